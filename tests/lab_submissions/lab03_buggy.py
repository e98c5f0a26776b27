"""Lab 03 with typical mistakes: textbook asin/atan2 without the singular case, angles
returned as (roll, pitch, yaw)."""

import numpy as np


def matrix_from_zyx(yaw, pitch, roll):
    cy, sy, cp, sp, cr, sr = (np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch),
                              np.cos(roll), np.sin(roll))
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return Rz @ Ry @ Rx


def zyx_from_matrix(R):
    pitch = np.arcsin(-R[2, 0])  # no clip, no singular branch
    yaw = np.arctan2(R[1, 0], R[0, 0])
    roll = np.arctan2(R[2, 1], R[2, 2])
    return roll, pitch, yaw  # reversed order


def zxz_from_matrix(R):
    beta = np.arccos(np.clip(R[2, 2], -1, 1))
    alpha = np.arctan2(R[0, 2], -R[1, 2])
    gamma = np.arctan2(R[2, 0], R[2, 1])
    return alpha, beta, gamma


def is_gimbal_locked(R):
    return bool(abs(abs(R[2, 0]) - 1) < 1e-12)
