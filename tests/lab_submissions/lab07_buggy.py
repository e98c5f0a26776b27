"""Lab 07 with typical mistakes: inverse translation not rotated; chain multiplied from the
tip."""

import numpy as np


def transform_from(R, p):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def transform_inverse(T):
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, 3]  # forgot to rotate
    return out


def transform_point(T, p):
    return T[:3, :3] @ p + T[:3, 3]


def compose(T_a_b, T_b_c):
    return T_a_b @ T_b_c


def chain(transforms):
    T = np.eye(4)
    for Ti in transforms:
        T = Ti @ T  # wrong order
    return T
