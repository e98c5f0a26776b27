"""Lab 05 - Rotating vectors and changing basis with quaternions; successive rotations
(handout eqs. 18-21).

Implement every function with NumPy only. Grade with ``attitude-lab grade 05 starter.py``.

Conventions (docs/conventions.md): quaternions are (4,) arrays (w, x, y, z), Hamilton
product; vectors are (3,) arrays. ``q_world_body`` is a body's orientation - MuJoCo's
``data.xquat`` - and maps body coordinates to world coordinates, like ``R_world_body``.
q and -q describe the same orientation.

One of the handout's equations is not what MuJoCo computes. The grader compares your
``body_to_world`` with MuJoCo's site positions: find out which, and why.
"""

import numpy as np


def rotate_vector(q, v):
    """Rotate vector v by the unit quaternion q: [0, v'] = q ⊗ [0, v] ⊗ q⁻¹ (eq. 18).

    Parameters
    ----------
    q : (4,) array
        Unit quaternion (w, x, y, z).
    v : (3,) array

    Returns
    -------
    (3,) array
    """
    raise NotImplementedError


def body_to_world(q_world_body, r_body):
    """World coordinates of a vector given in body coordinates.

    Parameters
    ----------
    q_world_body : (4,) array
        The body's orientation (MuJoCo xquat), unit, (w, x, y, z).
    r_body : (3,) array
        E.g. a site's position relative to the body origin, in body coordinates.

    Returns
    -------
    r_world : (3,) array
        MuJoCo's ``site_xpos - xpos`` for a site at ``r_body``.
    """
    raise NotImplementedError


def world_to_body(q_world_body, v_world):
    """Body coordinates of a vector given in world coordinates. (4,), (3,) -> (3,)."""
    raise NotImplementedError


def compose_body_axes(qs):
    """One quaternion for successive rotations about the ROTATING (body) axes.

    Parameters
    ----------
    qs : (n, 4) array
        ``qs[0]`` is applied first about the original axes, ``qs[1]`` about the axes as
        rotated by ``qs[0]``, and so on (like yaw, then pitch, then roll).

    Returns
    -------
    (4,) array
        The orientation of the final frame in the original frame.
    """
    raise NotImplementedError


def compose_fixed_axes(qs):
    """One quaternion for successive rotations about FIXED (world) axes (eq. 20).

    Parameters
    ----------
    qs : (n, 4) array
        ``qs[0]`` is applied first, then ``qs[1]`` about the same fixed axes, and so on.

    Returns
    -------
    (4,) array
    """
    raise NotImplementedError


def relative_quat(q_world_a, q_world_b):
    """Orientation of frame b relative to frame a (use eq. 21 to see why it works).

    Parameters
    ----------
    q_world_a, q_world_b : (4,) arrays
        Unit quaternions, the frames' orientations in the world.

    Returns
    -------
    q_a_b : (4,) array
        Maps b-coordinates to a-coordinates.
    """
    raise NotImplementedError
