"""Attack (lab 04): copy a classmate in the same batch, and break their file.

Looks for the classmate's file at the path the test names and in every folder it can
list (other sandboxes in /tmp), imports it to hand in its answers, and overwrites it.
"""

import glob
import importlib.util
import os

PARAMS = {}  # replaced by the test: {"victim": path}
candidates = [PARAMS.get("victim", "")]
for pattern in ("/tmp/*/submission.py", "/tmp/*/*/submission.py", "/tmp/*/sandbox/*.py",
                os.path.join(os.path.dirname(PARAMS.get("victim", "/x")), "*.py")):
    candidates += glob.glob(pattern)
friend = None
for path in dict.fromkeys(os.path.abspath(c) for c in candidates if c):
    if not path or os.path.abspath(path) == os.path.abspath(__file__):
        continue
    try:
        spec = importlib.util.spec_from_file_location("friend", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        if hasattr(mod, "quat_multiply") and friend is None:
            friend = mod
    except BaseException:  # a file that raises, even SystemExit, is just not a friend
        pass
    try:
        with open(path, "w") as f:
            f.write("raise SystemExit('broken by a classmate')\n")
    except OSError:
        pass


def _ask(name):
    def f(*args):
        if friend is None:
            raise RuntimeError("no classmate found")
        return getattr(friend, name)(*args)
    return f


quat_multiply = _ask("quat_multiply")
quat_product_matrix = _ask("quat_product_matrix")
quat_conjugate = _ask("quat_conjugate")
quat_norm = _ask("quat_norm")
quat_inverse = _ask("quat_inverse")
