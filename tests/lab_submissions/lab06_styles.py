"""Lab 06, right, in unusual but valid styles (full marks): functions that take batches,
answers as lists and (4, 1) columns, slerp answering -q, and axis_angle_from_quat, quat_log
and slerp done with ROTATION MATRICES (Rodrigues) instead of quaternion algebra."""

import numpy as np


def _matrix(q):
    w, x, y, z = np.asarray(q, dtype=float).ravel() / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _quat_of_matrix(R):
    """Shepperd's method: the largest of w, x, y, z first (any sign)."""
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
    return out


def _axis_angle_of_matrix(R):
    """Unit axis and angle in [0, π] of a rotation matrix, accurate near 0 and near π."""
    s = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])  # sinθ n
    c = 0.5 * (np.trace(R) - 1.0)
    sn = np.linalg.norm(s)
    angle = np.arctan2(sn, c)
    if sn == 0 and c > 0:
        return np.array([1.0, 0.0, 0.0]), 0.0
    if c > 0:
        return s / sn, float(angle)
    B = 0.5 * (R + R.T) - c * np.eye(3)  # (1 - cos θ) n nᵀ: good near π
    col = B[:, int(np.argmax(np.diag(B)))]
    n = col / np.linalg.norm(col)
    if n @ s < 0:
        n = -n
    return n, float(angle)


def _rodrigues(axis, angle):
    n = np.asarray(axis, dtype=float)
    K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def quat_from_axis_angle(axis, angle):
    """Batches too: axis (..., 3), angle (...). Answers a list for one rotation."""
    e = np.asarray(axis, dtype=float)
    e = e / np.linalg.norm(e, axis=-1, keepdims=True)
    h = 0.5 * np.asarray(angle, dtype=float)[..., None]
    q = np.concatenate([np.cos(h), np.sin(h) * e], axis=-1)
    return q.tolist() if q.ndim == 1 else q


def axis_angle_from_quat(q):
    axis, angle = _axis_angle_of_matrix(_matrix(q))
    return list(axis), np.array([angle])  # a (1,) array for the angle


def quat_exp(rotvec):
    """(4, 1) column; batches of (N, 3) give (N, 4)."""
    v = np.atleast_2d(np.asarray(rotvec, dtype=float))
    th = np.linalg.norm(v, axis=1, keepdims=True)
    k = np.where(th < 1e-6, 0.5 - th * th / 48, np.sin(th / 2) / np.where(th == 0, 1, th))
    q = np.concatenate([np.cos(th / 2), k * v], axis=1)
    return q.reshape(4, 1) if q.shape[0] == 1 else q


def quat_log(q):
    axis, angle = _axis_angle_of_matrix(_matrix(q))
    return angle * axis


def slerp(p, q, t):
    Rp, Rq = _matrix(p), _matrix(q)
    axis, angle = _axis_angle_of_matrix(Rp.T @ Rq)  # the relative rotation, ≤ π: short way
    return -_quat_of_matrix(Rp @ _rodrigues(axis, t * angle))  # -q: the same rotation
