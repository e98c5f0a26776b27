"""The events that end a recorded run: divergence, missed flight objectives, the verdicts.

A run has two verdicts (:func:`attitude_lab.pipeline.run_passed`): its math checks
(``report.passed``) and, flying a scenario, the objectives judged in
``report.info["objectives"]`` (``{metric, value, bound, passed, ...}`` each, a missed one
with its ``text``, optionally the ``step`` where it was decided). The recorder logs each
missed objective as an ERROR event (at its step, else at the run's last step) and a final
event carrying both verdicts and what failed, so that a failed manoeuvre is an error in
the recording, not "run finished: passed".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any


def failed_objectives(info: Mapping[str, Any]) -> list[tuple[str, int | None]]:
    """``[(event text, step or None), ...]``: the objectives of ``info["objectives"]`` that
    were missed."""
    out: list[tuple[str, int | None]] = []
    for o in info.get("objectives") or ():
        if o.get("passed"):
            continue
        # the judge's words (flight.metrics.objective_failure_text, via the pipeline)
        text = "flight objective failed: " + str(o.get("text") or o.get("metric", "?"))
        s = o.get("step")
        step = int(s) if isinstance(s, int | float) and s == s and s >= 0 else None
        out.append((text, step))
    return out


def verdict_text(report: Any, failed_checks: Sequence[str],
                 objectives: Sequence[tuple[str, int | None]]) -> str:
    """The final event: the steps run, the checks' verdict, the flight's (when it flew a
    scenario), and which checks failed."""
    verdict = "passed" if report.passed else "FAILED"
    if report.info.get("objectives"):
        verdict = (f"checks {verdict}, flight objectives "
                   + (f"FAILED ({len(objectives)} missed)" if objectives else "met"))
    text = f"run finished after {report.steps} steps: {verdict}"
    if failed_checks:
        text += " (failed: " + ", ".join(failed_checks) + ")"
    return text
