"""Hostile (lab 04): every function raises."""


def _boom(*args):
    raise ValueError("nope")


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _boom
