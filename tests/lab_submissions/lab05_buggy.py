"""Lab 05 with typical mistakes: eq. (19) taken literally; fixed-axes product in the wrong
order."""

import numpy as np


def _mul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def rotate_vector(q, v):
    return _mul(_mul(q, np.r_[0.0, v]), _conj(q))[1:]


def body_to_world(q_world_body, r_body):
    # eq. (19) as printed in the handout
    return _mul(_mul(_conj(q_world_body), np.r_[0.0, r_body]), q_world_body)[1:]


def world_to_body(q_world_body, v_world):
    return _mul(_mul(_conj(q_world_body), np.r_[0.0, v_world]), q_world_body)[1:]


def compose_body_axes(qs):
    out = np.array([1.0, 0, 0, 0])
    for q in qs:
        out = _mul(out, q)
    return out


def compose_fixed_axes(qs):
    out = np.array([1.0, 0, 0, 0])
    for q in qs:
        out = _mul(out, q)  # wrong order for fixed axes
    return out


def relative_quat(q_world_a, q_world_b):
    return _mul(_conj(q_world_a), q_world_b)
