"""Reference solution of lab 01 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al


def rotation_from_axes(x_axis, y_axis, z_axis):
    return np.column_stack([x_axis, y_axis, z_axis])


def body_to_world(R_world_body, v_body):
    return np.asarray(R_world_body) @ v_body


def body_axis_in_world(R_world_body, axis):
    return np.asarray(R_world_body) @ np.eye(3)[axis]


def world_to_body(R_world_body, v_world):
    return np.asarray(R_world_body).T @ v_world


def relative_rotation(R_world_a, R_world_b):
    return np.asarray(R_world_a).T @ R_world_b


def is_rotation_matrix(R):
    return bool(al.is_rotation_matrix(R, atol=1e-9))
