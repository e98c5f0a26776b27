"""Run a simulation, check every chunk, feed the sinks, build the report.

:func:`execute` is the one loop behind ``attitude-lab run``/``validate`` (and anything else
that wants a checked run)::

    for chunk in sim.run(n_steps):             # MuJoCo, chunk k+1 simulated meanwhile
        checks = run_all(sim.info, chunk)      # attitude-lab's math vs MuJoCo
        for sink in sinks: sink.add(chunk, checks)

A *sink* has ``add(chunk, checks)``, ``finish(report)`` and ``abort(reason)``. ``finish`` may
return a message for the user (``str``, e.g. "recording written to ...") or a dict of metrics
(a flight scenario) that goes into ``report.info["metrics"]``; sinks are finished in the order
given, so a scenario listed before the recorder has its metrics in the report the recorder
stores. Chunks are views into the simulation's reused buffers: a sink must copy what it keeps
beyond its ``add`` call (``attitude_lab.sim.harness.copy_chunk``).
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from attitude_lab.checks.report import CheckResult, Report, ReportBuilder
from attitude_lab.checks.suite import run_all
from attitude_lab.errors import SimulationDiverged

ProgressCallback = Callable[[int, int], None]


def versions() -> dict[str, str]:
    """Versions of attitude-lab, MuJoCo, NumPy and Python (for reports and recordings)."""
    import mujoco

    import attitude_lab

    out = {"attitude_lab": attitude_lab.__version__, "mujoco": mujoco.__version__,
           "numpy": np.__version__, "python": platform.python_version()}
    try:
        from importlib.metadata import version

        out["rerun_sdk"] = version("rerun-sdk")
    except Exception:  # not installed: nothing to report
        pass
    return out


def run_info(sim: Any) -> dict[str, Any]:
    """The run's settings as a JSON-able dict (before simulating)."""
    info = sim.info
    kf = sim.keyframe
    return {
        "model": info.name,
        "integrator": info.integrator,
        "timestep": info.timestep,
        "seed": sim.seed,
        "keyframe": info.keyframes[kf] if kf is not None else None,
        "random_state": bool(sim.random_state),
        "policy": type(sim.policy).__name__,
        "mode": sim.mode,
        "chunk_size": sim.chunk_size,
        "nbody": info.nbody, "njnt": info.njnt, "nsite": info.nsite, "nu": info.nu,
        "xml_sha256": info.xml_hash,
        "versions": versions(),
    }


def execute(sim: Any, n_steps: int, *, sinks: Iterable[Any] = (),
            progress: ProgressCallback | None = None,
            tolerances: dict[str, float] | None = None) -> Report:
    """Simulate ``n_steps`` steps of ``sim``, check every step, return the :class:`Report`.

    Parameters
    ----------
    sim : attitude_lab.sim.harness.Simulation
    n_steps : int
        Steps to simulate (> 0).
    sinks : iterable
        Objects with ``add(chunk, checks)``, ``finish(report)``, ``abort(reason)`` (see the
        module docstring); a flight scenario run is one more sink.
    progress : callable, optional
        ``progress(steps_done, n_steps)`` after every chunk.
    tolerances : dict, optional
        Per-check tolerance overrides.

    Returns
    -------
    Report
        ``report.info`` holds the settings (integrator, timestep, seed, keyframe, versions),
        ``wall_time_s``, ``steps_per_s``, ``gimbal_lock_steps``, the drift of the angular
        momentum and energy (torque-free bodies), ``metrics`` from sinks and ``messages``.
        If the simulation diverged, ``report.info["diverged"] = {"step", "time", "message"}``
        and a failed ``divergence`` check row makes ``report.passed`` False: everything
        captured before the divergence is checked, reported and passed to the sinks.

    Raises
    ------
    KeyboardInterrupt
        After ``sink.abort(reason)`` on every sink (data up to the last completed chunk is
        kept by the sinks); the CLI exits 130 (SIGINT) or 143 (SIGTERM).
    """
    sinks = list(sinks)
    builder = ReportBuilder(sim.info.name)
    info = run_info(sim)
    context: dict[str, Any] = {}
    diverged: SimulationDiverged | None = None
    done = 0
    t0 = time.perf_counter()
    chunks = sim.run(n_steps)
    try:
        try:
            for chunk in chunks:
                checks = run_all(sim.info, chunk, tolerances=tolerances, context=context)
                builder.add(chunk.step, chunk.time, checks)
                for s in sinks:
                    s.add(chunk, checks)
                done += len(chunk)
                if progress is not None:
                    progress(done, n_steps)
        except SimulationDiverged as e:
            diverged = e
    except KeyboardInterrupt as e:
        chunks.close()   # now, not at garbage collection: waits for the simulation thread
        e.messages = _abort(sinks, f"interrupted after {done} steps")   # for the CLI
        raise
    except Exception as e:
        # a sink or the simulation failed: let the other sinks close cleanly, then re-raise
        chunks.close()
        _abort(sinks, f"stopped after {done} steps: {e}")
        raise
    wall = time.perf_counter() - t0
    info.update(wall_time_s=wall, steps=done,
                steps_per_s=(done / wall) if wall > 0 else float("nan"),
                sim_time_s=done * sim.info.timestep)
    report = builder.finish(info)
    report.steps = done
    _summarise(report, context)
    if diverged is not None:
        report.info["diverged"] = {"step": diverged.step, "time": diverged.time,
                                   "message": str(diverged)}
        report.checks.append(CheckResult(
            name="divergence", description="the state stayed finite and MuJoCo raised no "
            "warning", max_error=float("inf"), rms_error=float("nan"), tolerance=0.0,
            passed=False, step=diverged.step, time=diverged.time, body="", samples=1))
    messages: list[str] = []
    for s in sinks:
        out = s.finish(report)
        if isinstance(out, dict):
            report.info.setdefault("metrics", {}).update(out)
        elif out:
            messages.append(str(out))
    if messages:
        report.info["messages"] = messages
    return report


def _abort(sinks: list[Any], reason: str) -> list[str]:
    """``sink.abort(reason)`` on every sink (errors in one do not stop the others)."""
    messages = []
    for s in sinks:
        abort = getattr(s, "abort", None)
        if not callable(abort):
            continue
        try:
            out = abort(reason)
        except Exception as err:  # report, keep closing the others
            out = f"{type(s).__name__}.abort failed: {err}"
        if out:
            messages.append(str(out))
    return messages


def _summarise(report: Report, context: dict[str, Any]) -> None:
    """Headline numbers into ``report.info`` (gimbal-lock steps, drift)."""
    for c in report.checks:
        if "gimbal_lock_steps" in c.counted:
            report.info["gimbal_lock_steps"] = int(c.counted["gimbal_lock_steps"])
        if c.name == "angular_momentum_drift" and c.samples:
            report.info["angular_momentum_drift"] = c.max_error
        if c.name == "kinetic_energy_drift" and c.samples:
            report.info["kinetic_energy_drift"] = c.max_error
    ref = context.get("momentum_reference")
    if ref is not None:
        report.info["angular_momentum_initial"] = [float(x) for x in ref[0]]
        report.info["kinetic_energy_initial"] = float(ref[1])
