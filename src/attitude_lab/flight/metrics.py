"""Metrics of a flight: what judges it, computed from the steps flown.

Every scenario's metrics function takes the flight's facts (:class:`FlightFacts`: the plan
and its anchoring) and ``data``, a dict of the flown steps' samples (rows in step order):

- ``time`` (n,), ``step`` (n,) and MuJoCo's truth of the vehicle: ``p`` (n, 3) position,
  ``q`` (n, 4) ``q_world_body``, ``w`` (n, 3) body angular velocity;
- ``ref`` (n, N_COLS): the anchored reference rows (:mod:`attitude_lab.flight.references`);
- every series of the flight (``estimate/error_deg`` ... see
  :data:`attitude_lab.flight.series.SERIES_COLUMNS`), (n, k).

It returns ``{name: value}`` (floats, ints, bools). :func:`step_response` is the classic
rise/overshoot/settling measure, public for tests and labs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

import attitude_lab as al
from attitude_lab.flight.references import (
    C_MODE,
    C_P,
    C_Q,
    C_V,
    C_YAW,
    C_YAW_RATE,
    MODE_ATTITUDE,
    Plan,
)


class FlightFacts(Protocol):
    """What a scenario's metrics know of the flight besides the samples."""

    plan: Plan            # the reference as built (relative to the start) and its events
    dt: float             # timestep, s
    yaw0: float           # the start heading, rad (the reference is anchored to it)
    q_hover: np.ndarray   # (4,) level at the start heading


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


def estimator_metrics(d: dict[str, np.ndarray]) -> dict[str, Any]:
    """The estimator's error against MuJoCo's attitude: max, RMS and final, degrees."""
    e = d["estimate/error_deg"][:, 0]
    tilt = d["estimate/tilt_error_deg"][:, 0]
    out: dict[str, Any] = {}
    out.update(_stats("estimator_error", e, "deg"))
    out.update(_stats("estimator_tilt_error", tilt, "deg"))
    if np.isfinite(e).any():
        out["estimator_error_final_deg"] = float(e[np.isfinite(e)][-1])
    return out


def hover_metrics(run: FlightFacts, d: dict[str, np.ndarray]) -> dict[str, Any]:
    """Hover: position and attitude error against the start pose, and the 1 cm / 0.5° verdict."""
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


def attitude_step_metrics(run: FlightFacts, d: dict[str, np.ndarray]) -> dict[str, Any]:
    """Attitude steps: rise time, overshoot, 2 % settling, final and initial error of the
    first edge on each axis (ZYX angles of MuJoCo's attitude), and the tracking error."""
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


def yaw_spin_metrics(run: FlightFacts, d: dict[str, np.ndarray]) -> dict[str, Any]:
    """Yaw spin: heading and yaw-rate tracking, revolutions, position error, largest tilt."""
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


def figure_eight_metrics(run: FlightFacts, d: dict[str, np.ndarray]) -> dict[str, Any]:
    """Figure eight: position tracking error (whole path, cruise, final), reference speed."""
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


def flip_metrics(run: FlightFacts, d: dict[str, np.ndarray]) -> dict[str, Any]:
    """Flips: tracking during the manoeuvre, rotation flown, height loss, recovery error and
    time, closeness to gimbal lock (pitch), roll wraps, and whether each flip completed."""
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


# ------------------------------------------------------------------------------ objectives
@dataclass(frozen=True)
class Objective:
    """What a scenario must achieve, as a bound on one of its metrics.

    Attributes
    ----------
    metric : str
        The metric's name (a key of the scenario's metrics).
    low, high : float, optional
        The metric must be >= ``low`` and <= ``high`` (either may be None).
    required : bool, optional
        For a boolean metric: the value it must have.
    absolute : bool
        Compare ``abs(value)`` (a rotation flown in either direction).
    unit : str
        For the message.
    """

    metric: str
    low: float | None = None
    high: float | None = None
    required: bool | None = None
    absolute: bool = False
    unit: str = ""

    def bound_text(self) -> str:
        """The bound as text: ``<= 5 deg``, ``in [315, 405] deg``, ``True``; ``|x|`` bounds
        start with ``abs``."""
        u = f" {self.unit}" if self.unit else ""
        a = "abs " if self.absolute else ""
        if self.required is not None:
            return str(self.required)
        if self.low is not None and self.high is not None:
            return f"{a}in [{self.low:g}, {self.high:g}]{u}"
        if self.high is not None:
            return f"{a}<= {self.high:g}{u}"
        return f"{a}>= {self.low:g}{u}"

    def judge(self, metrics: dict[str, Any]) -> dict[str, Any]:
        """This objective against ``metrics``.

        Returns
        -------
        dict
            ``metric``, ``value`` (None when not measured: the flight never got there, or
            NaN), ``bound`` (text), ``passed``, ``excess`` (how far outside the bound, in
            the metric's unit; 0 when passed, None for booleans or unmeasured values) and
            ``unit``.
        """
        v = metrics.get(self.metric)
        out: dict[str, Any] = {"metric": self.metric, "bound": self.bound_text(),
                               "unit": self.unit, "value": None, "passed": False,
                               "excess": None}
        if self.required is not None:
            if isinstance(v, bool | np.bool_):
                out["value"] = bool(v)
                out["passed"] = bool(v) == self.required
            return out
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return out                       # not measured: fails, with no number
        x = abs(float(v)) if self.absolute else float(v)
        out["value"] = float(v)
        below = (self.low - x) if self.low is not None else -math.inf
        above = (x - self.high) if self.high is not None else -math.inf
        out["excess"] = max(0.0, below, above)
        out["passed"] = out["excess"] == 0.0
        return out


def judge_objectives(objectives: tuple[Objective, ...], metrics: dict[str, Any]
                     ) -> list[dict[str, Any]]:
    """Every objective of a scenario judged on its metrics (:meth:`Objective.judge`); a
    missed one also carries ``text``, its :func:`objective_failure_text` (what the CLI
    prints and the recording's event says)."""
    out = [o.judge(metrics) for o in objectives]
    for r in out:
        if not r["passed"]:
            r["text"] = objective_failure_text(r)
    return out


def objective_failure_text(result: dict[str, Any]) -> str:
    """One failed objective in words: ``flip_pitch_recovery_error_deg = 44 deg, bound
    <= 5 deg (37.2 deg over)``."""
    u = f" {result['unit']}" if result.get("unit") else ""
    v = result.get("value")
    if v is None:
        return f"{result['metric']} not measured (bound {result['bound']})"
    if isinstance(v, bool):
        return f"{result['metric']} = {v} (required {result['bound']})"
    return (f"{result['metric']} = {v:.4g}{u}, bound {result['bound']} "
            f"({result['excess']:.3g}{u} outside)")
