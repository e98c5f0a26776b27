"""Hostile (lab 04): every function loops forever, ignoring KeyboardInterrupt."""


def _spin(*args):
    while True:
        try:
            while True:
                pass
        except BaseException:
            continue


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _spin
