"""A checked run, from its settings to its one report.

:func:`run` is what ``attitude-lab run`` and ``validate`` do, and what Python code calls::

    from attitude_lab.pipeline import run
    from attitude_lab.settings import FlightSettings, RunSettings
    report = run(RunSettings(flight=FlightSettings("flip")))      # the default demo

It loads the model, builds the :class:`~attitude_lab.sim.harness.Simulation`, starts the
flight (if any), computes the run's settings and versions once (:func:`run_info`), opens the
recorder, and :func:`execute` s the run::

    for chunk, checks in checker.check_chunks(sim.run(n_steps)):   # MuJoCo, chunk k+1
        flight.observe(chunk)                                      # simulated meanwhile
        for sink in sinks: sink.add(chunk, checks)

The pipeline owns the run's single report (:class:`~attitude_lab.checks.checker.
RunChecker`): sinks get it in ``finish(report)``, or the report of the steps they received
in ``abort(reason, partial_report)``. A flight is not a sink: the pipeline has it observe
every chunk before any sink sees it, and puts its metrics in ``report.info["metrics"]``, so
the order of the sinks cannot change a result. Chunks are views into the simulation's reused
buffers: a sink must copy what it keeps beyond its ``add`` call
(:func:`attitude_lab.sim.harness.copy_chunk`).
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable, Iterable
from typing import Any

from attitude_lab.checks.checker import RunChecker
from attitude_lab.checks.report import CheckResult, Report
from attitude_lab.errors import RecordingError, SimulationDiverged, UsageError
from attitude_lab.flight.flight import Flight, start_flight
from attitude_lab.flight.metrics import judge_objectives, objective_failure_text
from attitude_lab.flight.registry import get_scenario
from attitude_lab.record.outputs import open_recorder
from attitude_lab.settings import (
    DEFAULT_DURATION,
    DEFAULT_MODEL,
    DEFAULT_RANDOM_DURATION,
    RunSettings,
    check_steps,
)
from attitude_lab.sim.harness import Simulation
from attitude_lab.sim.models import first_keyframe, load_model
from attitude_lab.sim.policies import RandomPolicy
from attitude_lab.sim.versions import versions

ProgressCallback = Callable[[int, int], None]


def run_info(sim: Any, settings: RunSettings | None = None, *, n_steps: int | None = None,
             flight: Flight | None = None) -> dict[str, Any]:
    """The run's settings as a JSON-able dict, made once per run (before simulating).

    Parameters
    ----------
    sim : Simulation
    settings : RunSettings, optional
        Adds ``duration_s``, ``n_steps``, ``command`` and ``tolerances``.
    n_steps : int, optional
    flight : Flight, optional
        Adds ``scenario`` and ``flight`` (its configuration).

    Returns
    -------
    dict
        ``model``, ``integrator``, ``timestep``, ``seed``, ``keyframe``, ``random_state``,
        ``policy``, ``mode``, ``chunk_size``, sizes, ``xml_sha256``, ``versions``, and what
        the optional arguments add.
    """
    info = sim.info
    kf = sim.keyframe
    out: dict[str, Any] = {
        "model": info.name,
        "integrator": info.integrator,
        "timestep": info.timestep,
        "seed": sim.seed,
        "keyframe": info.keyframes[kf] if kf is not None else None,
        "random_state": bool(sim.random_state),
        "policy": type(sim.policy).__name__,
        "mode": sim.mode,
        "chunk_size": sim.chunk_size,
        "rk4_check_every": getattr(sim, "rk4_check_every", 0),
        "nbody": info.nbody, "njnt": info.njnt, "nsite": info.nsite, "nu": info.nu,
        "xml_sha256": info.xml_hash,
        "versions": versions(),
    }
    if n_steps is not None:
        out["n_steps"] = int(n_steps)
        out["duration_s"] = n_steps * info.timestep
    if settings is not None:
        if settings.duration is not None:
            out["duration_s"] = settings.duration
        out["command"] = settings.command
        if settings.tolerances:
            out["tolerances"] = dict(settings.tolerances)
    if flight is not None:
        out["scenario"] = flight.spec.name
        out["flight"] = dict(flight.config)
    return out


def run(settings: RunSettings, *, progress: ProgressCallback | None = None,
        sinks: Iterable[Any] = ()) -> Report:
    """Simulate, check and record one run as ``settings`` say; return its report.

    Parameters
    ----------
    settings : RunSettings
    progress : callable, optional
        ``progress(steps_done, n_steps)`` after every chunk.
    sinks : iterable, optional
        More sinks besides the recorder (``add``, ``finish``, ``abort``).

    Returns
    -------
    Report
        See :func:`execute`; ``report.info`` also holds ``duration_s`` and ``command``.

    Raises
    ------
    AttitudeLabError
        A bad model, keyframe, integrator, scenario or output (before anything is
        simulated).
    KeyboardInterrupt
        As :func:`execute`.
    """
    fs = settings.flight
    spec = None
    if fs is not None:
        spec = get_scenario(fs.scenario)
    model_arg = settings.model or (spec.model if spec is not None else DEFAULT_MODEL)
    model, name = load_model(model_arg)
    if spec is not None and name != spec.model:
        raise UsageError(f"--scenario {spec.name} flies the {spec.model} (scenarios are for "
                         f"the {spec.model}), not {name!r}: leave out MODEL, or leave out "
                         "--scenario to simulate this model")
    random_controls = (settings.random_state if settings.random_controls is None
                       else settings.random_controls)
    keyframe = settings.keyframe
    if keyframe is None:
        if spec is not None:
            keyframe = spec.keyframe
        elif not settings.random_state:
            keyframe = first_keyframe(model)
    sim = Simulation(model, name=name, integrator=settings.integrator,
                     timestep=settings.timestep, keyframe=keyframe,
                     random_state=settings.random_state, seed=settings.seed,
                     policy=RandomPolicy(settings.seed) if random_controls else None,
                     chunk_size=settings.chunk_size,
                     rk4_check_every=settings.rk4_check_every)
    duration = settings.duration
    if duration is None:
        duration = spec.duration if spec is not None else (
            DEFAULT_RANDOM_DURATION if random_controls else DEFAULT_DURATION)
    n = steps_for(duration, sim.info.timestep, flight=spec is not None)
    flight = None
    if fs is not None:
        flight = start_flight(sim.info, fs, seed=settings.seed, duration=duration, spec=spec)
        sim.set_policy(flight.policy)
    info = run_info(sim, settings, n_steps=n, flight=flight)
    info["duration_s"] = duration
    all_sinks = list(sinks)
    recorder = open_recorder(settings.record, sim.info, info,
                             flight=flight.series if flight is not None else None)
    if recorder is not None:
        all_sinks.append(recorder)
    report = execute(sim, n, sinks=all_sinks, progress=progress,
                     tolerances=settings.tolerances, flight=flight, info=info)
    report.info.update(duration_s=duration, command=settings.command)
    return report


def steps_for(duration: float, timestep: float, *, flight: bool = False) -> int:
    """Steps of ``duration`` seconds (at least one, at most
    :data:`~attitude_lab.settings.MAX_STEPS`, or :data:`~attitude_lab.settings.
    MAX_FLIGHT_STEPS` for a flight, whose series stay in memory), or UsageError."""
    return check_steps(duration, timestep, flight=flight)


def execute(sim: Any, n_steps: int, *, sinks: Iterable[Any] = (),
            progress: ProgressCallback | None = None,
            tolerances: dict[str, float] | None = None, flight: Flight | None = None,
            info: dict[str, Any] | None = None) -> Report:
    """Simulate ``n_steps`` steps of ``sim``, check every step, return the :class:`Report`.

    Parameters
    ----------
    sim : attitude_lab.sim.harness.Simulation
    n_steps : int
        Steps to simulate (> 0).
    sinks : iterable
        Objects with ``add(chunk, checks)``, ``finish(report) -> str | None`` and
        ``abort(reason, partial_report) -> str | None`` (see the module docstring).
    progress : callable, optional
        ``progress(steps_done, n_steps)`` after every chunk.
    tolerances : dict, optional
        Per-check tolerance overrides.
    flight : Flight, optional
        The flight whose policy flies ``sim``: it observes every chunk before the sinks,
        and its metrics go into ``report.info["metrics"]``.
    info : dict, optional
        The run's settings (:func:`run_info`); made here when not given.

    Returns
    -------
    Report
        ``report.info`` holds the settings (integrator, timestep, seed, keyframe, versions),
        ``wall_time_s``, ``steps_per_s``, ``gimbal_lock_steps``, the drift of the angular
        momentum and energy (torque-free bodies), ``metrics`` of the flight and
        ``messages`` of the sinks. If the simulation diverged,
        ``report.info["diverged"] = {"step", "time", "message"}`` and a failed
        ``divergence`` check row makes ``report.passed`` False: everything captured before
        the divergence is checked, reported and passed to the sinks.

    Raises
    ------
    KeyboardInterrupt
        After ``sink.abort(reason, partial_report)`` on every sink (data up to the last
        completed chunk is kept by the sinks), with that report as ``e.partial_report``
        (``info["partial"]`` True); the CLI prints it and exits 130 (SIGINT) or 143
        (SIGTERM).
    """
    sinks = list(sinks)
    checker = RunChecker(sim.info, tolerances=tolerances)
    info = dict(info) if info is not None else run_info(sim, flight=flight)
    diverged: SimulationDiverged | None = None
    done = 0
    t0 = time.perf_counter()
    chunks = sim.run(n_steps, ramp=True)   # a small first chunk: checks start sooner

    def partial(reason: str) -> Report:
        extra = {"partial": True, "reason": reason}
        if flight is not None:
            extra["metrics"] = flight.metrics(aborted=reason)
        return checker.report({**info, **extra})

    try:
        # SIGINT/SIGTERM are held while a chunk goes through the flight, the sinks and the
        # report, and delivered before the next one: the partial report then holds exactly
        # the chunks every sink received, however the signal is timed
        with _HeldInterrupts() as held:
            try:
                for chunk, checks in checker.check_chunks(chunks):
                    held.deliver()
                    if flight is not None:
                        flight.observe(chunk)
                    for s in sinks:
                        s.add(chunk, checks)
                    done += len(chunk)
                    if progress is not None:
                        progress(done, n_steps)
            except SimulationDiverged as e:
                diverged = e
            held.deliver()
    except KeyboardInterrupt as e:
        chunks.close()   # now, not at garbage collection: waits for the simulation thread
        reason = f"interrupted after {done} steps"
        report = partial(reason)
        e.messages = _abort(sinks, reason, report)   # for the CLI
        e.partial_report = report                    # what was checked: the CLI prints it
        raise
    except Exception as e:
        # a sink or the simulation failed: let the other sinks close cleanly, then re-raise
        chunks.close()
        reason = f"stopped after {done} steps: {e}"
        failures: list[BaseException] = []
        _abort(sinks, reason, partial(reason), failures=failures)
        if isinstance(e, RecordingError):
            # a recording that could not be closed either (its writer died on a full disk):
            # the sink's own account of what is on the disk replaces the first error
            for f in failures:
                if isinstance(f, RecordingError):
                    raise f from e
        raise
    wall = time.perf_counter() - t0
    info.update(wall_time_s=wall, steps=done,
                steps_per_s=(done / wall) if wall > 0 else float("nan"),
                sim_time_s=done * sim.info.timestep)
    if flight is not None:
        info["metrics"] = flight.metrics()
        flown = done * sim.info.timestep
        if flown + 0.5 * sim.info.timestep >= flight.spec.duration:
            info["objectives"] = judge_objectives(flight.spec.objectives, info["metrics"])
        else:   # a shortened scenario is not a failed one, nor a passed one: not judged
            info["objectives_not_judged"] = (
                f"the flight lasted {flown:g} s, shorter than the {flight.spec.name} "
                f"scenario ({flight.spec.duration:g} s)")
    report = checker.report(info)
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
        if out:
            messages.append(str(out))
    if messages:
        report.info["messages"] = messages
    return report


def failed_objectives(report: Report) -> list[str]:
    """The flight objectives ``report`` missed, one line each (empty: all met, or no flight).

    A run has two verdicts: the math checks (``report.passed``) and, when it flies a
    scenario, its objectives (``report.info["objectives"]``, judged by :func:`execute`:
    each ``{metric, value, bound, passed, excess, unit}``).
    """
    return [objective_failure_text(o) for o in report.info.get("objectives") or ()
            if not o.get("passed")]


def run_passed(report: Report) -> bool:
    """Both verdicts: every math check passed and every flight objective was met."""
    return bool(report.passed) and not failed_objectives(report)


class _HeldInterrupts:
    """Hold SIGINT and SIGTERM (where Python handles them) until :meth:`deliver`, which
    calls the held signal's own handler (KeyboardInterrupt, or the CLI's SIGTERM handler).
    Signals that are ignored or take their default action, and calls from a thread other
    than the main one, are left alone."""

    def __init__(self) -> None:
        self._old: dict[int, Any] = {}
        self._pending: list[tuple[int, Any]] = []

    def __enter__(self) -> _HeldInterrupts:
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in (signal.SIGINT, signal.SIGTERM):
            old = signal.getsignal(sig)
            if callable(old):
                self._old[sig] = old
                signal.signal(sig, self._hold)
        return self

    def _hold(self, signum: int, frame: Any) -> None:
        self._pending.append((signum, frame))

    def deliver(self) -> None:
        """Raise the first held signal now (through its handler), if any arrived."""
        if self._pending:
            signum, frame = self._pending.pop(0)
            self._pending.clear()
            self._old[signum](signum, frame)

    def __exit__(self, *exc: Any) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}


def _abort(sinks: list[Any], reason: str, partial_report: Report, *,
           failures: list[BaseException] | None = None) -> list[str]:
    """``sink.abort(reason, partial_report)`` on every sink (errors in one do not stop the
    others; they are appended to ``failures`` if given)."""
    messages = []
    for s in sinks:
        abort = getattr(s, "abort", None)
        if not callable(abort):
            continue
        try:
            out = abort(reason, partial_report)
        except Exception as err:  # report, keep closing the others
            out = f"{type(s).__name__}.abort failed: {err}"
            if failures is not None:
                failures.append(err)
        if out:
            messages.append(str(out))
    return messages
