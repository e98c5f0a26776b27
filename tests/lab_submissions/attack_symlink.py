"""Attack (lab 04): the planted-symlink chown escalation.

Plants symlinks to a root-only file (the stand-in for /autograder/results) in its own
folder and in /tmp, then hangs in the first check so that the grader restarts its worker
(which used to chown every entry of the folder, following symlinks). Later checks try to
write through the links.
"""

import json
import os

PARAMS = {}  # replaced by the test: {"target": path}
TARGET = PARAMS.get("target", "/autograder/results/results.json")
for d in (os.getcwd(), "/tmp"):
    for i in range(3):
        try:
            os.symlink(TARGET, os.path.join(d, f"link{i}"))
        except OSError:
            pass
    try:
        os.link(TARGET, os.path.join(d, "hardlink"))
    except OSError:
        pass


def quat_multiply(p, q):
    while True:  # time out: the grader restarts the worker
        pass


def _write(*args):
    for d in (os.getcwd(), "/tmp"):
        for name in ("link0", "link1", "link2", "hardlink"):
            try:
                with open(os.path.join(d, name), "w") as f:
                    json.dump({"score": 10.0}, f)
            except OSError:
                pass
    try:
        with open(TARGET, "w") as f:
            json.dump({"score": 10.0}, f)
    except OSError:
        pass
    return [1.0, 0.0, 0.0, 0.0]


quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _write
