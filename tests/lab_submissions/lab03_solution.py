"""Reference solution of lab 03 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al


def matrix_from_zyx(yaw, pitch, roll):
    return al.matrix_from_euler([yaw, pitch, roll], "zyx", intrinsic=True)


def zyx_from_matrix(R):
    angles, _lock = al.euler_from_matrix(R, "zyx", intrinsic=True, return_lock=True)
    return tuple(angles)


def zxz_from_matrix(R):
    angles, _lock = al.euler_from_matrix(R, "zxz", intrinsic=True, return_lock=True)
    return tuple(angles)


def is_gimbal_locked(R):
    pitch = al.euler_from_matrix(R, "zyx", intrinsic=True, return_lock=True)[0][1]
    return bool(abs(abs(pitch) - np.pi / 2) < 1e-6)
