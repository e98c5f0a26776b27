"""Rotation matrices: basic rotations (eq. 5), validation, repair, distances.

Conventions: docs/conventions.md. ``R_a_b`` has b's axes, in a's coordinates, as its
columns (eq. 1) and maps b-coordinates to a-coordinates: ``v_a = R_a_b @ v_b`` (eq. 2);
``R_a_b.T`` maps back (eq. 4). All functions are vectorized over leading axes and return
float64 arrays; none modifies its input.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from attitude_lab.math._validate import as_array, as_scalars, first_index

#: Default tolerance on ``max |RᵀR − I|`` and ``|det R − 1|`` when validating rotations.
#: Loose enough for matrices stored in float32 or printed to 7 digits, tight enough to
#: reject any matrix that is not a rotation (a shear or scale of 1e-6 is not one).
ROTATION_TOL = 1e-6


def _basic(angle: Any, axis: int) -> np.ndarray:
    a = as_scalars(angle, "angle", plural=False)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((*a.shape, 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle: Any) -> np.ndarray:
    """Rotation about x by ``angle`` (roll φ), eq. (5).

    Parameters
    ----------
    angle : (...) array_like, radians

    Returns
    -------
    R : (..., 3, 3) array
        ``[[1, 0, 0], [0, cos, -sin], [0, sin, cos]]``.
    """
    return _basic(angle, 0)


def rot_y(angle: Any) -> np.ndarray:
    """Rotation about y by ``angle`` (pitch θ), eq. (5).

    Returns ``[[cos, 0, sin], [0, 1, 0], [-sin, 0, cos]]`` with shape (..., 3, 3).
    """
    return _basic(angle, 1)


def rot_z(angle: Any) -> np.ndarray:
    """Rotation about z by ``angle`` (yaw ψ), eq. (5).

    Returns ``[[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]]`` with shape (..., 3, 3).
    """
    return _basic(angle, 2)


def skew(v: Any) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == np.cross(a, b)``.

    Parameters
    ----------
    v : (..., 3) array_like

    Returns
    -------
    (..., 3, 3) array
    """
    v = as_array(v, "v", (3,))
    S = np.zeros((*v.shape[:-1], 3, 3))
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    S[..., 0, 1] = -z
    S[..., 0, 2] = y
    S[..., 1, 0] = z
    S[..., 1, 2] = -x
    S[..., 2, 0] = -y
    S[..., 2, 1] = x
    return S


def _fmt(x: float) -> str:
    """``-1.0``, ``0.999``, ``1.00000012``: short but never hiding the deviation."""
    return np.format_float_positional(x, precision=9, unique=True, trim="0")


def _det3(R: np.ndarray) -> np.ndarray:
    return (R[..., 0, 0] * (R[..., 1, 1] * R[..., 2, 2] - R[..., 1, 2] * R[..., 2, 1])
            - R[..., 0, 1] * (R[..., 1, 0] * R[..., 2, 2] - R[..., 1, 2] * R[..., 2, 0])
            + R[..., 0, 2] * (R[..., 1, 0] * R[..., 2, 1] - R[..., 1, 1] * R[..., 2, 0]))


def orthogonality_error(R: np.ndarray) -> np.ndarray:
    """``max |RᵀR − I|`` over the 9 entries, per matrix. R: (..., 3, 3) -> (...)."""
    RtR = np.matmul(np.swapaxes(R, -1, -2), R)
    RtR[..., 0, 0] -= 1.0
    RtR[..., 1, 1] -= 1.0
    RtR[..., 2, 2] -= 1.0
    return np.abs(RtR).reshape(*R.shape[:-2], 9).max(axis=-1)


def is_rotation_matrix(R: Any, atol: float = ROTATION_TOL) -> np.ndarray:
    """Whether each matrix is a rotation: ``max |RᵀR − I| <= atol`` and ``|det R − 1| <= atol``.

    Parameters
    ----------
    R : (..., 3, 3) array_like
    atol : float

    Returns
    -------
    (...) bool array (a NumPy bool for a single matrix). NaN/Inf entries give False.
    """
    R = np.asarray(R, dtype=np.float64)
    if R.ndim < 2 or R.shape[-2:] != (3, 3):
        raise ValueError(f"R must have shape (..., 3, 3), got {R.shape}")
    with np.errstate(invalid="ignore"):
        ok = (orthogonality_error(R) <= atol) & (np.abs(_det3(R) - 1.0) <= atol)
    return ok & np.isfinite(R).all(axis=(-1, -2))


def check_rotation_matrix(R: Any, atol: float = ROTATION_TOL, *, name: str = "R") -> np.ndarray:
    """Validate rotation matrices; return them as float64 or raise saying what failed.

    Parameters
    ----------
    R : (..., 3, 3) array_like
    atol : float
        Tolerance on ``max |RᵀR − I|`` and ``|det R − 1|``.
    name : str
        The argument name used in messages.

    Returns
    -------
    (..., 3, 3) float64 array

    Raises
    ------
    ValueError
        With the property that failed and the measured value, e.g.
        ``"R is not a rotation matrix: det = -1.0 (a reflection)"`` or
        ``"R is not a rotation matrix at index 3: max |RᵀR − I| = 0.02 (tolerance 1e-06)"``.
    """
    R = as_array(R, name, (3, 3))
    det = _det3(R)
    refl = det < 0
    if refl.any():
        where = first_index(refl)
        d = float(np.ravel(det)[np.flatnonzero(np.ravel(refl))[0]])
        raise ValueError(f"{name} is not a rotation matrix{where}: det = {_fmt(d)} "
                         f"(a reflection; a rotation has det = +1)")
    orth = orthogonality_error(R)
    bad = orth > atol
    if bad.any():
        where = first_index(bad)
        e = float(np.ravel(orth)[np.flatnonzero(np.ravel(bad))[0]])
        raise ValueError(f"{name} is not a rotation matrix{where}: max |RᵀR − I| = {e:.3g} "
                         f"(tolerance {atol:g}); use orthonormalize() for a matrix that "
                         f"has drifted")
    bad = np.abs(det - 1.0) > atol
    if bad.any():
        where = first_index(bad)
        d = float(np.ravel(det)[np.flatnonzero(np.ravel(bad))[0]])
        raise ValueError(f"{name} is not a rotation matrix{where}: det = {_fmt(d)} "
                         f"(expected 1 within {atol:g})")
    return R


def orthonormalize(R: Any) -> np.ndarray:
    """Nearest rotation matrix (Frobenius norm), for matrices that have drifted.

    Uses the SVD ``R = U S Vᵀ`` -> ``U Vᵀ``. A reflection (det < 0) or a singular matrix is
    never "fixed": it raises, since the nearest rotation of a reflection is not meaningful.

    Parameters
    ----------
    R : (..., 3, 3) array_like

    Returns
    -------
    (..., 3, 3) float64 array
    """
    R = as_array(R, "R", (3, 3))
    det = _det3(R)
    bad = det <= 0
    if bad.any():
        d = float(np.ravel(det)[np.flatnonzero(np.ravel(bad))[0]])
        kind = "a reflection" if d < 0 else "singular"
        raise ValueError(f"R cannot be orthonormalized{first_index(bad)}: det = {d:.6g} "
                         f"({kind}); only matrices close to a rotation can be repaired")
    U, _, Vt = np.linalg.svd(R)
    return np.matmul(U, Vt)


def rotation_angle_between(R1: Any, R2: Any) -> np.ndarray:
    """Angle of the rotation taking ``R1`` to ``R2`` (geodesic distance on SO(3)), radians.

    Computed as ``atan2(|vee(skew part)|, (tr − 1)/2)`` of ``R1ᵀ R2``: accurate near 0 and π.

    Parameters
    ----------
    R1, R2 : (..., 3, 3) array_like, broadcastable

    Returns
    -------
    (...) array in [0, π]
    """
    R1 = as_array(R1, "R1", (3, 3))
    R2 = as_array(R2, "R2", (3, 3))
    D = np.matmul(np.swapaxes(R1, -1, -2), R2)
    c = 0.5 * (D[..., 0, 0] + D[..., 1, 1] + D[..., 2, 2] - 1.0)
    s = 0.5 * np.sqrt((D[..., 2, 1] - D[..., 1, 2]) ** 2 + (D[..., 0, 2] - D[..., 2, 0]) ** 2
                      + (D[..., 1, 0] - D[..., 0, 1]) ** 2)
    return np.arctan2(s, c)
