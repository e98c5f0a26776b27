"""Reference solution of lab 07 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al


def transform_from(R, p):
    return al.transform_from(R, p)


def transform_inverse(T):
    return al.transform_inverse(T)


def transform_point(T, p):
    return al.transform_points(T, p)


def compose(T_a_b, T_b_c):
    return np.asarray(T_a_b) @ T_b_c


def chain(transforms):
    T = np.eye(4)
    for Ti in transforms:
        T = T @ Ti
    return T
