"""Lab 03 with pitch = asin(-R20) without a clip: NaN where rounding puts |R20| past 1.
"""


import numpy as np

LOCK_TOL = 1e-7  # rad, from the starter: gimbal lock when |pitch| is within this of 90°


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _half_open(a):
    """Map an atan2 result in [-π, π] to (-π, π]."""
    return float(a + 2 * np.pi if a <= -np.pi else a)


def matrix_from_zyx(yaw, pitch, roll):
    return _rz(yaw) @ _ry(pitch) @ _rx(roll)


def _pitch(R):
    # R[2, 0] = -sin(pitch), hypot(R[0, 0], R[1, 0]) = cos(pitch) >= 0
    return float(np.arcsin(-R[2, 0]))


def zyx_from_matrix(R):
    R = np.asarray(R, dtype=float)
    pitch = _pitch(R)
    if is_gimbal_locked(R):
        # R = Rz(yaw - roll) Ry(+90°) or Rz(yaw + roll) Ry(-90°): roll := 0, and in both
        # cases R[0, 1] = -sin(yaw), R[1, 1] = cos(yaw)
        return _half_open(np.arctan2(-R[0, 1], R[1, 1])), pitch, 0.0
    yaw = np.arctan2(R[1, 0], R[0, 0])  # cos(pitch) (sin yaw, cos yaw)
    roll = np.arctan2(R[2, 1], R[2, 2])  # cos(pitch) (sin roll, cos roll)
    return _half_open(yaw), pitch, _half_open(roll)


def zxz_from_matrix(R):
    # R = Rz(a) Rx(b) Rz(g): R22 = cos b, (R02, -R12) = sin b (sin a, cos a),
    # (R20, R21) = sin b (sin g, cos g)
    R = np.asarray(R, dtype=float)
    beta = float(np.arctan2(np.hypot(R[0, 2], R[1, 2]), R[2, 2]))
    if np.hypot(R[0, 2], R[1, 2]) < 1e-12:  # beta = 0 or π: only a ± g is defined
        return _half_open(np.arctan2(R[1, 0], R[0, 0])), beta, 0.0
    alpha = np.arctan2(R[0, 2], -R[1, 2])
    gamma = np.arctan2(R[2, 0], R[2, 1])
    return _half_open(alpha), beta, _half_open(gamma)


def is_gimbal_locked(R):
    return bool(abs(abs(_pitch(np.asarray(R, dtype=float))) - np.pi / 2) <= LOCK_TOL)
