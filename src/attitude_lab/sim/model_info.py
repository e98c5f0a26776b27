"""The model description: what the checks and the recorder know of a MuJoCo model, as NumPy.

:func:`extract_model_info` reads a compiled ``MjModel`` (and the ``MjSpec`` it came from)
into a :class:`~attitude_lab.sim.capture.ModelInfo`: names, the kinematic tree, inertias,
sites, actuators, sensors, geoms (with mesh data), keyframes, the integrator, the MJCF text
and its SHA-256, and whether the model is a torque-free rigid body (:func:`torque_free`).
:data:`INTEGRATORS` maps the integrator names accepted on the command line to MuJoCo's
``mjtIntegrator`` values.
"""

from __future__ import annotations

import hashlib
from typing import Any

import mujoco
import numpy as np

from attitude_lab.sim import models
from attitude_lab.sim.capture import ModelInfo

#: Integrator names accepted by ``integrator=`` (MuJoCo's mjtIntegrator, lowercase).
INTEGRATORS: dict[str, int] = {
    e.name[len("mjINT_"):].lower(): int(e.value)
    for e in (getattr(mujoco.mjtIntegrator, a) for a in dir(mujoco.mjtIntegrator)
              if a.startswith("mjINT_"))
}
_INTEGRATOR_NAMES = {v: k for k, v in INTEGRATORS.items()}


def integrator_name(model: mujoco.MjModel) -> str:
    """``"euler"``, ``"rk4"``, ``"implicit"``, ``"implicitfast"`` ... of ``model.opt``."""
    return _INTEGRATOR_NAMES.get(int(model.opt.integrator), str(int(model.opt.integrator)))


def _name(model: mujoco.MjModel, objtype: Any, i: int, prefix: str) -> str:
    n = mujoco.mj_id2name(model, objtype, i)
    return n if n else f"{prefix}{i}"


def _sensor_type_name(t: int) -> str:
    try:
        return mujoco.mjtSensor(int(t)).name[len("mjSENS_"):].lower()
    except ValueError:
        return str(int(t))


def model_xml(model: mujoco.MjModel, spec: mujoco.MjSpec | None = None) -> str:
    """The model's MJCF as MuJoCo writes it (``MjSpec.to_xml``), or ``""`` if unavailable."""
    spec = spec if spec is not None else models.spec_for(model)
    if spec is not None:
        try:
            return spec.to_xml()
        except Exception:  # some specs (plugins) cannot be written
            pass
    return ""


def torque_free(model: mujoco.MjModel) -> tuple[bool, str]:
    """Is this a single free body on which nothing acts (momentum and energy conserved)?

    Returns
    -------
    (bool, str)
        ``(True, "")``, or ``(False, reason)`` naming the first thing that acts on the body
        (gravity, actuators, fluid forces, damping, armature, constraints, contacts).
    """
    D = mujoco.mjtDisableBit
    if not (model.njnt == 1 and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
            and model.nbody == 2):
        return False, "not a single free body"
    if np.any(model.opt.gravity != 0) and not model.opt.disableflags & D.mjDSBL_GRAVITY:
        return False, "gravity is on"
    if model.nu and not model.opt.disableflags & D.mjDSBL_ACTUATION:
        return False, "the model has actuators"
    if model.opt.density != 0 or model.opt.viscosity != 0:
        return False, "fluid forces (density/viscosity) act"
    if np.any(model.dof_damping != 0) or np.any(model.dof_frictionloss != 0):
        return False, "joint damping or friction loss"
    if np.any(model.dof_armature != 0):
        return False, "joint armature changes the effective inertia"
    if model.neq or model.ntendon:
        return False, "equality constraints or tendons"
    if not model.opt.disableflags & (D.mjDSBL_CONTACT | D.mjDSBL_CONSTRAINT):
        body = model.geom_bodyid == 1
        ct, ca = model.geom_contype, model.geom_conaffinity
        for g1 in np.flatnonzero(body):
            for g2 in np.flatnonzero(~body):
                if (ct[g1] & ca[g2]) or (ct[g2] & ca[g1]):
                    return False, "the body can touch world geoms"
        if model.npair:
            return False, "explicit contact pairs"
    return True, ""


def potential_energy_sources(model: mujoco.MjModel) -> str:
    """``""`` if gravity and linear joint springs are the only terms of MuJoCo's potential
    energy (``mj_energyPos``), else the first other term (for the report's n/a reason)."""
    springs = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SPRING
    if springs:
        if np.any(model.jnt_stiffnesspoly != 0):
            return "polynomial joint stiffness"
        if np.any((model.jnt_springyield != 0) & (model.jnt_stiffness != 0)):
            return "plastic joint springs (the rest pose moves)"
        if model.ntendon and (np.any(model.tendon_stiffness != 0)
                              or np.any(model.tendon_stiffnesspoly != 0)):
            return "tendon springs"
        if model.nflex:
            return "flex elasticity"
    return ""


def extract_model_info(model: mujoco.MjModel, name: str, *,
                       spec: mujoco.MjSpec | None = None) -> ModelInfo:
    """Everything the checks and the recorder need from ``model``, as plain NumPy.

    Parameters
    ----------
    model : mujoco.MjModel
    name : str
        Model name for reports (bundled name or file stem).
    spec : mujoco.MjSpec, optional
        The spec ``model`` was compiled from (default: the one :mod:`models` remembered);
        used for the XML text and its SHA-256.

    Returns
    -------
    ModelInfo
        See :class:`attitude_lab.sim.capture.ModelInfo` (every field filled, including
        ``qpos0``, ``torque_free``, ``body_mocapid`` and the actuator transmissions).
    """
    O = mujoco.mjtObj
    xml = model_xml(model, spec)
    geoms = []
    for g in range(model.ngeom):
        rgba = model.geom_rgba[g].copy()
        if model.geom_matid[g] >= 0:
            rgba = model.mat_rgba[model.geom_matid[g]].copy()
        gd: dict[str, Any] = {
            "name": _name(model, O.mjOBJ_GEOM, g, "geom"),
            "body": _name(model, O.mjOBJ_BODY, int(model.geom_bodyid[g]), "body")
            if model.geom_bodyid[g] else "world",
            "body_id": int(model.geom_bodyid[g]),
            "type": mujoco.mjtGeom(int(model.geom_type[g])).name[len("mjGEOM_"):].lower(),
            "size": model.geom_size[g].copy(),
            "pos": model.geom_pos[g].copy(),
            "quat": model.geom_quat[g].copy(),
            "rgba": rgba,
            "contype": int(model.geom_contype[g]),
            "conaffinity": int(model.geom_conaffinity[g]),
            "group": int(model.geom_group[g]),
        }
        mid = int(model.geom_dataid[g])
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and mid >= 0:
            va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
            fa, fn = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
            gd["vertices"] = model.mesh_vert[va:va + vn].astype(np.float64)
            gd["faces"] = model.mesh_face[fa:fa + fn].astype(np.int64)
        geoms.append(gd)

    body_names = ["world"] + [_name(model, O.mjOBJ_BODY, i, "body")
                              for i in range(1, model.nbody)]
    free, reason = torque_free(model)
    kw: dict[str, Any] = dict(
        name=name,
        xml_hash=hashlib.sha256(xml.encode("utf-8")).hexdigest(),
        timestep=float(model.opt.timestep),
        integrator=integrator_name(model),
        gravity=np.array(model.opt.gravity, dtype=np.float64),
        body_names=body_names,
        body_parentid=model.body_parentid.astype(np.int64),
        body_pos=model.body_pos.astype(np.float64),
        body_quat=model.body_quat.astype(np.float64),
        body_ipos=model.body_ipos.astype(np.float64),
        body_iquat=model.body_iquat.astype(np.float64),
        body_mass=model.body_mass.astype(np.float64),
        body_inertia=model.body_inertia.astype(np.float64),
        body_jntadr=model.body_jntadr.astype(np.int64),
        body_jntnum=model.body_jntnum.astype(np.int64),
        jnt_names=[_name(model, O.mjOBJ_JOINT, i, "joint") for i in range(model.njnt)],
        jnt_type=model.jnt_type.astype(np.int64),
        jnt_bodyid=model.jnt_bodyid.astype(np.int64),
        jnt_qposadr=model.jnt_qposadr.astype(np.int64),
        jnt_dofadr=model.jnt_dofadr.astype(np.int64),
        jnt_pos=model.jnt_pos.astype(np.float64),
        jnt_axis=model.jnt_axis.astype(np.float64),
        site_names=[_name(model, O.mjOBJ_SITE, i, "site") for i in range(model.nsite)],
        site_bodyid=model.site_bodyid.astype(np.int64),
        site_pos=model.site_pos.astype(np.float64),
        site_quat=model.site_quat.astype(np.float64),
        nq=int(model.nq), nv=int(model.nv), nu=int(model.nu),
        actuator_names=[_name(model, O.mjOBJ_ACTUATOR, i, "actuator")
                        for i in range(model.nu)],
        ctrl_range=np.where(model.actuator_ctrllimited[:, None].astype(bool),
                            model.actuator_ctrlrange,
                            np.array([-np.inf, np.inf])).astype(np.float64).reshape(-1, 2),
        sensor_names=[_name(model, O.mjOBJ_SENSOR, i, "sensor") for i in range(model.nsensor)],
        sensor_types=[_sensor_type_name(t) for t in model.sensor_type],
        sensor_adr=model.sensor_adr.astype(np.int64),
        sensor_dim=model.sensor_dim.astype(np.int64),
        geoms=geoms,
        keyframes=[_name(model, O.mjOBJ_KEY, i, "key") for i in range(model.nkey)],
        xml=xml,
    )
    kw.update(
        qpos0=model.qpos0.astype(np.float64), torque_free=free,
        torque_free_reason=reason, body_mocapid=model.body_mocapid.astype(np.int64),
        actuator_gear=np.array(model.actuator_gear, dtype=np.float64).reshape(-1, 6),
        actuator_trntype=np.array(model.actuator_trntype, dtype=np.int64).reshape(-1),
        actuator_trnid=np.array(model.actuator_trnid, dtype=np.int64).reshape(-1, 2),
        dof_armature=model.dof_armature.astype(np.float64),
        jnt_stiffness=model.jnt_stiffness.astype(np.float64),
        qpos_spring=model.qpos_spring.astype(np.float64),
        gravity_enabled=not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY,
        springs_enabled=not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SPRING,
        potential_energy_reason=potential_energy_sources(model),
        sleep_enabled=bool(model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP),
        dof_treeid=np.array(model.dof_treeid, dtype=np.int64).reshape(-1),
        body_treeid=np.array(model.body_treeid, dtype=np.int64).reshape(-1),
    )
    return ModelInfo(**kw)
