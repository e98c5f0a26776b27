"""Actuator transmissions of a MuJoCo model as plain arrays (gear, transmission type, target).

A thrust actuator on a site with ``gear = (0, 0, 1, 0, 0, k)`` applies ``ctrl`` newtons along
the site's z axis and ``k * ctrl`` newton-metres about it. The harness copies
``actuator_gear/trntype/trnid`` into :class:`~attitude_lab.sim.capture.ModelInfo` (which is
what :mod:`attitude_lab.flight` reads, without MuJoCo); :func:`actuator_table` reads the same
from a compiled model, with names and ranges, for tests and tools.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

# mjtTrn, repeated so callers need not import mujoco.
TRN_JOINT = 0
TRN_JOINTINPARENT = 1
TRN_SLIDERCRANK = 2
TRN_TENDON = 3
TRN_SITE = 4
TRN_BODY = 5
TRN_NAMES = {TRN_JOINT: "joint", TRN_JOINTINPARENT: "jointinparent",
             TRN_SLIDERCRANK: "slidercrank", TRN_TENDON: "tendon", TRN_SITE: "site",
             TRN_BODY: "body"}


@dataclass(frozen=True)
class ActuatorTable:
    """Transmission of every actuator.

    Attributes
    ----------
    names : list[str]
        ``nu`` actuator names (unnamed ones get ``"actuator<i>"``).
    gear : (nu, 6) array
        ``actuator_gear``. For a site transmission: force (0:3) and torque (3:6) per unit
        control, in the SITE frame.
    trntype : (nu,) int array
        ``TRN_SITE``, ``TRN_JOINT``, ... (mjtTrn).
    trntype_names : list[str]
        The same as names (``"site"``, ``"joint"``, ...).
    trnid : (nu,) int array
        Index of the transmission target (site id for ``TRN_SITE``, joint id for
        ``TRN_JOINT``), ``actuator_trnid[:, 0]``.
    refsite : (nu,) int array
        ``actuator_trnid[:, 1]`` (reference site of a site transmission, -1 if none).
    ctrl_range : (nu, 2) array
        Control limits, ``(-inf, inf)`` where ``ctrllimited`` is false.
    """

    names: list[str]
    gear: np.ndarray
    trntype: np.ndarray
    trntype_names: list[str]
    trnid: np.ndarray
    refsite: np.ndarray
    ctrl_range: np.ndarray

    @property
    def nu(self) -> int:
        return len(self.names)


def actuator_table(model: Any) -> ActuatorTable:
    """Read the actuator transmissions of a compiled ``mujoco.MjModel``.

    Parameters
    ----------
    model : mujoco.MjModel

    Returns
    -------
    ActuatorTable
    """
    import mujoco

    nu = int(model.nu)
    names = []
    for i in range(nu):
        n = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
        names.append(n if n else f"actuator{i}")
    trntype = np.array(model.actuator_trntype, dtype=np.int64).reshape(nu)
    trnid = np.array(model.actuator_trnid, dtype=np.int64).reshape(nu, 2)
    limited = np.array(model.actuator_ctrllimited, dtype=bool).reshape(nu)
    rng = np.array(model.actuator_ctrlrange, dtype=np.float64).reshape(nu, 2).copy()
    rng[~limited] = (-np.inf, np.inf)
    return ActuatorTable(
        names=names,
        gear=np.array(model.actuator_gear, dtype=np.float64).reshape(nu, 6).copy(),
        trntype=trntype,
        trntype_names=[TRN_NAMES.get(int(t), str(int(t))) for t in trntype],
        trnid=trnid[:, 0].copy(),
        refsite=trnid[:, 1].copy(),
        ctrl_range=rng,
    )
