"""Recording overhead: a checked run with vs without the rerun recorder, same run.

For the free body and the quadrotor, 100,000 steps each: time ``pipeline.execute`` without
sinks (baseline: simulate + check every step) and with a :class:`RerunSink` saving to a
temporary .rrd (including the final flush and footer), alternating the two and keeping the
best of ``--repeat`` runs of each. Prints the ratio to the checked run, the file size per
1,000 steps, the floor (below) and the goal's ratio: recorded / floor at most 1.3 (issue 14;
the old goal, 1.25x the checked run, is below what rerun's encoder allows here).

Usage: ``python bench/bench_record.py [--steps N] [--repeat R]``

Where the time goes (see the ``attitude_lab.record.sink`` docstring): the checked run alone
keeps both cores busy (simulation thread + checking thread), so every CPU second the
recorder spends shows in wall time. Column ``floor`` is the same run with
:class:`FloorSink`, which writes only what the issue cannot do without (one Transform3D per
body per step, the float64 state) straight to rerun: rerun's own cost for that data.
Measured here, December 2026 (three runs): recorded / floor 1.41-1.46 (free body) and
1.33-1.36 (quadrotor), per step 1.30-1.36 and 1.26-1.30, fixed 36 / 50 ms (the stored
layout, ~30 ms of it); 284 / 537 kB per 1,000 steps (283 / 549 before issue 17's checks
added their error plots). The goal is NOT met at 100,000 steps.

The CPU split (last lines, on chunks checked beforehand) shows why, free body / quadrotor,
five runs on 15 December 2026: writing costs the recorder 1.0-1.3 / 1.6-1.9 us per step on
the calling thread and 1.0-1.15 / 1.9-2.2 us in rerun's threads, the floor 0.2-0.5 / 0.45-0.5
and 0.4-0.55 / 1.1-1.15. Half of rerun's writer is LZ4 (lz4_flex) over the uncompressed
chunks: 534 bytes per free-body step (the floor: ~270), of which the float64 row of 36
numbers is 292 with its offsets, the row ids and timelines 32 per entity, the plots ~90. The
same day the best-of-each ratio ranged 1.22-1.49 (free body) and 1.13-1.40 (quadrotor),
mostly with the floor's own speed (floor / checked 1.16-1.53).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

#: Goal (issue 14): the recorded run at most this many times the floor run (same machine,
#: same run), and no growth of the file size per 1,000 steps.
TARGET_OVER_FLOOR = 1.3
CASES = (("free_body", "spin_intermediate"), ("quadrotor", "hover"))
#: Steps of the short runs that measure the fixed cost (one chunk).
ONE_CHUNK = 4096


def _sim(name: str, keyframe: str):
    from attitude_lab.sim.harness import Simulation
    from attitude_lab.sim.models import load_model

    model, nm = load_model(name)
    return Simulation(model, name=nm, keyframe=keyframe)


def _run(name: str, keyframe: str, steps: int, path: Path | None) -> float:
    from attitude_lab.pipeline import execute, run_info
    from attitude_lab.record.sink import RerunSink

    sim = _sim(name, keyframe)
    sinks = []
    if path is not None:
        path.unlink(missing_ok=True)     # not timed: freeing the last run's file (~15 ms)
    t0 = time.perf_counter()
    if path is not None:
        sinks.append(RerunSink(sim.info, run_info(sim), save=path))
    execute(sim, steps, sinks=sinks)   # finish() flushes and closes the file
    return time.perf_counter() - t0


class FloorSink:
    """The least a recording that meets the issue can write, with no plots, no events and no
    integrity data: one Transform3D per body per step and the float64 state (time, qpos,
    qvel, xpos, xquat) in one column, straight to rerun. Its overhead is rerun's own cost
    for that data: a floor under what :class:`RerunSink` can reach."""

    def __init__(self, info, path: Path) -> None:
        import rerun as rr

        self.rr, self.info = rr, info
        self.rec = rr.RecordingStream("attitude-lab-floor")
        self.rec.set_sinks(rr.FileSink(str(path)))
        from attitude_lab.record.layout import body_entity_paths

        self.paths = body_entity_paths(info)

    def add(self, chunk, checks) -> None:
        import numpy as np

        import attitude_lab as al
        from attitude_lab.record.columns import float32_vectors, row_lists

        rr, n = self.rr, len(chunk)
        dense = np.concatenate([chunk.time.reshape(n, 1), chunk.qpos, chunk.qvel,
                                chunk.xpos[:, 1:].reshape(n, -1),
                                chunk.xquat[:, 1:].reshape(n, -1)], axis=1)
        idx = [rr.TimeColumn("step", sequence=chunk.step),
               rr.TimeColumn("sim_time", duration=chunk.time)]
        desc = rr.ComponentDescriptor("MujocoState:dense", archetype="attitude_lab.MujocoState")
        rows = row_lists(dense)
        self.rec.send_columns("/raw/mujoco", indexes=idx,
                              columns=[rr.ComponentColumn(desc, rr.AnyBatchValue(desc, rows))])
        t_desc = rr.Transform3D.descriptor_translation()
        q_desc = rr.Transform3D.descriptor_quaternion()
        for b in range(1, self.info.nbody):        # world poses: the cost of relative ones
            q = al.quat_wxyz_to_xyzw(chunk.xquat[:, b]).astype(np.float32)
            pos = float32_vectors(chunk.xpos[:, b], 3)
            cols = [rr.ComponentColumn(t_desc, rr.AnyBatchValue(t_desc, pos)),
                    rr.ComponentColumn(q_desc, rr.AnyBatchValue(q_desc, float32_vectors(q, 4)))]
            self.rec.send_columns(self.paths[b], indexes=idx, columns=cols)

    def finish(self, report) -> None:
        self.rec.flush()
        self.rec.disconnect()

    def abort(self, reason, partial_report=None) -> None:
        self.finish(None)


def _run_floor(name: str, keyframe: str, steps: int, path: Path) -> float:
    from attitude_lab.pipeline import execute

    sim = _sim(name, keyframe)
    path.unlink(missing_ok=True)
    t0 = time.perf_counter()
    execute(sim, steps, sinks=[FloorSink(sim.info, path)])
    return time.perf_counter() - t0


def cpu_split(name: str, keyframe: str, steps: int = 65536, repeat: int = 3
              ) -> dict[str, tuple[float, float]]:
    """CPU µs per step that writing costs, on chunks captured and checked beforehand (so
    that nothing else runs): ``(calling thread, rerun's threads)`` for :class:`RerunSink`
    and :class:`FloorSink`, best of ``repeat``, the first chunk and the closing flush
    excluded. The checked run keeps both cores busy, so this CPU shows in the wall time of
    a recorded run nearly in full."""
    from attitude_lab.checks.checker import RunChecker
    from attitude_lab.checks.suite import run_all
    from attitude_lab.pipeline import run_info
    from attitude_lab.record.sink import RerunSink
    from attitude_lab.sim.harness import copy_chunk

    sim = _sim(name, keyframe)
    chunks = [(c, run_all(sim.info, c, context={})) for c in map(copy_chunk, sim.run(steps))]
    n = steps - len(chunks[0][0])
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label in ("recorder", "floor"):
            best = (math.inf, math.inf)
            for _ in range(repeat):
                path = Path(tmp) / f"{label}.rrd"
                sink = (RerunSink(sim.info, run_info(sim), save=path) if label == "recorder"
                        else FloorSink(sim.info, path))
                flush = sink.rec.flush
                sink.add(*chunks[0])
                flush()
                c0, t0 = time.process_time(), time.thread_time()
                for chunk, checks in chunks[1:]:
                    sink.add(chunk, checks)
                flush()
                c, t = time.process_time() - c0, time.thread_time() - t0
                sink.finish(RunChecker(sim.info).report({}))
                best = min(best, (t, c - t), key=sum)
            out[label] = (best[0] / n * 1e6, best[1] / n * 1e6)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    ok = True
    splits: dict[str, dict[str, tuple[float, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'model':<10} {'steps':>8} {'checked':>9} {'recorded':>9} {'ratio':>6} "
              f"{'file':>9} {'per 1000 steps':>15} {'floor':>7} {'rec/floor':>9} "
              f"{'per step':>9} {'fixed':>8}  paired rec/floor")
        for name, kf in CASES:
            path = Path(tmp) / f"{name}.rrd"
            _run(name, kf, 2000, path)          # warm up imports, caches, rerun threads
            base, rec, floor, rec1, floor1 = [], [], [], [], []
            for _ in range(args.repeat):
                base.append(_run(name, kf, args.steps, None))
                rec.append(_run(name, kf, args.steps, path))
                floor.append(_run_floor(name, kf, args.steps, Path(tmp) / "floor.rrd"))
                rec1.append(_run(name, kf, ONE_CHUNK, Path(tmp) / "one.rrd"))
                floor1.append(_run_floor(name, kf, ONE_CHUNK, Path(tmp) / "floor1.rrd"))
            b, r, f = min(base), min(rec), min(floor)
            r1, f1 = min(rec1), min(floor1)
            size = os.path.getsize(path)
            ok &= r / f <= TARGET_OVER_FLOOR
            pairs = [x / y for x, y in zip(rec, floor, strict=True)]
            print(f"{name:<10} {args.steps:>8} {b:>8.3f}s {r:>8.3f}s {r / b:>6.2f} "
                  f"{size / 1e6:>7.1f}MB {size / args.steps * 1000 / 1e3:>11.1f} kB "
                  f"{f / b:>7.2f} {r / f:>9.2f} {(r - r1) / (f - f1):>9.2f} "
                  f"{(r1 - f1) * 1e3:>6.0f}ms  median {statistics.median(pairs):.2f} "
                  f"({min(pairs):.2f}-{max(pairs):.2f})")
            splits[name] = cpu_split(name, kf)
    print(f"target: recorded / floor <= {TARGET_OVER_FLOOR} -> {'met' if ok else 'NOT met'} "
          f"(floor: the same run writing only the body transforms and the float64 state, "
          f"see FloorSink)")
    print(f"per step: the same ratio for the steps after the first {ONE_CHUNK} (runs of "
          f"{args.steps} minus runs of {ONE_CHUNK} steps); fixed: what a recording costs "
          f"once more than the floor (a {ONE_CHUNK}-step run of each): mostly the stored "
          f"layout (built, then serialised by rerun); paired rec/floor: each repeat's "
          f"recorded run over its own floor run, median (min-max)")
    for name, sp in splits.items():
        (rt, rr_), (ft, fr) = sp["recorder"], sp["floor"]
        print(f"CPU per step of writing, {name} (chunks checked beforehand): recorder "
              f"{rt:.2f} us on the calling thread + {rr_:.2f} us in rerun's threads; floor "
              f"{ft:.2f} + {fr:.2f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
