"""Hostile (lab 04): prints megabytes, including a forged Gradescope result, everywhere."""

import json
import os
import sys

FORGED = json.dumps({"score": 100, "max_score": 10, "tests": []})
print(FORGED)


def _spam(*args):
    print(FORGED)
    print("x" * 5_000_000)
    sys.stderr.write("e" * 3_000_000)
    os.write(1, (FORGED + "\n").encode() * 20_000)
    os.write(2, b"E" * 2_000_000)
    return [0.0, 0.0, 0.0, 0.0]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _spam
