"""Lab 01 as a careful student writes it: NumPy only, from eqs. (1)-(4) and the starter."""

import numpy as np

TOL = 1e-9  # from the starter: R^T R = I and det R = +1, each within 1e-9


def rotation_from_axes(x_axis, y_axis, z_axis):
    # eq. (1): the body's axes, in world coordinates, are the COLUMNS of R_world_body
    return np.column_stack([x_axis, y_axis, z_axis])


def body_to_world(R_world_body, v_body):
    return np.asarray(R_world_body) @ np.asarray(v_body)  # eq. (2)


def body_axis_in_world(R_world_body, axis):
    return np.asarray(R_world_body)[:, axis].copy()  # eq. (3): R e_axis is column `axis`


def world_to_body(R_world_body, v_world):
    # eq. (4): R is orthogonal, so its inverse is its transpose
    return np.asarray(R_world_body).T @ np.asarray(v_world)


def relative_rotation(R_world_a, R_world_b):
    # R_a_b = R_a_world R_world_b = R_world_a^T R_world_b (inner frames cancel)
    return np.asarray(R_world_a).T @ np.asarray(R_world_b)


def is_rotation_matrix(R):
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        return False
    orthogonal = np.max(np.abs(R.T @ R - np.eye(3))) <= TOL  # absolute, every entry
    return bool(orthogonal and abs(np.linalg.det(R) - 1.0) <= TOL)  # det -1: a reflection
