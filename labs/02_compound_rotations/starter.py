"""Lab 02 - Basic and compound rotations: intrinsic vs extrinsic order (handout eqs. 5-6).

Implement every function with NumPy only. Grade with ``attitude-lab grade 02 starter.py``.

Conventions (docs/conventions.md): right-handed frames, active rotations on column vectors,
angles in RADIANS. All matrices are (3, 3) float64 arrays.
"""

import numpy as np


def rot_x(angle):
    """Rotation about the x axis by ``angle`` (eq. 5, R_x(φ)).

    Parameters
    ----------
    angle : float
        Radians; positive is counter-clockwise looking down the +x axis.

    Returns
    -------
    R : (3, 3) array
    """
    raise NotImplementedError


def rot_y(angle):
    """Rotation about the y axis by ``angle`` (eq. 5, R_y(θ)). Returns a (3, 3) array."""
    raise NotImplementedError


def rot_z(angle):
    """Rotation about the z axis by ``angle`` (eq. 5, R_z(ψ)). Returns a (3, 3) array."""
    raise NotImplementedError


def compose_intrinsic(axes, angles):
    """Successive rotations about the ROTATING (body, intrinsic) axes.

    First rotate about ``axes[0]`` by ``angles[0]``, then about the RESULTING
    ``axes[1]`` axis by ``angles[1]``, and so on (eq. 6: ``axes="zy"`` gives
    ``R = R_z(ψ) R_y(θ)``).

    Parameters
    ----------
    axes : str
        Axis letters, lowercase, e.g. ``"zyx"``, ``"zxz"``, ``"zy"`` (any length >= 1).
    angles : (len(axes),) array
        Radians, in the order of ``axes``.

    Returns
    -------
    R : (3, 3) array
        The orientation of the final frame in the original frame.
    """
    raise NotImplementedError


def compose_extrinsic(axes, angles):
    """Successive rotations about the FIXED (world, extrinsic) axes.

    First rotate about the fixed ``axes[0]`` by ``angles[0]``, then about the fixed
    ``axes[1]`` by ``angles[1]``, and so on.

    Parameters
    ----------
    axes : str
        Axis letters, lowercase, e.g. ``"xyz"`` (any length >= 1).
    angles : (len(axes),) array
        Radians, in the order of ``axes``.

    Returns
    -------
    R : (3, 3) array
    """
    raise NotImplementedError
