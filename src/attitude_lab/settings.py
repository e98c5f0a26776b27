"""What a run is asked to do, as frozen values: :class:`RunSettings`, :class:`FlightSettings`
and :class:`RecordSettings`.

Each setting has its default and its validation here, once. ``attitude_lab.cli`` makes these
values from the command line (the only place that sees argparse); Python code makes them
directly::

    from attitude_lab.settings import FlightSettings, RunSettings
    from attitude_lab.pipeline import run
    report = run(RunSettings(flight=FlightSettings("flip", controller="euler")))

Validation raises :class:`~attitude_lab.errors.UsageError` with one line naming the setting
(and its command-line option) and what was expected. Names that only a registry knows (a
model, a scenario, a controller, an estimator, an integrator, a keyframe) are checked where
that registry lives, when the run starts.

This module imports only the standard library and :mod:`attitude_lab.errors`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from attitude_lab.errors import UsageError

#: Longest flight a scenario accepts, seconds (its metrics keep every step's series in memory,
#: ~350 bytes per 2 ms step: ~100 MB).
MAX_FLIGHT_DURATION = 600.0
#: Most steps of one run. The run streams (memory does not grow with its length), but 10^9
#: steps take hours (~10^5 checked steps/s here) and their recording ~300 GB.
MAX_STEPS = 1_000_000_000
#: Most steps of a flight: its series stay in memory (~350 bytes per step: ~100 MB), which
#: is :data:`MAX_FLIGHT_DURATION` at the quadrotor's 2 ms timestep.
MAX_FLIGHT_STEPS = 300_000
#: Steps per chunk of a run (rows per capture buffer).
DEFAULT_CHUNK_SIZE = 4096
#: RK4 runs: the RK4 step check (four ``mj_forward`` per checked step) runs on every N-th
#: step by default (``--every-step``: every step). See docs/equations.md for the reasoning.
DEFAULT_RK4_CHECK_EVERY = 100
#: Most steps per chunk: three capture buffers of this many rows stay allocated.
MAX_CHUNK_SIZE = 1 << 20
#: Default viewer address of ``--connect`` without a URL.
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
AIDING = ("none", "velocity")
EULER_WRAP = ("yaw", "all")


def _label(name: str) -> str:
    return f"{name} (--{name.replace('_', '-')})"


def _number(name: str, value: Any, *, low: float | None = None, positive: bool = False,
            optional: bool = False) -> float | None:
    """``value`` as a finite float (>= ``low``, > 0 if ``positive``), or UsageError."""
    if value is None and optional:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise UsageError(f"{_label(name)} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise UsageError(f"{_label(name)} must be finite, got {value!r}")
    if positive and not x > 0:
        raise UsageError(f"{_label(name)} must be positive, got {x:g}")
    if low is not None and x < low:
        raise UsageError(f"{_label(name)} must be >= {low:g}, got {x:g}")
    return x


def _vector(name: str, value: Any) -> tuple[float, ...]:
    vals = value if isinstance(value, list | tuple) else [value]
    out = []
    for v in vals:
        try:
            out.append(float(v))
        except (TypeError, ValueError):
            raise UsageError(f"{_label(name)} must be numbers, got {value!r}") from None
    if not all(math.isfinite(v) for v in out):
        raise UsageError(f"{_label(name)} must be finite, got {out}")
    if len(out) not in (1, 3):
        raise UsageError(f"{_label(name)} takes 1 value (a magnitude, random direction) or 3 "
                         f"(x y z in the body frame), got {len(out)}")
    if len(out) == 1 and out[0] < 0:
        raise UsageError(f"{_label(name)} magnitude must be >= 0, got {out[0]:g}")
    return tuple(out)


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise UsageError(f"{_label(name)} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)


@dataclass(frozen=True)
class FlightSettings:
    """How a quadrotor flight scenario is flown (``attitude-lab run --scenario NAME``).

    Attributes
    ----------
    scenario : str
        A scenario of :data:`attitude_lab.flight.registry.SCENARIOS` (checked there).
    controller : str
        Attitude controller: ``"quaternion"`` (geometric SO(3) PD) or ``"euler"`` (the
        textbook ZYX Euler-angle controller); checked by the flight layer.
    estimator : str
        Attitude estimator run from the IMU (``"mahony"``, ``"complementary"``).
    estimator_aiding : str
        ``"none"`` (plain IMU) or ``"velocity"`` (the vehicle's acceleration from its true
        velocity, as from GPS or motion capture).
    fly_on_estimate : bool
        Close the loop on the estimated attitude and the gyro instead of the true state.
    gyro_noise, accel_noise : float
        IMU white noise, standard deviation per sample (rad/s, m/s²), >= 0.
    gyro_bias, accel_bias : tuple of 1 or 3 floats
        Constant bias: one magnitude (random direction from the run's seed) or x, y, z in
        the body frame (rad/s, m/s²).
    euler_wrap : str
        Euler controller: wrap only the yaw error (``"yaw"``, textbook) or all three.
    """

    scenario: str = "flip"
    controller: str = "quaternion"
    estimator: str = "mahony"
    estimator_aiding: str = "none"
    fly_on_estimate: bool = False
    gyro_noise: float = 0.005
    accel_noise: float = 0.05
    gyro_bias: tuple[float, ...] = (0.005,)
    accel_bias: tuple[float, ...] = (0.0,)
    euler_wrap: str = "yaw"

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, str) or not self.scenario:
            raise UsageError(f"{_label('scenario')} must be a scenario name, got "
                             f"{self.scenario!r}")
        for name in ("controller", "estimator"):
            if not isinstance(getattr(self, name), str):
                raise UsageError(f"{_label(name)} must be a name, got {getattr(self, name)!r}")
        _choice("estimator_aiding", self.estimator_aiding, AIDING)
        _choice("euler_wrap", self.euler_wrap, EULER_WRAP)
        object.__setattr__(self, "fly_on_estimate", bool(self.fly_on_estimate))
        for name in ("gyro_noise", "accel_noise"):
            object.__setattr__(self, name, _number(name, getattr(self, name), low=0.0))
        for name in ("gyro_bias", "accel_bias"):
            object.__setattr__(self, name, _vector(name, getattr(self, name)))


@dataclass(frozen=True)
class RecordSettings:
    """Where a run's rerun recording goes.

    Attributes
    ----------
    enabled : bool
        False: record nothing (``--no-record``).
    save : Path, optional
        Write the recording to this ``.rrd`` file. When nothing else is chosen, the run
        writes ``runs/<model>-<UTC time>.rrd``.
    spawn : bool
        Stream to a new native viewer (needs a display).
    connect : str, optional
        Stream to a running viewer at this ``rerun+http://HOST:PORT/proxy`` URL.
    serve : bool
        Serve the web viewer on 127.0.0.1 (the server keeps running after the run).
    """

    enabled: bool = True
    save: Path | None = None
    spawn: bool = False
    connect: str | None = None
    serve: bool = False

    def __post_init__(self) -> None:
        if self.save is not None:
            object.__setattr__(self, "save", Path(self.save))
        streams = [bool(self.spawn), self.connect is not None, bool(self.serve)]
        if not self.enabled and (self.save is not None or any(streams)):
            raise UsageError("--no-record cannot be combined with --save/--spawn/--connect/"
                             "--serve")
        if sum(streams) > 1:
            raise UsageError("choose one of --spawn, --connect and --serve")

    @property
    def default_file(self) -> bool:
        """True when the recording goes to the default ``runs/`` file."""
        return self.enabled and self.save is None and not (
            self.spawn or self.connect is not None or self.serve)


NO_RECORDING = RecordSettings(enabled=False)


@dataclass(frozen=True)
class RunSettings:
    """One checked run: a model (or a flight scenario), its initial state, how long.

    Attributes
    ----------
    model : str, optional
        A bundled model's name or an MJCF path. Default: the flight scenario's model
        (``quadrotor``) when ``flight`` is given, else ``free_body``.
    duration : float, optional
        Simulated seconds, > 0. Default: the scenario's, else :data:`DEFAULT_DURATION` (or
        :data:`DEFAULT_RANDOM_DURATION` with ``random_state``).
    timestep : float, optional
        Integration step, seconds, > 0 (default: the model's).
    integrator : str, optional
        ``euler``, ``implicit``, ``implicitfast``, ``discrete`` or ``rk4`` (default: the
        model's; checked by the simulation).
    keyframe : str, optional
        Initial state keyframe. Default: the scenario's, else the model's first keyframe
        (none with ``random_state``).
    random_state : bool
        Start from a random state (``attitude-lab validate``; after the keyframe, if one is
        given: ``validate --keyframe K --randomize``).
    random_controls : bool, optional
        Drive the model with random controls (default: as ``random_state``; ``validate``
        always does).
    seed : int
        Seed of random states, controls and IMU noise, >= 0.
    flight : FlightSettings, optional
        Fly a quadrotor scenario.
    record : RecordSettings
        The recording (default: a file in ``runs/``).
    tolerances : dict, optional
        Per-check tolerance overrides ``{check name: tolerance}``.
    chunk_size : int
        Steps per chunk (>= 1).
    rk4_check_every : int
        RK4 runs: run the RK4 step check (four ``mj_forward`` per step) on every N-th step
        (>= 1; default :data:`DEFAULT_RK4_CHECK_EVERY`; ``--every-step`` is 1).
    command : str
        The command that asked for the run (``run``, ``validate``), for the report.
    """

    model: str | None = None
    duration: float | None = None
    timestep: float | None = None
    integrator: str | None = None
    keyframe: str | None = None
    random_state: bool = False
    random_controls: bool | None = None
    seed: int = 0
    flight: FlightSettings | None = None
    record: RecordSettings = field(default_factory=RecordSettings)
    tolerances: dict[str, float] | None = None
    chunk_size: int = DEFAULT_CHUNK_SIZE
    rk4_check_every: int = DEFAULT_RK4_CHECK_EVERY
    command: str = "run"

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration",
                           _number("duration", self.duration, positive=True, optional=True))
        object.__setattr__(self, "timestep",
                           _number("timestep", self.timestep, positive=True, optional=True))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise UsageError(f"{_label('seed')} must be a whole number, got {self.seed!r}")
        if not 0 <= self.seed < 2**63:
            raise UsageError(f"{_label('seed')} must be between 0 and 2^63-1, got {self.seed}")
        if isinstance(self.chunk_size, bool) or not isinstance(self.chunk_size, int) \
                or not 1 <= self.chunk_size <= MAX_CHUNK_SIZE:
            raise UsageError(f"chunk size (--chunk-size) must be a whole number from 1 to "
                             f"{MAX_CHUNK_SIZE}, got {self.chunk_size!r}")
        if isinstance(self.rk4_check_every, bool) or not isinstance(self.rk4_check_every, int) \
                or self.rk4_check_every < 1:
            raise UsageError(f"the RK4 step check interval (--every-step for 1) must be a whole "
                             f"number of steps >= 1, got {self.rk4_check_every!r}")
        if self.random_controls is not None:
            object.__setattr__(self, "random_controls", bool(self.random_controls))
        if self.flight is not None and self.duration is not None \
                and self.duration > MAX_FLIGHT_DURATION:
            raise UsageError(
                f"--duration {self.duration:g} s is too long for a flight scenario (at most "
                f"{MAX_FLIGHT_DURATION:g} s: its metrics keep every step's series in "
                "memory); for a long run of the model itself leave out --scenario")
        if self.tolerances is not None:
            tol = {}
            for k, v in dict(self.tolerances).items():
                tol[str(k)] = _number(f"tolerance of {k}", v, low=0.0)
            object.__setattr__(self, "tolerances", tol)


DEFAULT_MODEL = "free_body"          # without a flight scenario
DEFAULT_DURATION = 10.0              # s: long enough for the free body's first flips
DEFAULT_RANDOM_DURATION = 2.0        # s: validate, random states, many models


def check_steps(duration: float, timestep: float, *, flight: bool = False) -> int:
    """The steps of ``duration`` seconds at ``timestep``: at least one, at most
    :data:`MAX_STEPS` (:data:`MAX_FLIGHT_STEPS` for a flight), or UsageError naming
    ``--duration`` and ``--timestep``."""
    ratio = duration / timestep
    limit = MAX_FLIGHT_STEPS if flight else MAX_STEPS
    if not math.isfinite(ratio) or ratio > limit + 0.5:
        why = ("a flight keeps every step's series in memory" if flight else
               "a longer run takes days and its recording hundreds of GB")
        raise UsageError(f"--duration {duration:g} s at --timestep {timestep:g} s is "
                         f"{ratio:.3g} steps; at most {limit:,} ({why}): shorten "
                         "--duration or raise --timestep")
    n = round(ratio)
    if n < 1:
        raise UsageError(f"--duration {duration:g} s is shorter than one timestep "
                         f"({timestep:g} s)")
    return n
