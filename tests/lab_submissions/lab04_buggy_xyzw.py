"""Lab 04 with the scalar-last mistake: reads (w, x, y, z) arrays as (x, y, z, w)."""

import numpy as np


def quat_multiply(p, q):
    x1, y1, z1, w1 = p
    x2, y2, z2, w2 = q
    return np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                     w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])


def quat_product_matrix(p):
    return np.column_stack([quat_multiply(p, e) for e in np.eye(4)])


def quat_conjugate(q):
    return np.array([-q[0], -q[1], -q[2], q[3]])


def quat_norm(q):
    return float(np.sqrt(np.sum(np.square(q))))


def quat_inverse(q):
    return quat_conjugate(q) / np.dot(q, q)
