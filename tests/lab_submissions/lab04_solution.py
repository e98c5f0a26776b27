"""Lab 04 as a careful student writes it: NumPy only, from eqs. (8)-(17) and the starter.
Quaternions are (w, x, y, z), scalar first."""

import numpy as np


def quat_product_matrix(p):
    # eqs. (13)-(14): p ⊗ q = Q(p) q, written out from i² = j² = k² = ijk = -1
    p0, p1, p2, p3 = np.asarray(p, dtype=float)
    return np.array([[p0, -p1, -p2, -p3],
                     [p1, p0, -p3, p2],
                     [p2, p3, p0, -p1],
                     [p3, -p2, p1, p0]])


def quat_multiply(p, q):
    # eq. (12) in scalar/vector form: (p0 q0 - p·q, p0 q + q0 p + p × q)
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    w = p[0] * q[0] - np.dot(p[1:], q[1:])
    v = p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])
    return np.concatenate([[w], v])


def quat_conjugate(q):
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[:1], -q[1:]])  # eq. (11): negate the VECTOR part


def quat_norm(q):
    return float(np.sqrt(np.sum(np.square(q))))  # eq. (15)


def quat_inverse(q):
    # eq. (16): q* / ||q||², valid for any non-zero norm
    q = np.asarray(q, dtype=float)
    return quat_conjugate(q) / np.dot(q, q)
