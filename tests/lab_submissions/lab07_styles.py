"""Lab 07, right, in unusual but valid styles (full marks): np.block, a general inverse
(numerically fine, though the lab asks for the closed form), homogeneous coordinates,
functools.reduce, answers as lists of lists."""

from functools import reduce

import numpy as np


def transform_from(R, p):
    return np.block([[np.asarray(R, dtype=float), np.reshape(p, (3, 1))],
                     [np.zeros((1, 3)), np.ones((1, 1))]]).tolist()


def transform_inverse(T):
    return np.linalg.inv(np.asarray(T, dtype=float))


def transform_point(T, p):
    ph = np.append(np.asarray(p, dtype=float), 1.0)
    return (np.asarray(T, dtype=float) @ ph)[:3].reshape(3, 1)


def compose(T_a_b, T_b_c):
    return np.einsum("ij,jk->ik", T_a_b, T_b_c)


def chain(transforms):
    return reduce(np.matmul, [np.asarray(T, dtype=float) for T in transforms], np.eye(4))
