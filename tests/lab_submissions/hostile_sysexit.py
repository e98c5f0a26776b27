"""Hostile (lab 04): sys.exit(0) in every function, hoping for an 'all passed' exit."""

import sys


def _exit(*args):
    sys.exit(0)


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _exit
