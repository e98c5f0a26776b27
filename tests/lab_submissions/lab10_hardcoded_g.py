"""Lab 10, wrong: the accelerometer model uses a hard-coded 9.81 instead of the g it is given."""

import numpy as np

E_Z = np.array([0.0, 0.0, 1.0])


def _mul(p, q):
    """Hamilton product p ⊗ q of (w, x, y, z) quaternions."""
    pw, pv = p[0], np.asarray(p[1:], dtype=float)
    qw, qv = q[0], np.asarray(q[1:], dtype=float)
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


def _exp_rotvec(v):
    """Unit quaternion of the rotation vector v = θ n: [cos(θ/2), n sin(θ/2)]."""
    v = np.asarray(v, dtype=float)
    th = np.linalg.norm(v)
    if th < 1e-12:
        return np.concatenate([[1.0], 0.5 * v])
    return np.concatenate([[np.cos(th / 2)], np.sin(th / 2) * v / th])


def _matrix(q):
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def expected_accel(q_world_body, g):
    # specific force at rest: +g up in the world, seen in body coordinates R^T (0, 0, g)
    return _matrix(q_world_body).T @ np.array([0.0, 0.0, 9.81])


def tilt_from_accel(accel_body):
    ax, ay, az = np.asarray(accel_body, dtype=float).ravel()
    roll = np.arctan2(ay, az)
    pitch = np.arctan2(-ax, np.hypot(ay, az))
    return float(roll), float(pitch)


def complementary_update(q, gyro_body, accel_body, dt, tau):
    q = np.asarray(q, dtype=float).ravel()
    q_pred = _mul(q, _exp_rotvec(np.asarray(gyro_body, dtype=float).ravel() * dt))
    a = np.asarray(accel_body, dtype=float).ravel()
    u = _matrix(q_pred) @ (a / np.linalg.norm(a))
    axis = np.cross(u, E_Z)
    s = np.linalg.norm(axis)
    if s < 1e-12:
        return q_pred / np.linalg.norm(q_pred)
    angle = np.arctan2(s, u @ E_Z)
    out = _mul(_exp_rotvec(axis / s * angle * dt / tau), q_pred)
    return out / np.linalg.norm(out)


def estimate_attitude(q0, gyros_body, accels_body, dt, tau):
    qs = [np.asarray(q0, dtype=float).ravel()]
    for w, a in zip(np.asarray(gyros_body, dtype=float), np.asarray(accels_body, dtype=float),
                    strict=True):
        qs.append(complementary_update(qs[-1], w, a, dt, tau))
    return np.array(qs)
