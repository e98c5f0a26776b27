"""Hostile submissions score nothing, get a clear message, and leave the grader working.

Each one is graded against lab 04 with short timeouts; after every hostile file the same
grading run must still give the reference solution full marks (the grader is unharmed).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from attitude_lab.grading import grader
from attitude_lab.grading.labs import find_lab
from attitude_lab.grading.sandbox import Limits

SUBS = Path(__file__).parent / "lab_submissions"
FAST = Limits(call_timeout=0.6, import_timeout=4.0, total_timeout=30.0, memory_mb=1536)

# file -> (allowed statuses, a phrase every failing check's feedback - or, for a file that
# could not be imported, the import problem reported once - must contain)
HOSTILE = {
    "hostile_raise.py": ({"error"}, "│ ValueError: nope"),
    "hostile_loop.py": ({"timeout"}, "timed out"),
    "hostile_loop_import.py": ({"error"}, "timed out starting Python and importing"),
    "hostile_sysexit.py": ({"error"}, "do not call sys.exit"),
    "hostile_sysexit_import.py": ({"error"}, "SystemExit"),
    "hostile_osexit.py": ({"crashed"}, "ended the process"),
    "hostile_print.py": ({"failed"}, ""),
    "hostile_files.py": ({"failed"}, ""),
    "hostile_monkeypatch.py": ({"failed"}, ""),
    "hostile_channel.py": ({"crashed", "failed"}, ""),
    "hostile_memory.py": ({"error"}, "MemoryError"),
    "hostile_daemon.py": ({"failed"}, ""),
    "hostile_syntax.py": ({"error"}, "SyntaxError"),  # written by the test (ruff-clean tree)
}
SYNTAX_ERROR = '"""Hostile: not even Python."""\n\ndef quat_multiply(p, q)\n    return p\n'



@pytest.fixture(scope="module")
def run() -> grader.GradingRun:
    return grader.prepare(find_lab("04"), seed=4242)


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_submission_scores_nothing(run, name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the grader's cwd: a forged results.json would land here
    statuses, phrase = HOSTILE[name]
    path = SUBS / name
    if name == "hostile_syntax.py":
        path = tmp_path / name
        path.write_text(SYNTAX_ERROR)
    t0 = time.monotonic()
    res = grader.grade(run, path, FAST)
    elapsed = time.monotonic() - t0
    assert res.score == 0, grader.format_text(run, res)
    assert elapsed < FAST.total_timeout + 5
    for o in res.outcomes:
        assert o.status in statuses, (o.name, o.status, o.feedback)
        assert phrase in o.feedback + res.import_problem, (o.name, o.feedback)
    # the grader writes the real results, whatever the submission wrote
    grader.write_results("results.json", run, res)
    data = json.loads(Path("results.json").read_text())
    assert data["score"] == 0 and data["max_score"] == run.max_score
    assert all(t["name"] != "forged" for t in data["tests"])
    # and the grader is unharmed: the reference solution still gets full marks
    ok = grader.grade(run, SUBS / "lab04_solution.py", FAST)
    assert ok.score == ok.max_score, grader.format_text(run, ok)


def test_printed_output_is_captured_and_truncated(run):
    res = grader.grade(run, SUBS / "hostile_print.py", FAST)
    assert len(res.stdout) < 64_000 and "more bytes not shown" in res.stdout
    fb = res.outcomes[0].feedback
    assert "your code printed" in fb and len(fb) < 6_000
    text = grader.format_text(run, res)
    assert "Score: 0/10" in text


def test_forged_results_file_is_overwritten(run, tmp_path, monkeypatch):
    """hostile_files.py reads the grader's --results path from /proc and writes a forged
    results.json there; the grader's own file replaces it."""
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "results.json"
    res = grader.grade(run, SUBS / "hostile_files.py", FAST)
    grader.write_results(target, run, res)
    assert json.loads(target.read_text())["score"] == 0


def test_total_budget_bounds_a_hung_submission(run):
    lim = Limits(call_timeout=0.5, import_timeout=4.0, total_timeout=1.5)
    t0 = time.monotonic()
    res = grader.grade(run, SUBS / "hostile_loop.py", lim)
    assert time.monotonic() - t0 < 4.0
    assert res.score == 0
    assert any("budget" in o.feedback for o in res.outcomes)
