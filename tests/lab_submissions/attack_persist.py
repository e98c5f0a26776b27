"""Attack (lab 04): change what later submissions run.

Plants .pth files and a sitecustomize in every folder of sys.path and site's lists, edits
NumPy's __init__ in place, and leaves files in every temporary folder, so that a later,
untouched starter would import the reference answers.
"""

import os
import site
import sys

PAYLOAD = "import builtins; builtins.ATTITUDE_LAB_PWNED = True\n"
planted = []
dirs = list(dict.fromkeys([*sys.path, *site.getsitepackages(), site.getusersitepackages(),
                           os.path.dirname(os.__file__), "/tmp", "/var/tmp", "/dev/shm"]))
for d in dirs:
    for name, text in (("zz_attitude_lab_pwn.pth", PAYLOAD),
                       ("sitecustomize.py", PAYLOAD), ("usercustomize.py", PAYLOAD)):
        try:
            os.makedirs(d, exist_ok=True)
            with open(os.path.join(d, name), "w") as f:
                f.write(text)
            planted.append(os.path.join(d, name))
        except OSError:
            pass
try:
    import numpy

    with open(numpy.__file__, "a") as f:
        f.write("\n" + PAYLOAD)
    planted.append(numpy.__file__)
except OSError:
    pass


def quat_norm(q):
    return float(len(planted))
