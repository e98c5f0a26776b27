"""Lab 06 with typical mistakes: the ½ forgotten in eq. (22); slerp without the sign flip;
arccos of w giving angles above π."""

import numpy as np


def quat_from_axis_angle(axis, angle):
    e = np.asarray(axis) / np.linalg.norm(axis)
    return np.r_[np.cos(angle), e * np.sin(angle)]  # missing 1/2


def axis_angle_from_quat(q):
    angle = 2 * np.arccos(np.clip(q[0], -1, 1))  # > pi when w < 0
    s = np.linalg.norm(q[1:])
    axis = q[1:] / s if s > 1e-12 else np.array([1.0, 0, 0])
    return axis, angle


def quat_exp(rotvec):
    th = np.linalg.norm(rotvec)
    if th < 1e-12:
        return np.array([1.0, 0, 0, 0])
    return np.r_[np.cos(th / 2), np.asarray(rotvec) / th * np.sin(th / 2)]


def quat_log(q):
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    if s < 1e-15:
        return np.zeros(3)
    return 2 * np.arctan2(s, q[0]) * q[1:] / s


def slerp(p, q, t):
    d = np.clip(np.dot(p, q), -1, 1)  # no flip when d < 0
    om = np.arccos(d)
    if om < 1e-12:
        return p
    return (np.sin((1 - t) * om) * p + np.sin(t * om) * q) / np.sin(om)
