"""Quadrotor flight scenarios for ``attitude-lab run quadrotor --scenario NAME``.

A scenario is a reference (set-points over time, precomputed for every step) flown by
:class:`FlightPolicy` — IMU → attitude estimator → position/attitude controller → mixer — plus
the metrics that judge the flight. The run command uses the hook::

    spec = get_scenario(args.scenario)          # ScenarioSpec (model, keyframe, duration)
    run = spec.start(sim.info, seed=seed, args=args)
    # Simulation(..., keyframe=spec.keyframe, policy=run.policy); per chunk:
    run.add(chunk, checks)                      # sink protocol, like the recorder
    metrics = run.finish(report)                # dict name -> value, for summary and JSON
    # on failure: run.abort(reason)

Scenarios (``SCENARIOS``):

- ``hover`` — hold the start pose for 10 s (within 1 cm and 0.5°).
- ``attitude-step`` — roll, pitch and yaw set-point steps with altitude hold; rise time
  (10–90 %), overshoot and 2 % settling time of the first step on each axis.
- ``yaw-spin`` — one revolution per second about the vertical while holding position.
- ``figure-eight`` — a 3 m x 1.5 m figure eight (6 s per lap); position tracking error.
- ``flip`` — a 360° pitch flip (through ZYX gimbal lock at ±90° pitch) and a 360° roll flip
  (roll wraps at ±180°), each followed by a return to hover: recovery attitude error, height
  loss, tracking error during the flip. Flown with ``--controller euler`` it shows how the
  Euler-angle controller fails there.

Timing: every reference is a function of the step index (``t = step · timestep``), anchored
at the first call to the vehicle's initial position and heading. Positions and velocities fed
to the controller are the simulation's truth (no position sensor is modelled); attitude and
body rates are the truth or, with ``--fly-on-estimate``, the estimator's output and the
(noisy, biased, bias-corrected) gyro. The estimator always runs (from the IMU, seeded noise)
and is compared with MuJoCo's attitude every step; ``--estimator-aiding velocity`` gives it
the vehicle's acceleration from the velocity (GPS/motion-capture style).

The Euler controller is commanded the textbook way where a scenario has Euler set-points
(attitude steps, flips: the flip angle goes from 0 to 360°), otherwise from the quaternion
set-point of the position loop.

Per-step series (``ScenarioRun.series``, see ``SERIES_COLUMNS``): rows indexed by step,
written by the policy while it flies — the estimate and its error against the truth, IMU
readings, set-points, commanded thrust/torque, mixer saturation, controller mode.
"""

from __future__ import annotations

import argparse
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import attitude_lab as al
from attitude_lab.errors import ModelError, UsageError
from attitude_lab.flight.control import (
    CONTROLLERS,
    AttitudeGains,
    PositionController,
    PositionGains,
    attitude_from_thrust,
    make_attitude_controller,
)
from attitude_lab.flight.estimation import ESTIMATORS, make_estimator
from attitude_lab.flight.imu import Imu, ImuSpec, bias_vector, imu_layout
from attitude_lab.flight.mixer import Mixer, rotor_geometry
from attitude_lab.sim.capture import Chunk, ModelInfo

DEFAULT_SCENARIO = "flip"
_EZ = (0.0, 0.0, 1.0)
#: Longest flight a scenario accepts, seconds (~350 bytes of series per 2 ms step: ~100 MB).
MAX_SCENARIO_DURATION = 600.0
AIDING = ("none", "velocity")

# Reference table columns (one row per step).
MODE_POSITION, MODE_ATTITUDE, MODE_OPEN_THRUST = 0, 1, 2
MODE_NAMES = {MODE_POSITION: "position", MODE_ATTITUDE: "attitude+altitude",
              MODE_OPEN_THRUST: "attitude+open-loop thrust"}
C_MODE = 0
C_P = slice(1, 4)        # position relative to the start, world, m
C_V = slice(4, 7)        # velocity, m/s
C_A = slice(7, 10)       # acceleration feed-forward, m/s²
C_YAW, C_YAW_RATE, C_YAW_ACC = 10, 11, 12   # heading relative to the start, rad, rad/s, rad/s²
C_Q = slice(13, 17)      # attitude relative to the start heading (modes 1, 2)
C_W = slice(17, 20)      # desired angular velocity, desired frame, rad/s
C_AL = slice(20, 23)     # desired angular acceleration, desired frame, rad/s²
C_THRUST = 23            # mode 2: collective specific thrust, m/s² (thrust / mass)
# Euler-angle set-point (yaw relative to the start, pitch, roll), as a textbook Euler
# controller is commanded: UNWRAPPED angles (a flip's pitch goes 0 → 2π), their rates and
# accelerations. NaN where the scenario has none (position mode): the Euler controller then
# converts the quaternion set-point.
C_EUL = slice(24, 27)
C_EUL_RATE = slice(27, 30)
C_EUL_ACC = slice(30, 33)
N_COLS = 33


@dataclass
class Plan:
    """A scenario's reference: ``table (n, N_COLS)`` and what the metrics need to know."""

    table: np.ndarray
    events: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PlanContext:
    """What a scenario may use to build its reference."""

    dt: float
    n_steps: int
    mass: float
    gravity: float
    inertia_body: np.ndarray
    max_thrust: float        # sum of the rotors' upper limits, N
    max_torque: np.ndarray   # (3,) torque about x, y, z with every rotor in range, N·m


def _new_table(n: int) -> np.ndarray:
    t = np.zeros((n, N_COLS))
    t[:, C_Q.start] = 1.0
    t[:, C_EUL.start:] = np.nan
    return t


def _quintic(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk 0→1 profile s(u) and its first two derivatives w.r.t. u, u in [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    s = u ** 3 * (10 - 15 * u + 6 * u * u)
    ds = 30 * u * u * (1 - u) ** 2
    dds = 60 * u * (1 - u) * (1 - 2 * u)
    return s, ds, dds


# --------------------------------------------------------------------------- plans
def _plan_hover(ctx: PlanContext) -> Plan:
    return Plan(_new_table(ctx.n_steps), {})


ATT_STEP_DEG = 20.0
YAW_STEP_DEG = 45.0


def _plan_attitude_step(ctx: PlanContext) -> Plan:
    n, dt = ctx.n_steps, ctx.dt
    tab = _new_table(n)
    t = np.arange(n) * dt
    a = math.radians(ATT_STEP_DEG)
    # (axis index in (yaw, pitch, roll), start, value): doublets for roll and pitch so the
    # vehicle ends with little horizontal velocity; a single step for yaw.
    seq = [("roll", 2, 1.0, a), ("roll", 2, 2.5, -a), ("roll", 2, 4.0, 0.0),
           ("pitch", 1, 5.5, a), ("pitch", 1, 7.0, -a), ("pitch", 1, 8.5, 0.0),
           ("yaw", 0, 10.0, math.radians(YAW_STEP_DEG)), ("yaw", 0, 12.5, 0.0)]
    ypr = np.zeros((n, 3))
    for _, i, t0, v in seq:
        ypr[t >= t0, i] = v
    tab[:, C_Q] = al.quat_from_euler(ypr, "zyx", intrinsic=True)
    att = t >= 1.0
    tab[att, C_MODE] = MODE_ATTITUDE
    tab[att, C_EUL] = ypr[att]
    tab[att, C_EUL_RATE.start:] = 0.0
    steps = [{"axis": "roll", "index": 2, "t0": 1.0, "t1": 2.5, "target": a},
             {"axis": "pitch", "index": 1, "t0": 5.5, "t1": 7.0, "target": a},
             {"axis": "yaw", "index": 0, "t0": 10.0, "t1": 12.5,
              "target": math.radians(YAW_STEP_DEG)}]
    return Plan(tab, {"steps": steps})


SPIN_RATE = 2.0 * math.pi   # rad/s (1 rev/s)


def _plan_yaw_spin(ctx: PlanContext) -> Plan:
    n, dt = ctx.n_steps, ctx.dt
    tab = _new_table(n)
    t = np.arange(n) * dt
    t0, tr, t_hold_end = 1.0, 2.5, 7.5
    up_s, up_ds, _ = _quintic((t - t0) / tr)
    dn_s, dn_ds, _ = _quintic((t - t_hold_end) / tr)
    rate = SPIN_RATE * (up_s - dn_s)
    acc = SPIN_RATE * (up_ds - dn_ds) / tr
    yaw = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * dt)])
    tab[:, C_YAW] = yaw
    tab[:, C_YAW_RATE] = rate
    tab[:, C_YAW_ACC] = acc
    return Plan(tab, {"spin": (t0 + tr, t_hold_end), "ramp": (t0, t_hold_end + tr)})


EIGHT_AMPLITUDE = 1.5   # m (x half-width; y half-width is half of it)
EIGHT_PERIOD = 6.0      # s per lap
EIGHT_LAPS = 2


def _plan_figure_eight(ctx: PlanContext) -> Plan:
    n, dt = ctx.n_steps, ctx.dt
    tab = _new_table(n)
    t = np.arange(n) * dt
    tr = 2.0
    t0 = 1.0
    t1 = t0 + EIGHT_LAPS * EIGHT_PERIOD + tr   # the two ramps together lose tr of "s"
    # the phase s(t) advances at the rate ds/dt = ramp_up − ramp_down (0 → 1 → 0), each
    # ramp a minimum-jerk profile over tr seconds
    up, dup, _ = _quintic((t - t0) / tr)
    dn, ddn, _ = _quintic((t - (t1 - tr)) / tr)
    sd = up - dn                       # ds/dt
    sdd = dup / tr - ddn / tr          # d²s/dt²
    s = np.concatenate([[0.0], np.cumsum(0.5 * (sd[1:] + sd[:-1]) * dt)])
    w = 2 * math.pi / EIGHT_PERIOD
    A = EIGHT_AMPLITUDE
    ph = w * s
    tab[:, C_P.start] = A * np.sin(ph)
    tab[:, C_P.start + 1] = 0.5 * A * np.sin(2 * ph)
    tab[:, C_V.start] = A * w * np.cos(ph) * sd
    tab[:, C_V.start + 1] = A * w * np.cos(2 * ph) * sd
    tab[:, C_A.start] = -A * w * w * np.sin(ph) * sd ** 2 + A * w * np.cos(ph) * sdd
    tab[:, C_A.start + 1] = (-2 * A * w * w * np.sin(2 * ph) * sd ** 2
                             + A * w * np.cos(2 * ph) * sdd)
    return Plan(tab, {"track": (t0, t1), "cruise": (t0 + tr, t1 - tr)})


FLIP_HOLD = 3.0   # s of recovery between and after the flips


def flip_timing(ctx: PlanContext) -> dict[str, float]:
    """Durations of the flip: rotation time from the torque available, boost from gravity.

    The rotation follows a minimum-jerk 0 → 2π profile (peak angular acceleration
    5.77·2π/T²); ``T`` is chosen so that the peak needs at most 40 % of the torque all
    rotors together can give about the flip axis. The boost before it climbs at ``a_b``
    long enough that the vehicle has the vertical speed ``g T / 2`` when it starts
    rotating: a ballistic arc that comes back to the start height at the end of the flip.
    """
    J = np.diag(ctx.inertia_body)
    alpha = 0.4 * np.min(ctx.max_torque[:2] / J[:2])
    T = float(np.clip(math.sqrt(5.7735 * 2 * math.pi / alpha), 0.45, 1.5))
    a_b = float(min(ctx.gravity, 0.6 * ctx.max_thrust / ctx.mass - ctx.gravity))
    if a_b <= 0.5:
        raise ModelError("the vehicle's rotors cannot lift it fast enough for a flip "
                         f"(max thrust {ctx.max_thrust:.3g} N for {ctx.mass:.3g} kg)")
    v = 0.5 * ctx.gravity * T
    return {"rotation": T, "boost": v / a_b, "boost_accel": a_b,
            "coast_thrust": 0.25 * ctx.gravity}


def _plan_flip(ctx: PlanContext) -> Plan:
    n, dt = ctx.n_steps, ctx.dt
    tab = _new_table(n)
    t = np.arange(n) * dt
    tm = flip_timing(ctx)
    flips = []
    start = 1.5
    for axis_name, axis in (("pitch", 1), ("roll", 0)):
        b0 = start
        r0 = b0 + tm["boost"]
        r1 = r0 + tm["rotation"]
        end = r1 + FLIP_HOLD
        boost = (t >= b0) & (t < r0)
        rot = (t >= r0) & (t < r1)
        tab[boost | rot, C_MODE] = MODE_OPEN_THRUST
        tab[boost, C_THRUST] = ctx.gravity + tm["boost_accel"]
        tab[rot, C_THRUST] = tm["coast_thrust"]
        s, ds, dds = _quintic((t[rot] - r0) / tm["rotation"])
        ang = 2 * math.pi * s
        e = np.zeros(3)
        e[axis] = 1.0
        tab[rot, C_Q] = al.quat_from_axis_angle(e, ang)
        tab[rot, C_W.start + axis] = 2 * math.pi * ds / tm["rotation"]
        tab[rot, C_AL.start + axis] = 2 * math.pi * dds / tm["rotation"] ** 2
        # the same manoeuvre as Euler set-points: (yaw, pitch, roll) with the flip angle
        # unwrapped; from level, a pure pitch (roll) rotation has Euler rates = body rates
        ie = 1 if axis == 1 else 2
        tab[boost | rot, C_EUL.start:] = 0.0
        tab[rot, C_EUL.start + ie] = ang
        tab[rot, C_EUL_RATE.start + ie] = 2 * math.pi * ds / tm["rotation"]
        tab[rot, C_EUL_ACC.start + ie] = 2 * math.pi * dds / tm["rotation"] ** 2
        flips.append({"axis": axis_name, "index": axis, "boost": b0, "rotate": r0,
                      "rotate_end": r1, "end": end})
        start = end
    return Plan(tab, {"flips": flips, "timing": tm})


@dataclass(frozen=True)
class ScenarioSpec:
    """A named flight: model, initial keyframe, duration and reference builder.

    ``start(info, *, seed, args)`` returns the :class:`ScenarioRun` (policy + metrics sink).
    """

    name: str
    description: str
    duration: float
    build: Callable[[PlanContext], Plan]
    metrics: Callable[[ScenarioRun, dict[str, np.ndarray]], dict[str, Any]]
    model: str = "quadrotor"
    keyframe: str = "hover"

    def start(self, info: ModelInfo, *, seed: int = 0, args: argparse.Namespace | None = None,
              duration: float | None = None) -> ScenarioRun:
        """Build the policy for ``info`` (a quadrotor) from the options in ``args``.

        Parameters
        ----------
        info : ModelInfo
            The simulated model (the harness's ``Simulation.info``).
        seed : int
            Seed of the IMU noise and bias directions.
        args : argparse.Namespace, optional
            Parsed options from :func:`add_arguments` (defaults when missing).
        duration : float, optional
            Seconds to size the series for, if the run is not ``self.duration`` long (the
            reference holds its last row afterwards; the series grow on demand).
            At most ``MAX_SCENARIO_DURATION``: the metrics need every step's series, so
            memory grows with the flight (~350 bytes per step).
        """
        if duration is not None and duration > MAX_SCENARIO_DURATION:
            raise UsageError(
                f"--duration {duration:g} s is too long for the {self.name!r} scenario (at "
                f"most {MAX_SCENARIO_DURATION:g} s: its metrics keep every step's series in "
                f"memory); for a long run of the model itself use `attitude-lab run "
                f"{self.model}` without --scenario")
        return ScenarioRun(self, info, seed=seed, args=args, duration=duration)


def _opt(args: Any, name: str, default: Any) -> Any:
    v = getattr(args, name, None) if args is not None else None
    return default if v is None else v


class FlightPolicy:
    """IMU → estimator → controller → mixer, once per step (the harness's policy protocol).

    Built by :class:`ScenarioRun`; ``reset(info)`` restarts it (estimator, integrators,
    noise stream), ``__call__(step, time, qpos, qvel, sensordata) -> ctrl (nu,)``.
    """

    def __init__(self, run: ScenarioRun) -> None:
        self.run = run
        self.calls = 0
        self.wall = 0.0

    def reset(self, info: ModelInfo) -> None:
        self.run._reset()

    def __call__(self, step: int, time: float, qpos: np.ndarray, qvel: np.ndarray,
                 sensordata: np.ndarray) -> np.ndarray:
        t0 = _time.perf_counter()
        out = self.run._control(int(step), qpos, qvel, sensordata)
        self.wall += _time.perf_counter() - t0
        self.calls += 1
        return out


SERIES_COLUMNS = {
    "estimate/q_world_body": 4,       # the estimator's q_world_body (w, x, y, z)
    "estimate/error_deg": 1,          # angle between estimate and MuJoCo's attitude
    "estimate/tilt_error_deg": 1,     # angle between estimated and true up, body frame
    "estimate/gyro_bias_body": 3,     # estimated gyro bias, rad/s (Mahony; 0 otherwise)
    "imu/gyro_body": 3,               # corrupted gyro, rad/s, body frame
    "imu/accel_body": 3,              # corrupted accelerometer, m/s², body frame
    "setpoint/q_world_body": 4,       # the attitude controller's set-point
    "setpoint/p_world": 3,            # position set-point, m
    "control/attitude_error_deg": 1,  # controller's error (on the attitude it flies on)
    "control/thrust_N": 1,            # collective thrust commanded to the mixer
    "control/torque_body_Nm": 3,      # body torque commanded to the mixer
    "control/saturated": 1,           # 1 where the mixer had to give up authority
    "control/mode": 1,                # MODE_POSITION / MODE_ATTITUDE / MODE_OPEN_THRUST
}
EULER_SERIES = {"euler/angles_deg": 3, "euler/setpoint_deg": 3}  # (yaw, pitch, roll)


class ScenarioRun:
    """One flight of a scenario: the policy, the per-step series and the metrics sink.

    Attributes
    ----------
    policy : FlightPolicy
    series : dict[str, (n_steps, k) array]
        Filled as it flies, row = step index (see ``SERIES_COLUMNS``); rows of steps not
        flown yet are NaN. Read rows ``chunk.step`` after the chunk was simulated.
    config : dict
        Controller, estimator, noise, seed: what produced this flight.
    """

    def __init__(self, spec: ScenarioSpec, info: ModelInfo, *, seed: int,
                 args: argparse.Namespace | None, duration: float | None = None) -> None:
        self.spec = spec
        self.info = info
        self.seed = int(seed)
        self.aborted: str | None = None
        dt = float(info.timestep)
        dur = spec.duration if duration is None else duration
        try:
            dur = float(dur)
        except (TypeError, ValueError):
            raise UsageError(f"duration must be a number of seconds, got {dur!r}") from None
        if not (dur > 0 and math.isfinite(dur)):
            raise UsageError(f"duration must be positive, got {dur}")
        self.dt = dt
        self.duration = dur
        self.n_steps = max(round(dur / dt), 1)

        controller = _opt(args, "controller", "quaternion")
        if controller not in CONTROLLERS:
            raise UsageError(f"unknown controller {controller!r}; expected one of "
                             f"{', '.join(CONTROLLERS)}")
        estimator = _opt(args, "estimator", "mahony")
        if estimator not in ESTIMATORS:
            raise UsageError(f"unknown estimator {estimator!r}; expected one of "
                             f"{', '.join(ESTIMATORS)}")
        self.fly_on_estimate = bool(_opt(args, "fly_on_estimate", False))
        aiding = _opt(args, "estimator_aiding", "none")
        if aiding not in AIDING:
            raise UsageError(f"--estimator-aiding must be one of {', '.join(AIDING)}, got "
                             f"{aiding!r}")
        self.aiding = aiding == "velocity"
        self._v_prev = [0.0, 0.0, 0.0]
        euler_wrap = _opt(args, "euler_wrap", "yaw")
        if euler_wrap not in ("yaw", "all"):
            raise UsageError(f"--euler-wrap must be 'yaw' or 'all', got {euler_wrap!r}")
        rng = np.random.default_rng([self.seed, 0xF11])
        gyro_noise = float(_opt(args, "gyro_noise", DEFAULTS["gyro_noise"]))
        accel_noise = float(_opt(args, "accel_noise", DEFAULTS["accel_noise"]))
        for what, v in (("--gyro-noise", gyro_noise), ("--accel-noise", accel_noise)):
            if not (v >= 0 and math.isfinite(v)):
                raise UsageError(f"{what} must be a standard deviation >= 0, got {v}")
        imu_spec = ImuSpec(
            gyro_noise=gyro_noise, accel_noise=accel_noise,
            gyro_bias=bias_vector(_opt(args, "gyro_bias", DEFAULTS["gyro_bias"]),
                                  what="--gyro-bias", rng=rng),
            accel_bias=bias_vector(_opt(args, "accel_bias", DEFAULTS["accel_bias"]),
                                   what="--accel-bias", rng=rng))

        # --- model: rotors, IMU, mass properties
        if info.actuator_gear.shape != (info.nu, 6):
            raise ModelError(f"model {info.name!r}: its ModelInfo has no actuator gear "
                             f"(made by an older attitude-lab?); reload the model")
        self.geometry = rotor_geometry(info, info.actuator_gear, info.actuator_trntype,
                                       info.actuator_trnid[:, 0])
        self.mixer = Mixer(self.geometry)
        self.layout = imu_layout(info)
        self.imu_spec = imu_spec
        g = np.asarray(info.gravity, dtype=np.float64)
        self.gravity = float(np.linalg.norm(g))
        if self.gravity <= 0 or abs(g[0]) + abs(g[1]) > 1e-9 * self.gravity or g[2] >= 0:
            raise ModelError(f"model {info.name!r} has gravity {g.tolist()}; the flight "
                             "controllers and estimators need gravity along -z (world z up)")
        self.gravity_world = tuple(float(x) for x in g)
        root = self.geometry.root_body
        j = int(info.body_jntadr[root])
        self.qadr = int(info.jnt_qposadr[j])
        self.vadr = int(info.jnt_dofadr[j])
        self.root = root
        m = self.geometry.mass
        rng_ctrl = self.geometry.ctrl_range
        B = self.mixer.B
        hi = np.where(np.isfinite(rng_ctrl[:, 1]), rng_ctrl[:, 1], 0.0)
        lo = np.where(np.isfinite(rng_ctrl[:, 0]), rng_ctrl[:, 0], 0.0)
        max_torque = 0.5 * np.abs(B[1:]) @ (hi - lo)
        self.ctx = PlanContext(dt=dt, n_steps=self.n_steps + 1, mass=m, gravity=self.gravity,
                               inertia_body=self.geometry.inertia_body,
                               max_thrust=float(hi.sum()), max_torque=max_torque)
        self.plan = spec.build(self.ctx)
        self.controller_name = controller
        self._euler = controller == "euler"
        self.estimator_name = estimator
        self.attitude = make_attitude_controller(controller, self.geometry.inertia_body,
                                                 AttitudeGains(), euler_wrap=euler_wrap)
        self.position = PositionController(m, self.gravity_world, PositionGains())
        self.estimator = make_estimator(estimator, gravity=self.gravity)
        self.imu = Imu(self.layout, imu_spec, self.n_steps + 1, seed=self.seed)
        # controls: rotors from the mixer, every other actuator held at 0 (within range)
        cr = np.asarray(info.ctrl_range, dtype=np.float64)
        self._ctrl_hold = np.clip(np.zeros(info.nu), np.where(np.isfinite(cr[:, 0]), cr[:, 0],
                                                               -np.inf),
                                  np.where(np.isfinite(cr[:, 1]), cr[:, 1], np.inf))
        self._rotor_ids = [int(i) for i in self.geometry.actuator_ids]
        self.config = {
            "scenario": spec.name, "controller": controller, "estimator": estimator,
            "fly_on_estimate": self.fly_on_estimate, "estimator_aiding": aiding,
            "seed": self.seed,
            "gyro_noise_rad_s": imu_spec.gyro_noise, "accel_noise_m_s2": imu_spec.accel_noise,
            "gyro_bias_rad_s": list(imu_spec.gyro_bias),
            "accel_bias_m_s2": list(imu_spec.accel_bias), "euler_wrap": euler_wrap,
        }
        self.policy = FlightPolicy(self)
        self._reset()

    # ------------------------------------------------------------------ state
    def _reset(self) -> None:
        n = self.n_steps + 1
        names = dict(SERIES_COLUMNS)
        if self.controller_name == "euler":
            names.update(EULER_SERIES)
        self._series_cols = names
        # one (n, width) buffer written with ONE assignment per step; series are views
        self._buf = np.full((n, sum(names.values())), np.nan)
        self._series_views()
        self._anchored = False
        self._rows: list[list[float]] = []
        self.position.reset()
        self.estimator.reset()
        self.imu = Imu(self.layout, self.imu_spec, n, seed=self.seed)
        self._truth: dict[str, np.ndarray] = {
            "p": np.full((n, 3), np.nan), "q": np.full((n, 4), np.nan),
            "w": np.full((n, 3), np.nan), "time": np.full(n, np.nan)}
        self._max_step = -1
        self.policy.calls = 0
        self.policy.wall = 0.0

    def _series_views(self) -> None:
        self.series = {}
        c = 0
        for k, w in self._series_cols.items():
            self.series[k] = self._buf[:, c:c + w]
            c += w

    def _grow(self, step: int) -> None:
        n_old = self._buf.shape[0]
        n = max(step + 1, 2 * n_old)
        b = np.full((n, self._buf.shape[1]), np.nan)
        b[:n_old] = self._buf
        self._buf = b
        self._series_views()
        for k, a in list(self._truth.items()):
            b = np.full((n, *a.shape[1:]), np.nan)
            b[:n_old] = a
            self._truth[k] = b

    def _anchor(self, qpos: np.ndarray) -> None:
        p0 = np.array(qpos[self.qadr:self.qadr + 3], dtype=np.float64)
        q0 = al.quat_normalize(np.array(qpos[self.qadr + 3:self.qadr + 7], dtype=np.float64))
        yaw0 = float(al.euler_from_quat(q0, "zyx", intrinsic=True, return_lock=True)[0][0])
        tab = self.plan.table.copy()
        tab[:, C_P] += p0
        tab[:, C_YAW] += yaw0
        tab[:, C_EUL.start] += yaw0
        q_yaw0 = al.quat_from_axis_angle([0.0, 0.0, 1.0], yaw0)
        tab[:, C_Q] = al.quat_multiply(q_yaw0, tab[:, C_Q])
        self.p0, self.q0, self.yaw0 = p0, q0, yaw0
        self.q_hover = al.quat_from_axis_angle([0.0, 0.0, 1.0], yaw0)
        self.table = tab
        self._rows = tab.tolist()
        self.estimator.reset(tuple(float(x) for x in q0))
        self._anchored = True

    # ------------------------------------------------------------------ per step
    def _control(self, k: int, qpos: np.ndarray, qvel: np.ndarray,
                 sensordata: np.ndarray) -> np.ndarray:
        if not self._anchored:
            self._anchor(qpos)
        if k >= self._buf.shape[0]:
            self._grow(k)
        rows = self._rows
        row = rows[k] if k < len(rows) else rows[-1]
        qa, va = self.qadr, self.vadr
        pq = qpos[qa:qa + 7].tolist()
        vw = qvel[va:va + 6].tolist()
        p, q, v, w = pq[:3], pq[3:], vw[:3], vw[3:]
        dt = self.dt

        # IMU and estimator (the estimate of step 0 is the initial attitude)
        gyro, accel = self.imu.read(k, sensordata)
        est = self.estimator
        if k > 0:
            if self.aiding:
                # the accelerometer read now is the previous step's: (v_k - v_{k-1}) / dt
                vp = self._v_prev
                est.update(gyro, accel, dt, ((v[0] - vp[0]) / dt, (v[1] - vp[1]) / dt,
                                             (v[2] - vp[2]) / dt))
            else:
                est.update(gyro, accel, dt)
        self._v_prev = v
        qew, qex, qey, qez = est.q.tolist()
        bias = est.bias
        if self.fly_on_estimate:
            qc = (qew, qex, qey, qez)
            wc = (gyro[0] - bias[0], gyro[1] - bias[1], gyro[2] - bias[2])
        else:
            qc = q
            wc = w

        mode = int(row[C_MODE])
        mass = self.geometry.mass
        if mode == MODE_POSITION:
            F = self.position.force(p, v, row[1:4], row[4:7], row[7:10], dt)
            qd = attitude_from_thrust(F, row[C_YAW])
            # the thrust along the body z axis (in the world: R(q) e_z)
            b3x, b3y, b3z = al.quat_rotate(qc, _EZ).tolist()
            thrust = max(0.0, F[0] * b3x + F[1] * b3y + F[2] * b3z)
            wd = (0.0, 0.0, row[C_YAW_RATE])
            ad = (0.0, 0.0, row[C_YAW_ACC])
            psp = row[1:4]
        elif mode == MODE_ATTITUDE:
            F = self.position.force(p, v, (p[0], p[1], row[3]), (v[0], v[1], 0.0),
                                    (0.0, 0.0, 0.0), dt)
            qd = (row[13], row[14], row[15], row[16])
            b3z = al.quat_rotate(qc, _EZ).tolist()[2]
            thrust = F[2] / max(b3z, 0.3)
            wd = (row[17], row[18], row[19])
            ad = (row[20], row[21], row[22])
            psp = (p[0], p[1], row[3])
        else:
            qd = (row[13], row[14], row[15], row[16])
            thrust = mass * row[C_THRUST]
            wd = (row[17], row[18], row[19])
            ad = (row[20], row[21], row[22])
            psp = (math.nan, math.nan, math.nan)
        att = self.attitude
        if self._euler and row[24] == row[24]:   # an Euler set-point (not NaN)
            tau = att.torque(qc, wc, qd, wd, ad, euler_d=row[24:33])
        else:
            tau = att.torque(qc, wc, qd, wd, ad)
        f = self.mixer.mix(thrust, tau[0], tau[1], tau[2])
        ctrl = self._ctrl_hold.copy()
        for i, a in enumerate(self._rotor_ids):
            ctrl[a] = f[i]

        # series (rows = step), one row assignment in SERIES_COLUMNS order; the estimator's
        # errors against the truth and the controller's attitude error are filled per chunk
        # by add() (vectorized, NaN here)
        last = self.mixer.last
        row_out = (qew, qex, qey, qez, math.nan, math.nan, *bias, *gyro, *accel, *qd, *psp,
                   math.nan, last.thrust, *tau,
                   1.0 if last.saturated else 0.0, float(mode))
        if self.controller_name == "euler":
            row_out += (*(math.degrees(a) for a in att.euler),
                        *(math.degrees(a) for a in att.euler_d))
        self._buf[k] = row_out
        return ctrl

    # ------------------------------------------------------------------ sink protocol
    def add(self, chunk: Chunk, checks: Any = None) -> None:
        """Keep the vehicle's true pose of every step of ``chunk`` (for the metrics), and
        fill the estimator's error series of those steps (the policy flew them)."""
        st = np.asarray(chunk.step, dtype=np.int64)
        if st.size == 0:
            return
        top = int(st.max())
        if top >= self._truth["time"].shape[0]:
            self._grow(top)
        qa, va = self.qadr, self.vadr
        tr = self._truth
        tr["p"][st] = chunk.qpos[:, qa:qa + 3]
        tr["q"][st] = chunk.xquat[:, self.root]
        tr["w"][st] = chunk.qvel[:, va + 3:va + 6]
        tr["time"][st] = chunk.time
        self._max_step = max(self._max_step, top)
        self._errors(st, chunk.qpos[:, qa + 3:qa + 7])

    def _errors(self, st: np.ndarray, q_true: np.ndarray) -> None:
        """The error series of steps ``st``, from what the policy wrote and was given (qpos):

        - ``estimate/error_deg``: angle between the estimate and the true attitude;
        - ``estimate/tilt_error_deg``: angle between the estimated and the true "up" seen in
          the body, ``Rᵀ e_z`` (blind to heading, which gravity cannot see);
        - ``control/attitude_error_deg``: angle between the set-point and the attitude the
          controller flew on (the truth, or the estimate with ``--fly-on-estimate``).
        """
        q_est = self.series["estimate/q_world_body"][st]
        flown = np.isfinite(q_est).all(axis=1)
        if not flown.any():
            return
        st, q_est, q_true = st[flown], q_est[flown], al.quat_normalize(q_true[flown])
        self.series["estimate/error_deg"][st, 0] = np.degrees(
            al.quat_angle_between(q_true, q_est))
        q_sp = self.series["setpoint/q_world_body"][st]
        self.series["control/attitude_error_deg"][st, 0] = np.degrees(al.quat_angle_between(
            q_sp, q_est if self.fly_on_estimate else q_true))
        up_true = al.quat_rotate_inverse(q_true, _EZ)
        up_est = al.quat_rotate_inverse(q_est, _EZ)
        self.series["estimate/tilt_error_deg"][st, 0] = np.degrees(np.arctan2(
            np.linalg.norm(np.cross(up_true, up_est), axis=1),
            np.sum(up_true * up_est, axis=1)))

    def abort(self, reason: str) -> None:
        """The run ended early (divergence, interrupt); ``finish`` still reports what flew."""
        self.aborted = str(reason)

    def finish(self, report: Any = None) -> dict[str, Any]:
        """Metrics of the flight so far: ``{name: value}`` (floats, ints, bools, strings)."""
        n = self._max_step + 1
        out: dict[str, Any] = {"scenario": self.spec.name, "controller": self.controller_name,
                               "estimator": self.estimator_name,
                               "fly_on_estimate": self.fly_on_estimate}
        if n <= 0 or not self._anchored:
            out["steps_flown"] = 0
            return out
        flown = np.isfinite(self._truth["time"][:n])
        idx = np.flatnonzero(flown)
        if idx.size == 0:
            out["steps_flown"] = 0
            return out
        data = {k: v[idx] for k, v in self._truth.items()}
        data["step"] = idx
        data["ref"] = self.table[np.minimum(idx, self.table.shape[0] - 1)]
        for k, a in self.series.items():
            data[k] = a[idx]
        out["steps_flown"] = int(idx.size)
        out.update(self.spec.metrics(self, data))
        out.update(_estimator_metrics(data))
        if self.policy.calls:
            out["controller_us_per_step"] = 1e6 * self.policy.wall / self.policy.calls
        out["mixer_saturated_fraction"] = float(np.nanmean(data["control/saturated"]))
        if self.aborted:
            out["aborted"] = self.aborted
        return out


# --------------------------------------------------------------------------- metrics
def _deg(x: Any) -> Any:
    return np.degrees(x)


def _attitude_error_to(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    return _deg(al.quat_angle_between(al.quat_normalize(q), al.quat_normalize(q_ref)))


def _window(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return (t >= t0 - 1e-9) & (t < t1 - 1e-9)


def _stats(prefix: str, x: np.ndarray, unit: str) -> dict[str, float]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {}
    return {f"{prefix}_max_{unit}": float(np.max(x)),
            f"{prefix}_rms_{unit}": float(np.sqrt(np.mean(x * x)))}


def _estimator_metrics(d: dict[str, np.ndarray]) -> dict[str, Any]:
    e = d["estimate/error_deg"][:, 0]
    tilt = d["estimate/tilt_error_deg"][:, 0]
    out: dict[str, Any] = {}
    out.update(_stats("estimator_error", e, "deg"))
    out.update(_stats("estimator_tilt_error", tilt, "deg"))
    if np.isfinite(e).any():
        out["estimator_error_final_deg"] = float(e[np.isfinite(e)][-1])
    return out


def _metrics_hover(run: ScenarioRun, d: dict[str, np.ndarray]) -> dict[str, Any]:
    err_p = np.linalg.norm(d["p"] - d["ref"][:, C_P], axis=1)
    err_q = _attitude_error_to(d["q"], run.q_hover)
    out = {}
    out.update(_stats("hover_position_error", err_p, "m"))
    out.update(_stats("hover_attitude_error", err_q, "deg"))
    out["hover_duration_s"] = float(d["time"][-1] - d["time"][0])
    out["hover_within_1cm_0.5deg"] = bool(err_p.max() <= 0.01 and err_q.max() <= 0.5)
    return out


def step_response(t: np.ndarray, y: np.ndarray, y0: float, y1: float, t0: float,
                  *, band: float = 0.02) -> dict[str, float]:
    """Rise time (10→90 %), overshoot (% of the step) and settling time (``band``) of a step.

    Parameters
    ----------
    t, y : (n,) arrays
        Time from the step onwards (t[0] >= t0) and the response.
    y0, y1 : float
        Value before and set-point after the step.
    t0 : float
        Time of the step.

    Returns
    -------
    dict with ``rise_time_s``, ``overshoot_pct``, ``settling_time_s`` (NaN when never
    reached/settled within the window) and ``final_error`` (same unit as y).
    """
    h = y1 - y0
    if h == 0 or y.size == 0:
        raise ValueError("step_response needs a non-zero step and samples")
    r = (y - y0) / h
    i10 = np.flatnonzero(r >= 0.1)
    i90 = np.flatnonzero(r >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if i10.size and i90.size else math.nan
    over = float(max(0.0, (r.max() - 1.0) * 100.0))
    outside = np.flatnonzero(np.abs(r - 1.0) > band)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == r.size - 1:
        settle = math.nan
    else:
        settle = float(t[outside[-1] + 1] - t0)
    return {"rise_time_s": rise, "overshoot_pct": over, "settling_time_s": settle,
            "final_error": float(y[-1] - y1)}


def _metrics_attitude_step(run: ScenarioRun, d: dict[str, np.ndarray]) -> dict[str, Any]:
    t = d["time"]
    ypr, _ = al.euler_from_quat(al.quat_normalize(d["q"]), "zyx", intrinsic=True,
                                return_lock=True)
    ypr = ypr.copy()
    ypr[:, 0] = np.unwrap(ypr[:, 0]) - run.yaw0
    out: dict[str, Any] = {}
    for s in run.plan.events["steps"]:
        w = _window(t, s["t0"], s["t1"])
        if not w.any():
            continue
        y = ypr[w, s["index"]]
        before = _window(t, s["t0"] - 0.2, s["t0"])
        r = step_response(t[w], y, 0.0, s["target"], s["t0"])   # every first edge is from 0
        ax = s["axis"]
        out[f"{ax}_step_deg"] = math.degrees(s["target"])
        out[f"{ax}_rise_time_s"] = r["rise_time_s"]
        out[f"{ax}_overshoot_pct"] = r["overshoot_pct"]
        out[f"{ax}_settling_time_2pct_s"] = r["settling_time_s"]
        out[f"{ax}_final_error_deg"] = math.degrees(r["final_error"])
        if before.any():
            out[f"{ax}_initial_error_deg"] = float(np.degrees(np.abs(ypr[before, s["index"]]
                                                                    ).max()))
    track = _attitude_error_to(d["q"], d["ref"][:, C_Q])
    att = d["ref"][:, C_MODE] == MODE_ATTITUDE
    out.update(_stats("attitude_tracking_error", track[att], "deg"))
    return out


def _metrics_yaw_spin(run: ScenarioRun, d: dict[str, np.ndarray]) -> dict[str, Any]:
    t = d["time"]
    ypr, _ = al.euler_from_quat(al.quat_normalize(d["q"]), "zyx", intrinsic=True,
                                return_lock=True)
    yaw = np.unwrap(ypr[:, 0])
    yaw_ref = d["ref"][:, C_YAW]
    yaw_err = np.degrees(np.abs(yaw - yaw_ref - np.round((yaw - yaw_ref) / (2 * np.pi))
                                * 2 * np.pi))
    spin = _window(t, *run.plan.events["spin"])
    out: dict[str, Any] = {}
    out.update(_stats("yaw_tracking_error", yaw_err, "deg"))
    if spin.any():
        rate = d["w"][:, 2]
        out["yaw_rate_error_rms_deg_s"] = float(np.degrees(np.sqrt(np.mean(
            (rate[spin] - d["ref"][spin, C_YAW_RATE]) ** 2))))
    out["revolutions"] = float((yaw[-1] - yaw[0]) / (2 * np.pi))
    err_p = np.linalg.norm(d["p"] - d["ref"][:, C_P], axis=1)
    out.update(_stats("position_error", err_p, "m"))
    tilt = _deg(np.arccos(np.clip(1.0 - 2.0 * (d["q"][:, 1] ** 2 + d["q"][:, 2] ** 2)
                                  / np.sum(d["q"] ** 2, axis=1), -1.0, 1.0)))
    out["tilt_max_deg"] = float(tilt.max())
    return out


def _metrics_figure_eight(run: ScenarioRun, d: dict[str, np.ndarray]) -> dict[str, Any]:
    t = d["time"]
    err = np.linalg.norm(d["p"] - d["ref"][:, C_P], axis=1)
    out: dict[str, Any] = {}
    tr = _window(t, *run.plan.events["track"])
    cr = _window(t, *run.plan.events["cruise"])
    out.update(_stats("tracking_error", err[tr] if tr.any() else err, "m"))
    if cr.any():
        out.update(_stats("tracking_error_cruise", err[cr], "m"))
    out["final_position_error_m"] = float(err[-1])
    speed = np.linalg.norm(d["ref"][:, C_V], axis=1)
    out["reference_speed_max_m_s"] = float(speed.max())
    return out


FLIP_RECOVERY_DEG = 5.0


def _metrics_flip(run: ScenarioRun, d: dict[str, np.ndarray]) -> dict[str, Any]:
    t = d["time"]
    dt = run.dt
    q = al.quat_normalize(d["q"])
    err_hover = _attitude_error_to(q, run.q_hover)
    err_ref = _attitude_error_to(q, d["ref"][:, C_Q])
    ypr, _ = al.euler_from_quat(q, "zyx", intrinsic=True, return_lock=True)
    out: dict[str, Any] = {}
    tm = run.plan.events["timing"]
    out["flip_rotation_time_s"] = tm["rotation"]
    out["flip_boost_time_s"] = tm["boost"]
    all_ok = True
    for f in run.plan.events["flips"]:
        ax = f["axis"]
        whole = _window(t, f["boost"], f["end"])
        if not whole.any():
            all_ok = False
            continue
        maneuver = _window(t, f["boost"], f["rotate_end"])
        out[f"flip_{ax}_tracking_error_max_deg"] = float(err_ref[maneuver].max()) \
            if maneuver.any() else math.nan
        # rotation actually flown about the flip axis (body rate integrated)
        rot = float(np.degrees(np.sum(d["w"][whole, f["index"]]) * dt))
        out[f"flip_{ax}_rotation_deg"] = rot
        z0 = float(d["ref"][whole, C_P.start + 2][0])
        zmin = float(d["p"][whole, 2].min())
        out[f"flip_{ax}_height_loss_m"] = max(0.0, z0 - zmin)
        out[f"flip_{ax}_min_height_m"] = zmin
        out[f"flip_{ax}_max_height_m"] = float(d["p"][whole, 2].max())
        rec = _window(t, f["rotate_end"] + 1.0, f["end"])
        if rec.any():
            out[f"flip_{ax}_recovery_error_deg"] = float(err_hover[rec].max())
            out[f"flip_{ax}_recovery_position_error_m"] = float(np.linalg.norm(
                d["p"][rec][-1] - d["ref"][rec][-1, C_P]))
        after = _window(t, f["rotate_end"], f["end"])
        big = np.flatnonzero(err_hover[after] > FLIP_RECOVERY_DEG)
        ta = t[after]
        if ta.size:
            if big.size == 0:
                out[f"flip_{ax}_recovery_time_s"] = 0.0
            elif big[-1] == ta.size - 1:
                out[f"flip_{ax}_recovery_time_s"] = math.nan
            else:
                out[f"flip_{ax}_recovery_time_s"] = float(ta[big[-1] + 1] - f["rotate_end"])
        if ax == "pitch":
            out["flip_pitch_closest_to_gimbal_lock_deg"] = float(
                90.0 - np.degrees(np.abs(ypr[maneuver, 1])).max()) if maneuver.any() \
                else math.nan
        if ax == "roll":
            r = ypr[maneuver, 2]
            out["flip_roll_wraps"] = int(np.count_nonzero(np.abs(np.diff(r)) > np.pi))
        ok = (out.get(f"flip_{ax}_recovery_error_deg", math.inf) < FLIP_RECOVERY_DEG
              and abs(abs(rot) - 360.0) < 45.0)
        out[f"flip_{ax}_completed"] = bool(ok)
        all_ok &= ok
    out["flips_completed"] = bool(all_ok)
    return out


# --------------------------------------------------------------------------- registry
SCENARIOS: dict[str, ScenarioSpec] = {s.name: s for s in (
    ScenarioSpec("hover", "hold the start pose for 10 s (within 1 cm and 0.5 deg)", 10.0,
                 _plan_hover, _metrics_hover),
    ScenarioSpec("attitude-step", f"roll/pitch {ATT_STEP_DEG:g} deg doublets and a "
                 f"{YAW_STEP_DEG:g} deg yaw step with altitude hold: rise time, overshoot, "
                 "settling", 14.0, _plan_attitude_step, _metrics_attitude_step),
    ScenarioSpec("yaw-spin", "spin about the vertical at 1 rev/s while holding position",
                 12.0, _plan_yaw_spin, _metrics_yaw_spin),
    ScenarioSpec("figure-eight", f"{2 * EIGHT_AMPLITUDE:g} m x {EIGHT_AMPLITUDE:g} m figure "
                 f"eight, {EIGHT_LAPS} laps of {EIGHT_PERIOD:g} s: position tracking error",
                 EIGHT_LAPS * EIGHT_PERIOD + 5.0, _plan_figure_eight, _metrics_figure_eight),
    ScenarioSpec("flip", "360 deg pitch flip (through ZYX gimbal lock) and 360 deg roll flip "
                 "(roll wraps at 180 deg), each with recovery to hover", 10.0, _plan_flip,
                 _metrics_flip),
)}

DEFAULTS = {"gyro_noise": 0.005, "accel_noise": 0.05, "gyro_bias": [0.005],
            "accel_bias": [0.0]}


def get_scenario(name: str) -> ScenarioSpec:
    """The scenario called ``name``; UsageError listing the scenarios otherwise."""
    try:
        return SCENARIOS[name]
    except (KeyError, TypeError):
        raise UsageError(f"unknown scenario {name!r}; scenarios: "
                         f"{', '.join(SCENARIOS)}") from None


def scenario_help() -> str:
    """One line per scenario: ``name: description (duration)``."""
    return "\n".join(f"{s.name}: {s.description} ({s.duration:g} s)"
                     for s in SCENARIOS.values())


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flight options (``--scenario``, ``--controller``, estimator, IMU noise)."""
    g = parser.add_argument_group("quadrotor flight (with --scenario)")
    g.add_argument("--scenario", metavar="NAME", choices=list(SCENARIOS), default=None,
                   help="fly a scenario with the quadrotor: " + ", ".join(
                       f"{s.name} ({s.description})" for s in SCENARIOS.values()))
    g.add_argument("--controller", choices=CONTROLLERS, default="quaternion",
                   help="attitude controller: geometric quaternion/SO(3) PD, or the textbook "
                        "ZYX Euler-angle controller (fails in the flip) (default: quaternion)")
    g.add_argument("--estimator", choices=ESTIMATORS, default="mahony",
                   help="attitude estimator run from the IMU, compared with MuJoCo's attitude "
                        "every step (default: mahony)")
    g.add_argument("--estimator-aiding", choices=AIDING, default="none",
                   help="none: the estimator assumes the vehicle does not accelerate (plain "
                        "IMU); velocity: it is given the vehicle's acceleration from the "
                        "(true) velocity, as from GPS or motion capture (default: none)")
    g.add_argument("--fly-on-estimate", action="store_true",
                   help="close the loop on the estimated attitude and the gyro instead of "
                        "the true state")
    g.add_argument("--gyro-noise", type=float, metavar="RAD_S",
                   default=DEFAULTS["gyro_noise"],
                   help="gyro white noise, std per sample, rad/s (default: %(default)s)")
    g.add_argument("--accel-noise", type=float, metavar="M_S2",
                   default=DEFAULTS["accel_noise"],
                   help="accelerometer white noise, std per sample, m/s² "
                        "(default: %(default)s)")
    g.add_argument("--gyro-bias", type=float, nargs="+", metavar="RAD_S",
                   default=DEFAULTS["gyro_bias"],
                   help="constant gyro bias: one magnitude (random direction from the seed) or "
                        "x y z in the body frame, rad/s (default: 0.005)")
    g.add_argument("--accel-bias", type=float, nargs="+", metavar="M_S2",
                   default=DEFAULTS["accel_bias"],
                   help="constant accelerometer bias, like --gyro-bias, m/s² (default: 0)")
    g.add_argument("--euler-wrap", choices=("yaw", "all"), default="yaw",
                   help="Euler controller: wrap only the yaw error (textbook) or all three "
                        "(default: yaw)")
