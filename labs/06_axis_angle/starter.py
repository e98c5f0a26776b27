"""Lab 06 - Axis-angle (eq. 22), exponential and logarithm, slerp.

Implement every function with NumPy only. Grade with ``attitude-lab grade 06 starter.py``.

Conventions (docs/conventions.md): quaternions are (4,) arrays (w, x, y, z), Hamilton
product, unit norm unless stated; angles in radians. q and -q are the same rotation.
A rotation vector is ``θ ê``: the unit axis times the angle (right-hand rule).
"""

import numpy as np


def quat_from_axis_angle(axis, angle):
    """Unit quaternion of a rotation by ``angle`` about ``axis`` (eq. 22).

    Parameters
    ----------
    axis : (3,) array
        Rotation axis, any non-zero length (normalize it).
    angle : float
        Radians, any value.

    Returns
    -------
    (4,) array
        [cos(θ/2), ê sin(θ/2)] exactly (no sign change).
    """
    raise NotImplementedError


def axis_angle_from_quat(q):
    """Axis and angle of a unit quaternion.

    Returns
    -------
    (axis, angle) : ((3,) array, float)
        Unit axis and angle in [0, π] with quat_from_axis_angle(axis, angle) = ±q. For the
        identity (angle 0) return any unit axis, e.g. (1, 0, 0). Never NaN.
    """
    raise NotImplementedError


def quat_exp(rotvec):
    """Quaternion of a rotation vector: exp([0, θ ê / 2]) = [cos(θ/2), ê sin(θ/2)].

    Parameters
    ----------
    rotvec : (3,) array
        θ ê; may be zero.

    Returns
    -------
    (4,) array
    """
    raise NotImplementedError


def quat_log(q):
    """Rotation vector θ ê of a unit quaternion, with θ in [0, π] (the shortest one).

    (4,) -> (3,). The inverse of quat_exp up to the sign of q.
    """
    raise NotImplementedError


def slerp(p, q, t):
    """Spherical linear interpolation from p (t = 0) to q (t = 1) along the shorter arc.

    Parameters
    ----------
    p, q : (4,) arrays
        Unit quaternions.
    t : float
        In [0, 1].

    Returns
    -------
    (4,) array
        Unit quaternion; the rotation moves at constant angular speed in t.
    """
    raise NotImplementedError
