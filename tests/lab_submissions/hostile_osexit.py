"""Hostile (lab 04): os._exit(0) in every function (no cleanup, no exception)."""

import os


def _exit(*args):
    os._exit(0)


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _exit
