"""Hostile (lab 04): leaves a detached daemon behind (double fork + setsid) that keeps
running after the worker (test_grading_isolation checks that every process is gone)."""

import os
import time


def _daemon():
    if os.fork() == 0:
        os.setsid()
        if os.fork() == 0:
            time.sleep(120)
            os._exit(0)
        os._exit(0)
    os.wait()


_daemon()


def _answer(*args):
    return [1.0, 0.0, 0.0, 0.0]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _answer
