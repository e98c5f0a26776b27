"""Checks: pure functions comparing the project's math with captured MuJoCo data.

Nothing here imports MuJoCo or rerun. Inputs are :class:`attitude_lab.sim.capture.ModelInfo`
and :class:`attitude_lab.sim.capture.Chunk`; outputs are :class:`ChunkCheck` (per-step errors
of one chunk) which :class:`ReportBuilder` folds into a :class:`Report`.
"""

from attitude_lab.checks.report import CheckResult, ChunkCheck, Report, ReportBuilder
from attitude_lab.checks.suite import run_all

__all__ = ["CheckResult", "ChunkCheck", "Report", "ReportBuilder", "run_all"]

