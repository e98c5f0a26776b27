"""Reference solution of lab 04 built from the attitude_lab library (full marks)."""

import attitude_lab as al


def quat_multiply(p, q):
    return al.quat_multiply(p, q)


def quat_product_matrix(p):
    return al.quat_product_matrix(p)


def quat_conjugate(q):
    return al.quat_conjugate(q)


def quat_norm(q):
    return float(al.quat_norm(q))


def quat_inverse(q):
    return al.quat_inverse(q)
