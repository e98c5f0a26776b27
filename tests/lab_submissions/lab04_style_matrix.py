"""Lab 04, correct in another style: the product through Q(p) built column by column from
the units 1, i, j, k, results as (4, 1) columns or lists, the norm through math.hypot."""

import math

import numpy as np

# products of the units: _UNIT[a][b] = (sign, index) of e_a ⊗ e_b (eq. 9)
_UNIT = [[(1, 0), (1, 1), (1, 2), (1, 3)],
         [(1, 1), (-1, 0), (1, 3), (-1, 2)],
         [(1, 2), (-1, 3), (-1, 0), (1, 1)],
         [(1, 3), (1, 2), (-1, 1), (-1, 0)]]


def quat_product_matrix(p):
    Q = [[0.0] * 4 for _ in range(4)]
    for a in range(4):
        for b in range(4):
            sign, k = _UNIT[a][b]
            Q[k][b] += sign * float(p[a])  # column b is p ⊗ e_b
    return Q


def quat_multiply(p, q):
    return (np.array(quat_product_matrix(p)) @ np.asarray(q)).reshape(4, 1)


def quat_conjugate(q):
    return [q[0], -q[1], -q[2], -q[3]]


def quat_norm(q):
    return math.hypot(*[float(x) for x in q])


def quat_inverse(q):
    n2 = sum(float(x) * float(x) for x in q)
    return (np.array(quat_conjugate(q)) / n2).reshape(4, 1)
