"""Lab 03 - Euler angles: ZYX (eq. 7), a classic sequence, gimbal lock.

Implement every function with NumPy only. Grade with ``attitude-lab grade 03 starter.py``.

Conventions (docs/conventions.md): active rotations on column vectors, radians. ZYX Euler
angles are INTRINSIC: first yaw ψ about z, then pitch θ about the new y, then roll φ about
the newest x, so ``R = Rz(ψ) @ Ry(θ) @ Rx(φ)`` (eq. 7). The ``gimbal`` model shows this
physically: its three joint angles are (yaw, pitch, roll) of the inner ring.
"""

import numpy as np


def matrix_from_zyx(yaw, pitch, roll):
    """Rotation matrix of intrinsic ZYX Euler angles (eq. 7).

    Parameters
    ----------
    yaw, pitch, roll : float
        ψ about z, θ about the rotated y, φ about the twice-rotated x, radians.

    Returns
    -------
    R : (3, 3) array
    """
    raise NotImplementedError


def zyx_from_matrix(R):
    """Intrinsic ZYX Euler angles of a rotation matrix.

    Parameters
    ----------
    R : (3, 3) array
        A rotation matrix.

    Returns
    -------
    (yaw, pitch, roll) : tuple of 3 floats
        Radians, with ``matrix_from_zyx(yaw, pitch, roll) == R``. Ranges: yaw and roll in
        (-π, π], pitch in [-π/2, π/2]. At gimbal lock (pitch = ±90°) yaw and roll turn about
        the same axis and only their difference (or sum) is defined: set roll = 0 and put
        the whole rotation into yaw. Beware of rounding pushing sin(pitch) past ±1.
    """
    raise NotImplementedError


def zxz_from_matrix(R):
    """Intrinsic Z-X-Z (classic) Euler angles of a rotation matrix.

    ``R = Rz(alpha) @ Rx(beta) @ Rz(gamma)``.

    Parameters
    ----------
    R : (3, 3) array

    Returns
    -------
    (alpha, beta, gamma) : tuple of 3 floats
        Radians; alpha and gamma in (-π, π], beta in [0, π].
    """
    raise NotImplementedError


def is_gimbal_locked(R):
    """Whether the ZYX decomposition of ``R`` is at gimbal lock.

    Parameters
    ----------
    R : (3, 3) array

    Returns
    -------
    bool
        True when the pitch of ``R`` is within 1e-6 rad of +90° or -90°.
    """
    raise NotImplementedError
