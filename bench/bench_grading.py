"""Benchmark: what isolation costs per submission, and a class of lab 09 at ``--jobs 2``.

Measured in the same run:

- per submission: ``grade()`` of a lab's reference test solution in this machine's
  isolation (own uid, namespaces, jail, cgroup where available) against the same grading
  with the submission run as the grader's own user in a plain process (``unsafe``: what the
  grader did before it isolated submissions), for labs 04 (one request per check) and 09
  (a closed loop: one round trip per control step). Goal: isolated / plain <= 1.2.
- a class: ``--class-size`` copies (default 60) of the lab 09 solution graded with
  :func:`attitude_lab.grading.batch.grade_many` at ``--jobs 2``: wall time, seconds per
  submission, and the speed-up over grading the first few of them one at a time.

Run: ``python bench/bench_grading.py [--repeat 3] [--class-size 60] [--jobs 2]``.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from attitude_lab.grading import batch, grader, isolation
from attitude_lab.grading.isolation import Isolation
from attitude_lab.grading.labs import find_lab
from attitude_lab.grading.sandbox import Limits

SUBS = Path(__file__).resolve().parents[1] / "tests" / "lab_submissions"
PLAIN = Isolation("unsafe", namespaces=False, network=True, cgroups="")


def per_submission(lab: str, repeat: int) -> None:
    run = grader.prepare(find_lab(lab), seed=1)
    sub = SUBS / f"lab{lab}_solution.py"
    machine = isolation.detect()
    times = {}
    for label, iso in (("isolated", machine), ("plain", PLAIN)):
        best = float("inf")
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = grader.grade(run, sub, Limits(), isolation=iso)
            best = min(best, time.perf_counter() - t0)
            assert res.score == res.max_score, grader.format_text(run, res)
        times[label] = best
    print(f"lab {lab}: isolated ({machine.mode}) {times['isolated']:6.2f} s, plain "
          f"{times['plain']:6.2f} s, ratio {times['isolated'] / times['plain']:.2f} "
          f"(goal <= 1.2)")


def a_class(size: int, jobs: int, serial_sample: int) -> None:
    run = grader.prepare(find_lab("09"), seed=1)
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for i in range(size):
            f = Path(tmp) / f"student{i:03d}.py"
            shutil.copy(SUBS / "lab09_solution.py", f)
            files.append(f)
        t0 = time.perf_counter()
        serial = batch.grade_many(run, files[:serial_sample], Limits(), jobs=1)
        t_serial = (time.perf_counter() - t0) / serial_sample
        t0 = time.perf_counter()
        results = batch.grade_many(run, files, Limits(), jobs=jobs)
        wall = time.perf_counter() - t0
    assert all(r.score == r.max_score for r in serial + results)
    assert [r.score for r in results[:serial_sample]] == [r.score for r in serial]
    print(f"lab 09, {size} submissions at --jobs {jobs}: {wall:.1f} s wall, "
          f"{wall / size:.2f} s per submission; one at a time {t_serial:.2f} s per "
          f"submission (speed-up {t_serial * size / wall:.2f}x); a class of 300 would take "
          f"about {300 * wall / size / 60:.1f} min")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--class-size", type=int, default=60)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--serial-sample", type=int, default=4)
    a = ap.parse_args()
    for lab in ("04", "09"):
        per_submission(lab, a.repeat)
    a_class(a.class_size, a.jobs, a.serial_sample)


if __name__ == "__main__":
    main()
