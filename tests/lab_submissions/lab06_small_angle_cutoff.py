"""Lab 06, wrong: a small-angle cut-off - below |v| = 1e-6 the rotation is taken as the
identity (angle 0) in axis_angle_from_quat and quat_log, which is wrong by up to 2e-6 rad.
Random quaternions are never that close to the identity."""

import numpy as np

CUTOFF = 1e-6


def quat_from_axis_angle(axis, angle):
    e = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * e])


def axis_angle_from_quat(q):
    q = np.asarray(q, dtype=float) / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < CUTOFF:
        return np.array([1.0, 0.0, 0.0]), 0.0
    return q[1:] / s, float(2 * np.arctan2(s, q[0]))


def quat_exp(rotvec):
    v = np.asarray(rotvec, dtype=float)
    th = np.linalg.norm(v)
    if th < 1e-15:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[np.cos(th / 2)], np.sin(th / 2) / th * v])


def quat_log(q):
    axis, angle = axis_angle_from_quat(q)
    return angle * axis


def slerp(p, q, t):
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    if p @ q < 0:
        q = -q
    r = quat_log(np.concatenate([[p @ q], p[0] * q[1:] - q[0] * p[1:]
                                 - np.cross(p[1:], q[1:])]))  # p* ⊗ q
    return _mul(p, quat_exp(t * r))


def _mul(p, q):
    return np.concatenate([[p[0] * q[0] - p[1:] @ q[1:]],
                           p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])])
