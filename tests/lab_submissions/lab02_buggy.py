"""Lab 02 with typical mistakes: R_y with the sines swapped; intrinsic and extrinsic swapped."""

import numpy as np


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])  # transposed


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


_R = {"x": rot_x, "z": rot_z,
      "y": lambda a: np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])}


def compose_intrinsic(axes, angles):
    R = np.eye(3)
    for a, t in zip(axes, angles, strict=False):
        R = _R[a](t) @ R  # fixed-axes order: wrong
    return R


def compose_extrinsic(axes, angles):
    R = np.eye(3)
    for a, t in zip(axes, angles, strict=False):
        R = _R[a](t) @ R
    return R
