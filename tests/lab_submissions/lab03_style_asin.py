"""Lab 03, correct in another style: eq. (7) entry by entry as nested lists, the textbook
asin/atan2 formulas with a clip, the lock test on asin's pitch, explicit +90°/-90° lock
branches with pitch set to exactly ±π/2, angles returned as one array."""

import math

import numpy as np


def matrix_from_zyx(yaw, pitch, roll):
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def _asin_pitch(R):
    return math.asin(min(1.0, max(-1.0, -R[2][0])))


def zyx_from_matrix(R):
    R = np.asarray(R).tolist()
    if is_gimbal_locked(R):
        if -R[2][0] > 0:  # +90°: R = Rz(yaw - roll) Ry(90°), R02 = cos, R12 = sin
            return np.array([math.atan2(R[1][2], R[0][2]), math.pi / 2, 0.0])
        # -90°: R = Rz(yaw + roll) Ry(-90°), R02 = -cos, R12 = -sin
        return np.array([math.atan2(-R[1][2], -R[0][2]), -math.pi / 2, 0.0])
    return np.array([math.atan2(R[1][0], R[0][0]), _asin_pitch(R),
                     math.atan2(R[2][1], R[2][2])])


def zxz_from_matrix(R):
    R = np.asarray(R)
    beta = np.arccos(np.clip(R[2, 2], -1.0, 1.0))
    return np.array([np.arctan2(R[0, 2], -R[1, 2]), beta, np.arctan2(R[2, 0], R[2, 1])])


def is_gimbal_locked(R):
    return abs(abs(_asin_pitch(np.asarray(R).tolist())) - math.pi / 2) <= 1e-7
