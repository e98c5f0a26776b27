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
        (-π, π] (-π is accepted for π, as rounding decides between them), pitch in
        [-π/2, π/2]; the grader does not reduce your angles modulo 2π.

    Notes
    -----
    Gimbal lock is ``|pitch|`` within 1e-7 rad of 90° (the test of ``is_gimbal_locked``).
    There yaw and roll turn about the same axis and only yaw - roll (at +90°) or yaw + roll
    (at -90°) is defined: set roll = 0 and put the whole rotation into yaw. Outside it,
    even 3e-7 rad from ±90°, yaw and roll are defined and the general formulas give them.
    Within 1e-3 rad of ±90° the grader accepts any angles that reproduce R within 1e-6 rad
    (setting roll = 0 costs up to 2e-7 rad at the edge of the lock); elsewhere the angles
    must be right within 1e-9 rad. Beware of rounding pushing sin(pitch) = -R[2, 0] past
    ±1 (asin then returns NaN).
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
        Radians, reproducing R within 1e-9 rad; alpha and gamma in (-π, π] (-π accepted),
        beta in [0, π]. The grader uses beta between 0.001 and π - 0.001 (away from this
        sequence's lock at beta = 0 or π).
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
        True when the pitch of ``R`` is within 1e-7 rad of +90° or -90°, False otherwise
        (already 3e-7 rad away). Radians, and mind the tolerances of the tools you use:
        ``np.isclose(a, b)`` allows ``1e-8 + 1e-5 * |b|``, and ``|sin(pitch)| > 1 - eps``
        means ``|pitch|`` within ``sqrt(2 eps)`` of 90°. Near ±90° ``asin(-R[2, 0])`` is
        off by up to ~3e-8 rad (it loses half the digits there) - enough for this test;
        ``atan2(-R[2, 0], hypot(R[0, 0], R[1, 0]))`` keeps them all.
    """
    raise NotImplementedError
