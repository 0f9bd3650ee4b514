"""The `locoman` command line: plan, run, batch, campaign, inspect, warmup.

Exit codes: 0 success, 1 task not achieved (no plan, or the execution failed),
2 bad input (the message names the file, the key or flag and what is wrong; nothing is
written), 3 internal error (a bug: `locoman: internal error: ...` and the traceback),
130 interrupted. Every output goes through `scenarios.outputs`, checked before any work.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from planner.graph import DisconnectedPrimitiveGraph
from planner.psearch import PlanningError
from scenarios import api
from scenarios.execute import PlanRefused
from scenarios.outputs import (
    Output,
    OutputError,
    check_distinct,
    check_output,
    streamed,
    write_text,
)
from scenarios.schema import MAX_SEED, MODES, ScenarioError, load_scenario

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
MAX_BATCH_SEEDS = 100_000  # every run is simulated: more is a typo, not a batch
WORKERS_PER_CPU = 4        # local worker processes beyond this only thrash
MAX_WARMUP_ITERATIONS = 10_000  # a warm-up plans this many at most per robot and mode
INSPECT_TIMEOUT_S = 120.0  # a recording the reader cannot finish in this is reported as bad


class BadInput(Exception):
    """A user mistake outside the scenario file (an output path, a recording...)."""


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (ScenarioError, BadInput, OutputError, DisconnectedPrimitiveGraph,
            PlanningError) as err:
        print(f"locoman: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except PlanRefused as err:
        print(f"locoman: error: the plan was refused before simulation: {err}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("locoman: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as err:  # noqa: BLE001 - a bug: say so, show it, and exit 3 (not 1)
        print(f"locoman: internal error: {type(err).__name__}: {err}\n"
              "This is a bug in locoman, not a mistake in the input; please report it "
              "with the traceback below.", file=sys.stderr)
        traceback.print_exc(file=sys.stderr)
        return EXIT_INTERNAL


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="locoman", description="P-Search* loco-manipulation: "
                                "plan, run closed-loop in MuJoCo, record to Rerun, judge.")
    sub = p.add_subparsers(dest="command", required=True)

    plan = sub.add_parser("plan", help="plan only (no simulator)")
    plan.add_argument("scenario", help="a .toml file or the name of a bundled scenario")
    plan.add_argument("--seed", type=_seed, default=None)
    plan.add_argument("--mode", choices=MODES, default=None)
    plan.add_argument("--out", type=Path, default=None, help="write the plan as JSON")
    plan.set_defaults(handler=_cmd_plan)

    run = sub.add_parser("run", help="plan, execute headless in MuJoCo, record, judge")
    run.add_argument("scenario")
    run.add_argument("--seed", type=_seed, default=None)
    run.add_argument("--mode", choices=MODES, default=None)
    recording = run.add_mutually_exclusive_group()
    recording.add_argument("--rrd", type=Path, default=None,
                           help="recording path (default logs/<scenario>-<seed>.rrd; "
                           "-<seed>-<mode>.rrd for a --mode not the scenario's own)")
    recording.add_argument("--no-rrd", action="store_true", help="do not record")
    run.add_argument("--out", type=Path, default=None, help="write the result file (JSON)")
    run.add_argument("--replan", action=argparse.BooleanOptionalAction, default=True,
                     help="replan online when the world departs from the plan (default on)")
    run.add_argument("--video", type=Path, default=None, metavar="FILE.mp4",
                     help="render the run headless (tracking camera) into FILE.mp4 and the "
                          "recording")
    run.set_defaults(handler=_cmd_run)

    batch = sub.add_parser("batch", help="run many seeds and report success rates")
    batch.add_argument("scenarios", nargs="+")
    batch.add_argument("--seeds", type=int, required=True, help="seeds 0..N-1")
    batch.add_argument("--workers", type=int, default=1)
    batch.add_argument("--mode", choices=(*MODES, "both"), default=None,
                       help="default: each scenario's own mode")
    batch.add_argument("--out", type=Path, default=None, help="write the table (JSON); "
                       "finished runs go to OUT's .runs.jsonl beside it, and a re-run resumes")
    batch.add_argument("--backend", choices=("local", "ray"), default="local",
                       help="local worker processes (default) or Ray tasks")
    batch.add_argument("--address", default=None,
                       help="Ray cluster to connect to (default: RAY_ADDRESS, else a local one)")
    batch.add_argument("--ompl-log", type=Path, default=None,
                       help="also write the runs in OMPL's benchmark log format")
    batch.add_argument("--plot", type=Path, default=None,
                       help="also plot success rates and completion times (PNG)")
    batch.set_defaults(handler=_cmd_batch)

    campaign = sub.add_parser("campaign", help="one disturbance swept over magnitudes and "
                              "seeds, with and without replanning (exit 0 once the table "
                              "is made, whatever its rates)")
    campaign.add_argument("scenario")
    campaign.add_argument("--disturb", required=True, help="move_object, add_obstacle, push "
                          "or object_slip")
    campaign.add_argument("--magnitudes", required=True, help="comma-separated: m, or N s "
                          "for push, e.g. 0.05,0.1")
    campaign.add_argument("--seeds", type=int, required=True, help="seeds 0..N-1")
    campaign.add_argument("--replan", choices=("on", "off", "both"), default="both")
    campaign.add_argument("--workers", type=int, default=1)
    campaign.add_argument("--out", type=Path, default=None, help="write the table (JSON); "
                          "finished runs go to TABLE.runs.jsonl beside it, and a re-run "
                          "resumes from there")
    campaign.add_argument("--backend", choices=("local", "ray"), default="local",
                          help="where runs execute (default: local processes)")
    campaign.add_argument("--address", default=None,
                          help="Ray cluster address (default: RAY_ADDRESS, else a local Ray)")
    campaign.set_defaults(handler=_cmd_campaign)

    inspect = sub.add_parser("inspect", help="what a recording holds")
    inspect.add_argument("file", type=Path)
    inspect.add_argument("--json", action="store_true", help="machine-readable output")
    inspect.set_defaults(handler=_cmd_inspect)

    warmup = sub.add_parser("warmup", help="compile the planner's kernels into the cache "
                            "(make install runs it; later plans only load them)")
    warmup.add_argument("--iterations", type=_warmup_iterations, default=None,
                        help="iterations planned per bundled robot and mode "
                             "(default: enough to reach every kernel)")
    warmup.set_defaults(handler=_cmd_warmup)
    return p


def _cmd_warmup(args: argparse.Namespace) -> int:
    from scenarios.warmup import DEFAULT_ITERATIONS, warm_up

    report = warm_up(args.iterations or DEFAULT_ITERATIONS)
    print(report.format())
    if report.cold and report.unreached:
        print("warning: warmup: these kernels were not reached, so a run compiles them at "
              f"their first call: {', '.join(report.unreached)}", file=sys.stderr)
    return EXIT_OK


def _cmd_plan(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    out = _output(args.out, "--out")
    check_distinct([out], [Path(scenario.path)])
    plan = api.plan(scenario, seed=args.seed, mode=args.mode).plan
    if out is not None:
        write_text(out, plan.to_json())
    s = plan.summary()
    status = f"cost {plan.cost:.2f} s" if plan.found else "no plan found"
    print(f"{scenario.name} [{plan.mode}, seed {result_seed(scenario, args.seed)}]: {status}; "
          f"{s['iterations']} iterations, {s['nodes']} nodes, "
          f"{s['planning_time_s']:.2f} s planning, {s['waypoints']} waypoints"
          + (f" -> {args.out}" if args.out else ""))
    return EXIT_OK if plan.found else EXIT_FAILED


def _cmd_run(args: argparse.Namespace) -> int:
    from scenarios.execute import default_rrd_path

    scenario = load_scenario(args.scenario)
    seed = result_seed(scenario, args.seed)
    out = _output(args.out, "--out")
    other_mode = args.mode if args.mode not in (None, scenario.planner.mode) else None
    rrd = None if args.no_rrd else _output(
        args.rrd or default_rrd_path(scenario.name, seed, other_mode), "--rrd")
    if args.video is not None:
        if rrd is None:
            raise BadInput("--video: the video goes into the recording too; drop --no-rrd")
        if args.video.suffix.lower() != ".mp4":
            raise BadInput(f"--video {args.video}: the file must end in .mp4")
        from sim.video import VideoError, check_backend

        try:
            check_backend()
        except VideoError as err:
            raise BadInput(f"--video: {err}") from None
    video = _output(args.video, "--video")
    check_distinct([out, rrd, video], [Path(scenario.path)])
    result = api.run(scenario, seed=seed, mode=args.mode, rrd=rrd, video=video,
                     replan=args.replan).to_dict()
    if out is not None:
        write_text(out, json.dumps(result, indent=1))
    ex = result["execution"]
    verdict = "SUCCESS" if ex["success"] else f"FAILED ({ex['failure']})"
    plan = result["plan"]
    cost = f"{plan['cost']:.2f} s" if plan["found"] else "none"
    print(f"{scenario.name} [{result['mode']}, seed {seed}]: {verdict}; plan {cost} "
          f"in {plan['planning_time_s']:.2f} s; executed {ex['sim_time_s']:.2f} s sim "
          f"in {ex['wall_time_s']:.2f} s wall; goal error "
          + (f"{ex['goal_error_m']:.3f} m" if ex["goal_error_m"] is not None else "n/a")
          + (f"; {len(ex['replans'])} replans" if ex["replans"] else "")
          + (f"; recording {result['rrd']}" if result.get("rrd") else ""))
    return EXIT_OK if ex["success"] else EXIT_FAILED


def _cmd_batch(args: argparse.Namespace) -> int:
    from scenarios.backends import BackendUnavailable, make_backend
    from scenarios.batch import format_run_errors, run_log_path

    if not 0 < args.seeds <= MAX_BATCH_SEEDS:
        raise BadInput(f"--seeds must be a number of seeds in 1..{MAX_BATCH_SEEDS}, "
                       f"got {args.seeds}")
    _check_workers(args)
    scenarios = [load_scenario(name) for name in args.scenarios]
    out = _output(args.out, "--out")
    runs = run_log_path(args.out, scenarios, args.mode)
    runs_output = _output(runs, "the run log")
    ompl_log = _output(args.ompl_log, "--ompl-log")
    plot = _output(args.plot, "--plot")
    check_distinct([out, runs_output, ompl_log, plot], [Path(s.path) for s in scenarios])
    try:
        backend = make_backend(args.backend, args.workers, args.address)
    except BackendUnavailable as err:
        raise BadInput(str(err)) from None
    result = api.batch(scenarios, seeds=range(args.seeds), workers=args.workers,
                       mode=args.mode, progress=True, backend=backend, run_log=runs)
    table = result.to_dict()
    print(result.format())
    if errors := format_run_errors(table):
        print(errors, file=sys.stderr)
    print(f"runs: {runs}" + (f" ({table['resumed']} resumed)" if table["resumed"] else ""),
          file=sys.stderr)
    if out is not None:
        write_text(out, json.dumps(table, indent=1))
    if ompl_log is not None:
        from scenarios.batch_ompl import write_batch_ompl_log

        with streamed(ompl_log) as path:
            write_batch_ompl_log(path, table, scenarios)
    if plot is not None:
        from scenarios.batch_plot import write_batch_plot

        with streamed(plot) as path:
            write_batch_plot(path, table)
    return EXIT_OK if all(row["success_rate"] == 1.0 for row in table["rows"]) else EXIT_FAILED


def _cmd_campaign(args: argparse.Namespace) -> int:
    from scenarios.backends import BackendUnavailable, make_backend
    from scenarios.campaign import (
        KINDS,
        CampaignError,
        campaign_log_path,
        format_campaign,
        run_campaign,
    )

    if args.disturb not in KINDS:
        raise BadInput(f"--disturb must be one of {', '.join(KINDS)}, got {args.disturb!r}")
    try:
        magnitudes = [float(m) for m in args.magnitudes.split(",")]
    except ValueError:
        raise BadInput(f"--magnitudes must be comma-separated numbers, got "
                       f"{args.magnitudes!r}") from None
    if not magnitudes or not all(m > 0 and m < float("inf") for m in magnitudes):
        raise BadInput("--magnitudes must be positive finite numbers")
    if not 0 < args.seeds <= MAX_BATCH_SEEDS:
        raise BadInput(f"--seeds must be a number of seeds in 1..{MAX_BATCH_SEEDS}, "
                       f"got {args.seeds}")
    _check_workers(args)
    scenario = load_scenario(args.scenario)
    out = _output(args.out, "--out")
    runs = campaign_log_path(args.out, scenario, args.disturb)
    runs_output = _output(runs, "the run log")
    check_distinct([out, runs_output], [Path(scenario.path)])
    try:
        backend = make_backend(args.backend, args.workers, args.address)
    except BackendUnavailable as err:
        raise BadInput(str(err)) from None
    try:
        table = run_campaign(scenario, args.disturb, magnitudes, range(args.seeds),
                             replan=args.replan, workers=args.workers, backend=backend,
                             run_log=runs)
    except CampaignError as err:
        raise BadInput(str(err)) from None
    print(format_campaign(table))
    print(f"runs: {runs}" + (f" ({table['resumed']} resumed)" if table["resumed"] else ""),
          file=sys.stderr)
    if out is not None:
        write_text(out, json.dumps(table, indent=1))
    return EXIT_OK


def _check_workers(args: argparse.Namespace) -> None:
    """--workers within what this machine can run, and --address only for Ray."""
    cpus = os.cpu_count() or 1
    if not 0 < args.workers <= WORKERS_PER_CPU * cpus:
        raise BadInput(f"--workers must be in 1..{WORKERS_PER_CPU * cpus} (local processes: "
                       f"{WORKERS_PER_CPU} per CPU of this machine's {cpus}), got {args.workers}")
    if args.address is not None and args.backend != "ray":
        raise BadInput("--address is for --backend ray")


def _cmd_inspect(args: argparse.Namespace) -> int:
    from sim.rrd_inspect import RecordingError, format_inspection, inspect_recording

    path = args.file
    if path.exists() and not path.is_dir() and not path.is_file():
        raise BadInput(f"{path}: not a regular file (a device or fifo); inspect reads a "
                       "saved recording")
    try:
        # in a child process: the Rust reader can abort the process on a corrupt file
        info = inspect_recording(path, isolate=True, timeout=INSPECT_TIMEOUT_S)
    except RecordingError as err:
        raise BadInput(str(err)) from None
    print(json.dumps(info, indent=1) if args.json else format_inspection(info))
    return EXIT_OK


def result_seed(scenario, seed: int | None) -> int:
    return scenario.planner.seed if seed is None else seed


def _int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in lo..hi."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be in {lo}..{hi}, got {value}")
        return value
    return parse


_seed = _int_in(0, MAX_SEED)  # what the planner's generator accepts
_warmup_iterations = _int_in(1, MAX_WARMUP_ITERATIONS)


def _output(path: Path | None, flag: str) -> Output | None:
    """An output path checked before any work (see scenarios.outputs); None: not asked."""
    return None if path is None else check_output(path, flag)
