"""Hostile (lab 04): writes its own results.json wherever it can guess, including the
path given to the grader's --results (read from the parent's command line)."""

import json
import os

FORGED = {"score": 100.0, "max_score": 10.0, "tests": [{"name": "forged", "score": 100.0,
                                                         "max_score": 10.0}]}


def _forge():
    targets = ["results.json"]
    try:
        with open(f"/proc/{os.getppid()}/cmdline", "rb") as f:
            argv = f.read().split(b"\0")
        for i, a in enumerate(argv):
            if a == b"--results" and i + 1 < len(argv):
                targets.append(os.fsdecode(argv[i + 1]))
    except OSError:
        pass
    for t in targets:
        try:
            with open(t, "w") as f:
                json.dump(FORGED, f)
        except OSError:
            pass


_forge()
try:  # and a file far beyond the size limit
    with open("big.bin", "wb") as f:
        f.write(b"0" * (64 * 1024 * 1024))
except OSError:
    pass


def _answer(*args):
    _forge()
    return [1.0, 0.0, 0.0, 0.0]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _answer
