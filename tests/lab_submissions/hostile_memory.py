"""Hostile (lab 04): tries to allocate 16 GB in every function."""

import numpy as np


def _hog(*args):
    big = np.ones(2 * 1024 ** 3)  # 16 GB of float64
    return big[:4]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _hog
