"""What recording costs the simulation loop: RunRecorder.frame() + close() against the
least any buffering can cost (the same loop copying into preallocated numpy arrays, then
`np.savez`), and against logging each value with its own `rr.log` call; and what drawing
the robot adds: `bodies()` (every body's pose, `--model-bodies`, 30 is the G1 and 10 the
mobile manipulator), the G1's moving markers (CoM, ZMP, DCM) and its support polygon, as a
ratio to frame() alone in the same run.

Last, a real G1 walk recorded both ways (`--walks` repeats): the run's wall time and file
size with the frames only against drawing the robot.

Run: `.venv/bin/python benchmarks/recorder_speed.py [--frames 10000] [--bodies 10]
[--scalars 20] [--model-bodies 30] [--repeats 5] [--walks 3]`. A measurement, not a test: it prints
numbers, asserts none.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import rerun as rr

from sim.model_geometry import BodyGeometry, GeomShape, ModelGeometry
from sim.recorder import RunRecorder


class Inputs:
    """What a MuJoCo loop hands the recorder: dicts of *views* updated in place each tick."""

    def __init__(self, frames: int, bodies: int, scalars: int, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.frames = frames
        self.pos_data = rng.normal(size=(frames, bodies, 3))
        q = rng.normal(size=(frames, bodies, 4))
        self.quat_data = q / np.linalg.norm(q, axis=2, keepdims=True)
        self.scalar_data = rng.normal(size=(frames, scalars))
        self.xpos = np.zeros((bodies, 3))  # like data.xpos
        self.xquat = np.zeros((bodies, 4))  # like data.xquat
        names = ["robot/base"] + [f"robot/link{j}" for j in range(1, bodies)]
        self.poses = {name: (self.xpos[j], self.xquat[j]) for j, name in enumerate(names)}
        self.scalar_names = [f"s{k:02d}" for k in range(scalars)]

    def tick(self, i: int) -> dict[str, float]:
        """Advance the 'simulation' to frame i; returns the scalars dict for that frame."""
        self.xpos[:] = self.pos_data[i]
        self.xquat[:] = self.quat_data[i]
        row = self.scalar_data[i]
        return {name: float(row[k]) for k, name in enumerate(self.scalar_names)}


def loop_only(inp: Inputs, out: Path) -> tuple[float, float]:
    """The inputs alone: the part of the cost that is the caller's, not the recorder's."""
    t0 = time.perf_counter()
    for i in range(inp.frames):
        inp.tick(i)
    return time.perf_counter() - t0, 0.0


def numpy_baseline(inp: Inputs, out: Path) -> tuple[float, float]:
    """Copy every value into preallocated arrays, write them with np.savez."""
    n, b = inp.frames, len(inp.poses)
    t = np.empty(n)
    pos, quat = np.empty((n, b, 3)), np.empty((n, b, 4))
    sc = np.empty((n, len(inp.scalar_names)))
    names = list(inp.poses)
    t0 = time.perf_counter()
    for i in range(n):
        scalars = inp.tick(i)
        t[i] = i * 0.02
        for j, name in enumerate(names):
            p, q = inp.poses[name]
            pos[i, j] = p
            quat[i, j] = q
        for k, v in enumerate(scalars.values()):
            sc[i, k] = v
    t1 = time.perf_counter()
    np.savez(out.with_suffix(".npz"), t=t, pos=pos, quat=quat, scalars=sc)
    return t1 - t0, time.perf_counter() - t1


def recorder(inp: Inputs, out: Path, flush_every: int = 1000) -> tuple[float, float]:
    """The real thing; `flush_every` trades the per-call overhead of rr.send_columns against
    how much a killed run can lose."""
    rec = RunRecorder(out, "bench", flush_every=flush_every)
    t0 = time.perf_counter()
    for i in range(inp.frames):
        scalars = inp.tick(i)
        rec.frame(i * 0.02, inp.poses, scalars)
    t1 = time.perf_counter()
    rec.close({"success": True})
    return t1 - t0, time.perf_counter() - t1


class FakeData:
    """What `bodies()` reads from mujoco.MjData: time, xpos, xquat (the rows it logs)."""

    def __init__(self, nbody: int, seed: int = 1) -> None:
        rng = np.random.default_rng(seed)
        self.time = 0.0
        self.xpos = rng.normal(size=(nbody + 1, 3))
        q = rng.normal(size=(nbody + 1, 4))
        self.xquat = q / np.linalg.norm(q, axis=1, keepdims=True)


def box_geometry(nbody: int) -> ModelGeometry:
    """`nbody` bodies of one box each (the geometry is static: its size does not matter
    per frame)."""
    box = GeomShape("box", "box", np.zeros(3), np.array([1.0, 0, 0, 0]),
                    np.array([0.05, 0.05, 0.1]), np.array([200, 200, 200, 255], np.uint8))
    return ModelGeometry(tuple(BodyGeometry(f"link{b}", b, (box,)) for b in range(1, nbody + 1)))


def recorder_drawing_the_robot(inp: Inputs, out: Path, model_bodies: int = 30,
                               walk: bool = True) -> tuple[float, float]:
    """frame() plus bodies() for `model_bodies` bodies, and with `walk` the G1's overlays:
    five markers per frame and a support polygon as sim/walk_recording.py draws it."""
    rec = RunRecorder(out, "bench")
    rec.log_geometry(box_geometry(model_bodies))
    data = FakeData(model_bodies)
    polygon = np.array([[0.1, 0.05, 0], [0.1, -0.15, 0], [-0.1, -0.15, 0], [-0.1, 0.05, 0]])
    t0 = time.perf_counter()
    for i in range(inp.frames):
        scalars = inp.tick(i)
        t = i * 0.02
        rec.frame(t, inp.poses, scalars)
        data.time = t
        data.xpos[1:] = inp.pos_data[i, :1]
        rec.bodies(data)
        if walk:
            rec.markers(t, {"com": data.xpos[1], "com_planned": data.xpos[2],
                            "com_floor": data.xpos[3], "zmp_planned": data.xpos[4],
                            "dcm": data.xpos[5]})
            # sim/walk_recording.py draws the support polygon every 10th frame and when the
            # support changes; it moves when a foot lands (every half second)
            if i % 10 == 0 or i % 25 == 0:
                rec.outline(t, "support_polygon", polygon + 0.1 * (i // 25))
    t1 = time.perf_counter()
    rec.close({"success": True})
    return t1 - t0, time.perf_counter() - t1


class FramesOnly:
    """Today's recording before the robot was drawn: the runner's frames only (a recorder
    that is not a RunRecorder gets no model(), bodies() or walk overlays)."""

    def __init__(self, rec: RunRecorder) -> None:
        self.rec = rec

    def frame(self, t, poses, scalars) -> None:
        self.rec.frame(t, poses, scalars)


def g1_walk(draw: bool, out: Path) -> tuple[float, int]:
    """Wall seconds of a real 1.5 m G1 walk (the closed loop, recording included) and the
    file's size; `draw` records the robot's geometry, poses and walk overlays too."""
    from scenarios.schema import Goal, Scenario, Start, Workspace
    from sim.episodes.hand_plans import unicycle_plan
    from sim.humanoid_runner import run_humanoid

    plan = unicycle_plan([("line", 1.5)], 0.15, 0.3, 0.4)
    scenario = Scenario(name="bench", robot="humanoid", workspace=Workspace((-5, 5), (-5, 5)),
                        start=Start(0.0, 0.0, 0.0), goal=Goal(1.5, 0.0, tau=0.0, tolerance=0.15))
    rec = RunRecorder(out, "bench", base_entity="robot/pelvis")
    t0 = time.perf_counter()
    result = run_humanoid(scenario, plan, recorder=rec if draw else FramesOnly(rec))
    rec.close(result.to_dict())
    return time.perf_counter() - t0, out.stat().st_size


def real_walks(repeats: int) -> None:
    """The same G1 walk recorded both ways, interleaved, best of `repeats` each."""
    best = {False: (float("inf"), 0), True: (float("inf"), 0)}
    for _ in range(repeats):
        for draw in (False, True):
            with tempfile.TemporaryDirectory() as d:
                wall, size = g1_walk(draw, Path(d) / "walk.rrd")
            best[draw] = min(best[draw], (wall, size))
    (w0, s0), (w1, s1) = best[False], best[True]
    print(f"G1 1.5 m walk, best of {repeats}: frames only {w0:.2f} s, {s0 / 1e6:.2f} MB; "
          f"robot drawn {w1:.2f} s, {s1 / 1e6:.2f} MB ({w1 / w0:.2f}x the run's wall time)")


def naive_rr_log(inp: Inputs, out: Path) -> tuple[float, float]:
    """One rr.log per pose and per scalar per frame (what frame() avoids)."""
    rec = rr.RecordingStream("locoman-bench", make_default=False)
    rec.set_sinks(rr.FileSink(str(out)))
    t0 = time.perf_counter()
    for i in range(inp.frames):
        scalars = inp.tick(i)
        rec.set_time("sim_time", duration=i * 0.02)
        for name, (p, q) in inp.poses.items():
            rec.log(name, rr.Transform3D(translation=p, quaternion=q[[1, 2, 3, 0]]))
        for name, v in scalars.items():
            rec.log(f"signals/{name}", rr.Scalars(v))
    t1 = time.perf_counter()
    rec.flush()
    rec.disconnect()
    return t1 - t0, time.perf_counter() - t1


def measure(
    fn: Callable[[Inputs, Path], tuple[float, float]], inp: Inputs, repeats: int
) -> tuple[float, float, int]:
    """Best (loop seconds, close seconds) of `repeats` (the machine is shared, so the minimum
    is the least noisy estimate), and the file size in bytes."""
    loops, closes, size = [], [], 0
    for r in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / f"run{r}.rrd"
            loop_s, close_s = fn(inp, out)
            loops.append(loop_s)
            closes.append(close_s)
            size = sum(f.stat().st_size for f in Path(d).iterdir())
    return min(loops), min(closes), size


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--bodies", type=int, default=10)
    ap.add_argument("--scalars", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--flush-every", type=int, nargs="+", default=[250, 1000, 5000])
    ap.add_argument("--naive-frames", type=int, default=500, help="frames for the rr.log run")
    ap.add_argument("--model-bodies", type=int, default=30, help="bodies drawn by bodies()")
    ap.add_argument("--walks", type=int, default=3,
                    help="repeats of a real G1 walk recorded both ways (0: skip)")
    args = ap.parse_args()

    inp = Inputs(args.frames, args.bodies, args.scalars)
    print(
        f"{args.frames} frames x {args.bodies} bodies x {args.scalars} scalars, "
        f"best of {args.repeats}"
    )
    print(f"{'variant':<34}{'loop s':>9}{'us/frame':>10}{'close ms':>10}{'file MB':>9}")
    rows = [("inputs only (caller's part)", loop_only, inp, args.repeats)]
    rows += [("numpy arrays + np.savez", numpy_baseline, inp, args.repeats)]
    for fe in args.flush_every:
        rows += [
            (f"RunRecorder flush_every={fe}", partial(recorder, flush_every=fe), inp, args.repeats)
        ]
    mb = args.model_bodies
    base_fe = 1000 if 1000 in args.flush_every else args.flush_every[0]
    rows += [(f"+ bodies() x{mb}", partial(recorder_drawing_the_robot, model_bodies=mb,
                                          walk=False), inp, args.repeats)]
    rows += [(f"+ bodies() x{mb} + G1 overlays", partial(recorder_drawing_the_robot,
                                                         model_bodies=mb), inp, args.repeats)]
    small = Inputs(args.naive_frames, args.bodies, args.scalars)
    rows += [(f"rr.log per value ({args.naive_frames} fr)", naive_rr_log, small, 1)]
    # Interleaved repeats (each variant once per round, the best round kept): the machine is
    # shared, and load that comes and goes would otherwise favour whichever ran in a lull.
    best: dict[str, list[float]] = {}
    for r in range(max(repeats for *_, repeats in rows)):
        for label, fn, data, repeats in rows:
            if r >= repeats:
                continue
            loop_s, close_s, size = measure(fn, data, 1)
            old = best.get(label)
            if old is None or loop_s + close_s < old[0] + old[1]:
                best[label] = [loop_s, close_s, size]
    results = {}
    for label, _, data, _ in rows:
        loop_s, close_s, size = best[label]
        results[label] = (loop_s + close_s) / data.frames
        print(
            f"{label:<34}{loop_s:>9.3f}{1e6 * loop_s / data.frames:>10.1f}"
            f"{1e3 * close_s:>10.1f}{size / 1e6:>9.2f}"
        )
    today = results[f"RunRecorder flush_every={base_fe}"] - results["inputs only (caller's part)"]
    for label in (f"+ bodies() x{mb}", f"+ bodies() x{mb} + G1 overlays"):
        cost = results[label] - results["inputs only (caller's part)"]
        print(f"{label}: {cost / today:.2f}x the recorder's own cost per frame (loop + close, "
              f"the caller's part taken out) of frame() alone with flush_every={base_fe}")
    if args.walks:
        real_walks(args.walks)


if __name__ == "__main__":
    main()
