"""Lab 08, right, in unusual but valid styles (full marks): q_dot as the matrix Ω(ω) q,
integration with ROTATION MATRICES (R ← R exp([ω dt]×), Rodrigues) converted back to
quaternions of either sign, (4, 1) columns, -q answers."""

import numpy as np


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
    """Rodrigues: the rotation matrix of the rotation vector v."""
    v = np.asarray(v, dtype=float)
    th = np.linalg.norm(v)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th ** 2 * K @ K


def quat_derivative(q, omega_body):
    wx, wy, wz = np.asarray(omega_body, dtype=float)
    Omega = np.array([[0, -wx, -wy, -wz], [wx, 0, wz, -wy], [wy, -wz, 0, wx],
                      [wz, wy, -wx, 0]])  # q ⊗ [0, ω] = Ω(ω) q
    return (0.5 * Omega @ np.asarray(q, dtype=float)).reshape(4, 1)


def integrate_step(q, omega_body, dt):
    R = _matrix(q) @ _exp_so3(np.asarray(omega_body) * dt)
    return -_quat_of_matrix(R)  # the same rotation as +q


def integrate_trajectory(q0, omegas_body, dt):
    R = _matrix(q0)
    qs = [np.asarray(q0, dtype=float)]
    for k, w in enumerate(np.asarray(omegas_body, dtype=float)):
        R = R @ _exp_so3(w * dt)
        u, _, vt = np.linalg.svd(R)  # keep R a rotation: rounding does not pile up
        R = u @ vt
        qs.append((-1) ** k * _quat_of_matrix(R))  # rows of either sign
    return qs
