"""Lab 05, correct in another style: vectors rotated through the rotation matrix of q,
products vectorised with functools.reduce over Q(p) matrices, quaternion results returned
with the OTHER sign (-q, the same rotation) and as (4, 1) columns or lists."""

import functools

import numpy as np


def _matrix(q):
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _Q(p):
    w, x, y, z = p
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def rotate_vector(q, v):
    return (_matrix(q) @ np.reshape(v, (3, 1))).tolist()  # a (3, 1) column, as a list


def body_to_world(q_world_body, r_body):
    # eq. (19) as printed rotates the other way; R(q) of eq. (18) maps body -> world
    return _matrix(q_world_body) @ r_body


def world_to_body(q_world_body, v_world):
    return _matrix(q_world_body).T @ v_world


def compose_body_axes(qs):
    q = functools.reduce(lambda acc, qi: _Q(acc) @ qi, list(qs), np.array([1.0, 0, 0, 0]))
    return (-q).reshape(4, 1)


def compose_fixed_axes(qs):
    q = functools.reduce(lambda acc, qi: _Q(qi) @ acc, list(qs), np.array([1.0, 0, 0, 0]))
    return list(-q)


def relative_quat(q_world_a, q_world_b):
    conj_a = np.asarray(q_world_a) * [1, -1, -1, -1]
    q = _Q(conj_a) @ q_world_b
    return -q if q[0] >= 0 else q  # w <= 0: the other sign of the usual choice
