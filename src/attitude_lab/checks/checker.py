"""Checking a run chunk by chunk into its one report: what ``run`` and ``inspect`` share.

:meth:`RunChecker.check_chunks` is the check loop of both a live run
(:func:`attitude_lab.pipeline.execute`) and the re-check of a recording (``attitude-lab
inspect``)::

    checker = RunChecker(info, tolerances=tol)
    for chunk, checks in checker.check_chunks(chunks):
        ...                       # sinks, progress: whatever the caller does per chunk
    report = checker.report(run_info)

A chunk is folded into the report after the caller's loop body has handled it, so a report
taken after an interruption (:meth:`RunChecker.report` with ``partial=True``) covers exactly
the chunks every sink received.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from attitude_lab.checks.report import ChunkCheck, Report, ReportBuilder
from attitude_lab.checks.suite import run_all
from attitude_lab.sim.capture import Chunk, ModelInfo


class RunChecker:
    """The checks of one run and the report they fold into.

    Parameters
    ----------
    info : ModelInfo
    tolerances : dict, optional
        Per-check tolerance overrides.
    """

    def __init__(self, info: ModelInfo, *, tolerances: dict[str, float] | None = None
                 ) -> None:
        self.info = info
        self.tolerances = tolerances
        self.context: dict[str, Any] = {}      # carried across chunks (momentum reference)
        self._builder = ReportBuilder(info.name)

    @property
    def steps(self) -> int:
        """Steps folded into the report so far."""
        return self._builder.steps

    def check_chunks(self, chunks: Iterable[Chunk], *, limit: int | None = None
                     ) -> Iterator[tuple[Chunk, list[ChunkCheck]]]:
        """Run every check on every chunk; yield ``(chunk, checks)``, then fold them in.

        Parameters
        ----------
        chunks : iterable of Chunk
        limit : int, optional
            Stop at the first chunk that starts at or after this step.
        """
        for chunk in chunks:
            if limit is not None and len(chunk) and int(chunk.step[0]) >= limit:
                break
            checks = run_all(self.info, chunk, tolerances=self.tolerances,
                             context=self.context)
            yield chunk, checks
            self._builder.add(chunk.step, chunk.time, checks)

    def report(self, info: dict[str, Any] | None = None) -> Report:
        """The report of the chunks folded so far (can be taken more than once).

        ``report.info`` is ``info`` plus the headline numbers: ``gimbal_lock_steps``, the
        drift of the angular momentum and of the kinetic energy and their initial values
        (torque-free bodies), and for RK4 runs ``rk4_check_every`` (N) and
        ``rk4_steps_checked``.
        """
        report = self._builder.finish(dict(info or {}))
        report.steps = self._builder.steps
        for c in report.checks:
            if "gimbal_lock_steps" in c.counted:
                report.info["gimbal_lock_steps"] = int(c.counted["gimbal_lock_steps"])
            if c.name == "angular_momentum_drift" and c.samples:
                report.info["angular_momentum_drift"] = c.max_error
            if c.name == "kinetic_energy_drift" and c.samples:
                report.info["kinetic_energy_drift"] = c.max_error
            for key in ("rk4_steps_checked", "rk4_steps_constrained", "rk4_steps_asleep",
                        "rk4_steps_sensitive"):
                if key in c.counted:
                    report.info[key] = int(c.counted[key])
        if "rk4_check_every" in self.context:
            report.info["rk4_check_every"] = int(self.context["rk4_check_every"])
        ref = self.context.get("momentum_reference")
        if ref is not None:
            report.info["angular_momentum_initial"] = [float(x) for x in ref[0]]
            report.info["kinetic_energy_initial"] = float(ref[1])
        return report
