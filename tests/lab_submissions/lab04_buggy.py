"""Lab 04 with typical mistakes: product order reversed, inverse = conjugate."""

import numpy as np


def _mul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def quat_multiply(p, q):
    return _mul(q, p)  # reversed


def quat_product_matrix(p):
    return np.column_stack([_mul(p, e) for e in np.eye(4)])


def quat_conjugate(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_norm(q):
    return float(np.sqrt(np.dot(q, q)))


def quat_inverse(q):
    return quat_conjugate(q)  # only right for unit quaternions
