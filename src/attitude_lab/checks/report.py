"""Check results: per-chunk per-step errors, and the run report they fold into.

A check function returns a :class:`ChunkCheck` for one chunk: the error of every step (the
worst over bodies/sites/joints) and which item was worst. :class:`ReportBuilder` accumulates
chunks into a :class:`Report` with, per check, the maximum and RMS error, the step, time and
item of the maximum, the tolerance and pass/fail. The recorder logs ``ChunkCheck.errors`` as
time series; the CLI prints the report and writes it as JSON.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from attitude_lab.jsonable import jsonable


@dataclass
class ChunkCheck:
    """Errors of one check over one chunk.

    Attributes
    ----------
    name : str
        Check name, e.g. ``"matrix_from_quat"``; stable, used in JSON and recordings.
    description : str
        One line saying what is compared with what.
    tolerance : float
        Error above which a step fails.
    errors : (n,) float64 array
        Per-step error (worst item). NaN where the check does not apply at that step.
    worst_item : (n,) int array
        Index into ``items`` of the worst item at each step (-1 where not applicable).
    items : list[str]
        Names of the items (bodies, sites, joints) the check ran over.
    unit : str
        Unit of the error (``"rad"``, ``"m"``, ``""`` ...).
    counted : dict[str, int]
        Extra counts to report, e.g. ``{"gimbal_lock_steps": 12}`` (summed across chunks).
    informational : bool
        True for quantities reported but never failed (e.g. energy drift of a driven body).
    step_flags : dict[str, (n,) bool array]
        Per-step flags for events, e.g. ``{"gimbal_lock": mask}``; the recorder turns their
        rising/falling edges into text-log events.
    values : dict[str, array]
        Intermediate results worth reusing, so the recorder need not compute them again,
        e.g. ``{"euler_zyx": (n, nbody - 1, 3) angles}`` of every moving body.
    """

    name: str
    description: str
    tolerance: float
    errors: np.ndarray
    worst_item: np.ndarray
    items: list[str]
    unit: str = ""
    counted: dict[str, int] = field(default_factory=dict)
    informational: bool = False
    step_flags: dict[str, np.ndarray] = field(default_factory=dict)
    values: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class CheckResult:
    """One row of the report."""

    name: str
    description: str
    max_error: float
    rms_error: float
    tolerance: float
    passed: bool
    step: int
    time: float
    body: str
    unit: str = ""
    samples: int = 0
    informational: bool = False
    counted: dict[str, int] = field(default_factory=dict)


@dataclass
class Report:
    """The result of a checked run (or of re-checking a recording).

    ``to_dict()`` gives the JSON report: ``{"model", "steps", "passed", "checks": [...],
    ...}`` with the fields of :class:`CheckResult` per check, plus ``info``.
    """

    model: str
    steps: int
    checks: list[CheckResult]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "steps": self.steps,
            "passed": self.passed,
            "checks": [jsonable(asdict(c)) for c in self.checks],
            "info": jsonable(self.info),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Report:
        checks = [CheckResult(**{k: (float("nan") if v is None and k in _FLOAT_FIELDS else v)
                                 for k, v in c.items()}) for c in d["checks"]]
        return cls(model=d["model"], steps=int(d["steps"]), checks=checks,
                   info=dict(d.get("info", {})))

    def check(self, name: str) -> CheckResult:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(f"no check named {name!r}; have {[c.name for c in self.checks]}")


def worst_per_step(err: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, items) errors -> per-step worst error and item index (NaN/-1 where none apply:
    a NaN entry is an item the check does not apply to at that step)."""
    n = err.shape[0]
    if err.shape[1] == 0:
        return np.full(n, np.nan), np.full(n, -1, dtype=np.int64)
    if err.shape[1] == 1:
        worst = err[:, 0].copy()
        return worst, np.where(np.isnan(worst), -1, 0).astype(np.int64)
    if not np.isnan(err).any():
        idx = np.argmax(err, axis=1)
        return np.take_along_axis(err, idx[:, None], axis=1)[:, 0], idx.astype(np.int64)
    valid = ~np.isnan(err)
    filled = np.where(valid, err, -np.inf)
    idx = np.argmax(filled, axis=1)
    worst = filled[np.arange(n), idx]
    any_valid = valid.any(axis=1)
    worst = np.where(any_valid, worst, np.nan)
    idx = np.where(any_valid, idx, -1)
    return worst, idx.astype(np.int64)


_FLOAT_FIELDS = {"max_error", "rms_error", "tolerance", "time"}


class ReportBuilder:
    """Fold :class:`ChunkCheck` results of successive chunks into a :class:`Report`.

    Parameters
    ----------
    model : str
        Model name for the report.
    """

    def __init__(self, model: str) -> None:
        self.model = model
        self.steps = 0
        self._acc: dict[str, dict[str, Any]] = {}
        self.info: dict[str, Any] = {}

    def add(self, step: np.ndarray, time: np.ndarray, checks: list[ChunkCheck]) -> None:
        """Add one chunk's check results; ``step``/``time`` are the chunk's (n,) columns."""
        step = np.asarray(step)
        time = np.asarray(time)
        if step.size:
            self.steps = max(self.steps, int(step[-1]) + 1)
        for c in checks:
            a = self._acc.setdefault(c.name, {
                "check": c, "max": -math.inf, "sumsq": 0.0, "n": 0, "step": -1,
                "time": math.nan, "item": "", "counted": {}, "nan_steps": 0,
            })
            a["check"] = c
            for k, v in c.counted.items():
                a["counted"][k] = a["counted"].get(k, 0) + int(v)
            e = np.asarray(c.errors, dtype=np.float64)
            finite = ~np.isnan(e)
            if not finite.any():
                continue
            ef = np.where(finite, e, -np.inf)
            # inf errors (a diverged value) count as the maximum
            i = int(np.argmax(ef))
            a["sumsq"] += float(np.sum(np.square(e[finite])))
            a["n"] += int(finite.sum())
            if ef[i] > a["max"]:
                a["max"] = float(ef[i])
                a["step"] = int(step[i])
                a["time"] = float(time[i])
                wi = int(c.worst_item[i])
                a["item"] = c.items[wi] if 0 <= wi < len(c.items) else ""

    def finish(self, info: dict[str, Any] | None = None) -> Report:
        """The report of everything added so far (can be called more than once)."""
        rows = []
        for name, a in self._acc.items():
            c: ChunkCheck = a["check"]
            n = a["n"]
            mx = a["max"] if n else math.nan
            rms = math.sqrt(a["sumsq"] / n) if n else math.nan
            passed = c.informational or (n == 0) or (mx <= c.tolerance)
            rows.append(CheckResult(
                name=name, description=c.description, max_error=mx, rms_error=rms,
                tolerance=c.tolerance, passed=bool(passed), step=a["step"], time=a["time"],
                body=a["item"], unit=c.unit, samples=n, informational=c.informational,
                counted=dict(a["counted"]),
            ))
        merged = dict(self.info)
        if info:
            merged.update(info)
        return Report(model=self.model, steps=self.steps, checks=rows, info=merged)


#: CheckResult fields compared by :func:`compare_reports`.
COMPARED_FIELDS = ("max_error", "rms_error", "tolerance", "passed", "step", "time", "body",
                   "samples", "counted")


def _same(a: Any, b: Any) -> bool:
    """Equal, with NaN equal to NaN and to None (a NaN stored in JSON reads back as None)."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if a is None and isinstance(b, float) and math.isnan(b):
        return True
    if b is None and isinstance(a, float) and math.isnan(a):
        return True
    return a == b


def compare_reports(stored: Report, new: Report) -> list[str]:
    """Differences between two reports' check rows (empty list: they agree exactly).

    Compares the step counts and, check by check, :data:`COMPARED_FIELDS`, exactly (no
    tolerance: a re-check of the same float64 data must reproduce every bit).

    Returns
    -------
    list[str]
        One line per difference, e.g. ``"quat_matrix.max_error: stored 1e-16, re-checked
        2e-16"``.
    """
    diffs = []
    if stored.steps != new.steps:
        diffs.append(f"steps: stored {stored.steps}, re-checked {new.steps}")
    old = {c.name: c for c in stored.checks}
    cur = {c.name: c for c in new.checks}
    for name in sorted(set(old) | set(cur)):
        if name not in cur:
            diffs.append(f"{name}: in the stored report only")
            continue
        if name not in old:
            diffs.append(f"{name}: in the re-check only")
            continue
        for f in COMPARED_FIELDS:
            a, b = getattr(old[name], f), getattr(cur[name], f)
            if not _same(a, b):
                diffs.append(f"{name}.{f}: stored {a!r}, re-checked {b!r}")
    return diffs
