"""Lab 06, wrong: θ = 2 arccos(w) without clipping. |w| can come out a rounding above 1 (an
error quaternion q* ⊗ q, a product of unit quaternions), and arccos then returns NaN. The
rest is right; random inputs never have |w| > 1."""

import numpy as np


def quat_from_axis_angle(axis, angle):
    e = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * e])


def axis_angle_from_quat(q):
    q = np.asarray(q, dtype=float)
    if q[0] < 0:
        q = -q
    angle = 2 * np.arccos(q[0])  # NaN for w = 1 + 2e-16
    s = np.linalg.norm(q[1:])
    if s == 0:
        return np.array([1.0, 0.0, 0.0]), float(angle)
    return q[1:] / s, float(angle)


def quat_exp(rotvec):
    v = np.asarray(rotvec, dtype=float)
    th = np.linalg.norm(v)
    k = 0.5 - th * th / 48 if th < 1e-6 else np.sin(th / 2) / th
    return np.concatenate([[np.cos(th / 2)], k * v])


def quat_log(q):
    q = np.asarray(q, dtype=float) / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    return np.zeros(3) if s == 0 else 2 * np.arctan2(s, q[0]) / s * q[1:]


def slerp(p, q, t):
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    d = p @ q
    if d < 0:
        q, d = -q, -d
    if d > 1 - 1e-12:
        r = (1 - t) * p + t * q
        return r / np.linalg.norm(r)
    om = np.arccos(d)
    return (np.sin((1 - t) * om) * p + np.sin(t * om) * q) / np.sin(om)
