"""Cache-blocked evaluation of elementwise kernels on large batches.

NumPy is memory-bound on big arrays: a rotation formula of ~30 elementwise operations over
1,000,000 rotations streams ~30 arrays of 8 MB through memory. Evaluating the same formula
on blocks of a few thousand rows keeps the temporaries in cache, which makes the hot
conversions 2–10x faster (see bench/bench_math.py). Kernels see component-major blocks:
an input of shape (n, k) arrives as a contiguous (k, b) array, so ``w, x, y, z = qT``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

#: Rows per block: 4096 rows x a few dozen float64 temporaries fit in L2 cache.
BLOCK = 4096


def blockwise(kernel: Callable[..., Sequence[np.ndarray]], inputs: Sequence[np.ndarray],
              out_dims: Sequence[int], block: int = BLOCK) -> list[np.ndarray]:
    """Apply ``kernel`` to row blocks of 2-D ``inputs`` (all (n, k_i)); return (n, d_j) outputs.

    ``kernel(*blocks_T)`` receives contiguous (k_i, b) arrays and returns a sequence of
    (d_j, b) arrays, one per entry of ``out_dims``.
    """
    n = inputs[0].shape[0]
    outs = [np.empty((n, d)) for d in out_dims]
    for s in range(0, max(n, 1), block):
        e = min(s + block, n)
        if e <= s:
            break
        blocks = [np.ascontiguousarray(a[s:e].T) for a in inputs]
        res = kernel(*blocks)
        for o, r in zip(outs, res, strict=True):
            o[s:e] = r.T
    return outs


def matrix_from_quat_kernel(qT: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(4, b) quaternions (w, x, y, z) -> (9, b) row-major rotation and (1, b) squared norm.

    Uses ``s = 2 / |q|²`` so the matrix is exact for any non-zero norm (the caller checks
    the returned norms: zero gives NaN here and an error there).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return _matrix_from_quat(qT)


def _matrix_from_quat(qT: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w, x, y, z = qT
    n2 = w * w + x * x + y * y + z * z
    s = 2.0 / n2
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    out = np.empty((9, qT.shape[1]))
    np.subtract(1.0, yy + zz, out=out[0])
    np.subtract(xy, wz, out=out[1])
    np.add(xz, wy, out=out[2])
    np.add(xy, wz, out=out[3])
    np.subtract(1.0, xx + zz, out=out[4])
    np.subtract(yz, wx, out=out[5])
    np.subtract(xz, wy, out=out[6])
    np.add(yz, wx, out=out[7])
    np.subtract(1.0, xx + yy, out=out[8])
    return out, n2[None, :]


def quat_from_matrix_kernel(RT: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(9, b) row-major matrices -> (4, b) unit quaternions with w >= 0, and (2, b) stats.

    Shepperd's method, branch-free: the four candidate vectors (each proportional to the
    quaternion, one per largest component) are formed and the best-conditioned one is
    selected per column. Stats rows: max |RᵀR − I| and det R, for validation.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = RT
    b = RT.shape[1]
    tr = r00 + r11 + r22
    d21, d02, d10 = r21 - r12, r02 - r20, r10 - r01
    s10, s02, s21 = r10 + r01, r02 + r20, r21 + r12
    cand = np.empty((4, 4, b))
    cand[0, 0] = 1.0 + tr
    cand[0, 1] = d21
    cand[0, 2] = d02
    cand[0, 3] = d10
    cand[1, 0] = d21
    cand[1, 1] = 1.0 + 2.0 * r00 - tr
    cand[1, 2] = s10
    cand[1, 3] = s02
    cand[2, 0] = d02
    cand[2, 1] = s10
    cand[2, 2] = 1.0 + 2.0 * r11 - tr
    cand[2, 3] = s21
    cand[3, 0] = d10
    cand[3, 1] = s02
    cand[3, 2] = s21
    cand[3, 3] = 1.0 + 2.0 * r22 - tr
    diag = np.stack([cand[0, 0], cand[1, 1], cand[2, 2], cand[3, 3]])
    choice = np.argmax(diag, axis=0)
    q = np.take_along_axis(cand, choice[None, None, :], axis=0)[0]
    scale = np.copysign(1.0, q[0]) / np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]
                                             + q[3] * q[3])
    q *= scale
    stats = np.empty((2, b))
    # RᵀR − I from column dot products
    c0c0 = r00 * r00 + r10 * r10 + r20 * r20 - 1.0
    c1c1 = r01 * r01 + r11 * r11 + r21 * r21 - 1.0
    c2c2 = r02 * r02 + r12 * r12 + r22 * r22 - 1.0
    c0c1 = r00 * r01 + r10 * r11 + r20 * r21
    c0c2 = r00 * r02 + r10 * r12 + r20 * r22
    c1c2 = r01 * r02 + r11 * r12 + r21 * r22
    np.maximum.reduce([np.abs(c0c0), np.abs(c1c1), np.abs(c2c2), np.abs(c0c1), np.abs(c0c2),
                       np.abs(c1c2)], out=stats[0])
    stats[1] = (r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20)
                + r02 * (r10 * r21 - r11 * r20))
    return q, stats


def euler_from_quat_kernel(qT: np.ndarray, *, i: int, j: int, k: int, symmetric: bool,
                           sign: int, intrinsic: bool, lock_tol: float, exact_tol: float
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Bernardes–Viollet decomposition of (4, b) quaternions (any non-zero scale).

    ``i, j, k`` are the axes of the equivalent EXTRINSIC sequence (k already replaced for
    symmetric sequences), ``sign`` the permutation parity. Rows whose middle angle is within
    ``lock_tol`` of the singularity are flagged; within ``exact_tol`` (where the split of
    first and third angle is lost to rounding) the third angle is set to 0. Returns (3, b)
    angles in the caller's order, each of the first/third in (−π, π], and a (2, b) array:
    lock flag (0/1) and squared norm.
    """
    w, qi, qj, qk = qT[0], qT[1 + i], qT[1 + j], qT[1 + k] * sign
    if symmetric:
        a, b, c, d = w, qi, qj, qk
    else:
        a, b, c, d = w - qj, qi + qk, qj + w, qk - qi
    n = qT.shape[1]
    angles = np.empty((3, n))
    mid = 2.0 * np.arctan2(np.hypot(c, d), np.hypot(a, b))
    lock = (np.abs(mid) <= lock_tol) | (np.abs(mid - np.pi) <= lock_tol)
    lock0 = np.abs(mid) <= exact_tol
    lockpi = np.abs(mid - np.pi) <= exact_tol
    exact = lock0 | lockpi
    half_sum = np.arctan2(b, a)
    half_diff = np.arctan2(d, c)
    first, third = (2, 0) if intrinsic else (0, 2)
    np.subtract(half_sum, half_diff, out=angles[first])
    np.add(half_sum, half_diff, out=angles[third])
    if exact.any():
        # only the sum (at 0) or difference (at π) is defined: third angle := 0
        angles[2][exact] = 0.0
        angles[0][lock0] = 2.0 * half_sum[lock0]
        angles[0][lockpi] = (2.0 * half_diff[lockpi]) * (1.0 if intrinsic else -1.0)
    angles[1] = mid
    if not symmetric:
        angles[third] *= sign
        angles[1] -= np.pi / 2
    angles[angles <= -np.pi] += 2 * np.pi
    angles[angles > np.pi] -= 2 * np.pi
    extra = np.empty((2, n))
    extra[0] = lock
    extra[1] = qT[0] * qT[0] + qT[1] * qT[1] + qT[2] * qT[2] + qT[3] * qT[3]
    return angles, extra
