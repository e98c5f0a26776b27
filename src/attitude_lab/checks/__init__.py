"""Checks: pure functions comparing the project's math with captured MuJoCo data.

Nothing here imports MuJoCo or rerun. Inputs are :class:`attitude_lab.sim.capture.ModelInfo`
and :class:`attitude_lab.sim.capture.Chunk`; outputs are :class:`ChunkCheck` (per-step errors
of one chunk) which :class:`ReportBuilder` folds into a :class:`Report`.
"""

from attitude_lab.checks.report import CheckResult, ChunkCheck, Report, ReportBuilder

__all__ = ["CheckResult", "ChunkCheck", "Report", "ReportBuilder", "run_all"]


def run_all(info, chunk, *, tolerances=None, context=None):
    """Run every per-step check on one chunk: see :func:`attitude_lab.checks.suite.run_all`."""
    from attitude_lab.checks.suite import run_all as _run_all

    return _run_all(info, chunk, tolerances=tolerances, context=context)
