"""Lab 07 solution written by a careful student in plain NumPy (full marks)."""

import numpy as np


def transform_from(R, p):
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(p, dtype=float).ravel()
    return T


def transform_inverse(T):
    T = np.asarray(T, dtype=float)
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def transform_point(T, p):
    T = np.asarray(T, dtype=float)
    return T[:3, :3] @ np.asarray(p, dtype=float).ravel() + T[:3, 3]


def compose(T_a_b, T_b_c):
    return np.asarray(T_a_b, dtype=float) @ np.asarray(T_b_c, dtype=float)


def chain(transforms):
    T = np.eye(4)
    for T_i in np.asarray(transforms, dtype=float):
        T = T @ T_i  # root first: the inner frame names cancel
    return T
