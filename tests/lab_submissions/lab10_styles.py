"""Lab 10, right, in unusual but valid styles (full marks): the filter on ROTATION MATRICES
(Rodrigues) converted to a quaternion of either sign, the rotation q* ⊗ [0, v] ⊗ q for the
accelerometer, pitch by arcsin, answers as lists and (4, 1) columns."""

import numpy as np

E_Z = np.array([0.0, 0.0, 1.0])


def _mul(p, q):
    pw, pv = p[0], np.asarray(p[1:], dtype=float)
    qw, qv = q[0], np.asarray(q[1:], dtype=float)
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


def _matrix(q):
    w, x, y, z = np.asarray(q, dtype=float).ravel() / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _quat_of_matrix(R):
    t = np.trace(R)
    d = np.array([t, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(d))
    if k == 0:
        w = 0.5 * np.sqrt(1 + t)
        return np.array([w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                         (R[1, 0] - R[0, 1]) / (4 * w)])
    i, j, m = [(0, 1, 2), (1, 2, 0), (2, 0, 1)][k - 1]
    s = 0.5 * np.sqrt(1 + R[i, i] - R[j, j] - R[m, m])
    out = np.empty(4)
    out[0] = (R[m, j] - R[j, m]) / (4 * s)
    out[1 + i] = s
    out[1 + j] = (R[j, i] + R[i, j]) / (4 * s)
    out[1 + m] = (R[m, i] + R[i, m]) / (4 * s)
    return out / np.linalg.norm(out)


def _exp_so3(v):
    v = np.asarray(v, dtype=float)
    th = np.linalg.norm(v)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th ** 2 * K @ K


def expected_accel(q_world_body, g):
    q = np.asarray(q_world_body, dtype=float) / np.linalg.norm(q_world_body)
    qc = np.concatenate([[q[0]], -q[1:]])
    return list(_mul(_mul(qc, [0.0, 0.0, 0.0, g]), q)[1:])  # q* ⊗ [0, +g e_z] ⊗ q


def tilt_from_accel(accel_body):
    a = np.asarray(accel_body, dtype=float)
    return [np.arctan2(a[1], a[2]), np.arcsin(-a[0] / np.linalg.norm(a))]


def _step(R, gyro_body, accel_body, dt, tau):
    R = R @ _exp_so3(np.asarray(gyro_body, dtype=float) * dt)
    a = np.asarray(accel_body, dtype=float)
    u = R @ (a / np.linalg.norm(a))
    axis = np.cross(u, E_Z)
    s = np.linalg.norm(axis)
    if s > 1e-12:
        R = _exp_so3(axis / s * np.arctan2(s, u @ E_Z) * dt / tau) @ R
    return R


def complementary_update(q, gyro_body, accel_body, dt, tau):
    return (-_quat_of_matrix(_step(_matrix(q), gyro_body, accel_body, dt, tau))).reshape(4, 1)


def estimate_attitude(q0, gyros_body, accels_body, dt, tau):
    R = _matrix(q0)
    out = [list(q0)]
    for k, (w, a) in enumerate(zip(gyros_body, accels_body, strict=True)):
        R = _step(R, w, a, dt, tau)
        out.append(list((-1) ** k * _quat_of_matrix(R)))
    return out
