"""Lab 10 with typical mistakes: gravity instead of specific force; correction applied in
the body frame."""

import numpy as np

E_Z = np.array([0.0, 0.0, 1.0])


def _mul(p, q):
    pw, pv = p[0], np.asarray(p[1:], dtype=float)
    qw, qv = q[0], np.asarray(q[1:], dtype=float)
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


def _exp_rotvec(v):
    v = np.asarray(v, dtype=float)
    th = np.linalg.norm(v)
    if th < 1e-12:
        return np.concatenate([[1.0], 0.5 * v])
    return np.concatenate([[np.cos(th / 2)], np.sin(th / 2) * v / th])


def _rotate(q, v):
    """q ⊗ [0, v] ⊗ q*."""
    qc = np.concatenate([[q[0]], -np.asarray(q[1:])])
    return _mul(_mul(q, np.concatenate([[0.0], v])), qc)[1:]


def expected_accel(q_world_body, g):
    qc = np.concatenate([[q_world_body[0]], -np.asarray(q_world_body[1:])])
    return _rotate(qc, [0.0, 0.0, -g])  # gravity, not the specific force


def tilt_from_accel(accel_body):
    a = np.asarray(accel_body, dtype=float)
    return float(np.arctan2(a[1], a[2])), float(np.arctan2(-a[0], np.hypot(a[1], a[2])))


def complementary_update(q, gyro_body, accel_body, dt, tau):
    q_pred = _mul(np.asarray(q, dtype=float), _exp_rotvec(np.asarray(gyro_body) * dt))
    a = np.asarray(accel_body, dtype=float)
    u = _rotate(q_pred, a / np.linalg.norm(a))
    axis = np.cross(u, E_Z)
    s = np.linalg.norm(axis)
    if s < 1e-12:
        return q_pred
    angle = np.arctan2(s, u @ E_Z)
    return _mul(q_pred, _exp_rotvec(axis / s * angle * dt / tau))  # body frame


def estimate_attitude(q0, gyros_body, accels_body, dt, tau):
    qs = [np.asarray(q0, dtype=float)]
    for w, a in zip(gyros_body, accels_body, strict=True):
        qs.append(complementary_update(qs[-1], w, a, dt, tau))
    return np.array(qs)
