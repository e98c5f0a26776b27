"""Run every ``bench/bench_*.py`` (``make bench``), one after the other, and print their tables.

Each benchmark runs in its own interpreter (so one cannot warm caches or imports for
another) with the interpreter running this script. Exit status: 0 if every benchmark
exited 0, else 1 (the names of the failing ones are printed at the end).

Run: ``python bench/run_all.py [NAME ...]`` — optional names (``sim``, ``bench_math``) select
benchmarks.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> int:
    scripts = sorted(HERE.glob("bench_*.py"))
    if argv:
        want = {a.removeprefix("bench_").removesuffix(".py") for a in argv}
        scripts = [s for s in scripts if s.stem.removeprefix("bench_") in want]
        if not scripts:
            print(f"no benchmark matches {argv}; have "
                  f"{[s.stem for s in sorted(HERE.glob('bench_*.py'))]}", file=sys.stderr)
            return 2
    failed = []
    for script in scripts:
        print(f"=== {script.name} ===", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(script)], cwd=HERE.parent)
        print(f"=== {script.name}: exit {rc}, {time.perf_counter() - t0:.1f} s ===\n",
              flush=True)
        if rc != 0:
            failed.append(script.name)
    if failed:
        print(f"failed: {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
