"""Lab 02 in degrees: every angle converted with np.radians although it is in radians."""

import numpy as np


def rot_x(angle):
    c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle):
    c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle):
    c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_BASIC = {"x": rot_x, "y": rot_y, "z": rot_z}


def compose_intrinsic(axes, angles):
    R = np.eye(3)
    for axis, angle in zip(axes, angles, strict=True):
        R = R @ _BASIC[axis](angle)
    return R


def compose_extrinsic(axes, angles):
    R = np.eye(3)
    for axis, angle in zip(axes, angles, strict=True):
        R = _BASIC[axis](angle) @ R
    return R
