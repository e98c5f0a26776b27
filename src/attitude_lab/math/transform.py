"""Homogeneous transforms (eqs. 23–24).

Conventions: docs/conventions.md. ``T_a_b = [[R_a_b, p_a_b], [0, 0, 0, 1]]`` is b's pose in
a: ``p_a = T_a_b @ [p_b, 1]`` (eq. 24), ``T_a_c = T_a_b @ T_b_c``. Vectorized over leading
axes; float64 out; inputs never modified.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from attitude_lab.math._validate import as_array, broadcast_batch, first_index
from attitude_lab.math.quaternion import matrix_from_quat
from attitude_lab.math.rotation import ROTATION_TOL, check_rotation_matrix


def transform_from(R: Any, p: Any) -> np.ndarray:
    """Build ``T = [[R, p], [0, 1]]`` (eq. 23).

    Parameters
    ----------
    R : (..., 3, 3) array_like
        Rotation ``R_a_b`` (validated).
    p : (..., 3) array_like
        Translation ``p_a_b``: b's origin in a-coordinates. Batch shapes broadcast.

    Returns
    -------
    T_a_b : (..., 4, 4) array
    """
    R = check_rotation_matrix(R)
    p = as_array(p, "p", (3,))
    shape = broadcast_batch("R", R, 2, "p", p, 1)
    T = np.zeros((*shape, 4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def transform_from_quat(q: Any, p: Any) -> np.ndarray:
    """Build ``T`` from a unit quaternion ``q_a_b`` (w, x, y, z) and translation ``p_a_b``.

    q : (..., 4), p : (..., 3) -> (..., 4, 4).
    """
    return transform_from(matrix_from_quat(q), p)


def check_transform(T: Any, atol: float = ROTATION_TOL, *, name: str = "T") -> np.ndarray:
    """Validate homogeneous transforms; return them as float64 or raise saying what failed.

    Checks the shape (..., 4, 4), finiteness, the last row ``[0, 0, 0, 1]`` (within
    ``atol``) and that the upper-left 3x3 block is a rotation.
    """
    T = as_array(T, name, (4, 4))
    last = np.abs(T[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=-1)
    bad = last > atol
    if bad.any():
        row = np.reshape(T, (-1, 4, 4))[np.flatnonzero(np.ravel(bad))[0], 3]
        raise ValueError(f"{name} is not a homogeneous transform{first_index(bad)}: last row "
                         f"is {np.array2string(row, precision=6)}, expected [0 0 0 1]")
    check_rotation_matrix(T[..., :3, :3], atol, name=f"{name}[..., :3, :3]")
    return T


def transform_inverse(T: Any) -> np.ndarray:
    """Closed-form inverse ``[[Rᵀ, −Rᵀ p], [0, 1]]``: ``T_b_a`` from ``T_a_b``.

    T : (..., 4, 4) -> (..., 4, 4).
    """
    T = check_transform(T)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def transform_points(T_a_b: Any, points_b: Any) -> np.ndarray:
    """Map points from frame b to frame a: ``p_a = R_a_b @ p_b + p_a_b`` (eq. 24).

    Parameters
    ----------
    T_a_b : (..., 4, 4) array_like
    points_b : (..., 3) array_like
        Batch shapes broadcast, e.g. one T (4, 4) with N points (N, 3), or N transforms
        (N, 4, 4) with N points (N, 3).

    Returns
    -------
    points_a : (..., 3) array
    """
    T = check_transform(T_a_b, name="T")
    p = as_array(points_b, "points", (3,), plural=True)
    broadcast_batch("T", T, 2, "points", p, 1)
    return np.einsum("...ij,...j->...i", T[..., :3, :3], p) + T[..., :3, 3]
