"""Lab 02, correct in another style: basic rotations from Rodrigues' formula as lists,
extrinsic composition as the intrinsic one of the reversed sequence, functools.reduce."""

import functools
import math

import numpy as np

_E = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _about(axis, angle):
    """R = I + sin(a) K + (1 - cos(a)) K^2 for a unit axis (a list of lists)."""
    x, y, z = _E[axis]
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    R = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)
    return R.tolist()


def rot_x(angle):
    return _about("x", angle)


def rot_y(angle):
    return _about("y", angle)


def rot_z(angle):
    return _about("z", angle)


def compose_intrinsic(axes, angles):
    mats = [np.array(_about(a, t)) for a, t in zip(axes, angles, strict=True)]
    return functools.reduce(np.matmul, mats, np.eye(3))


def compose_extrinsic(axes, angles):
    # about fixed axes a, b, c = about rotating axes c, b, a
    return compose_intrinsic(axes[::-1], list(angles)[::-1])
