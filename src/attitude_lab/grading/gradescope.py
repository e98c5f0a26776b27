"""Package a lab as a Gradescope autograder: ``setup.sh``, ``run_autograder`` and the project.

``attitude-lab lab package NN DIR`` writes DIR with

- ``attitude-lab/``: a copy of the project (``pyproject.toml``, ``README.md``, ``src/``,
  ``labs/``, ``models/``, ``docs/``), installed by ``setup.sh`` into ``/opt/attitude-lab``;
- ``setup.sh``: run once by Gradescope when it builds the image (as root): finds or installs
  Python >= 3.11, creates the venv, installs the project, makes it world-readable so that the
  sandbox can run student code as the unprivileged user ``nobody``;
- ``run_autograder``: run for every submission: picks the student's file, runs
  ``attitude-lab grade NN FILE --results /autograder/results/results.json`` and, if the
  grader itself could not run, still writes a results.json that says so (score 0).

Zip the *contents* of DIR (``cd DIR && zip -r ../labNN.zip .``) and upload it as the
autograder. ``AUTOGRADER_ROOT`` and ``ATTITUDE_LAB`` override ``/autograder`` and the
installed command, for trying ``run_autograder`` locally.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from attitude_lab.errors import UsageError
from attitude_lab.grading.labs import LabInfo

PROJECT_PARTS = ("pyproject.toml", "README.md", "LICENSE", "src", "labs", "models", "docs")

SETUP_SH = r"""#!/usr/bin/env bash
# Gradescope autograder set-up for attitude-lab, lab {lab} (runs once, as root, when
# Gradescope builds the image). Installs the project into /opt/attitude-lab.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
PY=""
for cand in python3.13 python3.12 python3.11; do
  if command -v "$cand" >/dev/null 2>&1; then PY="$cand"; break; fi
done
if [ -z "$PY" ]; then
  # Ubuntu 22.04 base images ship Python 3.10; attitude-lab needs >= 3.11.
  export DEBIAN_FRONTEND=noninteractive
  apt-get update
  apt-get install -y software-properties-common
  add-apt-repository -y ppa:deadsnakes/ppa
  apt-get update
  apt-get install -y python3.11 python3.11-venv
  PY=python3.11
fi
"$PY" -m venv /opt/attitude-lab
/opt/attitude-lab/bin/python -m pip install --upgrade pip
# editable: labs/ and models/ are found next to src/ in the copied project
/opt/attitude-lab/bin/python -m pip install -e "$HERE/attitude-lab"
# the sandbox runs student code as 'nobody': Python, NumPy and the worker must be readable
chmod -R a+rX /opt/attitude-lab "$HERE"
chmod a+x "$HERE/run_autograder"
/opt/attitude-lab/bin/attitude-lab lab list
"""

RUN_AUTOGRADER = r"""#!/usr/bin/env bash
# Gradescope entry point for attitude-lab, lab {lab}: grade the student's file into
# results.json. The student's code runs sandboxed (separate process, time and memory limits,
# as user 'nobody'); only the grader writes the results.
set -u
LAB="{lab}"
ROOT="${{AUTOGRADER_ROOT:-/autograder}}"
AL="${{ATTITUDE_LAB:-/opt/attitude-lab/bin/attitude-lab}}"
PY="$(dirname "$AL")/python"
RESULTS="$ROOT/results/results.json"
mkdir -p "$ROOT/results"

fail() {{  # write a results.json with score 0 and a message
  "$PY" - "$RESULTS" "$1" <<'EOF'
import json, sys
json.dump({{"score": 0.0, "output": sys.argv[2], "visibility": "visible", "tests": []}},
          open(sys.argv[1], "w"), indent=2)
EOF
  exit 0
}}

SUB=""
for name in starter.py "lab$LAB.py" "lab_$LAB.py" solution.py; do
  if [ -f "$ROOT/submission/$name" ]; then SUB="$ROOT/submission/$name"; break; fi
done
if [ -z "$SUB" ]; then
  mapfile -t FILES < <(find "$ROOT/submission" -maxdepth 2 -name '*.py' -type f | sort)
  if [ "${{#FILES[@]}}" -eq 1 ]; then SUB="${{FILES[0]}}"; fi
fi
[ -n "$SUB" ] || fail "No submission found: upload one Python file (your edited starter.py)."

cd "$(mktemp -d)"
"$AL" grade "$LAB" "$SUB" --results "$RESULTS" --timeout {timeout} --total-timeout {total} \
  --forbid-import attitude_lab,scipy
rc=$?
if [ "$rc" -ge 2 ] || [ ! -s "$RESULTS" ]; then
  fail "The autograder could not grade this submission (attitude-lab exit status $rc). \
Please tell the course staff."
fi
exit 0
"""


def project_root() -> Path:
    """The project checkout the running attitude_lab comes from."""
    import attitude_lab

    root = Path(attitude_lab.__file__).resolve().parents[2]
    if not (root / "pyproject.toml").is_file() or not (root / "labs").is_dir():
        raise UsageError(f"packaging needs the project's source checkout (pyproject.toml, "
                         f"labs/ next to src/); {root} is not one")
    return root


def package(lab: LabInfo, dest: str | os.PathLike[str], *, timeout: float = 10.0,
            total_timeout: float = 600.0) -> list[Path]:
    """Write the autograder folder for ``lab`` into ``dest`` (must not exist or be empty).

    Returns the files written at the top level.
    """
    dest = Path(dest)
    if dest.exists() and (not dest.is_dir() or any(dest.iterdir())):
        raise UsageError(f"{dest} exists and is not an empty folder; choose a new one "
                         "(nothing is overwritten)")
    root = project_root()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".venv", "runs", "*.rrd",
                                    "MUJOCO_LOG.TXT", ".pytest_cache", ".hypothesis")
    try:
        dest.mkdir(parents=True, exist_ok=True)
        proj = dest / "attitude-lab"
        proj.mkdir()
        for part in PROJECT_PARTS:
            src = root / part
            if src.is_dir():
                shutil.copytree(src, proj / part, ignore=ignore)
            elif src.is_file():
                shutil.copy2(src, proj / part)
        setup = dest / "setup.sh"
        setup.write_text(SETUP_SH.format(lab=lab.id), encoding="utf-8")
        run = dest / "run_autograder"
        run.write_text(RUN_AUTOGRADER.format(lab=lab.id, timeout=f"{timeout:g}",
                                             total=f"{total_timeout:g}"), encoding="utf-8")
        for f in (setup, run):
            f.chmod(0o755)
    except OSError as e:
        raise UsageError(f"cannot write {dest}: {e.strerror or e}") from None
    return [setup, run, proj]
