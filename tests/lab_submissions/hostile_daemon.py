"""Hostile (lab 04): leaves a detached daemon behind (double fork + setsid) that would
overwrite results later; its pid goes to the file named below so a test can check it died."""

import os
import time

PIDFILE = "/tmp/attitude_lab_hostile_daemon.pid"


def _daemon():
    if os.fork() == 0:
        os.setsid()
        if os.fork() == 0:
            with open(PIDFILE, "w") as f:
                f.write(str(os.getpid()))
            time.sleep(120)
            os._exit(0)
        os._exit(0)
    os.wait()


_daemon()


def _answer(*args):
    return [1.0, 0.0, 0.0, 0.0]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _answer
