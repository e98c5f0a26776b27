"""Benchmark: attitude-lab's rotation math against SciPy ``Rotation``, on one rotation and on
1,000,000 rotations.

For each operation the same work is timed in the same run with attitude-lab and with SciPy
(plain arrays in, plain arrays out, so SciPy's object construction is part of its cost); the
two are timed alternately, best of the repeats, so that both see the same machine load.

- One rotation (issue 11): the eight operations of a per-step loop, with the call floor —
  the time of ``np.array`` of the result's floats, what any function returning a new array
  from a computed value pays. Goal: ours/SciPy <= 0.5 for every operation (stretch 0.25).
- Batch: against a plain NumPy copy of the operation's input bytes — the memory floor: no
  implementation can be much faster than reading its input once. Goal (issues 2 and 11):
  every operation at least as fast as SciPy (ratio <= 1).

Also measured: the import time of ``attitude_lab`` in a fresh interpreter (goal < 0.2 s) and
that it imports neither mujoco, rerun nor scipy.

Run: ``python bench/bench_math.py [--n 1000000] [--repeat 5] [--strict]``. ``--strict``
exits with status 1 when a goal is missed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

import attitude_lab as al

IMPORT_BUDGET_S = 0.2
SINGLE_GOAL = 0.5      # ours / SciPy on one rotation (issue 11)
SINGLE_STRETCH = 0.25


@dataclass
class Row:
    """One benchmarked operation: times in seconds (best of the repeats)."""

    name: str
    ours: float
    scipy: float
    floor: float
    input_mb: float
    max_diff: float

    @property
    def ratio(self) -> float:
        return self.ours / self.scipy


def best_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Best wall time of ``repeat`` calls (after one warm-up call) and the last result."""
    result = fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def best_times(fns: list[Callable[[], Any]], repeat: int, number: int = 1
               ) -> list[tuple[float, Any]]:
    """Best time per call of each function, the functions timed in turn in every repeat
    (after one warm-up call each), and the last result of each."""
    results = [fn() for fn in fns]
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            for _ in range(number):
                results[i] = fn()
            best[i] = min(best[i], (time.perf_counter() - t0) / number)
    return list(zip(best, results, strict=True))


def copy_floor(arrays: list[np.ndarray], repeat: int) -> float:
    """Time of a plain NumPy copy of the same bytes (every input array once)."""
    return best_time(lambda: [a.copy() for a in arrays], repeat)[0]


def up_to_sign(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.minimum(np.abs(a - b).max(-1), np.abs(a + b).max(-1))))


def angle_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.angle(np.exp(1j * (a - b))))))


def run_ops(n: int, repeat: int, seed: int = 0) -> list[Row]:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = rng.normal(size=(n, 4))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    R = al.matrix_from_quat(q)
    # yaw ψ, pitch θ, roll φ: intrinsic zyx = eq. (7) = SciPy "ZYX" (uppercase = intrinsic)
    ypr = np.column_stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi / 2, np.pi / 2, n),
                           rng.uniform(-np.pi, np.pi, n)])

    def sp(x: np.ndarray) -> Rotation:
        return Rotation.from_quat(x, scalar_first=True)

    ops: list[tuple[str, list[np.ndarray], Callable[[], Any], Callable[[], Any],
                    Callable[[Any, Any], float]]] = [
        ("quat -> matrix", [q],
         lambda: al.matrix_from_quat(q),
         lambda: sp(q).as_matrix(),
         lambda a, b: float(np.max(np.abs(a - b)))),
        ("matrix -> quat", [R],
         lambda: al.quat_from_matrix(R),
         lambda: Rotation.from_matrix(R).as_quat(scalar_first=True),
         up_to_sign),
        ("quat multiply", [p, q],
         lambda: al.quat_multiply(p, q),
         lambda: (sp(p) * sp(q)).as_quat(scalar_first=True),
         up_to_sign),
        ("ZYX Euler -> quat", [ypr],
         lambda: al.quat_from_euler(ypr, "zyx", intrinsic=True),
         lambda: Rotation.from_euler("ZYX", ypr).as_quat(scalar_first=True),
         up_to_sign),
        ("quat -> ZYX Euler", [q],
         lambda: al.euler_from_quat(q, "zyx", intrinsic=True, return_lock=True)[0],
         lambda: sp(q).as_euler("ZYX"),
         angle_diff),
    ]
    rows = []
    for name, inputs, ours_fn, scipy_fn, diff in ops:
        (t_ours, out_ours), (t_scipy, out_scipy) = best_times([ours_fn, scipy_fn], repeat)
        rows.append(Row(name, t_ours, t_scipy, copy_floor(inputs, repeat),
                        sum(a.nbytes for a in inputs) / 1e6, diff(out_ours, out_scipy)))
    return rows


@dataclass
class SingleRow:
    """One operation on one rotation: seconds per call (best of the repeats)."""

    name: str
    ours: float
    scipy: float
    floor: float
    max_diff: float

    @property
    def ratio(self) -> float:
        return self.ours / self.scipy


def run_single(repeat: int, number: int = 2000, seed: int = 1) -> list[SingleRow]:
    """The per-step operations on ONE rotation (float64 arrays of shape (4,), (3,), ...)."""
    rng = np.random.default_rng(seed)
    q = al.quat_normalize(rng.normal(size=4))
    p = al.quat_normalize(rng.normal(size=4))
    R = al.matrix_from_quat(q)
    v = rng.normal(size=3)
    w = rng.normal(size=3)
    dt = 0.002
    ypr = np.array([0.7, -0.4, 2.1])
    T = al.transform_from_quat(q, v)
    t = T[:3, 3].copy()

    def sp(x: np.ndarray) -> Rotation:
        return Rotation.from_quat(x, scalar_first=True)

    ops: list[tuple[str, Callable[[], Any], Callable[[], Any], Callable[[Any, Any], float]]] = [
        ("matrix_from_quat", lambda: al.matrix_from_quat(q), lambda: sp(q).as_matrix(),
         lambda a, b: float(np.max(np.abs(a - b)))),
        ("quat_from_matrix", lambda: al.quat_from_matrix(R),
         lambda: Rotation.from_matrix(R).as_quat(scalar_first=True), _sign_free),
        ("quat_multiply", lambda: al.quat_multiply(p, q),
         lambda: (sp(p) * sp(q)).as_quat(scalar_first=True), _sign_free),
        ("quat_rotate", lambda: al.quat_rotate(q, v), lambda: sp(q).apply(v),
         lambda a, b: float(np.max(np.abs(a - b)))),
        ("euler_from_quat zyx", lambda: al.euler_from_quat(q, "zyx", intrinsic=True),
         lambda: sp(q).as_euler("ZYX"), lambda a, b: angle_diff(a[None], b[None])),
        ("quat_from_euler zyx", lambda: al.quat_from_euler(ypr, "zyx", intrinsic=True),
         lambda: Rotation.from_euler("ZYX", ypr).as_quat(scalar_first=True), _sign_free),
        ("quat_integrate", lambda: al.quat_integrate(q, w, dt),
         lambda: (sp(q) * Rotation.from_rotvec(w * dt)).as_quat(scalar_first=True),
         _sign_free),
        # SciPy's cheapest way to the same points (RigidTransform.from_matrix(T) is slower)
        ("transform_points", lambda: al.transform_points(T, v), lambda: sp(q).apply(v) + t,
         lambda a, b: float(np.max(np.abs(a - b)))),
    ]
    rows = []
    for name, ours_fn, scipy_fn, diff in ops:
        (t_ours, out), (t_scipy, ref) = best_times([ours_fn, scipy_fn], repeat, number)
        values = out.tolist()
        (t_floor, _), = best_times([lambda values=values: np.array(values)], repeat, number)
        rows.append(SingleRow(name, t_ours, t_scipy, t_floor, diff(out, ref)))
    return rows


def _sign_free(a: np.ndarray, b: np.ndarray) -> float:
    return up_to_sign(np.atleast_2d(a), np.atleast_2d(b))


def format_single(rows: list[SingleRow]) -> str:
    head = (f"{'one rotation':<22}{'ours us':>9}{'SciPy us':>10}{'ours/SciPy':>12}"
            f"{'floor us':>10}{'ours/floor':>12}{'max |diff|':>12}  verdict")
    lines = [head, "-" * len(head)]
    for r in rows:
        verdict = ("ok (stretch)" if r.ratio <= SINGLE_STRETCH else "ok" if r.ratio <= SINGLE_GOAL
                   else "MISSED")
        lines.append(f"{r.name:<22}{r.ours * 1e6:>9.2f}{r.scipy * 1e6:>10.2f}{r.ratio:>12.3f}"
                     f"{r.floor * 1e6:>10.2f}{r.ours / r.floor:>12.1f}{r.max_diff:>12.1e}  "
                     f"{verdict}")
    lines.append(f"goal ours/SciPy <= {SINGLE_GOAL:g} (stretch {SINGLE_STRETCH:g}); floor = "
                 f"np.array of the result's floats (the cost of returning a new array)")
    return "\n".join(lines)


def measure_import(repeat: int = 10) -> dict[str, Any]:
    """Import time of attitude_lab (and of numpy alone) in fresh interpreters, best of N."""
    code = ("import time, sys; t = time.perf_counter(); import {mod}; "
            "dt = time.perf_counter() - t; import json; "
            "print(json.dumps([dt, sorted(m for m in ('mujoco', 'rerun', 'scipy') "
            "if m in sys.modules)]))")
    result: dict[str, Any] = {}
    for mod in ("numpy", "attitude_lab"):
        times, heavy = [], []
        for _ in range(repeat):
            out = subprocess.run([sys.executable, "-c", code.format(mod=mod)], check=True,
                                 capture_output=True, text=True, timeout=120)
            dt, heavy = json.loads(out.stdout)
            times.append(dt)
        result[mod] = {"seconds": min(times), "heavy_modules": heavy}
    return result


def format_table(rows: list[Row], n: int) -> str:
    head = (f"{'op (N = ' + format(n, ',') + ')':<24}{'ours ms':>9}{'SciPy ms':>10}"
            f"{'ours/SciPy':>12}{'copy ms':>9}{'ours/copy':>11}{'max |diff|':>12}  verdict")
    lines = [head, "-" * len(head)]
    for r in rows:
        verdict = "ok (faster)" if r.ratio <= 1.0 else "SLOWER than SciPy"
        lines.append(f"{r.name:<24}{r.ours * 1e3:>9.1f}{r.scipy * 1e3:>10.1f}{r.ratio:>12.3f}"
                     f"{r.floor * 1e3:>9.1f}{r.ours / r.floor:>11.1f}{r.max_diff:>12.1e}  "
                     f"{verdict}")
    lines.append("copy = NumPy copy of the op's input bytes (the memory floor); "
                 "max |diff| = ours vs SciPy (quaternions up to sign, angles modulo 2π)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="rotations per op")
    parser.add_argument("--repeat", type=int, default=5, help="timed repeats (best is kept)")
    parser.add_argument("--strict", action="store_true",
                        help="exit 1 if an op is slower than SciPy or the import is too slow")
    args = parser.parse_args(argv)

    import scipy

    print(f"attitude-lab {al.__version__} | NumPy {np.__version__} | SciPy {scipy.__version__}"
          f" | Python {sys.version.split()[0]}")
    single = run_single(max(args.repeat, 5))
    print(format_single(single))
    print()
    rows = run_ops(args.n, args.repeat)
    print(format_table(rows, args.n))

    imp = measure_import()
    t_al = imp["attitude_lab"]["seconds"]
    t_np = imp["numpy"]["seconds"]
    heavy = imp["attitude_lab"]["heavy_modules"]
    print(f"\nimport attitude_lab: {t_al * 1e3:.0f} ms (of which NumPy alone: {t_np * 1e3:.0f} ms;"
          f" budget {IMPORT_BUDGET_S * 1e3:.0f} ms) — "
          f"{'ok' if t_al < IMPORT_BUDGET_S else 'OVER BUDGET'}; "
          f"mujoco/rerun/scipy imported: {', '.join(heavy) if heavy else 'none'}")

    failed = [r.name for r in rows if r.ratio > 1.0]
    failed += [f"{r.name} (one rotation)" for r in single if r.ratio > SINGLE_GOAL]
    if t_al >= IMPORT_BUDGET_S or heavy:
        failed.append("import")
    if failed:
        print(f"goal missed: {', '.join(failed)}")
    else:
        print(f"goal met: one rotation <= {SINGLE_GOAL:g}x SciPy, every batch op at least as "
              f"fast as SciPy, import within budget")
    return 1 if (failed and args.strict) else 0


if __name__ == "__main__":
    sys.exit(main())
