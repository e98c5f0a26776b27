"""``attitude-lab run``, ``validate`` and ``models``.

- ``run [MODEL]``: simulate a bundled model or an MJCF file, check every step, print the
  summary. Without MODEL: the quadrotor's ``flip`` scenario (360° pitch and roll flips
  through ZYX gimbal lock, attitude estimator running), the default demo. ``run free_body``
  shows the Dzhanibekov flip (keyframe ``spin_intermediate``).
- ``validate PATH.xml [...]``: the same for user models, from a random initial state with
  random controls.
- ``models``: the bundled models, one line each.

Exit status: 0 all checks passed, 1 a check failed or the simulation diverged, 2 bad usage or
bad input, 130/143 interrupted (SIGINT/SIGTERM).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

from attitude_lab.cli.output import (
    SigtermAsInterrupt,
    check_json_target,
    console,
    write_json,
)
from attitude_lab.errors import AttitudeLabError, UsageError
from attitude_lab.settings import (
    DEFAULT_CONNECT_URL,
    DEFAULT_DURATION,
    DEFAULT_RANDOM_DURATION,
    DEFAULT_RK4_CHECK_EVERY,
    FlightSettings,
    RecordSettings,
    RunSettings,
)

PROGRESS_AFTER_S = 2.0           # show a progress bar once a run has taken this long
_FLIGHT_DEFAULTS = FlightSettings()


def _seconds(text: str | None, what: str) -> float | None:
    """Parse a positive number of seconds (validated here, not by argparse, so that a bad
    value gives one line instead of the usage text)."""
    if text is None:
        return None
    try:
        x = float(text)
    except ValueError:
        raise UsageError(f"{what} must be a number of seconds, got {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise UsageError(f"{what} must be a positive number of seconds, got {text}")
    return x


def _common(p: argparse.ArgumentParser, duration: float) -> None:
    p.add_argument("--duration", default=None, metavar="S",
                   help=f"simulated seconds (default {duration:g})")
    p.add_argument("--timestep", default=None, metavar="DT",
                   help="integration step in seconds (default: the model's)")
    p.add_argument("--integrator", default=None, metavar="NAME",
                   help="euler, implicit, implicitfast, discrete (MuJoCo 4) or rk4 "
                   "(default: the model's)")
    p.add_argument("--keyframe", default=None, metavar="NAME",
                   help="initial state keyframe (run: default the model's first keyframe, "
                   "if it has any; validate: a random state)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="seed of random states and controls (default 0)")
    p.add_argument("--json", default=None, metavar="FILE", help="write the report as JSON")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="print every metric (default: what the run was about)")
    p.add_argument("--chunk-size", type=int, default=4096, metavar="N",
                   help=argparse.SUPPRESS)
    p.add_argument("--every-step", action="store_true",
                   help="RK4: run the RK4 step check (4 mj_forward per step, 8 where "
                   "contacts, limits or equalities are active) on every step instead of "
                   "every 100th")


def _output_arguments(parser: argparse.ArgumentParser) -> None:
    """``--save/--spawn/--connect/--serve/--no-record`` (:class:`RecordSettings`)."""
    g = parser.add_argument_group("recording (rerun)")
    g.add_argument("--save", metavar="FILE.rrd", help="write the recording to FILE.rrd "
                   "(default when no other output is chosen: runs/<model>-<time>.rrd)")
    g.add_argument("--spawn", action="store_true", help="stream to a new native viewer "
                   "(needs a display)")
    g.add_argument("--connect", nargs="?", const=DEFAULT_CONNECT_URL, metavar="URL",
                   help=f"stream to a running viewer (default {DEFAULT_CONNECT_URL})")
    g.add_argument("--serve", action="store_true",
                   help="serve the web viewer on 127.0.0.1 and print its URL")
    g.add_argument("--no-record", action="store_true", help="record nothing")


def add_flight_arguments(parser: argparse.ArgumentParser) -> None:
    """The flight options (:class:`FlightSettings`): ``--scenario``, ``--controller``,
    estimator, IMU noise and biases."""
    from attitude_lab.flight.control import CONTROLLERS
    from attitude_lab.flight.estimation import ESTIMATORS
    from attitude_lab.flight.registry import SCENARIOS
    from attitude_lab.settings import AIDING, EULER_WRAP

    d = _FLIGHT_DEFAULTS
    g = parser.add_argument_group("quadrotor flight (with --scenario)")
    g.add_argument("--scenario", metavar="NAME", choices=list(SCENARIOS), default=None,
                   help="fly a scenario with the quadrotor: " + ", ".join(
                       f"{s.name} ({s.description})" for s in SCENARIOS.values()))
    g.add_argument("--controller", choices=CONTROLLERS, default=d.controller,
                   help="attitude controller: geometric quaternion/SO(3) PD, or the textbook "
                        "ZYX Euler-angle controller (fails in the flip) (default: "
                        f"{d.controller})")
    g.add_argument("--estimator", choices=ESTIMATORS, default=d.estimator,
                   help="attitude estimator run from the IMU, compared with MuJoCo's attitude "
                        f"every step (default: {d.estimator})")
    g.add_argument("--estimator-aiding", choices=AIDING, default=d.estimator_aiding,
                   help="none: the estimator assumes the vehicle does not accelerate (plain "
                        "IMU); velocity: it is given the vehicle's acceleration from the "
                        "(true) velocity, as from GPS or motion capture (default: none)")
    g.add_argument("--fly-on-estimate", action="store_true",
                   help="close the loop on the estimated attitude and the gyro instead of "
                        "the true state")
    g.add_argument("--gyro-noise", type=float, metavar="RAD_S", default=d.gyro_noise,
                   help="gyro white noise, std per sample, rad/s (default: %(default)s)")
    g.add_argument("--accel-noise", type=float, metavar="M_S2", default=d.accel_noise,
                   help="accelerometer white noise, std per sample, m/s² "
                        "(default: %(default)s)")
    g.add_argument("--gyro-bias", type=float, nargs="+", metavar="RAD_S",
                   default=list(d.gyro_bias),
                   help="constant gyro bias: one magnitude (random direction from the seed) or "
                        "x y z in the body frame, rad/s (default: 0.005)")
    g.add_argument("--accel-bias", type=float, nargs="+", metavar="M_S2",
                   default=list(d.accel_bias),
                   help="constant accelerometer bias, like --gyro-bias, m/s² (default: 0)")
    g.add_argument("--euler-wrap", choices=EULER_WRAP, default=d.euler_wrap,
                   help="Euler controller: wrap only the yaw error (textbook) or all three "
                        "(default: yaw)")


def _record_settings(args: argparse.Namespace, save: str | None = None) -> RecordSettings:
    return RecordSettings(enabled=not args.no_record, save=save or args.save,
                          spawn=args.spawn, connect=args.connect, serve=args.serve)


def _per_model_save(save: str | None, model_path: str, used: set[str]) -> str | None:
    """``validate A.xml B.xml --save x.rrd``: A to ``x.rrd``, B to ``x-B.rrd`` (``-2``...
    if taken in this command), so that no model's recording replaces another's."""
    if save is None:
        return None
    p = Path(save)
    cand, k = p, 1
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(model_path).stem) or "model"
    while str(cand) in used:
        k += 1
        cand = p.with_name(f"{p.stem}-{stem}{p.suffix}" if k == 2 else
                           f"{p.stem}-{stem}-{k - 1}{p.suffix}")
    used.add(str(cand))
    return str(cand)


def flight_settings(args: argparse.Namespace) -> FlightSettings | None:
    if not getattr(args, "scenario", None):
        return None
    return FlightSettings(
        scenario=args.scenario, controller=args.controller, estimator=args.estimator,
        estimator_aiding=args.estimator_aiding, fly_on_estimate=args.fly_on_estimate,
        gyro_noise=args.gyro_noise, accel_noise=args.accel_noise,
        gyro_bias=tuple(args.gyro_bias), accel_bias=tuple(args.accel_bias),
        euler_wrap=args.euler_wrap)


def _run_settings(args: argparse.Namespace, model: str | None, *, random: bool,
                  flight: FlightSettings | None = None,
                  random_controls: bool | None = None, save: str | None = None
                  ) -> RunSettings:
    """``args`` as the frozen settings of one run (validated there)."""
    return RunSettings(
        model=model, duration=_seconds(args.duration, "--duration"),
        timestep=_seconds(args.timestep, "--timestep"), integrator=args.integrator,
        keyframe=args.keyframe, random_state=random, random_controls=random_controls,
        seed=args.seed, flight=flight, record=_record_settings(args, save),
        chunk_size=args.chunk_size,
        rk4_check_every=1 if args.every_step else DEFAULT_RK4_CHECK_EVERY,
        command=args.command)


def register(subparsers: Any) -> None:
    """Add ``run``, ``validate`` and ``models`` to the ``attitude-lab`` parser."""
    run = subparsers.add_parser(
        "run", help="simulate a model and check every step with attitude-lab's math",
        description="Simulate a bundled model or an MJCF file; every step, every body's "
        "pose from MuJoCo is checked against attitude-lab's own rotation math.")
    run.add_argument("model", nargs="?", default=None, metavar="MODEL",
                     help="bundled model name or MJCF path (default: the quadrotor's 'flip' "
                     "scenario)")
    _common(run, DEFAULT_DURATION)
    _output_arguments(run)
    add_flight_arguments(run)
    run.set_defaults(func=cmd_run, prepare=prepare)

    val = subparsers.add_parser(
        "validate", help="check any MJCF model from random states with random controls",
        description="Run every check on your own MJCF models, from a random initial state "
        "(random joint positions, quaternions and velocities) with random controls.")
    val.add_argument("paths", nargs="+", metavar="PATH.xml", help="MJCF files")
    _common(val, DEFAULT_RANDOM_DURATION)
    val.add_argument("--randomize", action="store_true",
                     help="with --keyframe: randomize the joint positions and velocities "
                     "after loading it (without: start exactly from the keyframe)")
    _output_arguments(val)
    val.set_defaults(func=cmd_validate, prepare=prepare)

    mod = subparsers.add_parser("models", help="list the bundled models")
    mod.set_defaults(func=cmd_models)


# --------------------------------------------------------------------------- helpers
def prepare(args: argparse.Namespace) -> None:
    """Import what a run needs (MuJoCo, and rerun when it records) before it starts: the
    command calls this while a Ctrl-C still exits 130 at once."""
    import importlib

    for name in ("attitude_lab.pipeline", "attitude_lab.cli.summary", "rich.progress"):
        importlib.import_module(name)
    if not getattr(args, "no_record", False):
        importlib.import_module("attitude_lab.record.sink")


class _Progress:
    """A rich progress bar that appears only once the run has taken PROGRESS_AFTER_S."""

    def __init__(self, console: Any, label: str) -> None:
        self.console = console
        self.label = label
        self.t0 = time.perf_counter()
        self.bar: Any = None
        self.task: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            if time.perf_counter() - self.t0 < PROGRESS_AFTER_S:
                return
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                MofNCompleteColumn(), TimeRemainingColumn(),
                                console=self.console, transient=True)
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()






def _simulate(settings: RunSettings, console: Any) -> Any:
    """The run, with a progress bar on long runs. Returns the Report."""
    from attitude_lab.pipeline import run

    progress = _Progress(console, settings.model or (settings.flight.scenario
                                                     if settings.flight else "run"))
    try:
        return run(settings, progress=progress)
    finally:
        progress.close()


def _finish(report: Any, console: Any, verbose: bool = False) -> int:
    """Print the report and the flight's verdict; 0 when both verdicts pass, else 1."""
    from attitude_lab.cli.summary import offer_viewer, print_replay_hint, print_report
    from attitude_lab.pipeline import failed_objectives, run_passed

    print_report(report, console, verbose=verbose, replay=False)
    objectives = report.info.get("objectives")
    if objectives:
        missed = failed_objectives(report)
        if missed:
            console.print(f"[bold red]flight objectives FAILED[/bold red] ({len(missed)} of "
                          f"{len(objectives)} missed):", highlight=False)
            for m in missed:
                console.print(f"  {m}", highlight=False, markup=False)
        else:
            console.print(f"[bold green]flight objectives met[/bold green] "
                          f"({len(objectives)})", highlight=False)
    elif report.info.get("objectives_not_judged"):
        console.print(f"flight objectives not judged: {report.info['objectives_not_judged']}",
                      highlight=False)
    d = report.info.get("diverged")
    if d:
        print(f"attitude-lab: error: {d['message']}", file=sys.stderr)
    print_replay_hint(report, console)   # both verdicts first, then where to watch the run
    offer_viewer(report, console)        # a display and a terminal: open the viewer?
    return 0 if run_passed(report) else 1


def _payload(report: Any) -> dict[str, Any]:
    """The JSON report with both verdicts: ``checks_passed`` (the math checks),
    ``objectives_passed`` (the flight's, None without a flight) and ``passed`` (both)."""
    from attitude_lab.pipeline import failed_objectives, run_passed

    payload = report.to_dict()
    payload["checks_passed"] = bool(report.passed)
    payload["objectives_passed"] = (not failed_objectives(report)
                                    if report.info.get("objectives") else None)
    # a run that stopped early (interrupted) is not judged a pass, whatever it got through
    payload["passed"] = run_passed(report) and not report.info.get("partial")
    return payload


def _reports_payload(reports: list[dict[str, Any]], partial: bool = False) -> dict[str, Any]:
    """``--json`` of one or more models' payloads: the one itself, or ``{"passed",
    "reports"}`` (and ``"partial": True`` when the run was interrupted)."""
    if len(reports) == 1:
        return reports[0]
    out: dict[str, Any] = {"passed": all(r.get("passed") for r in reports)}
    if partial:
        out["partial"] = True
    out["reports"] = reports
    return out


def _interrupted(sig: SigtermAsInterrupt, e: KeyboardInterrupt, console: Any = None,
                 json_path: str | None = None, done: list[dict[str, Any]] | None = None
                 ) -> int:
    """An interrupted run: the checks of the steps it got through (its partial report,
    printed and written to ``--json`` with the ``done`` reports of earlier models), what
    the sinks kept, one line; 143 for SIGTERM, else 130."""
    from attitude_lab.cli.summary import print_report

    report = getattr(e, "partial_report", None)
    payloads = list(done or [])
    if report is not None:
        if console is not None and report.steps:
            print_report(report, console, replay=False)
        payloads.append(_payload(report))
    if json_path and payloads:
        try:
            write_json(json_path, _reports_payload(payloads, partial=True))
        except AttitudeLabError as err:   # the interrupt is the news; say this too
            print(f"attitude-lab: error: {err}", file=sys.stderr)
    for m in getattr(e, "messages", []) or []:
        print(m, file=sys.stderr)
    print("attitude-lab: interrupted" + (" (SIGTERM)" if sig.terminated else ""),
          file=sys.stderr)
    return 143 if sig.terminated else 130




# --------------------------------------------------------------------------- commands
def cmd_run(args: argparse.Namespace) -> int:
    """``attitude-lab run``."""
    from attitude_lab.flight.registry import DEFAULT_SCENARIO

    con = console()
    if args.model is None and not args.scenario:
        args.scenario = DEFAULT_SCENARIO   # the default demo: the quadrotor flip
    settings = _run_settings(args, args.model, random=False, flight=flight_settings(args))
    check_json_target(args.json)
    with SigtermAsInterrupt() as sig:
        try:
            report = _simulate(settings, con)
        except KeyboardInterrupt as e:
            return _interrupted(sig, e, con, args.json)
    if args.json:
        write_json(args.json, _payload(report))
    return _finish(report, con, verbose=args.verbose)


def cmd_validate(args: argparse.Namespace) -> int:
    """``attitude-lab validate PATH.xml [...]``: every model, random state and controls."""
    check_json_target(args.json)
    con = console()
    status = 0
    reports = []
    used: set[str] = set()
    with SigtermAsInterrupt() as sig:
        for path in args.paths:
            try:
                # --keyframe K starts exactly from K (random controls still); --randomize
                # randomizes the state after loading it
                random = args.keyframe is None or args.randomize
                report = _simulate(_run_settings(
                    args, path, random=random, random_controls=True,
                    save=_per_model_save(args.save, path, used)), con)
            except KeyboardInterrupt as e:
                return _interrupted(sig, e, con, args.json, reports)
            except AttitudeLabError as e:
                print(f"attitude-lab: error: {e}", file=sys.stderr)
                status = max(status, e.exit_code)
                reports.append({"model": path, "error": str(e), "passed": False})
                continue
            reports.append(_payload(report))
            status = max(status, _finish(report, con))
    if args.json:
        write_json(args.json, _reports_payload(reports))
    return status


def cmd_models(args: argparse.Namespace) -> int:
    """``attitude-lab models``: bundled models, one line each."""
    from attitude_lab.flight.registry import scenario_help
    from attitude_lab.sim.models import list_models, models_dir

    models = list_models()
    if not models:
        print(f"attitude-lab: error: no bundled models found in {models_dir()}",
              file=sys.stderr)
        return 2
    width = max(len(n) for n, _ in models)
    for name, desc in models:
        print(f"{name:<{width}}  {desc}".rstrip())
        if name == "quadrotor":
            print(f"{'':<{width}}  scenarios (attitude-lab run --scenario NAME):")
            for line in scenario_help().splitlines():
                print(f"{'':<{width}}    {line}")
    return 0
