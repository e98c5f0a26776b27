"""Grade submissions: build a lab's checks once per run, run each submission in its sandbox.

Only this process computes scores. Every submission gets one worker process (restarted only
after a timeout or crash), one request per check; see :mod:`attitude_lab.grading.sandbox`.
The random seed is drawn once per grading run (or given), recorded in every result, and
used to build the inputs, so a run can be reproduced and hard-coded answers fail.
"""

from __future__ import annotations

import csv
import json
import os
import secrets
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from attitude_lab.errors import UsageError
from attitude_lab.grading.checks import Check, LoopCheck, Outcome, evaluate, run_loop
from attitude_lab.grading.labs import LabInfo, load_checks_module
from attitude_lab.grading.protocol import WorkerError
from attitude_lab.grading.sandbox import Limits, Sandbox


@dataclass
class GradingRun:
    """A lab's checks built for one seed (shared by all submissions of the run)."""

    lab: LabInfo
    title: str
    functions: list[str]
    checks: list[Check | LoopCheck]
    seed: int

    @property
    def max_score(self) -> float:
        return float(sum(c.points for c in self.checks))


@dataclass
class SubmissionResult:
    """Everything the grader concluded about one file."""

    path: Path
    lab: str
    seed: int
    outcomes: list[Outcome]
    import_problem: str = ""
    stdout: str = ""
    stderr: str = ""
    seconds: float = 0.0
    restarts: int = 0
    missing: list[str] = field(default_factory=list)

    @property
    def score(self) -> float:
        return float(sum(o.score for o in self.outcomes))

    @property
    def max_score(self) -> float:
        return float(sum(o.max_score for o in self.outcomes))


def new_seed() -> int:
    """A fresh random seed for a grading run (recorded in the results)."""
    return secrets.randbits(31)


def prepare(lab: LabInfo, seed: int | None = None) -> GradingRun:
    """Load ``lab``'s checks and build them from ``seed`` (random when None)."""
    seed = new_seed() if seed is None else int(seed)
    module = load_checks_module(lab)
    rng = np.random.default_rng(seed)
    checks = list(module.build_checks(rng))
    params = starter_parameters(lab.starter)
    for c in checks:
        if isinstance(c, Check) and c.arg_names is None:
            c.arg_names = params.get(c.func)
    names = [c.name for c in checks]
    if len(set(names)) != len(names):
        raise UsageError(f"lab {lab.id}: duplicate check names")
    return GradingRun(lab=lab, title=getattr(module, "TITLE", lab.title()),
                      functions=list(module.FUNCTIONS), checks=checks, seed=seed)


def starter_parameters(starter: Path) -> dict[str, list[str]]:
    """Parameter names of every function in a lab's starter (parsed, never imported)."""
    import ast

    try:
        tree = ast.parse(starter.read_text(encoding="utf-8"))
    except (OSError, SyntaxError):
        return {}
    return {node.name: [a.arg for a in node.args.args] for node in tree.body
            if isinstance(node, ast.FunctionDef)}


def grade(run: GradingRun, submission: str | os.PathLike[str],
          limits: Limits | None = None) -> SubmissionResult:
    """Grade one file. Never raises for anything the submission does."""
    path = Path(submission)
    if not path.is_file():
        raise UsageError(f"no such submission file: {path}")
    if path.suffix != ".py":
        raise UsageError(f"submission {path} is not a .py file")
    t0 = time.monotonic()
    outcomes: list[Outcome] = []
    import_problem = ""
    missing: list[str] = []
    with Sandbox(path, limits) as box:
        info = box.start()
        if not info.ok:
            if info.failure is not None:
                import_problem = info.failure.message
            else:
                import_problem = f"{info.error}: {info.message}"
                if info.error == "SystemExit":
                    import_problem += " (your file calls sys.exit/exit() when imported)"
                if info.traceback.strip():
                    import_problem += "\n" + info.traceback.strip()[-1500:]
            fail = WorkerError("import", f"your file could not be imported - {import_problem}")
            outcomes = [evaluate(c, fail) if isinstance(c, Check) else Outcome(
                c.name, 0.0, c.points, "error", f"No answer: {fail.message}.",
                visibility=c.visibility) for c in run.checks]
        else:
            missing = [f for f in run.functions if f not in info.functions]
            for c in run.checks:
                if isinstance(c, LoopCheck):
                    outcomes.append(run_loop(c, box.call))
                    continue
                try:
                    results: Any = box.call(c.calls())
                except WorkerError as f:
                    results = f
                outcomes.append(evaluate(c, results))
        box.close()
        stdout = info.stdout + box.stream_stdout
        stderr = info.stderr + box.stream_stderr
        restarts = box.restarts
    return SubmissionResult(path=path, lab=run.lab.id, seed=run.seed, outcomes=outcomes,
                            import_problem=import_problem, stdout=stdout, stderr=stderr,
                            seconds=time.monotonic() - t0, restarts=restarts, missing=missing)


# ---- output ------------------------------------------------------------------------------

def _pts(x: float) -> str:
    return f"{x:g}"


def format_text(run: GradingRun, res: SubmissionResult, *, verbose: bool = True) -> str:
    """Per-check results and the score, as printed by ``attitude-lab grade``."""
    lines = [f"Lab {run.lab.id} - {run.title}: {res.path}  (seed {run.seed})"]
    if res.import_problem:
        lines.append(f"  Your file could not be imported: {res.import_problem}")
    if res.missing:
        lines.append("  Missing functions: " + ", ".join(res.missing))
    marks = {"passed": "PASS", "not_implemented": "TODO", "timeout": "TIME",
             "crashed": "CRASH", "error": "ERROR", "failed": "FAIL"}
    for o in res.outcomes:
        lines.append(f"  [{marks.get(o.status, o.status.upper()):5}] {o.name}  "
                     f"{_pts(o.score)}/{_pts(o.max_score)}")
        if verbose and not o.passed:
            lines.extend("          " + ln for ln in o.feedback.splitlines())
    lines.append(f"  Score: {_pts(res.score)}/{_pts(res.max_score)}  "
                 f"({res.seconds:.1f} s)")
    return "\n".join(lines)


def gradescope_results(run: GradingRun, res: SubmissionResult) -> dict[str, Any]:
    """Gradescope's ``results.json``: ``score``, ``max_score``, ``tests[]`` and more."""
    tests = [{"name": o.name, "score": o.score, "max_score": o.max_score,
              "status": "passed" if o.passed else "failed", "output": o.feedback,
              "visibility": o.visibility} for o in res.outcomes]
    head = (f"Lab {run.lab.id} - {run.title}. Random seed of this grading run: {run.seed}. "
            f"Score {_pts(res.score)}/{_pts(res.max_score)}.")
    if res.import_problem:
        head += f"\nYour file could not be imported: {res.import_problem}"
    if res.missing:
        head += "\nMissing functions: " + ", ".join(res.missing)
    if res.stdout.strip():
        head += "\nYour code wrote to stdout:\n" + res.stdout[:2000]
    return {
        "score": res.score,
        "max_score": res.max_score,
        "execution_time": round(res.seconds, 3),
        "output": head,
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {"seed": run.seed, "lab": run.lab.id, "restarts": res.restarts},
    }


def write_results(path: str | os.PathLike[str], run: GradingRun,
                  res: SubmissionResult) -> None:
    """Write Gradescope ``results.json`` (atomically, replacing whatever was there)."""
    data = gradescope_results(run, res)
    _atomic_write(Path(path), json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_csv(path: str | os.PathLike[str], run: GradingRun,
              results: list[SubmissionResult]) -> None:
    """One row per submission: file, score, max, per-check points, seed, problems."""
    rows = []
    header = ["submission", "score", "max_score", *[c.name for c in run.checks], "seed",
              "seconds", "problems"]
    for r in results:
        problems = []
        if r.import_problem:
            problems.append("import: " + r.import_problem.splitlines()[0])
        problems += [f"{o.name}: {o.status}" + (f" ({o.mistake})" if o.mistake else "")
                     for o in r.outcomes if not o.passed]
        rows.append([str(r.path), _pts(r.score), _pts(r.max_score),
                     *[_pts(o.score) for o in r.outcomes], run.seed, f"{r.seconds:.2f}",
                     "; ".join(problems)])
    import io

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    w.writerows(rows)
    _atomic_write(Path(path), buf.getvalue())


def _atomic_write(path: Path, text: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as e:
        raise UsageError(f"cannot write {path}: {e.strerror or e}") from None

