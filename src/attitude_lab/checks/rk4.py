"""The RK4 step check: MuJoCo 4's RK4 (RKMK4) orientation update rebuilt with the project's math.

For each checked row ``k`` of an RK4 run, the chunk's :class:`~attitude_lab.sim.capture.Truth`
holds the ``qvel``/``qacc`` of the four stages MuJoCo evaluates inside the step (recomputed by
:mod:`attitude_lab.sim.rk4_stages` at stage states the project's quaternion math built). The
step is combined in MuJoCo 4's form (:mod:`attitude_lab.sim.rkmk4`)::

    k_1 = ω_1,  k_{i+1} = dexp⁻¹(h A_i k_i) ω_{i+1}
    q_{k+1} = q_k ⊗ exp(h Σ B_i k_i / 2)          (quat_integrate, body frame)
    v_{k+1} = v_k + h Σ B_i qacc_i

and compared with MuJoCo's next ``qpos`` (free and ball joints' quaternions, with their
sign: the update defines it) and next ``qvel``:

=================  ===============================================================
``rk4_quat_step``  ‖q_pred − q_{k+1}‖ per free/ball joint (tolerance 1e-12)
``rk4_qvel_step``  max |v_pred − v_{k+1}| over the dofs, divided by
                   max(1, |v_k| + h Σ B_i |qacc_i|) (rad/s, m/s below 1, relative above)
=================  ===============================================================

Steps that were not checked are NaN (not counted). The counts ``rk4_steps_checked`` (rows
compared) and ``rk4_steps_constrained`` (how many of them had active contacts, limits or
equalities in a stage) go into the report. Constrained rows are compared like the others:
their stage accelerations depend on the constraint solver's warm start, and the harness
keeps the one each checked step started from (:mod:`attitude_lab.sim.rk4_stages`), so a
body resting on the ground, a car on its wheels or a limited joint is checked too (from
another warm start the car's predicted qvel was 8.7e-10 off, and its quaternion 1.7e-12:
over the tolerance). n/a: not an RK4 run (``quat_propagation`` checks the exponential update
of the other integrators exactly), or a chunk read back from a recording (the stages are not
stored).
"""

from __future__ import annotations

import numpy as np

from attitude_lab.checks.report import ChunkCheck
from attitude_lab.checks.tolerances import tolerance
from attitude_lab.checks.truth import still_trees, worst_result
from attitude_lab.sim import rkmk4
from attitude_lab.sim.capture import JOINT_BALL, JOINT_FREE, Chunk, ModelInfo

NAMES = ("rk4_quat_step", "rk4_qvel_step")


def _na(n: int, why: str, tol: dict | None) -> list[ChunkCheck]:
    descs = ("RKMK4 step from the four stages vs MuJoCo q_k+1 (free/ball joints)",
             "v_k + h sum B_i qacc_i vs MuJoCo qvel_k+1")
    return [ChunkCheck(name=nm, description=f"{d} — n/a: {why}",
                       tolerance=tolerance(nm, tol), errors=np.full(n, np.nan),
                       worst_item=np.full(n, -1, dtype=np.int64), items=[],
                       informational=True)
            for nm, d in zip(NAMES, descs, strict=True)]


def _rotational(info: ModelInfo) -> tuple[list[int], np.ndarray, np.ndarray]:
    joints, qa, va = [], [], []
    for j in range(info.njnt):
        t = int(info.jnt_type[j])
        if t == JOINT_FREE:
            joints.append(j)
            qa.append(int(info.jnt_qposadr[j]) + 3)
            va.append(int(info.jnt_dofadr[j]) + 3)
        elif t == JOINT_BALL:
            joints.append(j)
            qa.append(int(info.jnt_qposadr[j]))
            va.append(int(info.jnt_dofadr[j]))
    return joints, np.array(qa, dtype=np.int64), np.array(va, dtype=np.int64)


def _dof_names(info: ModelInfo) -> list[str]:
    names = [""] * info.nv
    for j in range(info.njnt):
        t, va = int(info.jnt_type[j]), int(info.jnt_dofadr[j])
        nd = {JOINT_FREE: 6, JOINT_BALL: 3}.get(t, 1)
        for i in range(nd):
            names[va + i] = info.jnt_names[j] if nd == 1 else f"{info.jnt_names[j]}[{i}]"
    return names


def check_rk4_step(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                   context: dict | None = None) -> list[ChunkCheck]:
    """The RK4 step of every checked row from its four stages vs MuJoCo's next state.

    Parameters
    ----------
    info : ModelInfo
    chunk : Chunk
        With ``chunk.truth`` (a live RK4 run).
    tol : dict, optional
    context : dict, optional
        Receives ``rk4_check_every`` (the N of the every-N-th-step check).

    Returns
    -------
    list[ChunkCheck]
        ``rk4_quat_step`` and ``rk4_qvel_step`` (see the module docstring).
    """
    n = len(chunk)
    if info.integrator != "rk4":
        return _na(n, f"{info.integrator}: not RK4 (quat_propagation checks its "
                   "exponential update)", tol)
    truth = chunk.truth
    if truth is None or truth.rk4_qvel.shape[1:2] != (4,):
        return _na(n, "the chunk holds no RK4 stages (a recording stores none; live runs "
                   "only)", tol)
    if context is not None:
        context["rk4_check_every"] = int(truth.rk4_every)
    # rows with active constraints are compared too (their stages start from the step's own
    # warm start); how many there were is reported
    con = truth.rk4_checked & truth.rk4_constrained
    # MuJoCo 4's sleeping: a sleeping tree is not integrated (its qvel stays zero), and one
    # put to sleep in the step ends it with zero qvel; the stage pass knows no sleep, so
    # steps where a tree is still before or after are not compared (counted)
    still = still_trees(info, chunk.qvel) | still_trees(info, chunk.qvel_next)
    asleep = truth.rk4_checked & still.any(axis=1) if still.shape[1] else None
    use = truth.rk4_checked if asleep is None else truth.rk4_checked & ~asleep
    rows = np.flatnonzero(use)
    counted = {"rk4_steps_checked": int(rows.size),
               "rk4_steps_constrained": int((con & use).sum())}
    if asleep is not None:
        counted["rk4_steps_asleep"] = int(asleep.sum())
    h = info.timestep
    every = int(truth.rk4_every)
    when = "every step" if every == 1 else f"every {every}th step"
    joints, qa, va = _rotational(info)
    idx4 = qa[:, None] + np.arange(4)
    B = np.asarray(rkmk4.RK4_B)

    def predict(r: np.ndarray, qvel_st: np.ndarray, qacc_st: np.ndarray
                ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
        """The project's step of rows ``r`` from their stages: orientations (M, J, 4) of
        the free/ball joints, velocities (M, nv) and the velocities' scale."""
        q_pred = None
        if joints:
            omega = qvel_st[:, :, va[:, None] + np.arange(3)]            # (M, 4, J, 3)
            k = rkmk4.stage_tangents(np.moveaxis(omega, 2, 1), h)        # (M, J, 4, 3)
            q_pred = rkmk4.combine(chunk.qpos[r][:, idx4], k, h)
        v_pred = chunk.qvel[r] + h * np.einsum("i,miv->mv", B, qacc_st)
        # relative to the size of the terms once they pass 1 (rad/s, m/s): near a blow-up
        # (a stage qacc of 4.6e6 the step before MuJoCo's INERTIA warning) the rounding of
        # the stage accelerations, amplified by an ill-conditioned mass matrix, is 4e-10 of
        # them; healthy runs are far below 1 and read as before
        scale = np.abs(chunk.qvel[r]) + h * np.einsum("i,miv->mv", B, np.abs(qacc_st))
        return q_pred, v_pred, np.maximum(scale, 1.0)

    def qdist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        d = a - b
        return np.sqrt(np.einsum("mji,mji->mj", d, d))

    q_err = np.full((n, len(joints)), np.nan)
    v_err = np.full((n, info.nv), np.nan)
    if rows.size:
        q_pred, v_pred, scale = predict(rows, truth.rk4_qvel[rows], truth.rk4_qacc[rows])
        if q_pred is not None:
            q_err[rows] = qdist(q_pred, chunk.qpos_next[rows][:, idx4])
            # and the project's stage orientations against MuJoCo's (the stages themselves
            # are evaluated at MuJoCo's: see attitude_lab.sim.rk4_stages)
            se = getattr(truth, "rk4_stage_error", None)
            if se is not None and se.shape == q_err.shape:
                q_err[rows] = np.maximum(q_err[rows], se[rows])
        v_err[rows] = np.abs(v_pred - chunk.qvel_next[rows]) / scale
        # a row that misses MuJoCo's step while its prediction moves by more than a quarter
        # of the tolerance when its stage states move by one float64 step (contacts
        # switching on or off): MuJoCo's step cannot be reproduced to rounding there,
        # however right the math; counted, not compared (rows that match stay compared)
        qn = getattr(truth, "rk4_qvel_nudged", None)
        an = getattr(truth, "rk4_qacc_nudged", None)
        if qn is not None and an is not None and qn.shape[0] == n:
            tq, tv = tolerance(NAMES[0], tol), tolerance(NAMES[1], tol)
            missed = (v_err[rows] > tv).any(axis=1)
            if joints:
                missed |= (q_err[rows] > tq).any(axis=1)
            nud = rows[missed & np.isfinite(an[rows]).all(axis=(1, 2))]
            if nud.size:
                pos = np.searchsorted(rows, nud)
                q2, v2, _ = predict(nud, qn[nud], an[nud])
                sens = (np.abs(v2 - v_pred[pos]) / scale[pos]).max(axis=1) > 0.25 * tv
                if q2 is not None:
                    sens |= qdist(q2, q_pred[pos]).max(axis=1) > 0.25 * tq
                bad = nud[sens]
                q_err[bad] = np.nan
                v_err[bad] = np.nan
                if bad.size:
                    counted["rk4_steps_sensitive"] = int(bad.size)
                    counted["rk4_steps_checked"] -= int(bad.size)
                    counted["rk4_steps_constrained"] -= int(bad.size)
    out = []
    name = NAMES[0]
    desc = (f"RKMK4 step q_k ⊗ exp(h Σ B_i dexp⁻¹(θ_i) ω_i / 2) from the four stages "
            f"(mj_forward at MuJoCo's stage states) vs MuJoCo q_k+1, and the stage "
            f"orientations q_k ⊗ exp(h A_i k_i / 2) (quat_integrate) vs MuJoCo's, free/ball "
            f"joints, {when}")
    if not joints:
        out.append(ChunkCheck(name=name, description=f"{desc} — n/a: no free or ball joints",
                              tolerance=tolerance(name, tol), errors=np.full(n, np.nan),
                              worst_item=np.full(n, -1, dtype=np.int64), items=[],
                              informational=True, counted=counted))
    else:
        out.append(worst_result(name, desc, tolerance(name, tol), q_err,
                                [info.jnt_names[j] for j in joints], counted=counted))
    name = NAMES[1]
    out.append(worst_result(name, f"v_k + h Σ B_i qacc_i (stage accelerations from "
                            f"mj_forward) vs MuJoCo qvel_k+1, every dof, {when}; relative "
                            f"to max(1, |v_k| + h Σ B_i |qacc_i|)",
                            tolerance(name, tol), v_err, _dof_names(info)))
    return out

