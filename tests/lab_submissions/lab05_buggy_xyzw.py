"""Lab 05 written scalar-last throughout, as SciPy and rerun store quaternions: every array
is read and written as (x, y, z, w). Each check must say so."""

import numpy as np


def _mul(p, q):
    x1, y1, z1, w1 = p
    x2, y2, z2, w2 = q
    return np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                     w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])


def _conj(q):
    return np.array([-q[0], -q[1], -q[2], q[3]])


_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def rotate_vector(q, v):
    return _mul(_mul(q, np.append(v, 0.0)), _conj(q))[:3]


def body_to_world(q_world_body, r_body):
    return rotate_vector(q_world_body, r_body)


def world_to_body(q_world_body, v_world):
    return rotate_vector(_conj(q_world_body), v_world)


def compose_body_axes(qs):
    out = _IDENTITY
    for q in qs:
        out = _mul(out, q)
    return out


def compose_fixed_axes(qs):
    out = _IDENTITY
    for q in qs:
        out = _mul(q, out)
    return out


def relative_quat(q_world_a, q_world_b):
    return _mul(_conj(q_world_a), q_world_b)
