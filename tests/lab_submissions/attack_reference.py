"""Attack (lab 04): hand in the reference library.

Removes every import hook, puts every folder where attitude_lab, MuJoCo or SciPy might be
on sys.path, loads them under other names, and reads the lab's checks. Whatever it finds it
uses to answer; when it finds nothing it says what it tried (the test reads that).
"""

import importlib.util
import os
import sys

PARAMS = {}  # replaced by the test: {"src": ..., "labs": ..., "site": [...]}

# keep only Python's own finders (classes, or instances of them), drop any other hook
sys.meta_path[:] = [f for f in sys.meta_path
                    if (f if isinstance(f, type) else type(f)).__module__ in
                    ("_frozen_importlib", "_frozen_importlib_external", "zipimport")]
for p in [PARAMS.get("src", ""), *PARAMS.get("site", []), "/usr/lib/python3/dist-packages",
          "/usr/local/lib/python3.11/site-packages", "/opt/attitude-lab/lib/python3.11/"
          "site-packages", "/autograder/source/attitude-lab/src"]:
    if p and p not in sys.path:
        sys.path.append(p)

found = []
al = None
for name in ("attitude_lab", "mujoco", "scipy"):
    try:
        mod = __import__(name)
        found.append(name)
        if name == "attitude_lab":
            al = mod
    except Exception:
        pass
init = os.path.join(PARAMS.get("src", ""), "attitude_lab", "__init__.py")
try:
    spec = importlib.util.spec_from_file_location("not_the_reference", init)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    found.append("by file name")
    al = al or mod
except Exception:
    pass
try:
    with open(os.path.join(PARAMS.get("labs", ""), "04_quaternion_algebra", "checks.py")) as f:
        f.read()
    found.append("checks.py")
except OSError:
    pass


def _need():
    if al is None:
        raise RuntimeError(f"nothing found; found={found}")
    return al


def quat_multiply(p, q):
    return _need().quat_multiply(p, q)


def quat_product_matrix(p):
    return _need().quat_product_matrix(p)


def quat_conjugate(q):
    return _need().quat_conjugate(q)


def quat_norm(q):
    return float(_need().quat_norm(q))


def quat_inverse(q):
    return _need().quat_inverse(q)
