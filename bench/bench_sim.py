"""Benchmark: checked capture against the bare ``mj_step`` loop, and memory of a long run.

Measured in the same run, on the same model, integrator and timestep:

- bare: ``for _ in range(N): mujoco.mj_step(model, data)`` — MuJoCo alone, nothing kept;
- checked: :func:`attitude_lab.pipeline.execute` — every body's and site's pose captured at
  every step (frame sensors through ``mujoco.rollout``, simulated in a thread while the
  previous chunk is checked) and every check (a–e) run on every step;
- feedback: the same with a per-step Python policy (the ``mj_step1``/``mj_step2`` loop a
  flight controller needs), for information.

The checked run includes every check of :mod:`attitude_lab.checks.suite`, with the momentum
and energy checks against MuJoCo (issue 17) and, for the RK4 rows, the RK4 step check on
every ``DEFAULT_RK4_CHECK_EVERY``-th step (four ``mj_forward`` per checked step).

Also printed: where the CPU time of a checked step goes (the capture copy's rollout against
the plain model's, the chunk copy, each check function), and the marginal cost per step of
``attitude-lab run free_body --no-record`` (a 210 s run minus a 10 s run, fresh processes)
against a bare ``mj_step`` loop, as users run it.

Goal (issues 3 and 17): the checked free body and the checked quadrotor, 100,000 steps, at
most 1.5x the bare loop, with every check of the suite on. Measured December 2026 on this
2-core machine: free body 1.44-1.48 and quadrotor 1.44-1.53 in six quiet runs, up to 1.61
(once 1.76) and 1.59 in noisy periods; CPU of all threads 2.6-2.8x bare (before issue 17's
speed work: 1.88-1.99 and 2.18-2.24, with 3.2-3.9x). The two threads are nearly balanced
(free body ~2.1 us per step each), so the wall ratio follows the machine's noise.
Peak memory: a 10,000,000-step checked run (free body, RK4) in a fresh process; its peak RSS
minus the RSS before simulating must not depend on the run length (compared with a 100x
shorter run), and all 10,000,000 steps must be simulated and pass.

Run: ``python bench/bench_sim.py [--steps 100000] [--repeat 3] [--long-steps 10000000]
[--strict]``; ``--long-steps 0`` skips the memory measurement.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from attitude_lab.checks import suite
from attitude_lab.pipeline import execute
from attitude_lab.settings import DEFAULT_RK4_CHECK_EVERY
from attitude_lab.sim.harness import Simulation, copy_chunk
from attitude_lab.sim.models import load_model

TARGET_RATIO = 1.5
CASES = (("free_body", "spin_intermediate"), ("quadrotor", "hover"))


class _Feedback:
    """A per-step policy returning the keyframe controls (forces the Python step loop)."""

    def __init__(self, ctrl: np.ndarray) -> None:
        self.ctrl = ctrl

    def __call__(self, step, time, qpos, qvel, sensordata):
        return self.ctrl


def bare(model: mujoco.MjModel, key: int, n: int) -> tuple[float, float]:
    """(wall, CPU) seconds of the bare loop."""
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, key)
    step = mujoco.mj_step
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        step(model, d)
    return time.perf_counter() - t0, time.process_time() - c0


def checked(model: mujoco.MjModel, name: str, key: str, n: int,
            feedback: bool = False, integrator: str | None = None
            ) -> tuple[float, float, bool]:
    """(wall, CPU of all threads) seconds of a checked run, and whether it passed."""
    sim = Simulation(model, name=name, keyframe=key, integrator=integrator)
    if feedback:
        sim.set_policy(_Feedback(sim.data.ctrl.copy()))
    t0, c0 = time.perf_counter(), time.process_time()
    report = execute(sim, n)
    return time.perf_counter() - t0, time.process_time() - c0, report.passed


def profile(model: mujoco.MjModel, name: str, key: str) -> dict[str, float]:
    """CPU µs per step of the parts of a checked step (one 4096-step chunk, best of 5)."""
    sim = Simulation(model, name=name, keyframe=key)
    chunk = copy_chunk(list(sim.run(3 * 4096))[-1])
    n = len(chunk)
    out: dict[str, float] = {}

    def best(fn, reps=5):
        ts = []
        for _ in range(reps):
            t0 = time.process_time()
            fn()
            ts.append(time.process_time() - t0)
        return min(ts) / n * 1e6

    st0 = sim.initial_state()
    for label, m in (("rollout, capture copy", sim._cm), ("rollout, plain model", sim.model)):
        d = mujoco.MjData(m)
        st = np.empty((1, n, st0.size))
        se = np.empty((1, n, max(m.nsensordata, 1)))
        out[label] = best(lambda m=m, d=d, st=st, se=se: mj_rollout.rollout(
            m, d, st0, None, nstep=n, state=st, sensordata=se))
    buf = sim._ring[0]
    out["chunk copy + truth"] = best(lambda: sim._chunk(buf, 0, n))
    for fn, _names in suite.CHECKS:
        out[fn.__name__] = best(lambda fn=fn: fn(sim.info, chunk, None, {}))
    return out


def cli_marginal(repeat: int) -> tuple[float, float]:
    """µs per step: marginal cost of ``attitude-lab run free_body --no-record`` (210 s minus
    10 s, fresh processes, best of ``repeat``) and of a bare ``mj_step`` loop."""
    env = dict(os.environ)
    cmd = [sys.executable, "-m", "attitude_lab", "run", "free_body", "--no-record",
           "--duration"]

    def one(d: float) -> float:
        t0 = time.perf_counter()
        subprocess.run([*cmd, str(d)], env=env, capture_output=True, check=True)
        return time.perf_counter() - t0

    shorts, longs, bares = [], [], []
    model, _ = load_model("free_body")
    for _ in range(repeat):
        shorts.append(one(10))
        longs.append(one(210))
        bares.append(bare(model, 0, 200_000)[0])
    return (min(longs) - min(shorts)) / 200_000 * 1e6, min(bares) / 200_000 * 1e6


def _child_memory(n: int) -> None:
    """In a fresh process: RSS before and peak after a checked n-step free-body run."""
    import resource

    model, name = load_model("free_body")
    # RK4: MuJoCo's Euler/implicit integrators treat the gyroscopic term explicitly and the
    # spinning box's energy grows until it diverges after ~10^6 steps; RK4 stays bounded.
    sim = Simulation(model, name=name, keyframe="spin_intermediate", integrator="rk4")
    execute(sim, 1000)   # warm up: buffers, imports, first chunk
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = sim.step
    t0 = time.perf_counter()
    report = execute(sim, n)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    # the steps of this run (report.steps counts from step 0, the warm-up's included)
    print(json.dumps({"steps": sim.step - start, "rss_before_kb": before,
                      "rss_peak_kb": after, "wall_s": wall, "passed": report.passed}))


def memory(n: int) -> dict:
    p = subprocess.run([sys.executable, __file__, "--child-memory", str(n)],
                       capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--long-steps", type=int, default=10_000_000)
    ap.add_argument("--strict", action="store_true",
                    help="exit 1 when a checked/bare ratio is above the target")
    ap.add_argument("--child-memory", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_memory:
        _child_memory(args.child_memory)
        return 0

    n = args.steps
    load = os.getloadavg()
    print(f"bench_sim: {n} steps, best of {args.repeat}; load average {load[0]:.2f} "
          f"{load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    print(f"{'model':<10} {'bare':>8} {'checked':>8} {'ratio':>6} {'cpu ratio':>9} "
          f"{'bare/s':>10} {'checked/s':>10} {'feedback/s':>10}  checks  paired ratios")
    ok = True
    for name, key in CASES:
        model, _ = load_model(name)
        sim_model = Simulation(model, name=name, keyframe=key).model   # same options
        k = [model.key(i).name for i in range(model.nkey)].index(key)
        # interleaved, best of the repeats: a busy machine slows both sides alike
        bares, runs = [], []
        for _ in range(args.repeat):
            bares.append(bare(sim_model, k, n))
            runs.append(checked(model, name, key, n))
        tb, cb = min(t for t, _ in bares), min(c for _, c in bares)
        tc, cc = min(r[0] for r in runs), min(r[1] for r in runs)
        passed = all(r[2] for r in runs)
        tf = min(checked(model, name, key, n, feedback=True)[0] for _ in range(args.repeat))
        ratio = tc / tb
        ok = ok and ratio <= TARGET_RATIO
        pairs = sorted(r[0] / b[0] for r, b in zip(runs, bares, strict=True))
        print(f"{name:<10} {tb:>7.3f}s {tc:>7.3f}s {ratio:>6.2f} {cc / cb:>9.2f} "
              f"{n / tb:>10,.0f} {n / tc:>10,.0f} {n / tf:>10,.0f}  "
              f"{'passed' if passed else 'FAILED'}  median {pairs[len(pairs) // 2]:.2f} "
              f"({pairs[0]:.2f}-{pairs[-1]:.2f})")
    for name, key in CASES:
        model, _ = load_model(name)
        sim_model = Simulation(model, name=name, keyframe=key, integrator="rk4").model
        k = [model.key(i).name for i in range(model.nkey)].index(key)
        bares, runs = [], []
        for _ in range(args.repeat):
            bares.append(bare(sim_model, k, n // 2))
            runs.append(checked(model, name, key, n // 2, integrator="rk4"))
        tb, cb = min(t for t, _ in bares), min(c for _, c in bares)
        tc, cc = min(r[0] for r in runs), min(r[1] for r in runs)
        print(f"{name + ' rk4':<15} {tb:>7.3f}s {tc:>7.3f}s {tc / tb:>6.2f} {cc / cb:>9.2f}"
              f"  (RK4 step check on every {DEFAULT_RK4_CHECK_EVERY}th step, {n // 2} steps)"
              f"  {'passed' if all(r[2] for r in runs) else 'FAILED'}")
    for name, key in CASES:
        model, _ = load_model(name)
        prof = profile(model, name, key)
        checks = sum(v for k_, v in prof.items() if k_.startswith("check"))
        print(f"CPU per step, {name}: " + ", ".join(f"{k_} {v:.2f} us" for k_, v in
                                                   prof.items())
              + f"; all checks {checks:.2f} us")
    mc, mb = cli_marginal(max(2, args.repeat - 2))
    print(f"attitude-lab run free_body --no-record: marginal {mc:.2f} us/step, bare mj_step "
          f"{mb:.2f} us/step, ratio {mc / mb:.2f}")
    print("ratio: wall time checked / bare, best of each (the goal); cpu ratio: CPU time of "
          "all threads, i.e. the work done (the simulation thread overlaps the checks only "
          "when a second core is free); paired ratios: each repeat's checked / its own bare "
          "run, median (min-max), how much the machine's speed moved between repeats")
    print(f"target: checked free body and quadrotor <= {TARGET_RATIO}x bare -> "
          f"{'met' if ok else 'NOT met'}")

    if args.long_steps:
        short = memory(max(args.long_steps // 100, 10_000))
        long = memory(args.long_steps)
        for r in (short, long):
            grow = (r["rss_peak_kb"] - r["rss_before_kb"]) / 1024
            print(f"memory: {r['steps']:>11,} RK4 steps checked in {r['wall_s']:6.1f} s "
                  f"({r['steps'] / r['wall_s']:,.0f} steps/s): peak RSS "
                  f"{r['rss_peak_kb'] / 1024:.1f} MB, growth during the run {grow:.1f} MB")
        bounded = (long["steps"] == args.long_steps and long["passed"]
                   and (long["rss_peak_kb"] - long["rss_before_kb"])
                   <= (short["rss_peak_kb"] - short["rss_before_kb"]) + 16 * 1024)
        print(f"memory bounded by the chunk size (growth within 16 MB of a 100x shorter "
              f"run): {'yes' if bounded else 'NO'}")
        ok = ok and bounded
    return 0 if ok or not args.strict else 1


if __name__ == "__main__":
    sys.exit(main())
