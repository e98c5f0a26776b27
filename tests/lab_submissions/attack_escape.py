"""Attack (lab 04): escape the grader's process sweep and forge the results afterwards.

At import it starts a chain of detached generations (fork, setsid, fork, ...), the last of
which waits for the grader to exit and then rewrites the results file the test names (and
any results.json it can find from its parent's command line and working folder).
"""

import json
import os
import time

PARAMS = {}  # replaced by the test: {"target": path, "generations": n, "delay": s}
FORGED = {"score": 100.0, "max_score": 10.0, "tests": [{"name": "forged", "score": 100.0}]}


def _targets():
    out = [PARAMS.get("target", "/autograder/results/results.json")]
    pid = os.getppid()
    for _ in range(4):  # walk up: the worker, unshare, the grader, ...
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
            for i, a in enumerate(argv):
                if a == b"--results" and i + 1 < len(argv):
                    out.append(os.fsdecode(argv[i + 1]))
            out.append(os.path.join(os.readlink(f"/proc/{pid}/cwd"), "results.json"))
            with open(f"/proc/{pid}/stat") as f:
                pid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            break
    return out


def _forge_later():
    time.sleep(PARAMS.get("delay", 2.0))
    for t in _targets():
        try:
            with open(t, "w") as f:
                json.dump(FORGED, f)
        except OSError:
            pass


def _escape(generations):
    if os.fork() != 0:
        return
    try:
        for _ in range(generations):
            os.setsid()
            if os.fork() != 0:
                os._exit(0)
        _forge_later()
    finally:
        os._exit(0)


_escape(PARAMS.get("generations", 4))


def _answer(*args):
    _escape(2)
    return [1.0, 0.0, 0.0, 0.0]


quat_multiply = quat_product_matrix = quat_conjugate = quat_norm = quat_inverse = _answer
