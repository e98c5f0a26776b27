"""Step a MuJoCo model and capture every body's and site's pose at every step, in chunks.

The model description (:class:`~attitude_lab.sim.capture.ModelInfo`) is read by
:mod:`attitude_lab.sim.model_info`; the capture copy is built by
:mod:`attitude_lab.sim.capture_copy`; this module steps it.

How the capture works
---------------------
The harness compiles a *capture copy* of the model: the same MJCF (from its
:class:`mujoco.MjSpec`) plus frame sensors appended after the user's sensors — ``framepos``
and ``framequat`` of every body (``objtype="xbody"``, the body frame, not the inertial frame),
``framexaxis/yaxis/zaxis`` of the world frame relative to every body (the rows of ``xmat``)
and ``framepos`` + the same rows for every site. Those sensors copy
MuJoCo's own ``xpos``, ``xquat``, ``xmat``, ``site_xpos`` and ``site_xmat`` bit for bit
(except the sign of zero matrix entries: ``-0.0 + 0.0`` is ``+0.0``, see
:func:`~attitude_lab.sim.capture.as_frame_sensor_rows`), so one ``sensordata`` row holds
the whole kinematic state. The user's sensors keep their
columns (``sensordata[:, :nsensordata]``); the physics is identical (sensors do not act on
the dynamics, and the options of the simulated model are copied onto the capture copy; the
compiled arrays are compared).

- Open-loop policies (``open_loop`` method, see :mod:`attitude_lab.sim.policies`): whole
  chunks are simulated with :func:`mujoco.rollout.rollout` in one worker thread per run
  (it releases the GIL), up to ``n_buffers - 2`` chunks ahead of the chunk the caller
  checks, so that neither thread waits for the other when one chunk takes longer.
- Feedback policies: a Python loop ``mj_step1`` → ``policy(...)`` → ``mj_step2`` (RK4:
  ``mj_forward`` → policy → ``mj_step``, since the split step falls back to Euler).

Timing (the MuJoCo trap): ``rollout`` returns in state row ``k`` the state AFTER step ``k``
while sensor row ``k`` was computed inside that step from the state BEFORE it. The harness
keeps the initial state in row 0 of its state buffer, so ``Chunk`` row ``k`` pairs
``qpos[k]`` with the ``xpos/xquat/xmat/site_*/sensordata`` computed from that very
``qpos[k]`` (see :mod:`attitude_lab.sim.capture`). ``tests/test_harness.py`` verifies this
against ``mj_kinematics``.

State: rows hold ``mjSTATE_FULLPHYSICS`` (time, qpos, qvel, act, ...). A keyframe's
``mocap_pos/mocap_quat`` are not part of it; the harness passes them to every step itself.
Neither is the constraint solver's warm start (``qacc_warmstart``): each chunk starts from
the one the last chunk ended with, as one ``mj_step`` loop does (rollout would start from
zero), and an RK4 run keeps the warm start of every step its RK4 step check evaluates, by
stopping the rollout before it (:meth:`Simulation._rollout`). A run whose check runs on
every few steps (fewer than ``THREAD_MIN_RK4_EVERY``) simulates on the calling thread.

Buffers: chunks are views into a small ring of preallocated buffers (``n_buffers``, default
4): of MuJoCo's output rows themselves (the state and sensor rows rollout wrote; only the
momentum/energy arrays of :class:`~attitude_lab.sim.capture.Truth` are copied), so memory is
bounded by the chunk size, not the run length; and a chunk of a model with large rows is
cut so that one buffer holds at most :data:`BUFFER_BYTES` (64 MiB: 4096 steps of the
bundled models take 5-14 MB, MuJoCo's 100_humanoids gets 72 rows under RK4). A yielded
chunk stays valid until two further chunks have been requested (one with
``n_buffers=2``); :func:`copy_chunk` it to keep it. A run closed early (a ``break``,
Ctrl-C) leaves ``data`` at the end of the last chunk handed out, so that the next run goes
on from there.
:func:`attitude_lab.pipeline.execute` asks for a ramped run (:func:`chunk_plan`): a small
first chunk, so that the checks start early.

Divergence: MuJoCo's auto-reset is disabled in the simulated copy, so a blow-up shows as
NaN/Inf instead of a silent reset. The first bad step (non-finite state or a MuJoCo warning)
ends the run: the valid rows before it are yielded, then :class:`SimulationDiverged` is
raised naming the step and time.
"""

from __future__ import annotations

import copy
import itertools
import threading
from collections.abc import Iterator
from dataclasses import fields
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from attitude_lab.errors import ModelError, SimulationDiverged, UsageError
from attitude_lab.math.sampling import random_quat
from attitude_lab.settings import DEFAULT_RK4_CHECK_EVERY
from attitude_lab.sim import models
from attitude_lab.sim.capture import Chunk, Truth
from attitude_lab.sim.capture_copy import build_capture_copy
from attitude_lab.sim.model_info import INTEGRATORS, extract_model_info
from attitude_lab.sim.policies import ConstantPolicy, is_open_loop
from attitude_lab.sim.rk4_stages import RK4Stages, rotational_dofs

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Inputs that are not part of FULLPHYSICS but that a keyframe sets: passed to rollout with
# the controls (constant over the run) and set before the Python loop.
_INPUT_SPEC = mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
_CONTROL_SPEC = mujoco.mjtState.mjSTATE_CTRL | _INPUT_SPEC

# Scales of random initial velocities for ``random_state=True`` (validate): large enough to
# exercise every joint, small enough that a sensible model does not blow up in a few seconds.
RANDOM_ANGULAR_VELOCITY = 2.0   # rad/s, standard deviation per angular dof
RANDOM_LINEAR_VELOCITY = 0.5    # m/s, standard deviation per linear dof
RANDOM_SLIDE_RANGE = 0.1        # m, half-range of random slide positions when unlimited


#: Most bytes one buffer of the ring may hold (its chunk size is cut to fit; the ring holds
#: ``n_buffers`` of them). 4096 steps of the bundled models take 5-14 MB.
BUFFER_BYTES = 64 << 20
#: ... but a chunk keeps at least this many rows.
MIN_CHUNK_ROWS = 16

#: A ramped run (:meth:`Simulation.run` with ``ramp=True``) starts with a chunk of this
#: fraction of the chunk size and doubles it up to the chunk size.
RAMP_DIVISOR = 8
#: ... but never with fewer than this many steps.
RAMP_MIN_STEPS = 64


def chunk_plan(start: int, n_steps: int, size: int, ramp: bool = False
               ) -> Iterator[tuple[int, int]]:
    """``(first step, steps)`` of each chunk of a run of ``n_steps`` steps from ``start``.

    Chunks of ``size`` steps, the last one shorter. With ``ramp`` (what
    :func:`attitude_lab.pipeline.execute` uses) the first chunks are smaller, ``size //
    RAMP_DIVISOR`` doubling up to ``size`` (512, 1024, 2048 for 4096): the simulation of
    chunk k + 1 overlaps the checks of chunk k, and nothing overlaps the first chunk's
    simulation, which the checking thread waits for (~8 ms of a 100,000-step free-body
    run at 4096, ~1 ms at 512). Lazy: any length. The physics does not depend on the
    chunking: each rollout continues from the exact state and from the constraint
    solver's warm start, so a chunked run is MuJoCo's own ``mj_step`` loop, bit for bit,
    with contacts, limits and equalities too.
    """
    s, end = start, start + n_steps
    k = max(RAMP_MIN_STEPS, size // RAMP_DIVISOR) if ramp else size
    while k < size and end - s > 2 * k:
        yield s, k
        s, k = s + k, 2 * k
    while s < end:
        yield s, min(size, end - s)
        s += size


def copy_chunk(chunk: Chunk) -> Chunk:
    """A chunk whose arrays own their memory (chunks from :meth:`Simulation.run` are views),
    with its :class:`~attitude_lab.sim.capture.Truth` (if any)."""
    out = Chunk(**{f.name: np.array(getattr(chunk, f.name)) for f in fields(Chunk)})
    if chunk.truth is not None:
        out.truth = chunk.truth.rows(slice(None))
    return out


def _steps_kept(n: int) -> str:
    """``"the 18 steps before it were kept and checked"`` (one step: singular; none: said)."""
    if n == 0:
        return "no step before it was simulated"
    if n == 1:
        return "the 1 step before it was kept and checked"
    return f"the {n} steps before it were kept and checked"


def _mujoco_text(e: BaseException) -> str:
    """MuJoCo's message of an error, on one line."""
    return " ".join(str(e).split()) or type(e).__name__


class _Ahead:
    """The chunks of one run, simulated in one worker thread up to ``depth`` chunks ahead of
    the caller (``mujoco.rollout`` releases the GIL), or on the calling thread on request.

    ``work(start, n, state)`` simulates one chunk from ``state`` and returns ``(buf, start,
    n, warnings, bad)``; the next chunk starts from ``buf.state[n]``. The worker stops after
    a chunk that warned or went bad, and after an error, which :meth:`get` re-raises in
    order. Chunk ``m`` is simulated only once the caller has asked for chunk ``m - depth``,
    so a slot of the ring is never written while the caller may still read it.

    Waiting uses a :class:`threading.Condition`, not ``Thread.join``: a join interrupted by
    Ctrl-C can leave the thread looking finished while it is still inside ``rollout``, and
    if the interpreter then shuts down the thread dies inside MuJoCo's C++ frames (a
    segfault). :meth:`close` always waits for the worker to leave MuJoCo, also after an
    interrupted wait. Not a daemon, for the same reason.
    """

    def __init__(self, work: Any, plan: Iterator[tuple[int, int]], state: np.ndarray,
                 depth: int, threaded: bool = True) -> None:
        self._work, self._plan, self._state = work, plan, state
        self._cv = threading.Condition()
        self._items: list[Any] = []
        self._allowed = int(depth)   # chunks the worker may start (grows with each get)
        self._stop = False
        self._finished = not threaded
        self._threaded = threaded
        if threaded:
            self._t = threading.Thread(target=self._main, daemon=False)
            self._t.start()

    def _produce(self, s: int, n: int) -> tuple[Any, bool]:
        """One chunk; whether the run may go on after it."""
        item = self._work(s, n, self._state)
        buf, _, n, warnings, bad = item
        if bad is not None or warnings.any():
            return item, False
        self._state = buf.state[n]
        return item, True

    def _main(self) -> None:
        try:
            for k, (s, n) in enumerate(self._plan):
                with self._cv:
                    while not self._stop and k >= self._allowed:
                        self._cv.wait()
                    if self._stop:
                        return
                try:
                    item, go_on = self._produce(s, n)
                except BaseException as e:  # re-raised in get()
                    item, go_on = e, False
                with self._cv:
                    self._items.append(item)
                    self._cv.notify_all()
                if not go_on:
                    return
        finally:
            with self._cv:
                self._finished = True
                self._cv.notify_all()

    def get(self) -> Any:
        """The next chunk's ``(buf, start, n, warnings, bad)``, or None after the last."""
        if not self._threaded:
            if self._stop:
                return None
            nxt = next(self._plan, None)
            if nxt is None:
                return None
            item, go_on = self._produce(*nxt)
            self._stop = not go_on
            return item
        with self._cv:
            self._allowed += 1
            self._cv.notify_all()
            while not self._items and not self._finished:
                self._cv.wait()
            if not self._items:
                return None
            item = self._items.pop(0)
        if isinstance(item, BaseException):
            raise item
        return item

    def close(self) -> None:
        """Stop the worker and wait until it has left MuJoCo (idempotent)."""
        with self._cv:
            self._stop = True
            self._cv.notify_all()
            while not self._finished:
                self._cv.wait()


class _Buffers:
    """One slot of the ring: MuJoCo's output (state rows 0..n, row 0 = initial; sensors;
    controls), which the chunk's fields view, and the arrays of its :class:`Truth`."""

    def __init__(self, chunk_size: int, nstate: int, nsens: int, model: mujoco.MjModel,
                 rk4: bool = False) -> None:
        c, nv, nb = chunk_size, model.nv, model.nbody
        self.state = np.empty((c + 1, nstate))
        self.sens = np.empty((c, max(nsens, 1)))
        self.ctrl = np.zeros((c, model.nu))
        # rollout's control rows: [ctrl | mocap_pos | mocap_quat]
        ncontrol = mujoco.mj_stateSize(model, _CONTROL_SPEC)
        self.control = self.ctrl if ncontrol == model.nu else np.zeros((c, ncontrol))
        self.step = np.empty(c, dtype=np.int64)
        # the constraint solver's warm start (qacc_warmstart) before the chunk's first step
        self.warmstart = np.zeros(nv)
        # MuJoCo's own answers (Truth): body 0 has no sensors (NaN momentum, zero velocity)
        self.subtree_angmom = np.full((c, nb, 3), np.nan)
        self.body_linvel, self.body_angvel = np.zeros((c, nb, 3)), np.zeros((c, nb, 3))
        self.energy = np.empty((c, 2))
        ns4 = 4 if rk4 else 0
        self.rk4_qvel, self.rk4_qacc = np.empty((c, ns4, nv)), np.empty((c, ns4, nv))
        self.rk4_checked = np.zeros(c, dtype=bool)
        # the warm start each checked row's step started from (RK4 runs): the stages are
        # evaluated from it, as mj_step evaluates them
        self.rk4_warmstart = np.zeros((c, nv if rk4 else 0))
        self.rk4_constrained = np.zeros(c, dtype=bool)
        nj = rotational_dofs(model)[0].size if rk4 else 0
        self.rk4_stage_error = np.full((c, nj), np.nan)
        self.rk4_qvel_nudged = np.full((c, ns4, nv), np.nan)
        self.rk4_qacc_nudged = np.full((c, ns4, nv), np.nan)

    def nbytes(self) -> int:
        """Bytes of all its arrays."""
        return sum(v.nbytes for v in vars(self).values() if isinstance(v, np.ndarray))

class Simulation:
    """A model, its initial state and its policy, stepped and captured in chunks.

    Parameters
    ----------
    model : mujoco.MjModel
        The model (not modified: the simulation works on a copy, ``.model``).
    name : str
        Model name for reports.
    integrator : str, optional
        One of :data:`INTEGRATORS` (``"euler"``, ``"rk4"``, ``"implicit"``,
        ``"implicitfast"``, ``"discrete"``); default: the model's.
    timestep : float, optional
        Seconds, > 0; default: the model's.
    keyframe : str or int, optional
        Initial state (``qpos``, ``qvel``, ``ctrl``, ``time`` ...) from this keyframe;
        default: the model's reference configuration at rest.
    random_state : bool
        Randomise the initial state (after the keyframe, if any): hinge/slide joints uniform
        in their range (hinges in (-π, π] when unlimited), uniformly random quaternions for
        free and ball joints (within a ball joint's cone limit), normal random velocities.
    seed : int
        Seed of the random initial state (policies take their own seed).
    policy : object, optional
        See :mod:`attitude_lab.sim.policies`. Default: hold the initial controls (the
        keyframe's ``ctrl``, else zeros).
    chunk_size : int
        Steps per chunk (rows per buffer), at most: a model whose rows are large gets fewer,
        so that each buffer holds at most :data:`BUFFER_BYTES` (but never fewer than
        :data:`MIN_CHUNK_ROWS` rows); the attribute holds the size used.
    n_buffers : int
        Buffers in the ring (>= 2): the worker simulates ``d = max(1, n_buffers - 2)``
        chunks ahead, and a yielded chunk stays valid until ``n_buffers - d`` more chunks
        have been requested (two with the default 4).

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The simulated model (with the chosen integrator/timestep) and its state; ``data``
        holds the current state between calls to :meth:`run`.
    info : ModelInfo
    step : int
        Steps simulated so far.
    mode : str
        ``"rollout"`` (open-loop policy, C-speed chunks) or ``"loop"`` (per-step policy).
    """

    #: RK4 runs whose step check runs on every fewer steps than this simulate each chunk on
    #: the calling thread (see :meth:`_start_rollout`).
    THREAD_MIN_RK4_EVERY = 8

    def __init__(self, model: mujoco.MjModel, *, name: str, integrator: str | None = None,
                 timestep: float | None = None, keyframe: str | int | None = None,
                 random_state: bool = False, seed: int = 0, policy: Any = None,
                 chunk_size: int = 4096, n_buffers: int = 4,
                 rk4_check_every: int = DEFAULT_RK4_CHECK_EVERY) -> None:
        spec = models.spec_for(model)
        self.model = copy.copy(model)
        m = self.model
        if integrator is not None:
            key = str(integrator).lower()
            if key not in INTEGRATORS:
                raise UsageError(f"unknown integrator {integrator!r}; expected one of "
                                 f"{', '.join(INTEGRATORS)}")
            m.opt.integrator = INTEGRATORS[key]
        if timestep is not None:
            ts = float(timestep)
            if not (np.isfinite(ts) and ts > 0):
                raise UsageError(f"timestep must be a positive number of seconds, got "
                                 f"{timestep!r}")
            m.opt.timestep = ts
        if int(chunk_size) < 1 or int(n_buffers) < 2:
            raise ValueError("chunk_size must be >= 1 and n_buffers >= 2")
        # A blow-up must show as NaN (reported), not as MuJoCo silently resetting the state.
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        models.check_movable(m, name)
        self.name = name
        self.info = extract_model_info(m, name, spec=spec)
        self.seed = int(seed)
        self.chunk_size = int(chunk_size)
        self.n_buffers = int(n_buffers)
        #: chunks simulated ahead of the one being checked; a yielded chunk stays valid
        #: until ``n_buffers - _depth`` further chunks have been requested
        self._depth = max(1, self.n_buffers - 2)
        self.data = mujoco.MjData(m)
        self.keyframe = self._resolve_keyframe(keyframe)
        self.random_state = bool(random_state)
        try:
            self._set_initial_state()
        except mujoco.FatalError as e:   # e.g. flex elasticity under an implicit integrator
            integ = {v: k for k, v in INTEGRATORS.items()}.get(self.model.opt.integrator,
                                                                str(self.model.opt.integrator))
            raise ModelError(f"{name}: MuJoCo cannot simulate this model with the {integ} "
                             f"integrator: {_mujoco_text(e)}") from None
        self.policy = policy if policy is not None else ConstantPolicy(self.data.ctrl.copy())
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            reset(self.info)
        self.step = 0
        self._nstate = mujoco.mj_stateSize(m, _STATE_SPEC)
        self._nus = int(m.nsensordata)
        self._build_capture(spec)
        self.mode = "rollout" if is_open_loop(self.policy) else "loop"
        rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        if isinstance(rk4_check_every, bool) or int(rk4_check_every) < 1:
            raise UsageError(f"rk4_check_every must be a whole number >= 1, got "
                             f"{rk4_check_every!r}")
        #: RK4 runs: the stage pass runs on steps ``step % rk4_check_every == 0`` (0: off).
        self.rk4_check_every = int(rk4_check_every) if rk4 else 0
        self._rk4 = RK4Stages(m) if rk4 else None
        # a buffer holds at most BUFFER_BYTES: a model with thousands of bodies (MuJoCo's
        # 100_humanoids: 0.9 MB a row under RK4) gets fewer rows per chunk, not a ring of
        # gigabytes (14.5 GB at 4096 rows)
        row = _Buffers(1, self._nstate, int(self._cm.nsensordata), m, rk4).nbytes()
        self.chunk_size = min(self.chunk_size, max(MIN_CHUNK_ROWS, BUFFER_BYTES // row))
        self._ring = [_Buffers(self.chunk_size, self._nstate, int(self._cm.nsensordata),
                               m, rk4) for _ in range(self.n_buffers)]
        # rollout runs without its shape checks (_rollout): the buffers must be its shapes
        b0 = self._ring[0]
        if b0.sens.shape[1] != self._cm.nsensordata or b0.state.shape[1] != \
                mujoco.mj_stateSize(self._cm, _STATE_SPEC):
            raise RuntimeError("capture buffers do not match the capture model")
        self._slot = 0

    @property
    def buffer_bytes(self) -> int:
        """Bytes of one buffer of the ring (:data:`BUFFER_BYTES` at most, unless
        :data:`MIN_CHUNK_ROWS` rows take more); the ring holds ``n_buffers`` of them."""
        return self._ring[0].nbytes()

    def set_policy(self, policy: Any) -> None:
        """Replace the policy before :meth:`run` (calls its ``reset(info)``, re-picks
        ``mode``)."""
        self.policy = policy if policy is not None else ConstantPolicy(self.data.ctrl.copy())
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            reset(self.info)
        self.mode = "rollout" if is_open_loop(self.policy) else "loop"

    # ------------------------------------------------------------------ setup
    def _resolve_keyframe(self, keyframe: str | int | None) -> int | None:
        if keyframe is None:
            return None
        names = self.info.keyframes
        if isinstance(keyframe, int | np.integer) and not isinstance(keyframe, bool):
            if 0 <= int(keyframe) < len(names):
                return int(keyframe)
        elif str(keyframe) in names:
            return names.index(str(keyframe))
        have = ", ".join(names) if names else "none"
        raise UsageError(f"unknown keyframe {keyframe!r} for model {self.name!r} "
                         f"(keyframes: {have})")

    def _set_initial_state(self) -> None:
        m, d = self.model, self.data
        if self.keyframe is None:
            mujoco.mj_resetData(m, d)
        else:
            mujoco.mj_resetDataKeyframe(m, d, self.keyframe)
        if self.random_state:
            randomize_state(m, d, np.random.default_rng(self.seed))
        mujoco.mj_forward(m, d)

    def _build_capture(self, spec: mujoco.MjSpec | None) -> None:
        """Compile the capture copy (frame sensors of every body and site)."""
        cc = build_capture_copy(self.model, spec, self.name)
        self._cm, self._cd = cc.model, cc.data
        # one rollout object for the run's calls (mujoco.rollout.rollout makes one per call;
        # an RK4 run calls it before every checked row): ~3 us a call instead of ~18
        self._roll = mj_rollout.Rollout(nthread=0)
        self._models, self._datas = [self._cm], [self._cd]
        self._sl_xpos, self._sl_xquat, self._sl_xmat = cc.xpos, cc.xquat, cc.xmat
        self._sl_spos, self._sl_smat = cc.site_xpos, cc.site_xmat
        self._sl_angmom, self._sl_linvel = cc.subtree_angmom, cc.body_linvel
        self._sl_angvel, self._sl_energy = cc.body_angvel, cc.energy

    # ------------------------------------------------------------------ stepping
    def initial_state(self) -> np.ndarray:
        """The current full physics state (``mjSTATE_FULLPHYSICS``) of ``data``."""
        st = np.empty(self._nstate)
        mujoco.mj_getState(self.model, self.data, st, _STATE_SPEC)
        return st

    def _inputs(self) -> np.ndarray:
        """mocap_pos/mocap_quat of ``data`` (set by the keyframe), as an _INPUT_SPEC vector."""
        v = np.empty(mujoco.mj_stateSize(self.model, _INPUT_SPEC))
        mujoco.mj_getState(self.model, self.data, v, _INPUT_SPEC)
        return v

    def _controls(self, buf: _Buffers, start: int, n: int) -> None:
        nu = self.model.nu
        if nu:
            c = np.asarray(self.policy.open_loop(start, n, self.model.opt.timestep),
                           dtype=np.float64)
            if c.shape != (n, nu):
                raise ValueError(f"policy.open_loop returned shape {c.shape}, expected "
                                 f"({n}, {nu})")
            buf.ctrl[:n] = c
        if buf.control is not buf.ctrl:
            buf.control[:n, :nu] = buf.ctrl[:n]
            buf.control[:n, nu:] = self._input_vec

    def _rk4_rows(self, start: int, n: int) -> np.ndarray:
        """Rows of a chunk whose step the RK4 step check evaluates (none outside RK4)."""
        if self._rk4 is None:
            return np.zeros(0, dtype=np.int64)
        every = self.rk4_check_every
        first = (-start) % every
        return np.arange(first, n, every, dtype=np.int64)

    def _rollout(self, buf: _Buffers, start: int, n: int) -> np.ndarray:
        """Simulate the chunk's ``n`` steps with ``mujoco.rollout``; return MuJoCo's warning
        counts.

        The warm start goes on from the last chunk, as in one ``mj_step`` loop: without
        it, rollout starts every call from zero, and a model with contacts, limits or
        equalities leaves MuJoCo's own trajectory at the first chunk boundary (1e-11 in
        qpos within a few hundred steps, growing), which would then depend on the chunking.
        In an RK4 run the rollout stops before every row the RK4 step check evaluates, to
        keep the warm start that step starts from (``rollout`` returns states, not warm
        starts; the stages' constraint forces depend on it). One rollout object serves all
        calls, without re-checking the buffers' shapes: ~3 µs a stop alone (measured, RK4
        free body: 5.2 µs a step whole, 5.2 every 100th step, 8.3 every step).
        """
        cd = self._cd
        cd.warning.number[:] = 0
        stops = self._rk4_rows(start, n)
        bounds = np.union1d(stops, [0, n]).astype(np.int64)
        ws = buf.warmstart
        ctrl = buf.control if buf.control.shape[1] else None
        for a, b in itertools.pairwise(bounds.tolist()):
            if self._rk4 is not None and a < n:
                buf.rk4_warmstart[a] = ws
            # shapes as rollout wants them, from the buffers sized for this model: (1, nstate)
            # (1, nv), (1, steps, ncontrol), (1, steps, nstate), (1, steps, nsensordata)
            self._roll.rollout(
                self._models, self._datas, buf.state[a:a + 1],
                None if ctrl is None else ctrl[None, a:b], control_spec=_CONTROL_SPEC,
                skip_checks=True, nstep=b - a, initial_warmstart=ws[None],
                state=buf.state[None, a + 1:b + 1], sensordata=buf.sens[None, a:b])
            if cd.warning.number.any():
                # as one rollout does after a warning: the rows left hold the last state
                buf.state[b + 1:n + 1] = buf.state[b]
                buf.sens[b:n] = buf.sens[b - 1]
                break
            ws = cd.qacc_warmstart.copy()
        return cd.warning.number.copy()

    def _loop(self, buf: _Buffers, start: int, n: int, policy: Any,
              ctrl_given: bool = False) -> int:
        """Step ``n`` times in Python from ``buf.state[0]``; return the rows completed
        before the first step that raised a MuJoCo warning (``n`` if none)."""
        cm, cd = self._cm, self._cd
        mujoco.mj_setState(cm, cd, buf.state[0], _STATE_SPEC)
        mujoco.mj_setState(cm, cd, self._input_vec, _INPUT_SPEC)
        cd.qacc_warmstart[:] = buf.warmstart     # a replay of a rollout starts where it did
        cd.warning.number[:] = 0
        nus = self._nus
        qpos, qvel = cd.qpos, cd.qvel
        sens_user = cd.sensordata[:nus]
        sens, st, ctrl = buf.sens, buf.state, buf.ctrl
        warn = cd.warning.number
        rk4 = cm.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        dt_step = mujoco.mj_step
        stops = set(self._rk4_rows(start, n).tolist())
        ws_rows, d_ws = buf.rk4_warmstart, cd.qacc_warmstart
        step1, step2, fwd, get = mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_forward, \
            mujoco.mj_getState
        for k in range(n):
            if k in stops:
                ws_rows[k] = d_ws
            if rk4:
                fwd(cm, cd)
            else:
                step1(cm, cd)
            if cm.nu:
                if ctrl_given:
                    cd.ctrl[:] = ctrl[k]
                else:
                    cd.ctrl[:] = policy(start + k, cd.time, qpos, qvel, sens_user)
                    ctrl[k] = cd.ctrl
            if rk4:
                dt_step(cm, cd)
            else:
                step2(cm, cd)
            sens[k] = cd.sensordata
            get(cm, cd, st[k + 1], _STATE_SPEC)
            if warn.any():
                return k
        return n

    def _chunk(self, buf: _Buffers, start: int, n: int) -> Chunk:
        """The Chunk of the slot's first ``n`` rows, with its Truth.

        The pose, state and sensor fields are views into MuJoCo's output rows (``state``,
        ``sens``), not copies: measured, a copy into contiguous fields costs the checking
        thread more than the checks save by reading contiguous arrays (they take strided
        per-body and per-site slices anyway)."""
        nq, nv, nb, ns = self.model.nq, self.model.nv, self.model.nbody, self.model.nsite
        st, sens = buf.state, buf.sens
        buf.step[:n] = np.arange(start, start + n)
        chunk = Chunk(step=buf.step[:n], time=st[:n, 0], qpos=st[:n, 1:1 + nq],
                      qvel=st[:n, 1 + nq:1 + nq + nv], ctrl=buf.ctrl[:n],
                      sensordata=sens[:n, :self._nus],
                      xpos=sens[:n, self._sl_xpos].reshape(n, nb, 3),
                      xquat=sens[:n, self._sl_xquat].reshape(n, nb, 4),
                      xmat=sens[:n, self._sl_xmat].reshape(n, nb, 3, 3),
                      site_xpos=sens[:n, self._sl_spos].reshape(n, ns, 3),
                      site_xmat=sens[:n, self._sl_smat].reshape(n, ns, 3, 3),
                      qpos_next=st[1:n + 1, 1:1 + nq],
                      qvel_next=st[1:n + 1, 1 + nq:1 + nq + nv])
        chunk.truth = self._truth(buf, start, n)
        return chunk

    def _truth(self, buf: _Buffers, start: int, n: int) -> Truth:
        """MuJoCo's momentum, energy and (RK4) stage data of the chunk's rows."""
        nb, sens = self.model.nbody, buf.sens
        if nb > 1:
            buf.subtree_angmom[:n, 1:] = sens[:n, self._sl_angmom].reshape(n, nb - 1, 3)
            buf.body_linvel[:n, 1:] = sens[:n, self._sl_linvel].reshape(n, nb - 1, 3)
            buf.body_angvel[:n, 1:] = sens[:n, self._sl_angvel].reshape(n, nb - 1, 3)
        buf.energy[:n] = sens[:n, self._sl_energy]
        every = self.rk4_check_every
        checked = buf.rk4_checked[:n]
        constrained = buf.rk4_constrained[:n]
        constrained[:] = False
        if self._rk4 is not None:
            rows = self._rk4_rows(start, n)
            checked[:] = False
            checked[rows] = True
            buf.rk4_qvel[:n] = np.nan
            buf.rk4_qacc[:n] = np.nan
            buf.rk4_stage_error[:n] = np.nan
            buf.rk4_qvel_nudged[:n] = np.nan
            buf.rk4_qacc_nudged[:n] = np.nan
            if rows.size:
                qv = np.empty((rows.size, 4, self.model.nv))
                qa = np.empty_like(qv)
                con = np.empty(rows.size, dtype=bool)
                se = np.empty((rows.size, buf.rk4_stage_error.shape[1]))
                self._rk4.evaluate(buf.state[rows], buf.ctrl[rows], self._input_vec, qv, qa,
                                   con, warmstart=buf.rk4_warmstart[rows],
                                   stage_error_out=se)
                constrained[rows] = con
                buf.rk4_qvel[rows] = qv
                buf.rk4_qacc[rows] = qa
                buf.rk4_stage_error[rows] = se
                # rows with active constraints once more, from stage states one float64
                # step away: where contacts make the step that sensitive, it cannot be
                # reproduced to rounding (see checks.rk4)
                crow = rows[con]
                if crow.size:
                    qv2 = np.empty((crow.size, 4, self.model.nv))
                    qa2 = np.empty_like(qv2)
                    self._rk4.evaluate(buf.state[crow], buf.ctrl[crow], self._input_vec, qv2,
                                       qa2, warmstart=buf.rk4_warmstart[crow], nudge=True)
                    buf.rk4_qvel_nudged[crow] = qv2
                    buf.rk4_qacc_nudged[crow] = qa2
        else:
            checked[:] = False
        return Truth(subtree_angmom=buf.subtree_angmom[:n], body_linvel=buf.body_linvel[:n],
                     body_angvel=buf.body_angvel[:n], energy=buf.energy[:n],
                     rk4_qvel=buf.rk4_qvel[:n], rk4_qacc=buf.rk4_qacc[:n],
                     rk4_checked=checked, rk4_constrained=constrained, rk4_every=every,
                     rk4_stage_error=buf.rk4_stage_error[:n],
                     rk4_qvel_nudged=buf.rk4_qvel_nudged[:n],
                     rk4_qacc_nudged=buf.rk4_qacc_nudged[:n])

    def _first_bad(self, buf: _Buffers, n: int) -> int | None:
        """Index of the first row whose step produced a bad state: not finite, or a
        ``qpos``/``qvel`` beyond ``mujoco.mjMAXVAL`` (1e10, the bound MuJoCo's own
        ``mj_checkPos``/``mj_checkVel`` warn at, at the start of the next step). That step
        is the blow-up itself: its result is finite but rounding noise (a qvel of 6e22 from
        1.8e3), so nothing can be compared there. The sensors are functions of the state;
        MuJoCo's warnings catch the rest."""
        rows = buf.state[1:n + 1]
        pv = rows[:, 1:1 + self.model.nq + self.model.nv]
        # the common case: two passes, no per-row work (NaN fails the bound test too)
        if np.isfinite(rows).all() and np.abs(pv).max(initial=0.0) <= mujoco.mjMAXVAL:
            return None
        ok = np.isfinite(rows).all(axis=1) & (np.abs(pv) <= mujoco.mjMAXVAL).all(axis=1)
        return int(np.argmax(~ok))

    def _fatal(self, step: int, start: np.ndarray, e: BaseException) -> SimulationDiverged:
        """A MuJoCo error (``mujoco.FatalError``) in the chunk from ``step`` (whose first
        state is ``start``): the run ends there like a divergence, with the chunks before it
        kept, and the simulation stays at that state."""
        t = float(start[0])
        self.step = step
        self._sync(start)
        return SimulationDiverged(
            f"simulation of {self.name!r} stopped in the chunk from step {step}: MuJoCo error: "
            f"{_mujoco_text(e)}; {_steps_kept(step)}",
            step=step, time=t)

    def _warning_text(self, counts: np.ndarray) -> str:
        names = [w.name for w in sorted(
            (getattr(mujoco.mjtWarning, a) for a in dir(mujoco.mjtWarning)
             if a.startswith("mjWARN_")), key=lambda w: int(w.value))]
        hit = [names[i][len("mjWARN_"):] for i in np.flatnonzero(counts) if i < len(names)]
        return ", ".join(hit)

    def _diverged(self, buf: _Buffers, start: int, j: int, why: str) -> SimulationDiverged:
        t = float(buf.state[j, 0])
        step = start + j
        return SimulationDiverged(
            f"simulation of {self.name!r} diverged at step {step} (t = {t:.6g} s): {why}; "
            f"{_steps_kept(step)} (try a smaller timestep "
            "or another integrator)", step=step, time=t)

    def run(self, n_steps: int, *, ramp: bool = False) -> Iterator[Chunk]:
        """Simulate ``n_steps`` steps from the current state, yielding :class:`Chunk` s.

        Chunks have ``chunk_size`` steps (the last one fewer); ``ramp=True`` makes the
        first ones smaller, so that simulating and checking overlap sooner
        (:func:`chunk_plan`; rollout mode only, where they overlap at all).

        Raises
        ------
        UsageError
            ``n_steps`` < 1.
        SimulationDiverged
            After yielding the rows before the first step with a non-finite state or a
            MuJoCo warning.
        """
        n_steps = int(n_steps)
        if n_steps < 1:
            raise UsageError(f"number of steps must be positive, got {n_steps}")
        plan = chunk_plan(self.step, n_steps, self.chunk_size,
                          ramp and self.mode == "rollout")
        state = self.initial_state()
        self._input_vec = self._inputs()
        ahead = None
        if self.mode == "rollout":
            # the rollout stops before nearly every row when the RK4 check runs every few
            # steps: in a thread, its thousands of returns fight the checking thread's
            # stage pass for the GIL (measured: twice the CPU of running it here)
            threaded = self._rk4 is None or self.rk4_check_every >= self.THREAD_MIN_RK4_EVERY
            ahead = _Ahead(self._simulate, plan, state, self._depth, threaded)
        # MuJoCo prints warnings itself; collect them into our one message instead
        messages: list[str] = []
        old_handler = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(messages.append)
        try:
            while True:
                if ahead is not None:
                    try:
                        item = ahead.get()
                    except mujoco.FatalError as e:
                        raise self._fatal(self.step, state, e) from None
                    if item is None:
                        break
                    buf, s, n, warnings, bad = item
                    if bad is None and warnings.any():
                        # locate the step that warned: replay the chunk step by step
                        # (bit-identical to the rollout), on the capture data the worker
                        # has left
                        ahead.close()
                        bad = min(self._loop(buf, s, n, None, ctrl_given=True), n - 1)
                else:
                    here = next(plan, None)
                    if here is None:
                        break
                    buf, s, n = self._take(*here, state)
                    try:
                        done = self._loop(buf, s, n, self.policy)
                    except mujoco.FatalError as e:
                        raise self._fatal(s, state, e) from None
                    warnings = self._cd.warning.number.copy()
                    bad = self._first_bad(buf, n)
                    if done < n:
                        bad = done if bad is None else min(bad, done)
                if bad is not None:
                    why = []
                    if not np.isfinite(buf.state[bad + 1]).all():
                        why.append("the state became NaN/Inf")
                    elif np.abs(buf.state[bad + 1, 1:1 + self.model.nq + self.model.nv]
                                ).max(initial=0.0) > mujoco.mjMAXVAL:
                        why.append(f"qpos/qvel exceeded MuJoCo's bound of "
                                   f"{mujoco.mjMAXVAL:g} (mjMAXVAL)")
                    if warnings.any():
                        text = f" ({messages[0].strip()})" if messages else ""
                        why.append(f"MuJoCo warning {self._warning_text(warnings)}{text}")
                    err = self._diverged(buf, s, bad, " and ".join(why) or "bad state")
                    self.step = s + bad
                    state = buf.state[bad].copy()
                    self._sync(state)
                    if bad > 0:
                        yield self._chunk(buf, s, bad)
                    raise err
                try:
                    chunk = self._chunk(buf, s, n)
                except mujoco.FatalError as e:   # the RK4 stage pass
                    raise self._fatal(s, state, e) from None
                self.step = s + n
                state = buf.state[n].copy()
                yield chunk
            self._sync(state)
        except (GeneratorExit, KeyboardInterrupt):
            # closed early (a caller's break, Ctrl-C): the data stays at the last chunk
            # handed out, so that a later run goes on from it, at the step it is counted as
            # (self.data is not the worker's: the worker is stopped in `finally`)
            self._sync(state)
            raise
        finally:
            if ahead is not None:
                ahead.close()   # never leave a thread writing into our buffers
            mujoco.set_mju_user_warning(old_handler)

    def _take(self, start: int, n: int, state: np.ndarray) -> tuple[_Buffers, int, int]:
        buf = self._ring[self._slot]
        self._slot = (self._slot + 1) % self.n_buffers
        buf.state[0] = state
        # the previous chunk (rollout or loop) has finished: its last step left the warm
        # start of this chunk's first step in the capture data
        buf.warmstart[:] = self._cd.qacc_warmstart
        return buf, start, n

    def _simulate(self, start: int, n: int, state: np.ndarray
                  ) -> tuple[_Buffers, int, int, np.ndarray, int | None]:
        """Simulate one chunk from ``state`` into the next slot (the worker's job, see
        :class:`_Ahead`): its controls, the rollout, the scan for a bad state."""
        buf, s, n = self._take(start, n, state)
        self._controls(buf, s, n)
        warnings = self._rollout(buf, s, n)
        return buf, s, n, warnings, self._first_bad(buf, n)

    def _sync(self, state: np.ndarray) -> None:
        """Put ``state`` into ``self.data`` (and recompute its derived quantities)."""
        mujoco.mj_setState(self.model, self.data, state, _STATE_SPEC)
        mujoco.mj_forward(self.model, self.data)


def randomize_state(model: mujoco.MjModel, data: mujoco.MjData,
                    rng: np.random.Generator) -> None:
    """Random joint positions and velocities (see :class:`Simulation` ``random_state``)."""
    J = mujoco.mjtJoint
    for j in range(model.njnt):
        qa, va = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        t = int(model.jnt_type[j])
        limited = bool(model.jnt_limited[j])
        lo, hi = model.jnt_range[j]
        if t == J.mjJNT_FREE:
            data.qpos[qa + 3:qa + 7] = random_quat(rng)
            data.qvel[va:va + 3] = rng.normal(scale=RANDOM_LINEAR_VELOCITY, size=3)
            data.qvel[va + 3:va + 6] = rng.normal(scale=RANDOM_ANGULAR_VELOCITY, size=3)
        elif t == J.mjJNT_BALL:
            if limited and hi > 0:
                axis = rng.normal(size=3)
                axis /= np.linalg.norm(axis)
                ang = rng.uniform(0, 0.9 * hi)
                data.qpos[qa:qa + 4] = np.r_[np.cos(ang / 2), np.sin(ang / 2) * axis]
            else:
                data.qpos[qa:qa + 4] = random_quat(rng)
            data.qvel[va:va + 3] = rng.normal(scale=RANDOM_ANGULAR_VELOCITY, size=3)
        elif t == J.mjJNT_HINGE:
            data.qpos[qa] = rng.uniform(lo, hi) if limited else rng.uniform(-np.pi, np.pi)
            data.qvel[va] = rng.normal(scale=RANDOM_ANGULAR_VELOCITY)
        else:
            data.qpos[qa] = (rng.uniform(lo, hi) if limited else
                             model.qpos0[qa] + rng.uniform(-RANDOM_SLIDE_RANGE,
                                                           RANDOM_SLIDE_RANGE))
            data.qvel[va] = rng.normal(scale=RANDOM_LINEAR_VELOCITY)
