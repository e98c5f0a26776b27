"""Lab 02 as a careful student writes it: NumPy only, from eqs. (5)-(6) and the starter."""

import numpy as np


def rot_x(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # +s top right (eq. 5)


def rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_BASIC = {"x": rot_x, "y": rot_y, "z": rot_z}


def compose_intrinsic(axes, angles):
    # each rotation about the axis as already rotated: multiply on the RIGHT (eq. 6)
    R = np.eye(3)
    for axis, angle in zip(axes, angles, strict=True):
        R = R @ _BASIC[axis](angle)
    return R


def compose_extrinsic(axes, angles):
    # each rotation about the fixed axes: multiply on the LEFT
    R = np.eye(3)
    for axis, angle in zip(axes, angles, strict=True):
        R = _BASIC[axis](angle) @ R
    return R
