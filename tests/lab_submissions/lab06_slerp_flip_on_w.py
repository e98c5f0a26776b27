"""Lab 06, wrong: slerp negates q on the signs of w (p_w q_w < 0) instead of on p · q < 0.
For most pairs the two tests agree; the random spin of the old check sometimes had no pair
where they differ (the mark was a lottery: 9 or 7 of 11)."""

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
    if p[0] * q[0] < 0:  # compares the signs of w, not the dot product
        q = -q
    d = p @ q
    if abs(d) > 1 - 1e-12:
        r = (1 - t) * p + t * q
        return r / np.linalg.norm(r)
    om = np.arccos(np.clip(d, -1, 1))
    return (np.sin((1 - t) * om) * p + np.sin(t * om) * q) / np.sin(om)
