"""Control policies for :class:`attitude_lab.sim.harness.Simulation`.

The policy protocol
-------------------
A policy is any object with

- ``__call__(step: int, time: float, qpos, qvel, sensordata) -> ctrl``: called once per step
  with the state at the START of the step (after ``mj_step1``: kinematics and position/velocity
  sensors are current; acceleration sensors hold the previous step's values). ``qpos (nq,)``,
  ``qvel (nv,)``, ``sensordata (nsensordata,)`` are read-only views valid only during the
  call (copy what you keep). Returns ``ctrl (nu,)``; values outside ``ctrlrange`` are clamped by
  MuJoCo when the actuator is ``ctrllimited``.
- optionally ``reset(info: ModelInfo) -> None``: called once before the first step.

Open-loop policies (whose controls do not depend on the state) may also implement
``open_loop(start_step: int, n: int, dt: float) -> (n, nu) array``: the controls of steps
``start_step .. start_step + n - 1``. The harness then simulates whole chunks with
``mujoco.rollout`` at C speed instead of calling ``__call__`` every step. The two methods must
agree (``open_loop(k, 1, dt)[0] == policy(k, k * dt, ...)`` for a run starting at time 0).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from attitude_lab.sim.capture import ModelInfo


@runtime_checkable
class Policy(Protocol):
    """A controller: state at the start of a step -> controls for that step."""

    def __call__(self, step: int, time: float, qpos: np.ndarray, qvel: np.ndarray,
                 sensordata: np.ndarray) -> np.ndarray: ...


def is_open_loop(policy: Any) -> bool:
    """True if ``policy`` provides ``open_loop(start_step, n, dt)`` (chunked controls)."""
    return callable(getattr(policy, "open_loop", None))


class ConstantPolicy:
    """The same controls every step.

    Parameters
    ----------
    ctrl : (nu,) array_like
    """

    def __init__(self, ctrl: Any) -> None:
        self.ctrl = np.array(ctrl, dtype=np.float64).reshape(-1)
        self._nu: int | None = None

    def reset(self, info: ModelInfo) -> None:
        if self.ctrl.shape != (info.nu,):
            raise ValueError(f"ConstantPolicy has {self.ctrl.size} controls; the model "
                             f"{info.name!r} has nu = {info.nu}")

    def __call__(self, step, time, qpos, qvel, sensordata) -> np.ndarray:
        return self.ctrl

    def open_loop(self, start_step: int, n: int, dt: float) -> np.ndarray:
        return np.broadcast_to(self.ctrl, (n, self.ctrl.size))


class ZeroPolicy(ConstantPolicy):
    """All controls zero (no actuation)."""

    def __init__(self) -> None:
        super().__init__(np.zeros(0))

    def reset(self, info: ModelInfo) -> None:
        self.ctrl = np.zeros(info.nu)


class KeyframePolicy(ConstantPolicy):
    """Hold a keyframe's controls (``key_ctrl``), e.g. the quadrotor's ``hover``.

    Parameters
    ----------
    model : mujoco.MjModel
    keyframe : str or int
        Keyframe name or index.
    """

    def __init__(self, model: Any, keyframe: str | int) -> None:
        if isinstance(keyframe, str):
            names = [model.key(i).name for i in range(model.nkey)]
            if keyframe not in names:
                raise ValueError(f"no keyframe {keyframe!r}; the model has {names}")
            keyframe = names.index(keyframe)
        super().__init__(np.array(model.key_ctrl[keyframe], dtype=np.float64))
        self.keyframe = keyframe


class RandomPolicy:
    """Smooth random controls within ``ctrlrange``, reproducible from a seed.

    Controls are piecewise-cubic (smoothstep) interpolations between knots drawn uniformly in
    each actuator's range every ``period`` seconds of simulated time (step × dt); unlimited
    actuators use
    ``[-unlimited_scale, unlimited_scale]``. The sequence depends only on ``seed``, the step
    index and ``dt`` — not on how the run is chunked.

    Parameters
    ----------
    seed : int
    period : float
        Seconds between knots.
    unlimited_scale : float
        Half-range used for actuators without ``ctrlrange``.
    """

    def __init__(self, seed: int = 0, *, period: float = 0.05,
                 unlimited_scale: float = 1.0) -> None:
        if not period > 0:
            raise ValueError(f"period must be positive, got {period}")
        self.seed = int(seed)
        self.period = float(period)
        self.unlimited_scale = float(unlimited_scale)
        self._lo = self._hi = np.zeros(0)
        self._knots = np.zeros((0, 0))
        self._rng = np.random.default_rng(self.seed)
        self._dt = 0.0

    def reset(self, info: ModelInfo) -> None:
        r = np.asarray(info.ctrl_range, dtype=np.float64).reshape(info.nu, 2)
        lo, hi = r[:, 0].copy(), r[:, 1].copy()
        bad = ~(np.isfinite(lo) & np.isfinite(hi) & (hi > lo))
        lo[bad], hi[bad] = -self.unlimited_scale, self.unlimited_scale
        self._lo, self._hi = lo, hi
        self._rng = np.random.default_rng(self.seed)
        self._knots = np.zeros((0, info.nu))
        self._dt = float(info.timestep)

    def _ensure(self, n_knots: int) -> None:
        have = self._knots.shape[0]
        if n_knots > have:
            more = max(n_knots - have, 64)
            new = self._lo + (self._hi - self._lo) * self._rng.random((more, self._lo.size))
            self._knots = np.concatenate([self._knots, new])

    def _at(self, t: np.ndarray) -> np.ndarray:
        s = np.maximum(t, 0.0) / self.period
        i = np.floor(s).astype(np.int64)
        self._ensure(int(i.max(initial=0)) + 2)
        f = (s - i)[:, None]
        f = f * f * (3.0 - 2.0 * f)   # smoothstep: continuous controls, zero slope at knots
        return self._knots[i] * (1.0 - f) + self._knots[i + 1] * f

    def open_loop(self, start_step: int, n: int, dt: float) -> np.ndarray:
        t = (start_step + np.arange(n)) * dt
        return self._at(t)

    def __call__(self, step, time, qpos, qvel, sensordata) -> np.ndarray:
        # by step index (not data.time), so that it matches open_loop() exactly
        return self._at(np.array([step * self._dt]))[0]


class SequencePolicy:
    """Replay a precomputed control sequence ``(n, nu)``; holds the last row afterwards."""

    def __init__(self, ctrl: Any) -> None:
        self.ctrl = np.atleast_2d(np.asarray(ctrl, dtype=np.float64))

    def open_loop(self, start_step: int, n: int, dt: float) -> np.ndarray:
        idx = np.minimum(start_step + np.arange(n), self.ctrl.shape[0] - 1)
        return self.ctrl[idx]

    def __call__(self, step, time, qpos, qvel, sensordata) -> np.ndarray:
        return self.ctrl[min(step, self.ctrl.shape[0] - 1)]
