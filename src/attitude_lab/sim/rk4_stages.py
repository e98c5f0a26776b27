"""Recompute the four stages of MuJoCo's RK4 step for chosen rows of a chunk.

For a row (the state before a step), :class:`RK4Stages` rebuilds the stage states as MuJoCo 4's
``mj_RungeKutta`` does: the tangent rates with the project's ``dexp⁻¹`` correction
(:mod:`attitude_lab.sim.rkmk4`), the state ``X[0] ⊕ h A_i k_i`` with MuJoCo's
``mj_integratePos``, and beside it the project's own stage orientation
``quat_integrate(q0, A_i k_i, h)``, compared with MuJoCo's (``stage_error_out``). It sets the
stage states on a second ``MjData`` and evaluates each with ``mj_forwardSkip(m, d,
mjSTAGE_NONE, 1)`` (``mj_forward`` without sensors, as ``mj_RungeKutta`` does; sensors do not
act on the dynamics). The stage ``qvel`` and ``qacc`` go into the chunk's
:class:`~attitude_lab.sim.capture.Truth`; :mod:`attitude_lab.checks.rk4` combines them into the
step with the project's math and compares it with MuJoCo's next ``qpos``/``qvel``. A wrong
quaternion update (a missing ½, a world-frame ω) builds the wrong stage orientations and
combines them wrongly; a wrong ``dexp⁻¹`` moves the stage states: each shows as a mismatch
with MuJoCo's own step.

Why MuJoCo's stage states and not the project's: with contacts, the ~1e-16 by which the
project's stage quaternions differ can switch a contact on or off, and the stage velocities
then differ by far more than rounding (MuJoCo's cube model: 1.5e-3 rad/s; 0.0 at MuJoCo's
stage states). Comparing the stage orientations themselves checks the same math without
that chaos.

Cost: four ``mj_forwardSkip``, three ``mj_integratePos`` and a few assignments per checked
row, in a Python loop; the project's quaternion work is vectorized over the chunk's rows.

Warm start: ``mj_step`` evaluates all four stages from the same ``qacc_warmstart`` (the
last step's final ``qacc``; ``mj_advance`` saves it). With contacts, limits or equalities the
constraint solver stops within its tolerance of the solution from wherever it starts, so the
stage accelerations depend on it: measured on MuJoCo's car model, 8.7e-10 in the predicted
``qvel`` from another warm start (1.7e-12 in the quaternion, over the check's tolerance),
1.4e-16 from the step's own. The harness keeps the warm start of every checked row
(``mjSTATE_FULLPHYSICS`` does not hold it and ``mujoco.rollout`` does not return it: the
rollout stops before each checked row) and :meth:`RK4Stages.evaluate` starts every stage
from it. Rows whose stages had active constraints are still flagged (``rk4_constrained``):
the report says how many of the compared steps had them.
"""

from __future__ import annotations

import mujoco
import numpy as np

from attitude_lab.sim.capture import JOINT_BALL, JOINT_FREE
from attitude_lab.sim.rkmk4 import RK4_A, RK4_C, dexp_inv, stage_rotation

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
_INPUT_SPEC = mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT


def rotational_dofs(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Quaternion qpos addresses (J,) and angular-velocity dof addresses (J,) of the free and
    ball joints of ``model`` (a free joint's quaternion is ``qpos[adr + 3 : adr + 7]``)."""
    qa, va = [], []
    for j in range(model.njnt):
        t = int(model.jnt_type[j])
        if t == JOINT_FREE:
            qa.append(int(model.jnt_qposadr[j]) + 3)
            va.append(int(model.jnt_dofadr[j]) + 3)
        elif t == JOINT_BALL:
            qa.append(int(model.jnt_qposadr[j]))
            va.append(int(model.jnt_dofadr[j]))
    return np.array(qa, dtype=np.int64), np.array(va, dtype=np.int64)


class RK4Stages:
    """The stage evaluator of one simulated model.

    Parameters
    ----------
    model : mujoco.MjModel
        The simulated model (its RK4 integrator and timestep).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        m = model
        self.h = float(m.opt.timestep)
        self.nq, self.nv, self.na = int(m.nq), int(m.nv), int(m.na)
        self.quat_adr, self.rot_dof = rotational_dofs(m)
        q4 = self.quat_adr[:, None] + np.arange(4)
        d3 = self.rot_dof[:, None] + np.arange(3)
        self._q4, self._d3 = q4, d3

    def evaluate(self, states: np.ndarray, ctrl: np.ndarray, inputs: np.ndarray | None,
                 qvel_out: np.ndarray, qacc_out: np.ndarray,
                 constrained_out: np.ndarray | None = None, *,
                 warmstart: np.ndarray | None = None,
                 stage_error_out: np.ndarray | None = None, nudge: bool = False) -> None:
        """The four stages of the step from each of ``M`` states.

        Parameters
        ----------
        states : (M, nstate) array
            ``mjSTATE_FULLPHYSICS`` rows (time, qpos, qvel, act, ...), the states before the
            steps.
        ctrl : (M, nu) array
            The controls of those steps.
        inputs : (n_input,) array or None
            ``mjSTATE_MOCAP_POS | mjSTATE_MOCAP_QUAT`` (constant over a run).
        qvel_out, qacc_out : (M, 4, nv) arrays
            Filled with ``qvel`` and ``qacc`` of stage 1..4 (stage 1: the state itself).
        constrained_out : (M,) bool array, optional
            True where a stage had active constraints (``nefc > 0``).
        warmstart : (M, nv) array, optional
            The ``qacc_warmstart`` each step started from; every stage of row ``r`` starts
            from ``warmstart[r]``, as in ``mj_step``. Without it (None) the stages start from
            whatever the evaluator's data holds, and rows with active constraints differ
            from MuJoCo's step by the solver's tolerance.
        stage_error_out : (M, J) array, optional
            Filled with the largest ``|q_project − q_mujoco|`` over stages 2..4 of every free
            and ball joint: the project's stage orientation ``quat_integrate(q0, a k, h)``
            against MuJoCo's own (``mj_integratePos``), from the same tangent rate ``k``.

        The stages are evaluated at MuJoCo's stage states (``mj_integratePos`` of the
        tangent rates built with the project's ``dexp⁻¹``), where ``mj_step`` evaluates
        them: with contacts, the ~1e-16 by which the project's stage quaternions differ can
        switch a contact on or off (MuJoCo's cube model: 1.5e-3 rad/s in the stage
        velocities from one such flip; 0.0 at MuJoCo's stage states). The project's stage
        orientations are compared with MuJoCo's instead (``stage_error_out``); a wrong
        ``dexp⁻¹`` still moves the stage states, a wrong ``quat_integrate`` both.

        ``nudge``: move every stage state of stages 2..4 up by one float64 step
        (``nextafter``) before evaluating it. The project's ``dexp⁻¹`` can differ from
        MuJoCo's in the last bit (one coordinate of one stage of MuJoCo's cube model), and
        where contacts make the dynamics that sensitive the step cannot be reproduced to
        rounding: the check compares a nudged pass with the plain one to find those rows.
        """
        m, d, h = self.model, self.data, self.h
        nq, nv, na = self.nq, self.nv, self.na
        M = states.shape[0]
        if M == 0:
            return
        if inputs is not None and inputs.size:
            mujoco.mj_setState(m, d, inputs, _INPUT_SPEC)
        t0 = states[:, 0]
        q0 = states[:, 1:1 + nq]
        v0 = states[:, 1 + nq:1 + nq + nv]
        act0 = states[:, 1 + nq + nv:1 + nq + nv + na]
        q0_rot = q0[:, self._q4]                       # (M, J, 4)
        acc = np.empty((M, nv))
        act_dot = np.empty((M, na))
        fwd, skip = mujoco.mj_forwardSkip, int(mujoco.mjtStage.mjSTAGE_NONE)
        set_state = mujoco.mj_setState
        d_qacc, d_act_dot, d_ctrl, d_ws = d.qacc, d.act_dot, d.ctrl, d.qacc_warmstart
        nu = ctrl.shape[1] if ctrl.ndim == 2 else 0
        constrained = np.zeros(M, dtype=bool)
        def evaluate(r: int) -> None:
            """mj_forward of row r's stage state (set in ``d`` by the caller); keep its
            accelerations, activation rates and whether constraints were active."""
            if nu:
                d_ctrl[:] = ctrl[r]
            if warmstart is not None:
                d_ws[:] = warmstart[r]
            fwd(m, d, skip, 1)
            acc[r] = d_qacc
            constrained[r] |= d.nefc > 0
            if na:
                act_dot[r] = d_act_dot

        # stage 1: the state of the step
        for r in range(M):
            set_state(m, d, states[r], _STATE_SPEC)
            evaluate(r)
        qvel_out[:, 0] = v0
        qacc_out[:, 0] = acc
        k = v0.copy()                                   # tangent rates k_1 = v_1
        qpos = np.empty((M, nq))
        d_qpos, d_qvel, d_act = d.qpos, d.qvel, d.act
        integrate_pos = mujoco.mj_integratePos
        J = self.quat_adr.size
        stage_err = np.zeros((M, J))
        for i in range(3):
            a = RK4_A[i]
            # stage state X[0] ⊕ h a k_i, as mj_RungeKutta builds it (mj_integratePos)
            dx = a * k
            for r in range(M):
                qpos[r] = q0[r]
                integrate_pos(m, qpos[r], dx[r], h)
            if nudge:
                np.nextafter(qpos, np.inf, out=qpos)
            theta = None
            if J:
                k_rot = k[:, self._d3]                  # (M, J, 3)
                # the project's stage orientation, against MuJoCo's
                dq = stage_rotation(q0_rot, k_rot, a, h) - qpos[:, self._q4]
                np.maximum(stage_err, np.sqrt(np.einsum("mji,mji->mj", dq, dq)),
                           out=stage_err)
                theta = h * (a * k_rot)
            qvel = v0 + h * (a * acc)
            act = act0 + h * (a * act_dot) if na else act0
            t = t0 + RK4_C[i] * h
            for r in range(M):
                set_state(m, d, states[r], _STATE_SPEC)
                d_qpos[:] = qpos[r]
                d_qvel[:] = qvel[r]
                if na:
                    d_act[:] = act[r]
                d.time = t[r]
                evaluate(r)
            qvel_out[:, i + 1] = qvel
            qacc_out[:, i + 1] = acc
            k = qvel.copy()
            if theta is not None:
                k[:, self._d3] = dexp_inv(theta, qvel[:, self._d3])
        if constrained_out is not None:
            constrained_out[:] = constrained
        if stage_error_out is not None:
            stage_error_out[:] = stage_err
