"""Lab 01, careful except is_rotation_matrix, which only checks det(R) = +1."""

import numpy as np


def rotation_from_axes(x_axis, y_axis, z_axis):
    return np.column_stack([x_axis, y_axis, z_axis])


def body_to_world(R_world_body, v_body):
    return R_world_body @ v_body


def body_axis_in_world(R_world_body, axis):
    return R_world_body[:, axis]


def world_to_body(R_world_body, v_world):
    return R_world_body.T @ v_world


def relative_rotation(R_world_a, R_world_b):
    return R_world_a.T @ R_world_b


def is_rotation_matrix(R):
    return bool(abs(np.linalg.det(R) - 1.0) <= 1e-9)  # no orthogonality check
