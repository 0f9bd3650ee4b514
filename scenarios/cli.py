"""The `locoman` command line: plan, run, batch, campaign, inspect.

Exit codes: 0 success, 1 task not achieved (no plan, or the execution failed),
2 bad input (the message names the file, the key and what is wrong).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from planner.graph import DisconnectedPrimitiveGraph
from planner.psearch import PlanningError
from scenarios import api
from scenarios.execute import PlanRefused
from scenarios.schema import MODES, ScenarioError, load_scenario

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class BadInput(Exception):
    """A user mistake outside the scenario file (an output path, a recording...)."""


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (ScenarioError, BadInput, DisconnectedPrimitiveGraph, PlanningError) as err:
        print(f"locoman: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except PlanRefused as err:
        print(f"locoman: error: the plan was refused before simulation: {err}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("locoman: interrupted", file=sys.stderr)
        return 130


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="locoman", description="P-Search* loco-manipulation: "
                                "plan, run closed-loop in MuJoCo, record to Rerun, judge.")
    sub = p.add_subparsers(dest="command", required=True)

    plan = sub.add_parser("plan", help="plan only (no simulator)")
    plan.add_argument("scenario", help="a .toml file or the name of a bundled scenario")
    plan.add_argument("--seed", type=int, default=None)
    plan.add_argument("--mode", choices=MODES, default=None)
    plan.add_argument("--out", type=Path, default=None, help="write the plan as JSON")
    plan.set_defaults(handler=_cmd_plan)

    run = sub.add_parser("run", help="plan, execute headless in MuJoCo, record, judge")
    run.add_argument("scenario")
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--mode", choices=MODES, default=None)
    run.add_argument("--rrd", type=Path, default=None,
                     help="recording path (default logs/<scenario>-<seed>.rrd)")
    run.add_argument("--no-rrd", action="store_true", help="do not record")
    run.add_argument("--out", type=Path, default=None, help="write the result file (JSON)")
    run.add_argument("--replan", action=argparse.BooleanOptionalAction, default=True,
                     help="replan online when the world departs from the plan (default on)")
    run.set_defaults(handler=_cmd_run)

    batch = sub.add_parser("batch", help="run many seeds and report success rates")
    batch.add_argument("scenarios", nargs="+")
    batch.add_argument("--seeds", type=int, required=True, help="seeds 0..N-1")
    batch.add_argument("--workers", type=int, default=1)
    batch.add_argument("--mode", choices=(*MODES, "both"), default=None,
                       help="default: each scenario's own mode")
    batch.add_argument("--out", type=Path, default=None, help="write the table (JSON)")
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
    campaign.add_argument("--out", type=Path, default=None, help="write the table (JSON)")
    campaign.set_defaults(handler=_cmd_campaign)

    inspect = sub.add_parser("inspect", help="what a recording holds")
    inspect.add_argument("file", type=Path)
    inspect.add_argument("--json", action="store_true", help="machine-readable output")
    inspect.set_defaults(handler=_cmd_inspect)
    return p


def _cmd_plan(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    _check_writable(args.out)
    plan = api.plan(scenario, seed=args.seed, mode=args.mode).plan
    if args.out is not None:
        plan.save(args.out)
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
    _check_writable(args.out)
    rrd = None if args.no_rrd else (args.rrd or default_rrd_path(scenario.name, seed))
    _check_writable(rrd)
    result = api.run(scenario, seed=seed, mode=args.mode, rrd=rrd,
                     replan=args.replan).to_dict()
    if args.out is not None:
        _write_json(args.out, result)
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
    if args.seeds <= 0:
        raise BadInput("--seeds must be a positive number of seeds")
    if args.workers <= 0:
        raise BadInput("--workers must be positive")
    scenarios = [load_scenario(name) for name in args.scenarios]
    _check_writable(args.out)
    table = api.batch(scenarios, seeds=range(args.seeds), workers=args.workers, mode=args.mode,
                      progress=True)
    print(table.format())
    if args.out is not None:
        _write_json(args.out, table.to_dict())
    return EXIT_OK if all(row["success_rate"] == 1.0 for row in table.rows) else EXIT_FAILED


def _cmd_campaign(args: argparse.Namespace) -> int:
    from scenarios.campaign import KINDS, CampaignError, format_campaign, run_campaign

    if args.disturb not in KINDS:
        raise BadInput(f"--disturb must be one of {', '.join(KINDS)}, got {args.disturb!r}")
    try:
        magnitudes = [float(m) for m in args.magnitudes.split(",")]
    except ValueError:
        raise BadInput(f"--magnitudes must be comma-separated numbers, got "
                       f"{args.magnitudes!r}") from None
    if not magnitudes or not all(m > 0 and m < float("inf") for m in magnitudes):
        raise BadInput("--magnitudes must be positive finite numbers")
    if args.seeds <= 0:
        raise BadInput("--seeds must be a positive number of seeds")
    if args.workers <= 0:
        raise BadInput("--workers must be positive")
    scenario = load_scenario(args.scenario)
    _check_writable(args.out)
    try:
        table = run_campaign(scenario, args.disturb, magnitudes, range(args.seeds),
                             replan=args.replan, workers=args.workers)
    except CampaignError as err:
        raise BadInput(str(err)) from None
    print(format_campaign(table))
    if args.out is not None:
        _write_json(args.out, table)
    return EXIT_OK


def _cmd_inspect(args: argparse.Namespace) -> int:
    from sim.rrd_inspect import RecordingError, format_inspection, inspect_recording

    try:
        info = inspect_recording(args.file)
    except RecordingError as err:
        raise BadInput(str(err)) from None
    print(json.dumps(info, indent=1) if args.json else format_inspection(info))
    return EXIT_OK


def result_seed(scenario, seed: int | None) -> int:
    return scenario.planner.seed if seed is None else seed


def _check_writable(path: Path | None) -> None:
    """Refuse an output path before any work is done, so nothing is lost to a typo."""
    if path is None:
        return
    parent = Path(path).parent
    if parent.exists() and not parent.is_dir():
        raise BadInput(f"{path}: the parent {parent} is not a folder")
    if not parent.exists():
        try:
            parent.mkdir(parents=True)
        except OSError as err:
            raise BadInput(f"{path}: cannot create folder {parent}: {err.strerror}") from None
    if Path(path).is_dir():
        raise BadInput(f"{path}: is a folder, not a file")


def _write_json(path: Path, data: dict) -> None:
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(path)
