"""Rotor mixer: collective thrust and body torques to rotor commands, from the model's geometry.

The allocation matrix is computed from the model, not hard-coded: for every thrust actuator
(a site transmission whose gear has a force part) the site pose in the root body's frame is
composed with the project's transforms (``transform_from_quat`` along the body chain,
``transform_points``), and the gear gives the force and the reaction (yaw) torque per unit
control in the site frame. With ``T_body_site = [R_body_site, p_body_site]`` and ``c_body`` the
vehicle's centre of mass in the root body frame, one unit of control on rotor ``i`` produces
(body frame, about the centre of mass)::

    F_body   = R_body_site @ gear[0:3]
    tau_body = (p_body_site - c_body) × F_body + R_body_site @ gear[3:6]

The mixer keeps the rows ``(F_z, tau_x, tau_y, tau_z)`` of that wrench: the 4 x n allocation
matrix ``B``, wrench = ``B @ f``. It inverts ``B`` (pseudo-inverse for n != 4) and, when the
result violates the actuator limits, gives up authority in this order: collective thrust
first, then yaw torque, then roll/pitch torque (attitude is what keeps a quadrotor in the air;
yaw authority is the cheapest to lose). See :meth:`Mixer.mix`.

Conventions: docs/conventions.md (body frame = the root body's frame, ``R_a_b`` maps b to a).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import attitude_lab as al
from attitude_lab.errors import ModelError
from attitude_lab.sim.capture import ModelInfo


@dataclass(frozen=True)
class RotorGeometry:
    """Thrust actuators of a multirotor, expressed in the root body frame.

    Attributes
    ----------
    root_body : int
        Body id of the vehicle (the body with the free joint).
    actuator_ids : (n,) int array
        Indices into ``ctrl`` of the rotors.
    names : list[str]
        Actuator names of the rotors.
    p_body_rotor : (n, 3) array
        Rotor site positions in the root body frame, metres.
    c_body : (3,) array
        Centre of mass of the vehicle (root body and its subtree) in the root body frame.
    force_body : (n, 3) array
        Force per unit control in the body frame (the thrust direction times the gear).
    torque_body : (n, 3) array
        Torque per unit control about ``c_body``, body frame: lever-arm torque plus the gear's
        reaction torque.
    ctrl_range : (n, 2) array
        Control limits of each rotor (newtons for a thrust actuator with unit gear).
    mass : float
        Total mass of the vehicle's subtree, kg.
    inertia_body : (3, 3) array
        Inertia tensor of the vehicle about ``c_body`` in the body frame, kg·m², with the
        subtree in its reference (qpos0) configuration.
    """

    root_body: int
    actuator_ids: np.ndarray
    names: list[str]
    p_body_rotor: np.ndarray
    c_body: np.ndarray
    force_body: np.ndarray
    torque_body: np.ndarray
    ctrl_range: np.ndarray
    mass: float
    inertia_body: np.ndarray

    @property
    def n(self) -> int:
        return len(self.names)

    def allocation(self) -> np.ndarray:
        """The (4, n) matrix mapping rotor controls to ``(F_z, tau_x, tau_y, tau_z)``."""
        return np.vstack([self.force_body[:, 2], self.torque_body.T])


def free_root_body(info: ModelInfo) -> int:
    """Id of the first body with a free joint (the vehicle). Raises ModelError if none."""
    for j, t in enumerate(np.asarray(info.jnt_type)):
        if int(t) == 0:  # JOINT_FREE
            return int(info.jnt_bodyid[j])
    raise ModelError(f"model {info.name!r} has no free joint: no vehicle to fly")


def _subtree(info: ModelInfo, root: int) -> list[int]:
    parent = np.asarray(info.body_parentid)
    out = [root]
    for b in range(root + 1, info.nbody):  # MuJoCo orders bodies parents-first
        if int(parent[b]) in out:
            out.append(b)
    return out


def transforms_root_body(info: ModelInfo, root: int) -> dict[int, np.ndarray]:
    """``T_root_b`` (4, 4) of every body ``b`` in ``root``'s subtree at the reference pose."""
    parent = np.asarray(info.body_parentid)
    T = {root: np.eye(4)}
    for b in _subtree(info, root)[1:]:
        T_parent_b = al.transform_from_quat(info.body_quat[b], info.body_pos[b])
        T[b] = T[int(parent[b])] @ T_parent_b
    return T


def rotor_geometry(info: ModelInfo, gear: np.ndarray, trntype: np.ndarray,
                   trnid: np.ndarray, *, names: list[str] | None = None) -> RotorGeometry:
    """Find the thrust actuators and express them in the vehicle's body frame.

    Parameters
    ----------
    info : ModelInfo
    gear : (nu, 6) array
        ``actuator_gear`` (see :mod:`attitude_lab.sim.actuators`).
    trntype : (nu,) int array
        ``actuator_trntype``; rotors are site transmissions (``4``).
    trnid : (nu,) int array
        Site id of each site transmission.
    names : list[str], optional
        Restrict to these actuator names (in this order); default: every site actuator
        whose gear has a force component, on a site of the vehicle.

    Raises
    ------
    ModelError
        No rotors, a named actuator missing, or an allocation that cannot produce the four
        independent wrench components.
    """
    gear = np.asarray(gear, dtype=np.float64).reshape(info.nu, 6)
    trntype = np.asarray(trntype).reshape(info.nu)
    trnid = np.asarray(trnid).reshape(info.nu)
    root = free_root_body(info)
    T_root = transforms_root_body(info, root)
    if names is None:
        ids = [i for i in range(info.nu)
               if int(trntype[i]) == 4 and np.linalg.norm(gear[i, :3]) > 0
               and int(info.site_bodyid[trnid[i]]) in T_root]
    else:
        ids = []
        for n in names:
            if n not in info.actuator_names:
                raise ModelError(f"model {info.name!r} has no actuator {n!r}; "
                                 f"actuators: {', '.join(info.actuator_names)}")
            ids.append(info.actuator_names.index(n))
        for i in ids:
            if int(trntype[i]) != 4:
                raise ModelError(f"actuator {info.actuator_names[i]!r} is not a site "
                                 "(thrust) actuator")
    if len(ids) < 4:
        raise ModelError(f"model {info.name!r} has {len(ids)} thrust actuators on site "
                         "transmissions; a multirotor mixer needs at least 4")

    # centre of mass and inertia of the subtree in the root body frame
    masses, coms, inertias = [], [], []
    for b, T_root_b in T_root.items():
        m = float(info.body_mass[b])
        masses.append(m)
        coms.append(al.transform_points(T_root_b, info.body_ipos[b]))
        R_root_inertial = T_root_b[:3, :3] @ al.matrix_from_quat(info.body_iquat[b])
        inertias.append(R_root_inertial @ np.diag(info.body_inertia[b]) @ R_root_inertial.T)
    masses_a = np.array(masses)
    mass = float(masses_a.sum())
    if mass <= 0:
        raise ModelError(f"vehicle body of {info.name!r} has no mass")
    coms_a = np.array(coms)
    c_body = (masses_a[:, None] * coms_a).sum(axis=0) / mass
    J = np.zeros((3, 3))
    for m, c, I_c in zip(masses_a, coms_a, inertias, strict=True):
        d = c - c_body
        J += I_c + m * (float(d @ d) * np.eye(3) - np.outer(d, d))

    p_rotor, f_body, t_body = [], [], []
    for i in ids:
        s = int(trnid[i])
        T_root_site = T_root[int(info.site_bodyid[s])] @ al.transform_from_quat(
            info.site_quat[s], info.site_pos[s])
        R_body_site = T_root_site[:3, :3]
        p = T_root_site[:3, 3]
        F = R_body_site @ gear[i, :3]
        tau = np.cross(p - c_body, F) + R_body_site @ gear[i, 3:]
        p_rotor.append(p)
        f_body.append(F)
        t_body.append(tau)
    geom = RotorGeometry(
        root_body=root, actuator_ids=np.array(ids, dtype=np.int64),
        names=[info.actuator_names[i] for i in ids],
        p_body_rotor=np.array(p_rotor), c_body=c_body, force_body=np.array(f_body),
        torque_body=np.array(t_body), ctrl_range=np.asarray(info.ctrl_range)[ids].copy(),
        mass=mass, inertia_body=J)
    B = geom.allocation()
    sv = np.linalg.svd(B, compute_uv=False)
    if sv[-1] < 1e-9 * max(sv[0], 1e-300):
        raise ModelError(f"the rotors of {info.name!r} cannot produce independent thrust, "
                         "roll, pitch and yaw torques (allocation matrix is singular; "
                         "check the yaw coefficients in the actuator gear)")
    return geom


@dataclass
class MixResult:
    """What the last :meth:`Mixer.mix` call achieved (for logging)."""

    saturated: bool = False
    yaw_scale: float = 1.0
    rp_scale: float = 1.0
    thrust: float = 0.0


@dataclass
class Mixer:
    """Wrench ``(T, tau_x, tau_y, tau_z)`` (body frame, about the CoM) to rotor controls.

    Build with :meth:`from_geometry` (or :meth:`from_model_info`).

    Attributes
    ----------
    geometry : RotorGeometry
    B : (4, n) array
        Allocation matrix, ``wrench = B @ f``.
    B_pinv : (n, 4) array
        Its (pseudo-)inverse.
    last : MixResult
        Saturation information of the last call.
    """

    geometry: RotorGeometry
    B: np.ndarray = field(init=False)
    B_pinv: np.ndarray = field(init=False)
    last: MixResult = field(default_factory=MixResult)

    def __post_init__(self) -> None:
        self.B = self.geometry.allocation()
        self.B_pinv = np.linalg.pinv(self.B)
        rng = self.geometry.ctrl_range
        lo = np.where(np.isfinite(rng[:, 0]), rng[:, 0], -1e30)
        hi = np.where(np.isfinite(rng[:, 1]), rng[:, 1], 1e30)
        self._lo = [float(x) for x in lo]
        self._hi = [float(x) for x in hi]
        self._span = float(min(hi) - max(lo))
        # columns of B_pinv as Python lists: plain float math in the per-step call
        self._uT = [float(x) for x in self.B_pinv[:, 0]]
        self._ux = [float(x) for x in self.B_pinv[:, 1]]
        self._uy = [float(x) for x in self.B_pinv[:, 2]]
        self._uz = [float(x) for x in self.B_pinv[:, 3]]
        self._n = self.geometry.n

    @classmethod
    def from_geometry(cls, geometry: RotorGeometry) -> Mixer:
        return cls(geometry)

    @classmethod
    def from_model_info(cls, info: ModelInfo, gear: np.ndarray, trntype: np.ndarray,
                        trnid: np.ndarray) -> Mixer:
        return cls(rotor_geometry(info, gear, trntype, trnid))

    def wrench(self, f: np.ndarray) -> np.ndarray:
        """``(..., 4)`` wrench ``(F_z, tau_x, tau_y, tau_z)`` of rotor controls ``f (..., n)``."""
        return np.asarray(f, dtype=np.float64) @ self.B.T

    def mix_unconstrained(self, wrench: np.ndarray) -> np.ndarray:
        """``(..., n)`` rotor controls reproducing ``wrench (..., 4)`` exactly (no limits)."""
        return np.asarray(wrench, dtype=np.float64) @ self.B_pinv.T

    def mix(self, thrust: float, tau_x: float, tau_y: float, tau_z: float) -> list[float]:
        """Rotor controls for a commanded wrench, within the actuator limits.

        Parameters
        ----------
        thrust : float
            Collective thrust along body z, newtons.
        tau_x, tau_y, tau_z : float
            Body-frame torques about the centre of mass, N·m.

        Returns
        -------
        list of n floats
            Rotor controls, in the order of ``geometry.actuator_ids``.

        Notes
        -----
        Writing ``f = T u_T + a + s b`` with ``a`` the roll/pitch part and ``b`` the yaw part
        of the inverse allocation: (1) if the spread ``max(a) - min(a)`` exceeds the control
        range, ``a`` is scaled down to fit; (2) the largest yaw fraction ``s`` in [0, 1] that
        still fits is kept; (3) the collective thrust is moved to the nearest value that puts
        every rotor inside its limits; (4) a final clip guards against geometries where
        ``u_T`` is not uniform. Plain float arithmetic: this runs once per simulation step.
        """
        n = self._n
        ux, uy, uz, uT = self._ux, self._uy, self._uz, self._uT
        lo, hi = self._lo, self._hi
        res = self.last
        # fast path: the exact solution is within the limits
        f = [ux[i] * tau_x + uy[i] * tau_y + uz[i] * tau_z + uT[i] * thrust for i in range(n)]
        for i in range(n):
            if not lo[i] <= f[i] <= hi[i]:
                break
        else:
            res.rp_scale = res.yaw_scale = 1.0
            res.thrust = thrust
            res.saturated = False
            return f
        a = [ux[i] * tau_x + uy[i] * tau_y for i in range(n)]
        b = [uz[i] * tau_z for i in range(n)]
        span = self._span
        res.rp_scale = 1.0
        res.yaw_scale = 1.0
        sa = max(a) - min(a)
        if sa > span:
            k = span / sa
            a = [x * k for x in a]
            res.rp_scale = k
        c = [a[i] + b[i] for i in range(n)]
        if max(c) - min(c) > span:
            # largest s with (a_i - a_j) + s (b_i - b_j) <= span for every pair
            s = 1.0
            for i in range(n):
                for j in range(n):
                    db = b[i] - b[j]
                    if db > 1e-15:
                        s = min(s, (span - (a[i] - a[j])) / db)
            s = max(s, 0.0)
            c = [a[i] + s * b[i] for i in range(n)]
            res.yaw_scale = s
        # collective: T in [max (lo - c)/u, min (hi - c)/u] for u > 0
        t_lo, t_hi = -math.inf, math.inf
        for i in range(n):
            u = uT[i]
            if u > 1e-15:
                t_lo = max(t_lo, (lo[i] - c[i]) / u)
                t_hi = min(t_hi, (hi[i] - c[i]) / u)
            elif u < -1e-15:
                t_lo = max(t_lo, (hi[i] - c[i]) / u)
                t_hi = min(t_hi, (lo[i] - c[i]) / u)
        T = thrust
        if t_lo <= t_hi:
            T = min(max(T, t_lo), t_hi)
        f = [min(max(c[i] + T * uT[i], lo[i]), hi[i]) for i in range(n)]
        res.thrust = T
        res.saturated = (res.rp_scale < 1.0 or res.yaw_scale < 1.0 or T != thrust)
        return f
