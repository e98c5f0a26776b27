"""Lab 07 - Homogeneous transforms and kinematic chains on the quadrotor's camera gimbal
(handout eqs. 23-24).

Implement every function with NumPy only. Grade with ``attitude-lab grade 07 starter.py``.

Conventions (docs/conventions.md): ``T_a_b`` is a (4, 4) array [[R_a_b, p_a_b], [0 0 0 1]]:
b's pose in a; it maps b-coordinates to a-coordinates, so transforms chain with the inner
letters cancelling: ``T_a_c = T_a_b @ T_b_c``. ``p_a_b`` is b's origin in a's coordinates.
"""

import numpy as np


def transform_from(R, p):
    """Homogeneous transform from a rotation and a translation (eq. 23).

    Parameters
    ----------
    R : (3, 3) array
        R_a_b.
    p : (3,) array
        p_a_b.

    Returns
    -------
    T_a_b : (4, 4) array
    """
    raise NotImplementedError


def transform_inverse(T):
    """Inverse of a homogeneous transform, T_b_a from T_a_b, in closed form.

    (4, 4) -> (4, 4). Do not call a general matrix inverse.
    """
    raise NotImplementedError


def transform_point(T, p):
    """Apply T_a_b to a point given in b-coordinates (eq. 24).

    Parameters
    ----------
    T : (4, 4) array
        T_a_b.
    p : (3,) array
        p_b, a point in b-coordinates.

    Returns
    -------
    p_a : (3,) array
    """
    raise NotImplementedError


def compose(T_a_b, T_b_c):
    """T_a_c from T_a_b and T_b_c. (4, 4), (4, 4) -> (4, 4)."""
    raise NotImplementedError


def chain(transforms):
    """Compose a kinematic chain.

    Parameters
    ----------
    transforms : (n, 4, 4) array
        ``[T_f0_f1, T_f1_f2, ..., T_f(n-1)_fn]``: each frame's pose in its parent, from the
        root (e.g. world) down to the tip (e.g. camera).

    Returns
    -------
    T_f0_fn : (4, 4) array
        The tip's pose in the root frame.
    """
    raise NotImplementedError
