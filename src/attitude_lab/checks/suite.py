"""The per-step checks (issue 3, a–e): attitude-lab's math against MuJoCo, chunk by chunk.

Each check is a pure function ``check(info, chunk, tol, context) -> list[ChunkCheck]``,
vectorized over the chunk's steps and the model's bodies/sites/joints (no per-step loop).
:func:`run_all` runs them all; it is what the pipeline runs on every chunk and what the
recorder re-runs on recorded data.

=========================  ==============================================================
check name                 what is compared
=========================  ==============================================================
matrix_from_quat           (a) ``matrix_from_quat(xquat)`` vs MuJoCo ``xmat``
quat_from_matrix           (a) ``quat_from_matrix(xmat)`` vs ``±xquat``
fk_body_pos, fk_body_rot   (b) forward kinematics from ``qpos`` vs ``xpos``/``xquat``/``xmat``
fk_site_pos, fk_site_rot   (b) ``T_world_body @ T_body_site`` vs ``site_xpos``/``site_xmat``
quat_propagation           (c) ``quat_integrate(q_k, ω_{k+1}, dt)`` vs MuJoCo's ``q_{k+1}``
euler_zyx_roundtrip        (d) rotation -> ZYX Euler angles -> rotation, away from lock
euler_zyx_near_lock        (d) the same at steps near gimbal lock (counted, not failed)
angular_momentum_drift     (e) torque-free body: world-frame L(t) vs L(0), relative
kinetic_energy_drift       (e) torque-free body: E(t) vs E(0), relative
rk4_quat_step              RK4: the RKMK4 step from the four stages vs MuJoCo's q_{k+1}
rk4_qvel_step              RK4: ``v_k + h Σ B_i qacc_i`` vs MuJoCo's qvel_{k+1}
subtree_angmom             every subtree's L from rotated inertias vs ``subtree_angmom``
kinetic_energy             ½ m v² + ½ ωᵀ I ω (+ armature) vs MuJoCo ``energy[1]``
potential_energy           −m g·c + joint springs vs MuJoCo ``energy[0]``
=========================  ==============================================================

The last five (:mod:`attitude_lab.checks.rk4`, :mod:`attitude_lab.checks.truth`) compare with
MuJoCo quantities that only a live run captures (``Chunk.truth``); on a chunk read back from
a recording they are n/a (:data:`LIVE_ONLY_CHECKS`).

The math is called through the ``attitude_lab`` module object (``al.matrix_from_quat``), so a
test can substitute a wrong function (transposed matrix, (x, y, z, w) order, world-frame ω,
a missing ½) and see the corresponding check fail at the right step. A math function that
raises makes its check fail at every step of the chunk (the error message goes into the
description) instead of crashing the run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

import attitude_lab as al
from attitude_lab.checks import rk4, truth
from attitude_lab.checks.kinematics import forward_kinematics, site_errors
from attitude_lab.checks.report import ChunkCheck, worst_per_step
from attitude_lab.checks.tolerances import (
    DRIFT_FIRST_ORDER_TOL,
    GIMBAL_NEAR_RAD,
    PROPAGATION_RK4_TOL,
    tolerance,
)
from attitude_lab.sim.capture import JOINT_BALL, JOINT_FREE, Chunk, ModelInfo

#: Integrators whose orientation update is a single exponential with the new velocity:
#: ``qpos_{k+1} = mj_integratePos(qpos_k, qvel_{k+1}, h)``. MuJoCo 4's ``discrete`` (its
#: constraint solve and implicit velocity update merged into one) keeps that position rule:
#: tests/test_checks.py shows it on MuJoCo's own steps, so a change there fails loudly.
EXPONENTIAL_INTEGRATORS = ("euler", "implicit", "implicitfast", "discrete")


# ------------------------------------------------------------------------- error measures
def quat_error(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Distance up to sign, ``min(‖q − q_ref‖, ‖q + q_ref‖)`` (Euclidean), (..., 4) -> (...).

    For unit quaternions ≈ half the rotation angle between them (radians)."""
    d_minus = q - q_ref
    d_plus = np.add(q, q_ref)
    return np.sqrt(np.minimum(np.einsum("...i,...i->...", d_minus, d_minus),
                              np.einsum("...i,...i->...", d_plus, d_plus)))


def matrix_error(R: np.ndarray, R_ref: np.ndarray) -> np.ndarray:
    """Frobenius norm of the difference of (..., 3, 3) matrices -> (...)."""
    d = np.subtract(R, R_ref)
    return np.sqrt(np.einsum("...ij,...ij->...", d, d))


def _norm3(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis of (..., 3) (cheaper than np.linalg.norm)."""
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def _result(name: str, description: str, tol: float, err: np.ndarray, items: list[str],
            unit: str = "", **kw: Any) -> ChunkCheck:
    worst, idx = worst_per_step(np.asarray(err, dtype=np.float64).reshape(err.shape[0], -1))
    return ChunkCheck(name=name, description=description, tolerance=tol, errors=worst,
                      worst_item=idx, items=items, unit=unit, **kw)


def _not_applicable(name: str, description: str, tol: float, n: int,
                    why: str, unit: str = "") -> ChunkCheck:
    return ChunkCheck(name=name, description=f"{description} — n/a: {why}", tolerance=tol,
                      errors=np.full(n, np.nan), worst_item=np.full(n, -1, dtype=np.int64),
                      items=[], unit=unit, informational=True)


def _body_items(info: ModelInfo) -> list[str]:
    return list(info.body_names[1:])


# ------------------------------------------------------------------------- (a)
def check_quat_matrix(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                      context: dict | None = None) -> list[ChunkCheck]:
    """(a) ``matrix_from_quat(xquat)`` vs ``xmat``; ``quat_from_matrix(xmat)`` vs ``±xquat``.

    Over every body but the world, every step of the chunk.
    """
    xquat, xmat = chunk.xquat[:, 1:], chunk.xmat[:, 1:]
    items = _body_items(info)
    R = al.matrix_from_quat(xquat)
    q = al.quat_from_matrix(xmat)
    return [
        _result("matrix_from_quat", "matrix_from_quat(xquat) vs MuJoCo xmat, Frobenius norm",
                tolerance("matrix_from_quat", tol), matrix_error(R, xmat), items),
        _result("quat_from_matrix", "quat_from_matrix(xmat) vs MuJoCo ±xquat, "
                "Euclidean norm", tolerance("quat_from_matrix", tol), quat_error(q, xquat), items),
    ]


# ------------------------------------------------------------------------- (b)
def check_forward_kinematics(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                             context: dict | None = None) -> list[ChunkCheck]:
    """(b) Forward kinematics of the whole tree from ``qpos`` vs MuJoCo's body and site poses.

    ``fk_body_rot`` is the worse of the quaternion (up to sign) and rotation-matrix
    differences; positions are Euclidean distances in metres.
    """
    # mocap bodies' poses are inputs (data.mocap_pos/quat), not functions of qpos
    p_body, q_body = forward_kinematics(info, chunk.qpos, mocap_xpos=chunk.xpos,
                                        mocap_xquat=chunk.xquat)
    items = _body_items(info)
    pos_err = _norm3(p_body[:, 1:] - chunk.xpos[:, 1:])
    # the quaternion is compared; check (a) ties MuJoCo's xmat to its xquat every step
    rot_err = quat_error(q_body[:, 1:], chunk.xquat[:, 1:])
    out = [
        _result("fk_body_pos", "forward kinematics from qpos vs MuJoCo xpos (every body)",
                tolerance("fk_body_pos", tol), pos_err, items, "m"),
        _result("fk_body_rot", "forward kinematics from qpos vs MuJoCo ±xquat (every body), "
                "Euclidean norm", tolerance("fk_body_rot", tol), rot_err, items),
    ]
    n = len(chunk)
    if info.nsite == 0:
        out += [_not_applicable("fk_site_pos", "T_world_body @ T_body_site vs site_xpos",
                                tolerance("fk_site_pos", tol), n, "the model has no sites",
                                "m"),
                _not_applicable("fk_site_rot", "T_world_body @ T_body_site vs site_xmat",
                                tolerance("fk_site_rot", tol), n, "the model has no sites")]
        return out
    site_pos_err, site_rot_err = site_errors(info, p_body, q_body, chunk.site_xpos,
                                             chunk.site_xmat)
    sitems = list(info.site_names)
    out += [
        _result("fk_site_pos", "T_world_body @ T_body_site vs MuJoCo site_xpos (every site)",
                tolerance("fk_site_pos", tol), site_pos_err, sitems, "m"),
        _result("fk_site_rot", "T_world_body @ T_body_site vs MuJoCo site_xmat (every site), "
                "Frobenius norm", tolerance("fk_site_rot", tol), site_rot_err, sitems),
    ]
    return out


# ------------------------------------------------------------------------- (c)
def _rotational_joints(info: ModelInfo) -> list[tuple[int, int, int]]:
    """(joint, quaternion qpos address, angular-velocity dof address) of free/ball joints."""
    out = []
    for j in range(info.njnt):
        t = int(info.jnt_type[j])
        if t == JOINT_FREE:
            out.append((j, int(info.jnt_qposadr[j]) + 3, int(info.jnt_dofadr[j]) + 3))
        elif t == JOINT_BALL:
            out.append((j, int(info.jnt_qposadr[j]), int(info.jnt_dofadr[j])))
    return out


def check_propagation(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                      context: dict | None = None) -> list[ChunkCheck]:
    """(c) ``quat_integrate(q_k, ω_body_{k+1}, dt)`` vs MuJoCo's ``q_{k+1}``, free/ball joints.

    MuJoCo's Euler, implicit, implicitfast and discrete integrators update positions with the
    NEW velocity: ``q_{k+1} = q_k ⊗ exp(ω_{k+1} dt / 2)`` (body-frame ω). RK4 (RKMK4 in MuJoCo 4)
    uses stage velocities the chunk does not hold: it is compared with the exponential of the
    mean of ω_k and ω_{k+1} and reported as informational (see ``PROPAGATION_RK4_TOL``).
    """
    n = len(chunk)
    name, desc = "quat_propagation", "quat_integrate(q_k, omega_body_k+1, dt) vs MuJoCo q_k+1"
    joints = _rotational_joints(info)
    if not joints:
        return [_not_applicable(name, desc, tolerance(name, tol), n,
                                "no free or ball joints")]
    qa = np.array([j[1] for j in joints])
    va = np.array([j[2] for j in joints])
    idx4 = qa[:, None] + np.arange(4)
    idx3 = va[:, None] + np.arange(3)
    q_k = chunk.qpos[:, idx4]              # (n, J, 4)
    q_next = chunk.qpos_next[:, idx4]
    omega_next = chunk.qvel_next[:, idx3]  # (n, J, 3) body frame
    items = [info.jnt_names[j[0]] for j in joints]
    if info.integrator in EXPONENTIAL_INTEGRATORS:
        q_pred = al.quat_integrate(q_k, omega_next, info.timestep, frame="body")
        return [_result(name, desc, tolerance(name, tol), quat_error(q_pred, q_next), items)]
    omega_mean = 0.5 * (chunk.qvel[:, idx3] + omega_next)
    q_pred = al.quat_integrate(q_k, omega_mean, info.timestep, frame="body")
    t = tol.get(name, PROPAGATION_RK4_TOL) if tol else PROPAGATION_RK4_TOL
    why = ("MuJoCo 4's Lie-group Runge-Kutta (RKMK4) uses stage velocities the chunk does "
           "not hold" if info.integrator == "rk4" else
           f"the {info.integrator!r} integrator is not a single exponential update")
    return [_result(name, f"{desc} — {info.integrator}: {why}; compared with exp of the mean "
                    "of omega_k and omega_k+1, mismatch expected, informational", t,
                    quat_error(q_pred, q_next), items, informational=True)]


# ------------------------------------------------------------------------- (d)
def check_euler_roundtrip(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                          context: dict | None = None) -> list[ChunkCheck]:
    """(d) ZYX (intrinsic: yaw, pitch, roll) Euler round trip of every body's orientation.

    ``xquat -> euler_from_quat -> quat_from_euler`` against ``±xquat`` (MuJoCo's xquat, which
    check (a) ties to its xmat; ``euler_from_matrix``/``matrix_from_euler`` are the same
    decomposition and are tested in the math's own tests). Body-steps whose pitch is within
    ``GIMBAL_NEAR_RAD`` of ±π/2 (or that the math flags as locked) are counted
    (``gimbal_lock_steps``, ``step_flags["gimbal_lock"]``) and reported separately as
    ``euler_zyx_near_lock`` (informational), not failed.
    """
    xquat = chunk.xquat[:, 1:]
    items = _body_items(info)
    angles, lock = al.euler_from_quat(xquat, "zyx", intrinsic=True, return_lock=True)
    q_back = al.quat_from_euler(angles, "zyx", intrinsic=True)
    err = quat_error(q_back, xquat)
    near = (np.abs(np.abs(angles[..., 1]) - np.pi / 2) < GIMBAL_NEAR_RAD) | lock
    step_lock = near.any(axis=1) if near.shape[1] else np.zeros(len(chunk), dtype=bool)
    counted = {"gimbal_lock_steps": int(step_lock.sum())}
    return [
        _result("euler_zyx_roundtrip", "xquat -> ZYX Euler (intrinsic) -> quaternion vs "
                "MuJoCo ±xquat, away from gimbal lock", tolerance("euler_zyx_roundtrip",
                                                                       tol),
                np.where(near, np.nan, err), items, counted=counted,
                step_flags={"gimbal_lock": step_lock}, values={"euler_zyx": angles}),
        _result("euler_zyx_near_lock", f"the same round trip at body-steps within "
                f"{np.degrees(GIMBAL_NEAR_RAD):g} deg of pitch ±90 deg (counted, not failed)",
                tolerance("euler_zyx_near_lock", tol), np.where(near, err, np.nan), items,
                informational=True),
    ]


# ------------------------------------------------------------------------- (e)
def _is_torque_free(info: ModelInfo) -> tuple[bool, str]:
    """The harness's verdict (``ModelInfo.torque_free``) on whether L and E are conserved."""
    if info.torque_free:
        return True, ""
    return False, info.torque_free_reason or "not known to be torque-free"


def momentum_and_energy(info: ModelInfo, qpos: np.ndarray,
                        qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame angular momentum about the centre of mass and rotational kinetic energy.

    For the single free body (body 1): ``I_body = R_body_inertial diag(I) R_body_inertialᵀ``,
    ``L_world = R_world_body I_body ω_body`` (``R_world_body = matrix_from_quat(qpos[3:7])``,
    ``R_body_inertial = matrix_from_quat(body_iquat)``), ``E = ½ ω_bodyᵀ I_body ω_body``.

    Parameters
    ----------
    qpos : (n, 7) or (n, nq) array
    qvel : (n, 6) or (n, nv) array

    Returns
    -------
    L_world : (n, 3) array, kg·m²/s
    E : (n,) array, J
    """
    R_body_inertial = al.matrix_from_quat(info.body_iquat[1])
    I_body = R_body_inertial @ np.diag(info.body_inertia[1]) @ R_body_inertial.T
    omega_body = qvel[:, 3:6]
    L_body = omega_body @ I_body.T
    R_world_body = al.matrix_from_quat(al.quat_normalize(qpos[:, 3:7]))
    L_world = np.einsum("nij,nj->ni", R_world_body, L_body)
    E = 0.5 * np.einsum("ni,ni->n", omega_body, L_body)
    return L_world, E


def check_momentum_energy(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                          context: dict | None = None) -> list[ChunkCheck]:
    """(e) Drift of the world-frame angular momentum and of the kinetic energy, relative to
    the run's first step (``context["momentum_reference"]``, set on the first chunk; without
    a context, relative to this chunk's first row). Only for a torque-free single free body
    (zero gravity, no actuators, no contacts, damping or fluid forces); n/a otherwise.
    """
    n = len(chunk)
    names = ("angular_momentum_drift", "kinetic_energy_drift")
    descs = ("|L_world(t) - L_world(0)| / |L_world(0)|, torque-free body",
             "|E(t) - E(0)| / E(0), torque-free body")
    ok, why = _is_torque_free(info)
    if not ok:
        return [_not_applicable(nm, d, tolerance(nm, tol), n, why) for nm, d in
                zip(names, descs, strict=True)]
    L, E = momentum_and_energy(info, chunk.qpos, chunk.qvel)
    ctx = context if context is not None else {}
    ref = ctx.get("momentum_reference")
    if ref is None:
        ref = (L[0].copy(), float(E[0]))
        ctx["momentum_reference"] = ref
    L0, E0 = ref
    nL, scale_E = float(np.linalg.norm(L0)), abs(E0)
    if nL == 0.0 or scale_E == 0.0:
        return [_not_applicable(nm, d, tolerance(nm, tol), n, "the body starts at rest")
                for nm, d in zip(names, descs, strict=True)]
    drift_L = _norm3(L - L0) / nL
    drift_E = np.abs(E - E0) / scale_E
    body = [info.body_names[1]]
    if info.integrator == "rk4":
        return [
            _result(names[0], descs[0], tolerance(names[0], tol), drift_L[:, None], body),
            _result(names[1], descs[1], tolerance(names[1], tol), drift_E[:, None], body),
        ]
    note = (f" — {info.integrator}: first-order drift of the integrator, reported, "
            "not failed (use --integrator rk4 for a conservation test)")
    t = DRIFT_FIRST_ORDER_TOL
    return [
        _result(names[0], descs[0] + note, tol.get(names[0], t) if tol else t,
                drift_L[:, None], body, informational=True),
        _result(names[1], descs[1] + note, tol.get(names[1], t) if tol else t,
                drift_E[:, None], body, informational=True),
    ]


# ------------------------------------------------------------------------- suite
CheckFunction = Callable[[ModelInfo, Chunk, "dict | None", "dict | None"], list[ChunkCheck]]

#: The suite, in report order: (function, names of the ChunkChecks it returns).
CHECKS: list[tuple[CheckFunction, tuple[str, ...]]] = [
    (check_quat_matrix, ("matrix_from_quat", "quat_from_matrix")),
    (check_forward_kinematics, ("fk_body_pos", "fk_body_rot", "fk_site_pos", "fk_site_rot")),
    (check_propagation, ("quat_propagation",)),
    (check_euler_roundtrip, ("euler_zyx_roundtrip", "euler_zyx_near_lock")),
    (check_momentum_energy, ("angular_momentum_drift", "kinetic_energy_drift")),
    (rk4.check_rk4_step, rk4.NAMES),
    (truth.check_momentum_energy_truth, truth.NAMES),
]

#: Checks that need MuJoCo data a recording does not hold (``Chunk.truth``): re-checking a
#: recording reports the stored rows for them (``attitude-lab inspect``).
LIVE_ONLY_CHECKS: tuple[str, ...] = rk4.NAMES + truth.NAMES


def _failed(names: tuple[str, ...], n: int, err: Exception, tol: dict | None) -> list[ChunkCheck]:
    msg = f"{type(err).__name__}: {err}".replace("\n", " ")
    if len(msg) > 200:
        msg = msg[:199] + "…"
    return [ChunkCheck(name=nm, description=f"the math raised — {msg}",
                       tolerance=tolerance(nm, tol), errors=np.full(n, math.inf),
                       worst_item=np.full(n, -1, dtype=np.int64), items=[]) for nm in names]


def run_all(info: ModelInfo, chunk: Chunk, *, tolerances: dict[str, float] | None = None,
            context: dict | None = None) -> list[ChunkCheck]:
    """Run every check (a–e) on one chunk.

    Parameters
    ----------
    info : ModelInfo
    chunk : Chunk
    tolerances : dict, optional
        Overrides by check name (see :mod:`attitude_lab.checks.tolerances`).
    context : dict, optional
        State carried across the chunks of one run (the momentum/energy reference at the
        run's first step). Pass the same dict for every chunk of a run; ``None`` measures
        drift within the chunk only.

    Returns
    -------
    list[ChunkCheck]
        Always the same names in the same order (see :data:`CHECKS`).
    """
    out: list[ChunkCheck] = []
    for fn, names in CHECKS:
        try:
            out.extend(fn(info, chunk, tolerances, context))
        except (ValueError, TypeError, FloatingPointError, IndexError) as e:
            out.extend(_failed(names, len(chunk), e, tolerances))
    return out
