"""Plain-NumPy containers for a model's kinematic tree and for chunks of captured state.

No MuJoCo import here: :class:`ModelInfo` is extracted from an ``mjModel`` by
:mod:`attitude_lab.sim.harness`, and :class:`Chunk` is filled from ``mjData`` there. The
checks (:mod:`attitude_lab.checks`) and the recorder read only these.

Conventions (docs/conventions.md): quaternions (w, x, y, z); ``xquat[k, b]`` is
``q_world_body`` of body ``b`` at step ``k``; ``xmat[k, b]`` is ``R_world_body`` as a 3x3
(columns = body axes in world coordinates); ``xpos[k, b]`` is ``p_world_body``.

Timing (the MuJoCo trap, see ../shared/notes/verified-facts.md): every array in row ``k``
describes the SAME instant ``time[k]``: ``qpos[k]``, ``qvel[k]`` and MuJoCo's kinematics
``xpos/xquat/xmat[k]`` computed from that ``qpos[k]``. ``qpos_next[k]``/``qvel_next[k]`` are
the state after ``mj_step`` from row ``k`` (the next row's ``qpos``/``qvel``), so a chunk is
self-contained for the orientation-propagation check.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# MuJoCo joint types (mjtJoint), repeated here so checks need not import mujoco.
JOINT_FREE = 0
JOINT_BALL = 1
JOINT_SLIDE = 2
JOINT_HINGE = 3
JOINT_TYPE_NAMES = {JOINT_FREE: "free", JOINT_BALL: "ball", JOINT_SLIDE: "slide",
                    JOINT_HINGE: "hinge"}


@dataclass(frozen=True)
class ModelInfo:
    """The parts of an ``mjModel`` the checks and the recorder need, as NumPy arrays.

    Body 0 is the world. All poses are relative to the parent body's frame, as in MuJoCo's
    compiled model (``body_pos``/``body_quat`` = ``p_parent_body``/``q_parent_body``).

    Attributes
    ----------
    name : str
        Model name (bundled model name, or file stem).
    xml_hash : str
        SHA-256 of the model's XML text (as saved by MuJoCo), hex.
    timestep : float
        Integration step ``opt.timestep``, seconds.
    integrator : str
        ``"euler"``, ``"rk4"``, ``"implicit"``, ``"implicitfast"`` or ``"discrete"``.
    gravity : (3,) array
        World-frame gravity, m/s².
    body_names : list[str]
        ``nbody`` names (unnamed bodies get ``"body<i>"``), index 0 is ``"world"``.
    body_parentid : (nbody,) int array
    body_pos : (nbody, 3) array
        ``p_parent_body``.
    body_quat : (nbody, 4) array
        ``q_parent_body`` (w, x, y, z).
    body_ipos : (nbody, 3) array
        Inertial-frame origin (centre of mass) in the body frame.
    body_iquat : (nbody, 4) array
        ``q_body_inertial`` (w, x, y, z): principal axes of inertia in the body frame.
    body_mass : (nbody,) array
    body_inertia : (nbody, 3) array
        Principal moments of inertia about the inertial frame's axes, kg·m².
    body_jntadr, body_jntnum : (nbody,) int arrays
        First joint index and number of joints of each body (-1/0 for none).
    jnt_names : list[str]
    jnt_type : (njnt,) int array
        ``JOINT_FREE``, ``JOINT_BALL``, ``JOINT_SLIDE`` or ``JOINT_HINGE``.
    jnt_bodyid, jnt_qposadr, jnt_dofadr : (njnt,) int arrays
    jnt_pos : (njnt, 3) array
        Joint anchor in the body frame.
    jnt_axis : (njnt, 3) array
        Joint axis in the body frame (unit).
    site_names : list[str]
    site_bodyid : (nsite,) int array
    site_pos : (nsite, 3) array
        ``p_body_site``.
    site_quat : (nsite, 4) array
        ``q_body_site`` (w, x, y, z).
    nq, nv, nu : int
        Sizes of qpos, qvel and ctrl.
    actuator_names : list[str]
    ctrl_range : (nu, 2) array
        Control limits (``-inf, inf`` where unlimited).
    sensor_names, sensor_types : list[str]
        Sensor names and MuJoCo type names (``"gyro"``, ``"accelerometer"``, ...).
    sensor_adr, sensor_dim : (nsensor,) int arrays
        Slices of ``sensordata``.
    geoms : list[dict]
        Static geometry for drawing: ``{"name", "body", "type", "size", "pos", "quat",
        "rgba"}`` with ``pos``/``quat`` in the body frame, MuJoCo ``geom_size`` semantics.
        Meshes add ``"vertices"`` (V, 3) and ``"faces"`` (F, 3).
    keyframes : list[str]
    xml : str
        The model's XML (as saved by MuJoCo), for recordings and hashes.
    qpos0 : (nq,) array
        Reference configuration: hinge/slide joints rotate/translate by ``qpos - qpos0``
        (MJCF ``ref``).
    torque_free : bool
        Whether angular momentum and kinetic energy must be conserved (zero gravity, no
        actuation, contacts, damping, springs ...); ``torque_free_reason`` says why not.
    torque_free_reason : str
    body_mocapid : (nbody,) int array
        >= 0 for mocap bodies (posed by ``mocap_pos/quat``, not by joints), else -1.
    actuator_gear : (nu, 6) array
        MuJoCo ``actuator_gear``: for a site transmission, force (0:3) and torque (3:6) per
        unit control in the SITE frame.
    actuator_trntype : (nu,) int array
        mjtTrn: 0 joint, 1 jointinparent, 2 slidercrank, 3 tendon, 4 site, 5 body.
    actuator_trnid : (nu, 2) int array
        Transmission target id (site id for a site transmission) and reference site id.
    dof_armature : (nv,) array
        Armature inertia added to the diagonal of the mass matrix, per dof (kg·m² or kg).
    jnt_stiffness : (njnt,) array
        Joint spring stiffness (N·m/rad or N/m); the spring's rest pose is ``qpos_spring``.
    qpos_spring : (nq,) array
        Rest configuration of the joint springs (MJCF ``springref``).
    gravity_enabled, springs_enabled : bool
        False when ``<flag gravity="disable"/>`` / ``<flag spring="disable"/>``.
    potential_energy_reason : str
        ``""`` when gravity and linear joint springs are the only sources of MuJoCo's
        potential energy (so :mod:`attitude_lab.checks.truth` can rebuild it), else what
        else contributes (tendon springs, polynomial stiffness, flexes ...).
    sleep_enabled : bool
        MuJoCo 4's island sleeping is on (``<flag sleep="enable"/>``): a tree at rest is put
        to sleep (its ``qvel`` set to zero, its velocity stage skipped) and woken on contact.
    dof_treeid, body_treeid : (nv,), (nbody,) int arrays
        MuJoCo ``dof_treeid`` / ``body_treeid``: the kinematic tree (the unit that sleeps) of
        every dof and body (-1: a body welded to the world).
    """

    name: str
    xml_hash: str
    timestep: float
    integrator: str
    gravity: np.ndarray
    body_names: list[str]
    body_parentid: np.ndarray
    body_pos: np.ndarray
    body_quat: np.ndarray
    body_ipos: np.ndarray
    body_iquat: np.ndarray
    body_mass: np.ndarray
    body_inertia: np.ndarray
    body_jntadr: np.ndarray
    body_jntnum: np.ndarray
    jnt_names: list[str]
    jnt_type: np.ndarray
    jnt_bodyid: np.ndarray
    jnt_qposadr: np.ndarray
    jnt_dofadr: np.ndarray
    jnt_pos: np.ndarray
    jnt_axis: np.ndarray
    site_names: list[str]
    site_bodyid: np.ndarray
    site_pos: np.ndarray
    site_quat: np.ndarray
    nq: int
    nv: int
    nu: int
    actuator_names: list[str]
    ctrl_range: np.ndarray
    sensor_names: list[str]
    sensor_types: list[str]
    sensor_adr: np.ndarray
    sensor_dim: np.ndarray
    geoms: list[dict] = field(default_factory=list)
    keyframes: list[str] = field(default_factory=list)
    xml: str = ""
    qpos0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    torque_free: bool = False
    torque_free_reason: str = ""
    body_mocapid: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    actuator_gear: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    actuator_trntype: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    actuator_trnid: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    dof_armature: np.ndarray = field(default_factory=lambda: np.zeros(0))
    jnt_stiffness: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qpos_spring: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gravity_enabled: bool = True
    springs_enabled: bool = True
    potential_energy_reason: str = "not known"
    sleep_enabled: bool = False
    dof_treeid: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    body_treeid: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @property
    def nbody(self) -> int:
        return len(self.body_names)

    @property
    def njnt(self) -> int:
        return len(self.jnt_names)

    @property
    def nsite(self) -> int:
        return len(self.site_names)


@dataclass
class Chunk:
    """Captured state of ``n`` consecutive steps; row ``k`` is one instant (see module doc).

    Attributes
    ----------
    step : (n,) int64 array
        Global step index of each row (0 = initial state).
    time : (n,) array
        Simulation time, seconds.
    qpos : (n, nq) array
    qvel : (n, nv) array
        Free joints: linear velocity in the WORLD frame, angular velocity in the BODY frame.
    ctrl : (n, nu) array
        Controls applied during the step from row ``k``.
    sensordata : (n, nsensordata) array
        Sensor values at the instant of row ``k``.
    xpos : (n, nbody, 3) array
        MuJoCo ``data.xpos``: ``p_world_body``.
    xquat : (n, nbody, 4) array
        MuJoCo ``data.xquat``: ``q_world_body`` (w, x, y, z).
    xmat : (n, nbody, 3, 3) array
        MuJoCo ``data.xmat`` reshaped: ``R_world_body``.
    site_xpos : (n, nsite, 3) array
    site_xmat : (n, nsite, 3, 3) array
    qpos_next, qvel_next : (n, nq), (n, nv) arrays
        State after stepping from row ``k``.
    """

    step: np.ndarray
    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    sensordata: np.ndarray
    xpos: np.ndarray
    xquat: np.ndarray
    xmat: np.ndarray
    site_xpos: np.ndarray
    site_xmat: np.ndarray
    qpos_next: np.ndarray
    qvel_next: np.ndarray

    #: MuJoCo's own answers for the checks of :mod:`attitude_lab.checks.truth` and
    #: :mod:`attitude_lab.checks.rk4` (a :class:`Truth`), captured by a live run. Not a
    #: dataclass field: recordings do not store it, so a chunk read back from a recording
    #: has ``None`` and those checks are n/a there.
    truth = None

    def __len__(self) -> int:
        return int(self.step.shape[0])


@dataclass
class Truth:
    """Quantities MuJoCo computes that the project rebuilds with its own math, per row.

    Row ``k`` describes the instant of the chunk's row ``k`` (the pre-step state, like the
    frame sensors). Arrays of width 0 (``subtree_angmom.shape[1] == 0``, ...) were not
    captured.

    Attributes
    ----------
    subtree_angmom : (n, nbody, 3) array
        MuJoCo ``subtree_angmom`` (``subtreeangmom`` sensors): angular momentum of the subtree
        rooted at each body about the subtree's centre of mass, world frame, kg·m²/s. Row 0
        of axis 1 (the world) is NaN (no sensor).
    body_linvel, body_angvel : (n, nbody, 3) arrays
        Linear velocity of each body frame's origin and angular velocity of the body, world
        frame (``framelinvel``/``frameangvel`` of ``objtype="xbody"``, from ``cvel``).
        Body 0 (the world) is zero.
    energy : (n, 2) array
        MuJoCo ``energy``: potential, kinetic (J) (``e_potential``/``e_kinetic`` sensors,
        ``mjENBL_ENERGY`` on in the capture model).
    rk4_qvel, rk4_qacc : (n, 4, nv) arrays
        RK4 only: ``qvel`` and ``qacc`` at the four stages MuJoCo evaluates inside the step
        from row ``k`` (stage 1 is row ``k`` itself), recomputed with ``mj_forward`` on a
        second ``MjData`` at MuJoCo's stage states, from tangent rates built by the
        project's ``dexp⁻¹`` (:mod:`attitude_lab.sim.rk4_stages`). NaN on rows that were
        not checked.
    rk4_qvel_nudged, rk4_qacc_nudged : (n, 4, nv) arrays
        RK4 only, rows with active constraints: the same stages from stage states one
        float64 step away (:meth:`~attitude_lab.sim.rk4_stages.RK4Stages.evaluate`
        ``nudge``): how sensitive the step is to the last bit. NaN elsewhere.
    rk4_stage_error : (n, J) array
        RK4 only: per free/ball joint, the largest difference of the project's stage
        orientation (``quat_integrate``) from MuJoCo's over the step's stages. NaN on rows
        that were not checked.
    rk4_checked : (n,) bool array
        Rows whose stages were computed (every ``rk4_every``-th step).
    rk4_constrained : (n,) bool array
        Checked rows whose stages had active constraints (contacts, limits, equalities):
        compared like the others (their stages start from the step's own warm start),
        counted in the report.
    rk4_every : int
        The stage pass ran on steps ``step % rk4_every == 0`` (0: not an RK4 run).
    """

    subtree_angmom: np.ndarray
    body_linvel: np.ndarray
    body_angvel: np.ndarray
    energy: np.ndarray
    rk4_qvel: np.ndarray
    rk4_qacc: np.ndarray
    rk4_checked: np.ndarray
    rk4_constrained: np.ndarray
    rk4_every: int = 0
    rk4_stage_error: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    rk4_qvel_nudged: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    rk4_qacc_nudged: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))

    def rows(self, rows: np.ndarray | slice) -> Truth:
        """The given rows (copies)."""
        return Truth(subtree_angmom=self.subtree_angmom[rows].copy(),
                     body_linvel=self.body_linvel[rows].copy(),
                     body_angvel=self.body_angvel[rows].copy(),
                     energy=self.energy[rows].copy(), rk4_qvel=self.rk4_qvel[rows].copy(),
                     rk4_qacc=self.rk4_qacc[rows].copy(),
                     rk4_checked=self.rk4_checked[rows].copy(),
                     rk4_constrained=self.rk4_constrained[rows].copy(),
                     rk4_every=self.rk4_every,
                     rk4_stage_error=_rows_of(self.rk4_stage_error, rows),
                     rk4_qvel_nudged=_rows_of(self.rk4_qvel_nudged, rows),
                     rk4_qacc_nudged=_rows_of(self.rk4_qacc_nudged, rows))


def _rows_of(a: np.ndarray, rows: np.ndarray | slice) -> np.ndarray:
    """``a[rows]`` copied, or ``a`` copied when it holds no rows (not captured)."""
    return a[rows].copy() if a.shape[0] else a.copy()


def as_frame_sensor_rows(R: np.ndarray) -> np.ndarray:
    """The rotation matrices as the harness captures them: each row ``i`` read by a frame-axis
    sensor as ``R_world_bodyᵀ e_i``, evaluated like MuJoCo's ``mju_mulMatTVec3``.

    The values are those of ``R`` exactly (products with exact 0s and 1s); only the sign of
    zero entries can differ from ``data.xmat`` (``-0.0`` plus ``+0.0`` is ``+0.0``). The
    recorder rebuilds the captured matrices with this, bit for bit.

    Parameters
    ----------
    R : (..., 3, 3) array
        MuJoCo's ``xmat``/``site_xmat`` reshaped.

    Returns
    -------
    (..., 3, 3) array
    """
    R = np.asarray(R, dtype=np.float64)
    out = np.empty_like(R)
    c0, c1, c2 = R[..., 0, :], R[..., 1, :], R[..., 2, :]
    out[..., 0, :] = (c0 * 1.0 + c1 * 0.0) + c2 * 0.0
    out[..., 1, :] = (c0 * 0.0 + c1 * 1.0) + c2 * 0.0
    out[..., 2, :] = (c0 * 0.0 + c1 * 0.0) + c2 * 1.0
    return out
