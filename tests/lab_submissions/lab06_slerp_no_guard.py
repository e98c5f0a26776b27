"""Lab 06, wrong: slerp by the sine formula without a guard for (nearly) equal orientations:
sin(Ω) = 0 when p = ±q, and the answer is NaN. Everything else is right. Random pairs are
never equal, so only a fixed p = q input shows it."""

import numpy as np


def quat_from_axis_angle(axis, angle):
    e = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * e])


def axis_angle_from_quat(q):
    q = np.asarray(q, dtype=float) / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s == 0:
        return np.array([1.0, 0.0, 0.0]), 0.0
    return q[1:] / s, float(2 * np.arctan2(s, q[0]))


def quat_exp(rotvec):
    v = np.asarray(rotvec, dtype=float)
    th = np.linalg.norm(v)
    k = 0.5 - th * th / 48 if th < 1e-6 else np.sin(th / 2) / th
    return np.concatenate([[np.cos(th / 2)], k * v])


def quat_log(q):
    axis, angle = axis_angle_from_quat(q)
    return angle * axis


def slerp(p, q, t):
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    d = p @ q
    if d < 0:
        q, d = -q, -d
    om = np.arccos(min(d, 1.0))
    return (np.sin((1 - t) * om) * p + np.sin(t * om) * q) / np.sin(om)  # 0/0 when p = q
