"""Reference solution of lab 02 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al

_R = {"x": al.rot_x, "y": al.rot_y, "z": al.rot_z}


def rot_x(angle):
    return al.rot_x(angle)


def rot_y(angle):
    return al.rot_y(angle)


def rot_z(angle):
    return al.rot_z(angle)


def compose_intrinsic(axes, angles):
    if len(axes) == 3:
        return al.matrix_from_euler(angles, axes, intrinsic=True)
    R = np.eye(3)
    for a, t in zip(axes, angles, strict=False):
        R = R @ _R[a](t)
    return R


def compose_extrinsic(axes, angles):
    if len(axes) == 3:
        return al.matrix_from_euler(angles, axes, intrinsic=False)
    R = np.eye(3)
    for a, t in zip(axes, angles, strict=False):
        R = _R[a](t) @ R
    return R
