"""Quaternions (w, x, y, z) with the Hamilton product: eqs. (8)–(22) of the handout.

Conventions: docs/conventions.md. ``q_a_b`` is b's orientation in a: it maps b-coordinates
to a-coordinates, ``v_a = quat_rotate(q_a_b, v_b)`` = q ⊗ [0, v_b] ⊗ q* (eq. 18), and
composes as ``q_a_c = quat_multiply(q_a_b, q_b_c)``. ``q`` and ``−q`` are the same
rotation. All functions are vectorized over leading axes (broadcasting where two arguments
meet), return float64 arrays and never modify their inputs.

Functions that need a rotation (unit quaternion) accept inputs whose norm is within
``UNIT_NORM_TOL`` of 1, normalize them, and raise beyond that; ``quat_normalize`` accepts
any non-zero quaternion.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from attitude_lab.math._kernels import (
    blockwise,
    matrix_from_quat_kernel,
    quat_from_matrix_kernel,
)
from attitude_lab.math._validate import as_array, as_scalars, broadcast_batch, first_index
from attitude_lab.math.rotation import ROTATION_TOL, check_rotation_matrix

#: Inputs to functions that need a rotation may deviate this much from unit norm; they are
#: normalized. Beyond it they raise: a quaternion of norm 1.1 is a bug, not rounding.
UNIT_NORM_TOL = 1e-6


# --------------------------------------------------------------------------- validation
def _as_quat(q: Any, name: str = "q") -> np.ndarray:
    return as_array(q, name, (4,))


def _norm2(q: np.ndarray) -> np.ndarray:
    return q[..., 0] ** 2 + q[..., 1] ** 2 + q[..., 2] ** 2 + q[..., 3] ** 2


def _check_nonzero(n2: np.ndarray, name: str) -> None:
    zero = n2 == 0.0
    if zero.any():
        raise ValueError(f"{name} has zero norm{first_index(zero)}; a zero quaternion is "
                         f"not a rotation")


def check_unit_norm2(n2: np.ndarray, name: str = "q") -> None:
    """Raise unless every squared norm is within ``UNIT_NORM_TOL`` of 1 (and non-zero)."""
    _check_nonzero(n2, name)
    n = np.sqrt(n2)
    off = np.abs(n - 1.0) > UNIT_NORM_TOL
    if off.any():
        v = float(np.ravel(n)[np.flatnonzero(np.ravel(off))[0]])
        raise ValueError(f"{name} is not a unit quaternion{first_index(off)}: norm = {v:.9g} "
                         f"(expected 1 within {UNIT_NORM_TOL:g}); call quat_normalize() "
                         f"first if it is meant to be a rotation")


def _as_unit_quat(q: Any, name: str = "q") -> np.ndarray:
    """Validate a rotation quaternion and return it normalized (float64, (..., 4))."""
    q = _as_quat(q, name)
    n2 = _norm2(q)
    check_unit_norm2(n2, name)
    return q / np.sqrt(n2)[..., None]


# --------------------------------------------------------------------------- algebra
def quat_identity(shape: int | tuple[int, ...] = ()) -> np.ndarray:
    """Identity quaternions ``(1, 0, 0, 0)`` of batch shape ``shape`` -> (*shape, 4)."""
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    q = np.zeros((*shape, 4))
    q[..., 0] = 1.0
    return q


def quat_multiply(p: Any, q: Any) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` (eq. 12), expanded with i² = j² = k² = ijk = −1 (eq. 9).

    For rotations: ``quat_multiply(q_a_b, q_b_c) = q_a_c`` (apply q_b_c first, then q_a_b).
    Not commutative. Works for any quaternions (no unit-norm requirement).

    Parameters
    ----------
    p, q : (..., 4) array_like, (w, x, y, z), broadcastable

    Returns
    -------
    (..., 4) array, (w, x, y, z)
    """
    p = _as_quat(p, "p")
    q = _as_quat(q, "q")
    shape = broadcast_batch("p", p, 1, "q", q, 1)
    pw, px, py, pz = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    qw, qx, qy, qz = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty((*shape, 4))
    out[..., 0] = pw * qw - px * qx - py * qy - pz * qz
    out[..., 1] = pw * qx + px * qw + py * qz - pz * qy
    out[..., 2] = pw * qy - px * qz + py * qw + pz * qx
    out[..., 3] = pw * qz + px * qy - py * qx + pz * qw
    return out


def quat_product_matrix(p: Any) -> np.ndarray:
    """The matrix ``Q(p)`` of eq. (14), with ``p ⊗ q = Q(p) @ q`` (eq. 13).

    Parameters
    ----------
    p : (..., 4) array_like, (w, x, y, z)

    Returns
    -------
    (..., 4, 4) array
    """
    p = _as_quat(p, "p")
    w, x, y, z = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    rows = [[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def quat_conjugate(q: Any) -> np.ndarray:
    """Conjugate ``q* = (w, −x, −y, −z)`` (eq. 11). For a rotation: the reverse rotation.

    q : (..., 4) array_like -> (..., 4) array.
    """
    q = _as_quat(q)
    out = -q
    out[..., 0] = q[..., 0]
    return out


def quat_norm(q: Any) -> np.ndarray:
    """Norm ``||q|| = sqrt(q ⊗ q*) = sqrt(w² + x² + y² + z²)`` (eq. 15). (..., 4) -> (...)."""
    q = _as_quat(q)
    return np.sqrt(_norm2(q))


def quat_inverse(q: Any) -> np.ndarray:
    """Inverse ``q⁻¹ = q* / ||q||²`` (eq. 16) of any non-zero quaternion.

    ``q ⊗ q⁻¹ = q⁻¹ ⊗ q = (1, 0, 0, 0)`` (eq. 17). (..., 4) -> (..., 4).
    """
    q = _as_quat(q)
    n2 = _norm2(q)
    _check_nonzero(n2, "q")
    out = -q / n2[..., None]
    out[..., 0] = q[..., 0] / n2
    return out


def quat_normalize(q: Any) -> np.ndarray:
    """``q / ||q||`` for any non-zero quaternion. (..., 4) -> (..., 4).

    Raises ``ValueError`` naming the index of a zero quaternion (never returns identity).
    """
    q = _as_quat(q)
    n2 = _norm2(q)
    _check_nonzero(n2, "q")
    return q / np.sqrt(n2)[..., None]


def quat_canonical(q: Any) -> np.ndarray:
    """The representative with ``w >= 0`` (for ``w == 0``: first non-zero of x, y, z > 0).

    ``q`` and ``−q`` are the same rotation; this picks one, e.g. for display or hashing.
    (..., 4) -> (..., 4). Does not normalize.
    """
    q = _as_quat(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    lead = np.where(w != 0, w, np.where(x != 0, x, np.where(y != 0, y, z)))
    return np.where((lead < 0)[..., None], -q, q)


# --------------------------------------------------------------------------- rotation of vectors
def quat_rotate(q_a_b: Any, v_b: Any) -> np.ndarray:
    """Rotate vectors: ``[0, v_a] = q ⊗ [0, v_b] ⊗ q*`` (eq. 18).

    With ``q = q_a_b`` (b's orientation in a) this gives a-coordinates of a vector given in
    b-coordinates, e.g. the world coordinates of a body-frame vector — what MuJoCo
    computes (``site_xpos − xpos = quat_rotate(xquat, site_pos)``). Equals
    ``matrix_from_quat(q) @ v``.

    Parameters
    ----------
    q_a_b : (..., 4) array_like, (w, x, y, z), unit
    v_b : (..., 3) array_like, broadcastable against q's batch shape

    Returns
    -------
    v_a : (..., 3) array
    """
    return _rotate(q_a_b, v_b, conjugate=False)


def quat_rotate_inverse(q_a_b: Any, v_a: Any) -> np.ndarray:
    """Reverse rotation: ``[0, v_b] = q* ⊗ [0, v_a] ⊗ q``.

    This is eq. (19) **as printed** (``q⁻¹ ⊗ r ⊗ q``). Read with q as in eq. (18), it gives
    the b-coordinates (body coordinates) of a vector given in a (world) coordinates — the
    opposite of what the handout's text says; see docs/equations.md (erratum). Equals
    ``matrix_from_quat(q).T @ v``.

    Parameters
    ----------
    q_a_b : (..., 4) array_like, (w, x, y, z), unit
    v_a : (..., 3) array_like

    Returns
    -------
    v_b : (..., 3) array
    """
    return _rotate(q_a_b, v_a, conjugate=True)


def _rotate(q: Any, v: Any, *, conjugate: bool) -> np.ndarray:
    """``v + 2w (u × v) + 2u × (u × v)``: q ⊗ [0, v] ⊗ q* without forming products."""
    q = _as_unit_quat(q, "q")
    v = as_array(v, "v", (3,))
    broadcast_batch("q", q, 1, "v", v, 1)
    w = q[..., 0:1]
    u = -q[..., 1:] if conjugate else q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


# --------------------------------------------------------------------------- matrices
def matrix_from_quat(q: Any) -> np.ndarray:
    """Rotation matrix of a unit quaternion: ``R_a_b`` from ``q_a_b``.

    ``matrix_from_quat(q) @ v == quat_rotate(q, v)``; matches MuJoCo's ``mju_quat2Mat``
    (``xmat`` from ``xquat``).

    Parameters
    ----------
    q : (..., 4) array_like, (w, x, y, z), unit within ``UNIT_NORM_TOL``

    Returns
    -------
    R : (..., 3, 3) array
    """
    q = _as_quat(q)
    R, n2 = blockwise(matrix_from_quat_kernel, [q.reshape(-1, 4)], [9, 1])
    check_unit_norm2(n2[:, 0].reshape(q.shape[:-1]), "q")
    return R.reshape(*q.shape[:-1], 3, 3)


def quat_from_matrix(R: Any) -> np.ndarray:
    """Unit quaternion of a rotation matrix, accurate everywhere including 180° rotations.

    Shepperd's method: of ``4w², 4x², 4y², 4z²`` (from the trace and diagonal) the largest
    is computed from the diagonal and the other three from off-diagonal sums/differences,
    so nothing is divided by a small number (no trouble at negative trace or 180°).

    Parameters
    ----------
    R : (..., 3, 3) array_like
        A rotation ``R_a_b``; validated with ``check_rotation_matrix`` (a reflection or a
        non-orthonormal matrix raises; it is never silently projected).

    Returns
    -------
    q : (..., 4) array, (w, x, y, z), unit, with ``w >= 0`` (``quat_canonical``)
    """
    R = as_array(R, "R", (3, 3))
    batch = R.shape[:-2]
    q, stats = blockwise(quat_from_matrix_kernel, [R.reshape(-1, 9)], [4, 2])
    if ((stats[:, 0] > ROTATION_TOL) | (np.abs(stats[:, 1] - 1.0) > ROTATION_TOL)).any():
        check_rotation_matrix(R)  # raises, saying which property failed and where
    return q.reshape(*batch, 4)


# --------------------------------------------------------------------------- axis-angle, exp/log
def quat_from_axis_angle(axis: Any, angle: Any) -> np.ndarray:
    """``q = (cos(θ/2), ê sin(θ/2))`` (eq. 22), as MuJoCo's ``mju_axisAngle2Quat``.

    Parameters
    ----------
    axis : (..., 3) array_like
        Rotation axis ê; normalized here (a zero axis raises).
    angle : (...) array_like
        θ in radians, broadcastable against axis's batch shape.

    Returns
    -------
    (..., 4) array, (w, x, y, z)
    """
    axis = as_array(axis, "axis", (3,))
    angle = as_scalars(angle, "angle", plural=False)
    n = np.linalg.norm(axis, axis=-1)
    zero = n == 0
    if zero.any():
        raise ValueError(f"axis has zero norm{first_index(zero)}; a rotation axis must be a "
                         f"non-zero vector")
    half = 0.5 * angle
    s = np.sin(half) / n
    shape = np.broadcast_shapes(axis.shape[:-1], angle.shape)
    q = np.empty((*shape, 4))
    q[..., 0] = np.cos(half)
    q[..., 1:] = axis * s[..., None]
    return q


def axis_angle_from_quat(q: Any) -> tuple[np.ndarray, np.ndarray]:
    """Axis ê and angle θ of a rotation (eq. 22 inverted), defined everywhere.

    Parameters
    ----------
    q : (..., 4) array_like, (w, x, y, z), unit

    Returns
    -------
    axis : (..., 3) array
        Unit vector. For θ = 0 (no rotation) the axis is arbitrary and returned as
        (1, 0, 0). For θ = π, ê and −ê are the same rotation; the one of ``q`` with
        ``w >= 0`` is returned.
    angle : (...) array in [0, π]
    """
    q = quat_canonical(_as_unit_quat(q))
    v = q[..., 1:]
    n = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(n, q[..., 0])
    safe = n > 0
    axis = np.where(safe[..., None], v / np.where(safe, n, 1.0)[..., None], 0.0)
    axis[..., 0] = np.where(safe, axis[..., 0], 1.0)
    return axis, angle


def quat_exp(rotvec: Any) -> np.ndarray:
    """Unit quaternion of a rotation vector θ = θ ê: ``exp([0, θ/2]) = (cos(θ/2), ê sin(θ/2))``.

    Same as ``quat_from_rotvec``. Exact at θ = 0 (no division by zero).

    Parameters
    ----------
    rotvec : (..., 3) array_like, radians (axis times angle)

    Returns
    -------
    (..., 4) array, (w, x, y, z)
    """
    r = as_array(rotvec, "rotvec", (3,))
    theta = np.sqrt(r[..., 0] ** 2 + r[..., 1] ** 2 + r[..., 2] ** 2)
    half = 0.5 * theta
    # sin(θ/2)/θ = ½ sinc(θ/(2π)), exact at 0
    k = 0.5 * np.sinc(half / np.pi)
    q = np.empty((*r.shape[:-1], 4))
    q[..., 0] = np.cos(half)
    q[..., 1:] = r * k[..., None]
    return q


def quat_log(q: Any) -> np.ndarray:
    """Rotation vector θ ê of a unit quaternion (inverse of ``quat_exp``), |θ| in [0, π].

    Same as ``rotvec_from_quat``. Sign-invariant (``q`` and ``−q`` give the same vector,
    except at exactly π where ±π ê are the same rotation).

    Parameters
    ----------
    q : (..., 4) array_like, (w, x, y, z), unit

    Returns
    -------
    (..., 3) array, radians
    """
    q = _as_unit_quat(q)
    w = q[..., 0]
    sign = np.where(w < 0, -1.0, 1.0)
    w = w * sign
    v = q[..., 1:] * sign[..., None]
    n = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2 + v[..., 2] ** 2)
    safe = n > 0
    k = np.where(safe, 2.0 * np.arctan2(n, w) / np.where(safe, n, 1.0), 2.0 / np.maximum(w, 1.0))
    return v * k[..., None]


quat_from_rotvec = quat_exp
rotvec_from_quat = quat_log


def quat_angle_between(p: Any, q: Any) -> np.ndarray:
    """Geodesic angle between two rotations, radians in [0, π]; sign-invariant.

    ``2·atan2(|vec(p* ⊗ q)|, |w(p* ⊗ q)|)``: accurate for tiny and for 180° differences.

    Parameters
    ----------
    p, q : (..., 4) array_like, (w, x, y, z), unit, broadcastable

    Returns
    -------
    (...) array
    """
    p = _as_unit_quat(p, "p")
    q = _as_unit_quat(q, "q")
    d = quat_multiply(quat_conjugate(p), q)
    n = np.sqrt(d[..., 1] ** 2 + d[..., 2] ** 2 + d[..., 3] ** 2)
    return 2.0 * np.arctan2(n, np.abs(d[..., 0]))


def quat_slerp(p: Any, q: Any, t: Any) -> np.ndarray:
    """Spherical linear interpolation along the shortest path.

    ``slerp(p, q, t) = p ⊗ exp(t · log(p* ⊗ q'))`` with ``q' = ±q`` chosen so that
    ``p · q' >= 0`` (never the long way round). t = 0 gives p, t = 1 gives q (up to sign).

    Parameters
    ----------
    p, q : (..., 4) array_like, (w, x, y, z), unit
    t : (...) array_like
        Interpolation parameter(s), broadcast against the quaternions' batch shape
        (e.g. p, q of shape (4,) and t of shape (N,) give (N, 4)).

    Returns
    -------
    (..., 4) array
    """
    p = _as_unit_quat(p, "p")
    q = _as_unit_quat(q, "q")
    t = as_scalars(t, "t", plural=False)
    dot = np.sum(p * q, axis=-1)
    q = np.where((dot < 0)[..., None], -q, q)
    r = quat_log(quat_multiply(quat_conjugate(p), q))
    return quat_multiply(p, quat_exp(r * t[..., None]))


def quat_integrate(q: Any, omega: Any, dt: Any, *,
                   frame: Literal["body", "world"] = "body") -> np.ndarray:
    """Exact exponential update of an orientation under constant angular velocity.

    - ``frame="body"``: ``q ⊗ exp(ω dt / 2)`` for ω in the BODY frame (``omega_body``) —
      MuJoCo's free/ball joints (``qvel[3:6]``) and ``mju_quatIntegrate``.
    - ``frame="world"``: ``exp(ω dt / 2) ⊗ q`` for ω in the WORLD frame.

    Both solve q̇ = ½ q ⊗ [0, ω_body] = ½ [0, ω_world] ⊗ q exactly for constant ω (the ½ is
    the one a first-order update forgets). Here ``exp(ω dt/2)`` is the quaternion exponential
    of the pure quaternion ``[0, ω dt/2]`` = ``quat_exp(ω dt)``.

    Parameters
    ----------
    q : (..., 4) array_like, (w, x, y, z), unit — ``q_world_body``
    omega : (..., 3) array_like, rad/s, in the frame named by ``frame``
    dt : float or (...) array_like, seconds
    frame : {"body", "world"}, keyword-only

    Returns
    -------
    (..., 4) array, unit, (w, x, y, z)
    """
    if frame not in ("body", "world"):
        raise ValueError(f"frame must be 'body' or 'world', got {frame!r}")
    q = _as_unit_quat(q)
    omega = as_array(omega, "omega", (3,))
    dt = as_scalars(dt, "dt", plural=False)
    dq = quat_exp(omega * dt[..., None])
    out = quat_multiply(q, dq) if frame == "body" else quat_multiply(dq, q)
    return out / np.sqrt(_norm2(out))[..., None]
