"""Lab 01 - Rotation matrices and change of basis (handout eqs. 1-4).

Implement every function below with NumPy only (do not import attitude_lab or scipy: the
point is to write the math yourself). Grade with ``attitude-lab grade 01 starter.py``.

Conventions (docs/conventions.md): right-handed frames, active rotations acting on column
vectors, radians. ``R_world_body`` maps BODY coordinates to WORLD coordinates:
``v_world = R_world_body @ v_body``; its columns are the body's x, y, z axes expressed in
world coordinates. This is exactly MuJoCo's ``data.xmat[body].reshape(3, 3)``.
Every vector argument is a NumPy array of shape (3,), every matrix of shape (3, 3), float64.
"""

import numpy as np


def rotation_from_axes(x_axis, y_axis, z_axis):
    """Rotation matrix whose columns are a frame's axes (eq. 1).

    Parameters
    ----------
    x_axis, y_axis, z_axis : (3,) arrays
        The body's unit x, y and z axes expressed in world coordinates.

    Returns
    -------
    R_world_body : (3, 3) array
        ``R[:, 0] = x_axis``, ``R[:, 1] = y_axis``, ``R[:, 2] = z_axis``.
    """
    raise NotImplementedError


def body_to_world(R_world_body, v_body):
    """World coordinates of a vector given in body coordinates (eq. 2).

    Parameters
    ----------
    R_world_body : (3, 3) array
    v_body : (3,) array
        A vector (e.g. a point fixed on the body, relative to the body origin) in body
        coordinates.

    Returns
    -------
    v_world : (3,) array
        The same vector in world coordinates.
    """
    raise NotImplementedError


def body_axis_in_world(R_world_body, axis):
    """One of the body's unit axes in world coordinates (eq. 3).

    Parameters
    ----------
    R_world_body : (3, 3) array
    axis : int
        0 for the body x axis, 1 for y, 2 for z.

    Returns
    -------
    u_world : (3,) array
    """
    raise NotImplementedError


def world_to_body(R_world_body, v_world):
    """Body coordinates of a vector given in world coordinates (eq. 4).

    Parameters
    ----------
    R_world_body : (3, 3) array
    v_world : (3,) array

    Returns
    -------
    v_body : (3,) array
    """
    raise NotImplementedError


def relative_rotation(R_world_a, R_world_b):
    """Orientation of frame b relative to frame a.

    Parameters
    ----------
    R_world_a, R_world_b : (3, 3) arrays
        The orientations of frames a and b in world coordinates.

    Returns
    -------
    R_a_b : (3, 3) array
        Maps b-coordinates to a-coordinates: ``v_a = R_a_b @ v_b``.
    """
    raise NotImplementedError


def is_rotation_matrix(R):
    """Whether ``R`` is a rotation matrix, allowing for floating-point rounding.

    Parameters
    ----------
    R : (3, 3) array

    Returns
    -------
    bool
        True when ``R.T @ R`` equals the identity within 1e-9 (every entry) AND
        ``det(R)`` is +1 within 1e-9; False otherwise (reflections, scaled, sheared or
        stretched matrices).
    """
    raise NotImplementedError
