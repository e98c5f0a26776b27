"""Momentum and energy rebuilt with the project's rotation math vs MuJoCo's own, every step.

On any model (gravity, joints, actuators, contacts), under every integrator, from the
chunk's :class:`~attitude_lab.sim.capture.Truth` (MuJoCo's ``subtree_angmom``, ``energy``
and the bodies' world-frame velocities from ``cvel``) and its poses:

- every body's world inertia ``I_b = R diag(body_inertia_b) Rᵀ`` with
  ``R = R_world_inertial = matrix_from_quat(xquat_b ⊗ body_iquat_b)`` and centre of mass
  ``c_b = xpos_b + R (quat_rotate(body_iquat_b*, body_ipos_b))`` (``R_world_body ipos``,
  through the inertial axes: one matrix per body-step serves both); the velocity of the
  centre of mass ``v_b = v_origin_b + ω_b × (c_b − xpos_b)``;
- ``subtree_angmom``: for the subtree ``S`` of every body, about its centre of mass
  ``c_S = Σ m_b c_b / Σ m_b`` (velocity ``v_S`` likewise),
  ``L_S = Σ_{b∈S} I_b ω_b + m_b (c_b − c_S) × (v_b − v_S)``, vs MuJoCo's
  ``subtree_angmom`` (``subtreeangmom`` sensor);
- ``kinetic_energy``: ``Σ_b ½ m_b |v_b|² + ½ ω_bᵀ I_b ω_b + ½ Σ_dof armature qvel²`` vs
  MuJoCo's ``energy[1]`` (``½ qvelᵀ M qvel``);
- ``potential_energy``: ``−Σ_b m_b g·c_b`` plus the joint springs ``½ k x²`` (hinge/slide
  ``x = q − q_spring``, ball ``x = |quat_log(q_spring* ⊗ q)|``, free: the position and the
  ball term), vs MuJoCo's ``energy[0]``; n/a when something else stores potential energy
  (tendon springs, polynomial stiffness, flexes).

Errors are relative to the sum of the magnitudes of the terms (the scale the float64
rounding works on, including the rounding MuJoCo's own velocities carry from absolute
positions: a body far from the origin; floored at :data:`SUBNORMAL_SCALE`), so they read as
float64 agreement:
~1e-16 per operation. A transposed inertia rotation, a body-frame ω used as world-frame, a
passive rotation of ``body_ipos`` or a forgotten parallel-axis term moves them to O(1).

The drift checks of :mod:`attitude_lab.checks.suite` stay informational: they measure the
integrator. These compare the math with MuJoCo at the same instant, so they are PASS/FAIL
under every integrator.
"""

from __future__ import annotations

import numpy as np

import attitude_lab as al
from attitude_lab.checks.report import ChunkCheck, worst_per_step
from attitude_lab.checks.tolerances import tolerance
from attitude_lab.sim.capture import JOINT_BALL, JOINT_FREE, Chunk, ModelInfo

NAMES = ("subtree_angmom", "kinetic_energy", "potential_energy")
DESCRIPTIONS = (
    "Σ R I Rᵀ ω + m (c − c_S) × (v − v_S) per subtree (rotated inertias, quat_rotate'd "
    "centres of mass) vs MuJoCo subtree_angmom, relative",
    "Σ ½ m |v_com|² + ½ ωᵀ R I Rᵀ ω + ½ armature qvel² vs MuJoCo energy[1] (mjENBL_ENERGY), "
    "relative",
    "−Σ m g·c_com + joint springs ½ k x² vs MuJoCo energy[0] (mjENBL_ENERGY), relative",
)


def subtree_members(parentid: np.ndarray) -> np.ndarray:
    """``S[a, b]``: body ``b`` is in the subtree rooted at body ``a`` (itself included).

    Parameters
    ----------
    parentid : (nbody,) int array
        MuJoCo ``body_parentid`` (parents before children; body 0 the world).

    Returns
    -------
    (nbody, nbody) bool array
    """
    nb = len(parentid)
    S = np.eye(nb, dtype=bool)
    for b in range(nb - 1, 0, -1):       # children after parents: fold upwards
        S[int(parentid[b])] |= S[b]
    return S


def _components(x: np.ndarray) -> np.ndarray:
    """(n, B, k) -> (k, n, B), contiguous: each component a contiguous (n, B) block, so the
    arithmetic below runs on whole blocks instead of strided 3-vectors."""
    return np.ascontiguousarray(np.moveaxis(x, -1, 0))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a × b`` of component-major (3, ...) arrays."""
    return np.stack((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]))


def _norm(v: np.ndarray) -> np.ndarray:
    """Euclidean norm of component-major (3, ...) arrays -> (...)."""
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def body_dynamics(info: ModelInfo, chunk: Chunk) -> dict[str, np.ndarray]:
    """Centres of mass, spins and velocities of bodies 1..nbody-1, with the project's math.

    Returns
    -------
    dict
        Component-major arrays (``x[i]`` is component ``i``, an (n, B) block; ``B = nbody -
        1``), world frame: ``com`` (3, n, B) m; ``vcom`` (3, n, B) m/s, the velocity of the
        centre of mass; ``omega`` (3, n, B) rad/s; ``spin`` (3, n, B) kg·m²/s, the angular
        momentum ``I_b ω_b`` about the centre of mass; and ``rot_energy`` (n, B) J,
        ``½ ω_bᵀ I_b ω_b``.
    """
    truth = chunk.truth
    xquat = chunk.xquat[:, 1:]
    n, B = xquat.shape[0], xquat.shape[1]
    # R_world_inertial = matrix_from_quat(xquat ⊗ iquat); I_b ω = R diag(I) Rᵀ ω. Where every
    # iquat is the identity (principal axes along the body axes, as MuJoCo usually compiles
    # them) the product is xquat itself, to the bit (up to the sign of a zero): skipped.
    iquat = info.body_iquat[1:]
    q_world_inertial = xquat if np.array_equal(iquat, al.quat_identity(B)) else \
        al.quat_multiply(xquat, np.broadcast_to(iquat, (n, B, 4)))
    R = al.matrix_from_quat(q_world_inertial)
    r = _components(R.reshape(n, B, 9))                          # r[3 i + j] = R[i, j]
    # c_b = xpos + R_world_body ipos = xpos + R_world_inertial (R_body_inertialᵀ ipos): the
    # centre of mass in the inertial axes is one vector per body (quat_rotate by iquat*)
    ipos_in = al.quat_rotate(al.quat_conjugate(info.body_iquat[1:]), info.body_ipos[1:])
    offset = np.stack([r[3 * i] * ipos_in[:, 0] + r[3 * i + 1] * ipos_in[:, 1]
                       + r[3 * i + 2] * ipos_in[:, 2] for i in range(3)])
    com = _components(chunk.xpos[:, 1:]) + offset
    omega = _components(truth.body_angvel[:, 1:])
    w0, w1, w2 = omega
    w_in = [r[j] * w0 + r[3 + j] * w1 + r[6 + j] * w2 for j in range(3)]   # Rᵀ ω
    inertia = info.body_inertia[1:]
    h_in = [inertia[:, j] * w_in[j] for j in range(3)]                    # diag(I) Rᵀ ω
    spin = np.stack([r[3 * i] * h_in[0] + r[3 * i + 1] * h_in[1] + r[3 * i + 2] * h_in[2]
                     for i in range(3)])
    rot_energy = 0.5 * (w_in[0] * h_in[0] + w_in[1] * h_in[1] + w_in[2] * h_in[2])
    vcom = _components(truth.body_linvel[:, 1:]) + _cross(omega, offset)
    return {"com": com, "vcom": vcom, "omega": omega, "spin": spin, "rot_energy": rot_energy}


def still_trees(info: ModelInfo, qvel: np.ndarray) -> np.ndarray:
    """(n, ntree) bool: the trees whose every dof has ``qvel`` exactly zero (asleep, or at
    rest). Empty (n, 0) unless the model enables MuJoCo 4's sleeping."""
    tid = np.asarray(info.dof_treeid, dtype=np.int64)
    if not info.sleep_enabled or tid.size != info.nv or tid.size == 0:
        return np.zeros((qvel.shape[0], 0), dtype=bool)
    moving = np.asarray(qvel) != 0.0                                   # (n, nv)
    T = int(tid.max()) + 1
    out = np.ones((qvel.shape[0], T), dtype=bool)
    for t in range(T):
        out[:, t] = ~moving[:, tid == t].any(axis=1)
    return out


def sleep_transition_rows(info: ModelInfo, qvel: np.ndarray, body_linvel: np.ndarray,
                          body_angvel: np.ndarray) -> np.ndarray:
    """(n,) bool: rows where a tree sleeps in MuJoCo's velocity stage but not in the state:
    the tree's body velocities (``cvel``, read by the frame sensors) are all exactly zero
    while its ``qvel`` is not, or the reverse. MuJoCo skips the velocities of a sleeping
    tree, so its own data disagree there (``energy[1]`` comes from ``qvel``,
    ``subtree_angmom`` from ``cvel``), and the momentum and energy checks do not compare
    those rows. Measured on a box and a ball coming to rest on a plane: under implicitfast
    the one row where each is put to sleep (``qvel`` ~1e-4, every velocity sensor 0); under
    RK4, 761 of 4000 rows (a sleeping box keeps a ``qvel`` of ~1e-3)."""
    still = still_trees(info, qvel)
    n = qvel.shape[0]
    if still.shape[1] == 0:
        return np.zeros(n, dtype=bool)
    btid = np.asarray(info.body_treeid, dtype=np.int64)
    v0 = ~((np.asarray(body_linvel) != 0.0).any(axis=2)
           | (np.asarray(body_angvel) != 0.0).any(axis=2))             # (n, nbody)
    out = np.zeros(n, dtype=bool)
    for t in range(still.shape[1]):
        bodies = np.flatnonzero(btid == t)
        if bodies.size:
            out |= v0[:, bodies].all(axis=1) != still[:, t]
    return out


#: Scales below this are made of subnormal numbers (a spring RK4 damps to 1e-160 m squares
#: to 1e-320 J): no relative accuracy is left there, so errors are taken relative to it.
SUBNORMAL_SCALE = 1e-290


def _relative(err: np.ndarray, scale: np.ndarray) -> np.ndarray:
    return err / np.maximum(scale, SUBNORMAL_SCALE)


def _na(n: int, why: str, tol: dict | None, which: range = range(3)) -> list[ChunkCheck]:
    return [ChunkCheck(name=NAMES[i], description=f"{DESCRIPTIONS[i]} — n/a: {why}",
                       tolerance=tolerance(NAMES[i], tol), errors=np.full(n, np.nan),
                       worst_item=np.full(n, -1, dtype=np.int64), items=[],
                       informational=True) for i in which]


def check_momentum_energy_truth(info: ModelInfo, chunk: Chunk, tol: dict | None = None,
                                context: dict | None = None) -> list[ChunkCheck]:
    """Subtree angular momentum, kinetic and potential energy vs MuJoCo (module docstring).

    Returns
    -------
    list[ChunkCheck]
        ``subtree_angmom`` (worst subtree), ``kinetic_energy``, ``potential_energy``.
    """
    n = len(chunk)
    truth = chunk.truth
    if truth is None or truth.energy.shape[1:] != (2,):
        return _na(n, "the chunk holds no MuJoCo momentum/energy (a recording stores none; "
                   "live runs only)", tol)
    dyn = body_dynamics(info, chunk)
    com, vcom, spin = dyn["com"], dyn["vcom"], dyn["spin"]
    # a tree asleep in MuJoCo's velocity stage but not in qvel (or the reverse)
    asleep = sleep_transition_rows(info, chunk.qvel, truth.body_linvel, truth.body_angvel)
    skip = {"steps_sleep_mismatch": int(asleep.sum())} if info.sleep_enabled else None
    mass = info.body_mass[1:]                                   # (B,)
    out: list[ChunkCheck] = []

    # --- subtree angular momentum about each subtree's centre of mass:
    # L_S = Σ_S (I ω + m c × v) − M_S c_S × v_S, with c, v taken relative to the whole
    # model's centre of mass (so the sums do not grow with the distance from the origin).
    # Sums over a subtree are products with the membership matrix S on the body axis:
    # (3, n, B) @ Sᵀ, one matrix product per component over the whole chunk.
    S = subtree_members(info.body_parentid)[1:, 1:].astype(np.float64)   # (B, B)
    Sm = S * mass
    msub = Sm.sum(axis=1)
    heavy = msub > 0
    total = float(mass.sum())
    # the size of the rounding in the relative c and v is that of the absolute ones: a
    # vehicle that only translates has relative velocities of ~1e-16 of its speed, and its
    # momentum terms are then rounding, not information (the scale must say so)
    c_abs, v_abs = _norm(com), _norm(vcom)
    if total > 0:
        com = com - (com @ mass)[..., None] / total
        vcom = vcom - (vcom @ mass)[..., None] / total
    orbit = mass * _cross(com, vcom)                          # m c × v, (3, n, B)
    safe = np.where(heavy, msub, 1.0)
    c_sub = (com @ Sm.T) / safe                                # (3, n, B)
    v_sub = (vcom @ Sm.T) / safe
    own = msub * _cross(c_sub, v_sub)
    L = (spin + orbit) @ S.T - own
    # the orbit terms' own size |m c × v| ≤ m |c| |v| (relative c, v) and the rounding they
    # carry from the absolute ones: a static body at the origin beside a moving one has
    # c_abs = v_abs = 0 while its relative terms cancel to rounding (MuJoCo's nut-and-bolt
    # model failed at 1e277 against a zero scale)
    v_rel = _norm(vcom)
    orbit_scale = mass * (_norm(com) * (v_abs + v_rel) + c_abs * v_rel)       # (n, B)
    own_scale = orbit_scale @ Sm.T                                          # ≥ |own| terms
    scale = (_norm(spin) + orbit_scale) @ S.T + own_scale
    err = _relative(_norm(L - _components(truth.subtree_angmom[:, 1:])), scale)
    err[:, ~heavy] = np.nan                                    # massless subtrees: no COM
    err[asleep] = np.nan
    out.append(worst_result(NAMES[0], DESCRIPTIONS[0], tolerance(NAMES[0], tol), err,
                            list(info.body_names[1:]), counted=skip))

    # --- kinetic energy
    v = dyn["vcom"]
    trans = 0.5 * mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    ke = trans.sum(axis=1) + dyn["rot_energy"].sum(axis=1)
    # every term is >= 0; MuJoCo's velocities (cvel, about the subtree's centre of mass)
    # and its mass matrix carry the rounding of the absolute positions they are differences
    # of: m |v| |ω| eps |c| per body, so a body 3e7 m from the origin reads as float64
    # agreement (it failed at 5e-10 against the terms alone)
    scale = ke + (mass * _norm(v) * _norm(dyn["omega"]) * c_abs).sum(axis=1)
    if info.dof_armature.size and np.any(info.dof_armature != 0):
        arm = 0.5 * np.einsum("v,nv,nv->n", info.dof_armature, chunk.qvel, chunk.qvel)
        ke, scale = ke + arm, scale + arm
    err = _relative(np.abs(ke - truth.energy[:, 1]), scale)
    err[asleep] = np.nan
    out.append(worst_result(NAMES[1], DESCRIPTIONS[1], tolerance(NAMES[1], tol),
                            err[:, None], ["model"], counted=skip))

    # --- potential energy
    why = info.potential_energy_reason
    if why:
        out += _na(n, f"MuJoCo's potential energy also holds {why}", tol, range(2, 3))
        return out
    terms = []
    if info.gravity_enabled and np.any(info.gravity != 0):
        g, c = info.gravity, dyn["com"]
        terms.append(-mass * (g[0] * c[0] + g[1] * c[1] + g[2] * c[2]))
    if info.springs_enabled and np.any(info.jnt_stiffness != 0):
        terms.append(_spring_terms(info, chunk.qpos))
    if terms:
        allt = np.concatenate(terms, axis=1)
        pe, scale = allt.sum(axis=1), np.abs(allt).sum(axis=1)
    else:
        pe = scale = np.zeros(n)
    err = _relative(np.abs(pe - truth.energy[:, 0]), scale)
    out.append(worst_result(NAMES[2], DESCRIPTIONS[2], tolerance(NAMES[2], tol),
                            err[:, None], ["model"]))
    return out


def _spring_terms(info: ModelInfo, qpos: np.ndarray) -> np.ndarray:
    """``½ k x²`` of every joint spring, (n, terms)."""
    cols = []
    for j in np.flatnonzero(info.jnt_stiffness != 0):
        k = float(info.jnt_stiffness[j])
        t, qa = int(info.jnt_type[j]), int(info.jnt_qposadr[j])
        if t == JOINT_FREE:
            dp = qpos[:, qa:qa + 3] - info.qpos_spring[qa:qa + 3]
            cols.append(0.5 * k * np.einsum("ni,ni->n", dp, dp))
            qa += 3
        if t in (JOINT_FREE, JOINT_BALL):
            q = al.quat_normalize(qpos[:, qa:qa + 4])
            q_ref = np.broadcast_to(info.qpos_spring[qa:qa + 4], q.shape)
            r = al.quat_log(al.quat_multiply(al.quat_conjugate(q_ref), q))
            cols.append(0.5 * k * np.einsum("ni,ni->n", r, r))
        else:
            x = qpos[:, qa] - info.qpos_spring[qa]
            cols.append(0.5 * k * x * x)
    return np.stack(cols, axis=1)


def worst_result(name: str, desc: str, tol: float, err: np.ndarray, items: list[str], *,
                 unit: str = "", counted: dict[str, int] | None = None) -> ChunkCheck:
    """A :class:`ChunkCheck` of the per-step worst of ``err`` (n, items); NaN entries do not
    apply (a row of NaN: the check did not run at that step)."""
    worst, idx = worst_per_step(err)
    return ChunkCheck(name=name, description=desc, tolerance=tol, errors=worst,
                      worst_item=idx, items=items, unit=unit, counted=dict(counted or {}))
