"""Lab 03, correct in another style: Euler matrix as a product of basic rotations written
with np.block-free loops, the lock test on cos(pitch) = hypot(R00, R10) <= sin(1e-7), the
rotation at lock split into yaw only through a 2-D rotation angle, angles returned as a list
and the lock flag as a NumPy bool."""

import numpy as np


def _basic(axis, a):
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def matrix_from_zyx(yaw, pitch, roll):
    R = np.eye(3)
    for axis, a in ((2, yaw), (1, pitch), (0, roll)):  # intrinsic: post-multiply
        R = R @ _basic(axis, a)
    return R


def _cos_pitch(R):
    return np.hypot(R[0, 0], R[1, 0])


def zyx_from_matrix(R):
    R = np.asarray(R, dtype=np.float64)
    pitch = np.arctan2(-R[2, 0], _cos_pitch(R))
    if is_gimbal_locked(R):
        # the top-left block's second column is (-sin yaw, cos yaw) for either sign
        yaw = np.angle(complex(R[1, 1], -R[0, 1]))
        return [yaw if yaw > -np.pi else np.pi, pitch, 0.0]
    out = [np.arctan2(R[1, 0], R[0, 0]), pitch, np.arctan2(R[2, 1], R[2, 2])]
    return [a + 2 * np.pi if a <= -np.pi else a for a in out]


def zxz_from_matrix(R):
    R = np.asarray(R, dtype=np.float64)
    s = np.hypot(R[2, 0], R[2, 1])
    return [np.arctan2(R[0, 2], -R[1, 2]), np.arctan2(s, R[2, 2]),
            np.arctan2(R[2, 0], R[2, 1])]


def is_gimbal_locked(R):
    return np.bool_(_cos_pitch(np.asarray(R, dtype=np.float64)) <= np.sin(1e-7))
