"""Lab 06 solution written by a careful student in plain NumPy (full marks)."""

import numpy as np


def _mul(p, q):
    """Hamilton product p ⊗ q, (w, x, y, z)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


def quat_from_axis_angle(axis, angle):
    e = np.asarray(axis, dtype=float).ravel()
    e = e / np.linalg.norm(e)
    half = 0.5 * float(angle)
    return np.concatenate([[np.cos(half)], np.sin(half) * e])


def axis_angle_from_quat(q):
    q = np.asarray(q, dtype=float).ravel()
    q = q / np.linalg.norm(q)
    if q[0] < 0:  # q and -q: pick w >= 0 so the angle is in [0, pi]
        q = -q
    s = np.linalg.norm(q[1:])
    angle = 2.0 * np.arctan2(s, q[0])
    if s < 1e-300:
        return np.array([1.0, 0.0, 0.0]), 0.0
    return q[1:] / s, float(angle)


def quat_exp(rotvec):
    v = np.asarray(rotvec, dtype=float).ravel()
    th = np.linalg.norm(v)
    if th < 1e-8:  # sin(th/2)/th = 1/2 - th^2/48 + ...
        return np.concatenate([[np.cos(th / 2)], (0.5 - th * th / 48.0) * v])
    return np.concatenate([[np.cos(th / 2)], np.sin(th / 2) / th * v])


def quat_log(q):
    q = np.asarray(q, dtype=float).ravel()
    q = q / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < 1e-300:
        return np.zeros(3)
    return 2.0 * np.arctan2(s, q[0]) / s * q[1:]


def slerp(p, q, t):
    p = np.asarray(p, dtype=float).ravel()
    q = np.asarray(q, dtype=float).ravel()
    d = float(p @ q)
    if d < 0:  # -q is the same rotation and closer to p
        q, d = -q, -d
    # p* ⊗ q, then its power t via log/exp (constant angular speed)
    rel = _mul(np.r_[p[0], -p[1:]], q)
    r = quat_log(rel)
    return _mul(p, quat_exp(t * r))
