"""Recording overhead: a checked run with vs without the rerun recorder, same run.

For the free body and the quadrotor, 100,000 steps each: time ``pipeline.execute`` without
sinks (baseline: simulate + check every step) and with a :class:`RerunSink` saving to a
temporary .rrd (including the final flush and footer), alternating the two and keeping the
best of ``--repeat`` runs of each. Prints the ratio (target: recording adds at most 25%,
i.e. ratio <= 1.25) and the file size per 1,000 steps.

Usage: ``python bench/bench_record.py [--steps N] [--repeat R] [--no-background]``

Where the time goes (see the ``attitude_lab.record.sink`` docstring for the per-component
numbers): the checked run alone already keeps both cores busy (simulation thread + checking
thread, ~0.23 s / ~0.45 s for 100,000 steps of the free body / quadrotor), so every CPU
second the recorder spends adds at least half a second of wall time. The recorder spends
~0.5 / ~0.85 s of CPU: ~0.3 / 0.5 s of NumPy (rebuild verification of xmat/site poses,
Euler angles, copies, poses) and ~0.15-0.3 s inside rerun (~20 ms per 100,000 rows per
entity). Measured here, December 2026: ratio ~2.6 (free body) and ~2.2-2.3 (quadrotor),
547 kB and 957 kB per 1,000 steps; the 25% target is NOT met on this machine — even logging
only the body transforms (no plots, no float64 data) measured 1.47x.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

TARGET_RATIO = 1.25
CASES = (("free_body", "spin_intermediate"), ("quadrotor", "hover"))


def _sim(name: str, keyframe: str):
    from attitude_lab.sim.harness import Simulation
    from attitude_lab.sim.models import load_model

    model, nm = load_model(name)
    return Simulation(model, name=nm, keyframe=keyframe)


def _run(name: str, keyframe: str, steps: int, path: Path | None,
         background: bool = True) -> float:
    from attitude_lab.pipeline import execute, run_info
    from attitude_lab.record.sink import RerunSink

    sim = _sim(name, keyframe)
    sinks = []
    t0 = time.perf_counter()
    if path is not None:
        sinks.append(RerunSink(sim.info, run_info(sim), save=path, background=background))
    execute(sim, steps, sinks=sinks)   # finish() flushes and closes the file
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-background", action="store_true",
                    help="encode on the caller's thread instead of the sink's worker")
    args = ap.parse_args()
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'model':<10} {'steps':>8} {'checked':>9} {'recorded':>9} {'ratio':>6} "
              f"{'file':>9} {'per 1000 steps':>15}")
        for name, kf in CASES:
            path = Path(tmp) / f"{name}.rrd"
            _run(name, kf, 2000, path)          # warm up imports, caches, rerun threads
            base, rec = [], []
            for _ in range(args.repeat):
                base.append(_run(name, kf, args.steps, None))
                rec.append(_run(name, kf, args.steps, path, not args.no_background))
            b, r = min(base), min(rec)
            size = os.path.getsize(path)
            ratio = r / b
            ok &= ratio <= TARGET_RATIO
            print(f"{name:<10} {args.steps:>8} {b:>8.3f}s {r:>8.3f}s {ratio:>6.2f} "
                  f"{size / 1e6:>7.1f}MB {size / args.steps * 1000 / 1e3:>11.1f} kB")
    print(f"target: ratio <= {TARGET_RATIO} -> {'met' if ok else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
