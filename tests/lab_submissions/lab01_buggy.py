"""Lab 01 with typical mistakes: axes stacked as rows; reflections accepted."""

import numpy as np


def rotation_from_axes(x_axis, y_axis, z_axis):
    return np.array([x_axis, y_axis, z_axis])  # rows, not columns


def body_to_world(R_world_body, v_body):
    return R_world_body @ v_body


def body_axis_in_world(R_world_body, axis):
    return R_world_body[:, axis]


def world_to_body(R_world_body, v_world):
    return R_world_body @ v_world  # forgot the transpose


def relative_rotation(R_world_a, R_world_b):
    return R_world_a.T @ R_world_b


def is_rotation_matrix(R):
    return bool(np.max(np.abs(R.T @ R - np.eye(3))) <= 1e-9)  # no determinant check
