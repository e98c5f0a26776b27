"""Euler angles for all 12 sequences, intrinsic and extrinsic (handout eqs. 5–7).

Conventions: docs/conventions.md. ``seq`` is three lowercase axis letters, ``intrinsic`` a
required keyword, and ``angles[..., i]`` is the rotation about axis ``seq[i]``:

- ``intrinsic=True`` (rotating axes): ``R = R_seq[0](a0) @ R_seq[1](a1) @ R_seq[2](a2)``,
  ``q = q0 ⊗ q1 ⊗ q2``. ``seq="zyx"`` with (yaw ψ, pitch θ, roll φ) is eq. (7).
- ``intrinsic=False`` (fixed axes): ``R = R_seq[2](a2) @ R_seq[1](a1) @ R_seq[0](a0)``,
  ``q = q2 ⊗ q1 ⊗ q0`` (the composition order of eq. 20).

Decomposition ranges: first and third angle in (−π, π]; middle angle in [−π/2, π/2] for
Tait–Bryan sequences (three different axes) and [0, π] for classic sequences (first = third).
Gimbal lock: when the middle angle is within ``GIMBAL_LOCK_TOL`` of ±π/2 (Tait–Bryan), resp.
of 0 or π (classic), the first and third angles are ill-conditioned (only their sum or
difference is well defined): such rotations are flagged and one ``GimbalLockWarning`` is
issued per call (``return_lock=True`` returns the mask instead of warning). Where the
singularity is exact to rounding (within ``GIMBAL_EXACT_TOL``) the third angle is set to 0
and the first absorbs the rotation. In every case the angles reproduce the rotation to
~1e-12.

Decomposition uses the direct quaternion method of Bernardes & Viollet (2022, PLoS ONE
17(11): e0276302), which handles all 12 sequences with one formula.
"""

from __future__ import annotations

import warnings
from functools import partial
from typing import Any

import numpy as np

from attitude_lab.math._kernels import blockwise, euler_from_quat_kernel
from attitude_lab.math._validate import as_array
from attitude_lab.math.quaternion import check_unit_norm2, matrix_from_quat, quat_from_matrix

#: The 12 sequences: 6 Tait–Bryan (roll-pitch-yaw), then 6 classic (proper) Euler.
EULER_SEQUENCES: tuple[str, ...] = (
    "xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
    "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
)

#: Middle-angle distance from the singularity (radians) treated as gimbal lock. Below it the
#: first and third angles cannot be separated to better than ~1e-9 rad.
GIMBAL_LOCK_TOL = 1e-7

#: Middle-angle distance from the singularity below which the split between first and third
#: angle is lost to rounding; the third angle is then set to 0 (error <= 1e-14 * |angle|).
GIMBAL_EXACT_TOL = 1e-14


class GimbalLockWarning(UserWarning):
    """Issued (once per call) when a decomposition hits gimbal lock; filter it by class."""


def _parse_seq(seq: Any) -> tuple[int, int, int]:
    if not isinstance(seq, str):
        raise TypeError(f"seq must be a string of three axis letters such as 'zyx', got "
                        f"{type(seq).__name__}")
    if len(seq) == 3 and seq != seq.lower() and set(seq.lower()) <= set("xyz"):
        raise ValueError(
            f"seq must be lowercase, got {seq!r}: letter case means opposite things in "
            f"SciPy (uppercase = intrinsic) and MuJoCo (lowercase = intrinsic), so "
            f"attitude-lab takes seq={seq.lower()!r} with an explicit intrinsic=True/False; "
            f"euler_seq_from_mujoco() translates a MuJoCo eulerseq string")
    if len(seq) != 3 or not set(seq) <= set("xyz"):
        raise ValueError(f"seq must be three letters from 'x', 'y', 'z' such as 'zyx', got "
                         f"{seq!r}")
    if seq[0] == seq[1] or seq[1] == seq[2]:
        raise ValueError(f"seq {seq!r} rotates twice in a row about the same axis; valid "
                         f"sequences are {', '.join(EULER_SEQUENCES)}")
    return tuple("xyz".index(c) for c in seq)  # type: ignore[return-value]


def _check_intrinsic(intrinsic: Any) -> bool:
    if not isinstance(intrinsic, bool | np.bool_):
        raise TypeError(f"intrinsic must be True (rotating axes) or False (fixed axes), got "
                        f"{intrinsic!r}")
    return bool(intrinsic)


def quat_from_euler(angles: Any, seq: str, *, intrinsic: bool) -> np.ndarray:
    """Quaternion of Euler angles; matches MuJoCo's ``mju_euler2Quat``.

    Parameters
    ----------
    angles : (..., 3) array_like
        Radians, in the order of ``seq``.
    seq : str
        Three lowercase letters, e.g. ``"zyx"``.
    intrinsic : bool, keyword-only
        True: rotating axes, ``q = q0 ⊗ q1 ⊗ q2``; False: fixed axes, ``q = q2 ⊗ q1 ⊗ q0``.

    Returns
    -------
    (..., 4) array, (w, x, y, z), unit (not sign-canonicalized, like MuJoCo)
    """
    axes = _parse_seq(seq)
    intrinsic = _check_intrinsic(intrinsic)
    a = as_array(angles, "angles", (3,), plural=True)
    half = 0.5 * a
    c = np.cos(half)
    s = np.sin(half)
    order = (0, 1, 2) if intrinsic else (2, 1, 0)
    # q = e[order[0]] ⊗ e[order[1]] ⊗ e[order[2]], each e a rotation about one axis:
    # multiply out with the sparsity of elementary quaternions (fast, no 4x4 products).
    i0 = order[0]
    q = np.zeros((*a.shape[:-1], 4))
    q[..., 0] = c[..., i0]
    q[..., 1 + axes[i0]] = s[..., i0]
    for k in order[1:]:
        ax = axes[k]
        ck, sk = c[..., k], s[..., k]
        w, v = q[..., 0], q[..., 1:]
        # (w, v) ⊗ (ck, sk e_ax) = (w ck − sk v_ax, ck v + w sk e_ax + sk (v × e_ax))
        out = np.empty_like(q)
        out[..., 0] = w * ck - sk * v[..., ax]
        out[..., 1:] = v * ck[..., None]
        out[..., 1 + ax] += w * sk
        j, m = (ax + 1) % 3, (ax + 2) % 3
        # v × e_ax: component j gets v_m, component m gets −v_j
        out[..., 1 + j] += sk * v[..., m]
        out[..., 1 + m] -= sk * v[..., j]
        q = out
    return q


def matrix_from_euler(angles: Any, seq: str, *, intrinsic: bool) -> np.ndarray:
    """Rotation matrix of Euler angles (eqs. 5–7).

    ``matrix_from_euler([ψ, θ, φ], "zyx", intrinsic=True) = Rz(ψ) @ Ry(θ) @ Rx(φ)`` (eq. 7).

    Parameters
    ----------
    angles : (..., 3) array_like, radians, in the order of ``seq``
    seq : str, three lowercase letters
    intrinsic : bool, keyword-only

    Returns
    -------
    (..., 3, 3) array
    """
    return matrix_from_quat(quat_from_euler(angles, seq, intrinsic=intrinsic))


def _decompose(q: np.ndarray, axes: tuple[int, int, int], intrinsic: bool
               ) -> tuple[np.ndarray, np.ndarray]:
    """Angles and lock mask of validated (..., 4) quaternions (unit within tolerance)."""
    # Work on the equivalent extrinsic sequence: intrinsic (a, b, c) == extrinsic (c, b, a).
    i, j, k = (axes[2], axes[1], axes[0]) if intrinsic else axes
    symmetric = i == k
    if symmetric:
        k = 3 - i - j
    sign = (i - j) * (j - k) * (k - i) // 2  # +1 for a cyclic (even) permutation, else −1
    kernel = partial(euler_from_quat_kernel, i=i, j=j, k=k, symmetric=symmetric, sign=sign,
                     intrinsic=intrinsic, lock_tol=GIMBAL_LOCK_TOL,
                     exact_tol=GIMBAL_EXACT_TOL)
    angles, extra = blockwise(kernel, [q.reshape(-1, 4)], [3, 2])
    batch = q.shape[:-1]
    check_unit_norm2(extra[:, 1].reshape(batch), "q")
    return angles.reshape(*batch, 3), extra[:, 0].astype(bool).reshape(batch)


def _warn_lock(lock: np.ndarray, seq: str) -> None:
    if lock.any():
        n = int(np.count_nonzero(lock))
        total = int(lock.size)
        warnings.warn(GimbalLockWarning(
            f"gimbal lock in {n} of {total} rotation(s) for seq={seq!r}: only the sum or "
            f"difference of the first and third angle is defined, so the third angle was set "
            f"to 0 (the angles still reproduce the rotation); pass return_lock=True to get "
            f"the mask without this warning"), stacklevel=4)


def euler_from_quat(q: Any, seq: str, *, intrinsic: bool, return_lock: bool = False
                    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Euler angles of unit quaternions (inverse of ``quat_from_euler``).

    Parameters
    ----------
    q : (..., 4) array_like, (w, x, y, z), unit
    seq : str, three lowercase letters
    intrinsic : bool, keyword-only
    return_lock : bool, keyword-only
        If True, return ``(angles, lock)`` and issue no warning.

    Returns
    -------
    angles : (..., 3) array
        Radians in the order of ``seq``; ranges in the module docstring.
    lock : (...) bool array, only with ``return_lock=True``
        True where the rotation is at gimbal lock (third angle set to 0).

    Warns
    -----
    GimbalLockWarning
        Once per call if any rotation is at gimbal lock (unless ``return_lock``).
    """
    return _euler(as_array(q, "q", (4,)), seq, intrinsic, return_lock)


def euler_from_matrix(R: Any, seq: str, *, intrinsic: bool, return_lock: bool = False
                      ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Euler angles of rotation matrices (inverse of ``matrix_from_euler``).

    Parameters
    ----------
    R : (..., 3, 3) array_like, a rotation (validated)
    seq : str, three lowercase letters
    intrinsic : bool, keyword-only
    return_lock : bool, keyword-only
        If True, return ``(angles, lock)`` and issue no warning.

    Returns
    -------
    angles : (..., 3) array, radians in the order of ``seq``
    lock : (...) bool array, only with ``return_lock=True``

    Warns
    -----
    GimbalLockWarning
        Once per call if any rotation is at gimbal lock (unless ``return_lock``).
    """
    _parse_seq(seq)  # report a bad seq before validating R
    return _euler(quat_from_matrix(R), seq, intrinsic, return_lock)


def _euler(q: np.ndarray, seq: str, intrinsic: Any, return_lock: bool
           ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Shared tail of the two decompositions: (angles[, lock]) with the warning policy."""
    axes = _parse_seq(seq)
    intrinsic = _check_intrinsic(intrinsic)
    angles, lock = _decompose(q, axes, intrinsic)
    if return_lock:
        return angles, lock
    _warn_lock(lock, seq)
    return angles


def gimbal_lock_mask(q: Any, seq: str, *, intrinsic: bool) -> np.ndarray:
    """Where a decomposition into ``seq`` is at gimbal lock; no warning.

    Parameters
    ----------
    q : (..., 4) array_like, (w, x, y, z), unit
    seq : str
    intrinsic : bool, keyword-only

    Returns
    -------
    (...) bool array
    """
    return euler_from_quat(q, seq, intrinsic=intrinsic, return_lock=True)[1]
