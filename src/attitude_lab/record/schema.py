"""What an attitude-lab recording contains: entity paths, component names, versions.

The writer (:mod:`attitude_lab.record.sink`) and the reader (:mod:`attitude_lab.record.reader`)
both use these names, so they cannot drift apart. Everything here is plain Python/NumPy; rerun
is imported only by the modules that need it.

Layout of a recording (entity paths)::

    /world                          ViewCoordinates (z up), root of the body tree
    /world/<body>/<child>/...       one entity per body, mirroring the model's body tree:
                                    Transform3D per step (pose in the PARENT body's frame,
                                    float32, quaternion x, y, z, w), TransformAxes3D (static)
    /world/<body>/.../geoms/<geom>  static Transform3D (geom pose in the body frame) and the
                                    geom's shape (Boxes3D, Ellipsoids3D, Capsules3D, ...)
    /world/paths/<body>             each free body's path: one LineStrips3D segment per row
    /plots/attitude/quat/<body>     q_world_body components (w, x, y, z), Scalars
    /plots/attitude/euler_zyx/<body>  intrinsic z-y-x angles (yaw, pitch, roll), rad
    /plots/rates/omega_body/<body>  free/ball joint angular velocity in the body frame, rad/s
    /plots/rates/joints             hinge/slide joint velocities
    /plots/checks/<check>           log10 of each check's per-step error, and of its tolerance
    /plots/conservation/<check>     energy / angular-momentum drift (linear) with tolerance
    /plots/controls                 ctrl
    /plots/sensors/<sensor>         sensordata slices
    /plots/flight/<series>          flight scenarios only: the estimator's and controller's
                                    per-step series (estimate/q_world_body, estimate/error_deg,
                                    setpoint/q_world_body, control/thrust_N, ...), float64
    /world/flight/estimate          flight scenarios only: the estimated attitude as a ghost
                                    of the vehicle (wireframe geoms, axes) beside it
    /world/flight/setpoint          flight scenarios only: the attitude set-point (axes) on
                                    the vehicle (see :mod:`attitude_lab.record.flight`)
    /events                         TextLog: gimbal lock entered/left, check failures, abort
    /model                          static: ModelInfo as JSON (``ModelInfo:info_json``)
    /model/mjcf                     static TextDocument: the model's XML
    /raw/mujoco                     float64 MuJoCo data of every step, bit-exact (see below)
    /__properties/attitude_lab      recording properties (versions, model, run settings,
                                    final report as JSON)

``/raw/mujoco`` holds one row per step: the :class:`~attitude_lab.sim.capture.Chunk` fields
packed into one fixed-size list of float64 (``MujocoState:dense``, layout
:func:`dense_layout`). Two kinds of redundancy are stored sparsely (an empty batch on rows
where the value is implied), losslessly:

- ``qpos_next[k]``/``qvel_next[k]`` are stored only where they differ bitwise from row
  ``k+1``'s ``qpos``/``qvel`` (always on a chunk's last row);
- the world body (index 0) is stored only where its ``xpos/xquat/xmat`` differ bitwise from
  (0, 0, 0), (1, 0, 0, 0) and the identity;
- ``xmat``, ``site_xpos`` and ``site_xmat`` are rebuilt from ``xpos``/``xquat`` with
  MuJoCo's own operation order (:func:`predict_kinematics`) and stored only on rows where
  that differs bitwise from what MuJoCo produced.

The first row of every written chunk carries ``MujocoState:checksum``: per stored array, the
wrapping sum and the XOR of its float64 bit patterns, and the chunk's row count, so that a
corrupt payload is detected when the recording is read back.
"""

from __future__ import annotations

import base64
import dataclasses
import json
from typing import Any

import numpy as np

#: Bumped when the layout above changes incompatibly.
RECORDING_FORMAT = 1

APPLICATION_ID = "attitude-lab"

WORLD = "/world"
PATHS = "/world/paths"
PLOTS = "/plots"
EVENTS = "/events"
MODEL = "/model"
MODEL_XML = "/model/mjcf"
RAW = "/raw/mujoco"
PROPERTY_NAME = "attitude_lab"
PROPERTY_ENTITY = "/__properties/" + PROPERTY_NAME

TIMELINE_STEP = "step"
TIMELINE_TIME = "sim_time"

RAW_ARCHETYPE = "attitude_lab.MujocoState"
MODEL_ARCHETYPE = "attitude_lab.ModelInfo"
INFO_JSON = "ModelInfo:info_json"


def raw_component(field: str) -> str:
    """Component identifier of a raw float64 field, e.g. ``"MujocoState:qpos"``."""
    return f"MujocoState:{field}"


#: Chunk fields packed, in this order, into one (n, W) float64 matrix ``MujocoState:dense``
#: (xpos/xquat: bodies 1..nbody-1; the world body is stored sparsely). ``xmat`` and the site
#: poses are rebuilt from these (:func:`predict_kinematics`) and stored only where the
#: rebuild misses a bit.
DENSE_FIELDS = ("time", "qpos", "qvel", "ctrl", "sensordata", "xpos", "xquat")
DENSE_FIELD = "dense"
#: Chunk fields stored sparsely (see module docstring).
NEXT_FIELDS = ("qpos_next", "qvel_next")
WORLD_FIELD = "world_kinematics"     # sparse (16,) = xpos(3), xquat(4), xmat(9) of body 0
XMAT_FIELD = "xmat_exceptions"       # sparse (9 * (nbody - 1),) rows the rebuild misses
SITE_POS_FIELD = "site_xpos_exceptions"    # sparse (3 * nsite,)
SITE_MAT_FIELD = "site_xmat_exceptions"    # sparse (9 * nsite,)
CHECKSUM_FIELD = "checksum"          # uint64 on a chunk's first row, see checksum()
#: Arrays covered by the checksum, in order: as stored, then the rebuilt arrays as captured
#: (the reader rebuilds them and verifies).
CHECKSUM_PARTS = (DENSE_FIELD, WORLD_FIELD, *NEXT_FIELDS, XMAT_FIELD, SITE_POS_FIELD,
                  SITE_MAT_FIELD)
CHECKSUM_REBUILT = ("xmat", "site_xpos", "site_xmat")

#: The world body's xpos (3), xquat (4), xmat (9) as MuJoCo sets them.
WORLD_KINEMATICS = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
                             1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])


def aligned_sites(info: Any) -> np.ndarray:
    """Indices of the sites whose frame has the body's orientation (``site_quat`` exactly
    (1, 0, 0, 0)): MuJoCo copies the body's ``xmat`` for them."""
    q = np.asarray(info.site_quat, dtype=np.float64).reshape(-1, 4)
    return np.flatnonzero(np.all(q == np.array([1.0, 0.0, 0.0, 0.0]), axis=1))


def _quat2mat_cm(w: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray,
                 out: np.ndarray) -> np.ndarray:
    """``mju_quat2Mat`` on component-major arrays: ``out[k]`` (k = 0..8, row-major entry)
    from the quaternion components (same shapes), with MuJoCo 4's operation order."""
    q00, q01, q02, q03 = w * w, w * x, w * y, w * z
    q11, q12, q13 = x * x, x * y, x * z
    q22, q23, q33 = y * y, y * z, z * z
    a, b = q00 - q22, q11 - q33
    np.add(a, b, out=out[0])
    np.subtract(q33, q11, out=b)
    np.add(a, b, out=out[8])
    np.subtract(q00 + q22, q11 + q33, out=out[4])
    # 2 * (u - v): the doubling is exact, so (u - v) * 2 has the same bits
    for k, u, v, sign in ((1, q12, q03, -1), (2, q13, q02, 1), (3, q12, q03, 1),
                          (5, q23, q01, -1), (6, q13, q02, -1), (7, q23, q01, 1)):
        (np.add if sign > 0 else np.subtract)(u, v, out=out[k])
        out[k] *= 2.0
    # mju_quat2Mat returns the exact identity for the unit quaternion (1, 0, 0, 0)
    cand = np.flatnonzero(w.reshape(-1) == 1.0)
    if cand.size:
        xs, ys, zs = x.reshape(-1)[cand], y.reshape(-1)[cand], z.reshape(-1)[cand]
        hit = cand[(xs == 0.0) & (ys == 0.0) & (zs == 0.0)]
        if hit.size:
            where = np.unravel_index(hit, w.shape)     # out may be a non-contiguous view
            for k in range(9):
                out[k][where] = 1.0 if k in (0, 4, 8) else 0.0
    return out


def mujoco_quat2mat(q: np.ndarray) -> np.ndarray:
    """``mju_quat2Mat`` with MuJoCo 4's operation order (its bits, not just its value).

    Parameters
    ----------
    q : (..., 4) array, (w, x, y, z)

    Returns
    -------
    (..., 3, 3) array
    """
    q = np.asarray(q, dtype=np.float64)
    qc = np.ascontiguousarray(np.moveaxis(q, -1, 0))           # (4, ...) contiguous
    out = _quat2mat_cm(qc[0], qc[1], qc[2], qc[3], np.empty((9, *q.shape[:-1])))
    return np.ascontiguousarray(np.moveaxis(out, 0, -1)).reshape(*q.shape[:-1], 3, 3)


def _mulquat_cm(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, ...]:
    """``mju_mulQuat(a, b)`` on component-major (4, ...) arrays; returns the 4 components."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return ((a0 * b0 - a1 * b1) + (-a2 * b2 - a3 * b3),
            (a0 * b1 + a1 * b0) + (a2 * b3 - a3 * b2),
            (a0 * b2 - a1 * b3) + (a2 * b0 + a3 * b1),
            (a0 * b3 + a1 * b2) + (-a2 * b1 + a3 * b0))


def mujoco_mulquat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``mju_mulQuat(a, b)`` = a ⊗ b with MuJoCo 4's operation order. (..., 4) (w, x, y, z)."""
    a = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    b = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(_mulquat_cm(a, b), axis=-1)


def predict_kinematics(info: Any, xpos: np.ndarray, xquat: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's ``xmat``, ``site_xpos``, ``site_xmat`` from ``xpos``/``xquat``, bit for bit.

    Evaluated with the operation order of MuJoCo 4's ``mju_quat2Mat``, ``mju_mulQuat``,
    ``mju_mulMatVec3`` + ``mju_addTo3`` (aligned sites copy the body's ``xmat``). Measured
    here: every bit reproduced for the bundled and test models except ~4e-5 of rotated-site
    rows; rows that differ are stored as exceptions, and the reader checks the rebuilt arrays
    against the checksum of the captured ones, so the round trip is exact either way.
    Computed on component-major (contiguous) arrays, a few whole-chunk NumPy calls (the
    recorder runs beside the checking thread: fewer, larger calls contend less for the GIL).

    Parameters
    ----------
    xpos : (n, nbody, 3) array
    xquat : (n, nbody, 4) array

    Returns
    -------
    xmat : (n, nbody, 3, 3) array
    site_xpos : (n, nsite, 3) array
    site_xmat : (n, nsite, 3, 3) array
    """
    n, nb = xquat.shape[0], xquat.shape[1]
    sb = np.asarray(info.site_bodyid, dtype=np.int64)
    ns = sb.size
    qc = np.ascontiguousarray(np.asarray(xquat, dtype=np.float64).transpose(2, 0, 1))
    Mc = np.empty((9, n, nb))                                                # (9, n, nb)
    # the world body (index 0) is (1, 0, 0, 0) in MuJoCo: its matrix is the identity
    world_ident = bool(np.all(qc[0, :, 0] == 1.0) and not np.any(qc[1:, :, 0]))
    if world_ident and nb > 1:
        Mc[:, :, 0] = np.eye(3).reshape(9, 1)
        sub = qc[:, :, 1:]
        _quat2mat_cm(sub[0], sub[1], sub[2], sub[3], Mc[:, :, 1:])
    else:
        _quat2mat_cm(qc[0], qc[1], qc[2], qc[3], Mc)
    xmat = np.ascontiguousarray(Mc.transpose(1, 2, 0)).reshape(n, nb, 3, 3)
    if not ns:
        return xmat, np.empty((n, 0, 3)), np.empty((n, 0, 3, 3))
    p = np.asarray(info.site_pos, dtype=np.float64).reshape(-1, 3)
    qs = np.asarray(info.site_quat, dtype=np.float64).reshape(-1, 4)
    Ms = Mc[:, :, sb]                                                        # (9, n, ns)
    pc = np.ascontiguousarray(np.asarray(xpos, dtype=np.float64)[:, sb].transpose(2, 0, 1))
    pos_c = np.empty((3, n, ns))
    for i in range(3):
        np.add(Ms[3 * i] * p[:, 0] + Ms[3 * i + 1] * p[:, 1] + Ms[3 * i + 2] * p[:, 2],
               pc[i], out=pos_c[i])
    smat_c = Ms                         # aligned sites: the body's xmat (a copy already)
    rot = np.setdiff1d(np.arange(ns), aligned_sites(info))
    if rot.size:
        qr = qc[:, :, sb[rot]]                                               # (4, n, r)
        w, x, y, z = _mulquat_cm(qr, qs[rot].T[:, None, :])
        smat_c[:, :, rot] = _quat2mat_cm(w, x, y, z, np.empty((9, n, rot.size)))
    site_xpos = np.ascontiguousarray(pos_c.transpose(1, 2, 0))
    site_xmat = np.ascontiguousarray(smat_c.transpose(1, 2, 0)).reshape(n, ns, 3, 3)
    return xmat, site_xpos, site_xmat


def dense_layout(info: Any) -> list[tuple[str, int]]:
    """``[(field, width), ...]`` of the ``MujocoState:dense`` matrix for a model."""
    nsd = int(np.sum(info.sensor_dim)) if len(info.sensor_dim) else 0
    nb1 = info.nbody - 1
    return [("time", 1), ("qpos", info.nq), ("qvel", info.nv), ("ctrl", info.nu),
            ("sensordata", nsd), ("xpos", 3 * nb1), ("xquat", 4 * nb1)]


def checksum(arrays: list[np.ndarray], n_rows: int) -> np.ndarray:
    """Per array: wrapping sum and XOR of its float64 bit patterns; then the row count.

    Parameters
    ----------
    arrays : list of float64 arrays
        The arrays as stored (:data:`CHECKSUM_PARTS`: the dense matrix, then the sparse
        values).
    n_rows : int
        Rows (steps) of the chunk.

    Returns
    -------
    (2 * len(arrays) + 1,) uint64 array; the last entry is ``n_rows``.
    """
    out = []
    for a in arrays:
        words = np.ascontiguousarray(a, dtype=np.float64).view(np.uint64).reshape(-1)
        out.append(np.sum(words, dtype=np.uint64) if words.size else np.uint64(0))
        out.append(np.bitwise_xor.reduce(words) if words.size else np.uint64(0))
    out.append(np.uint64(n_rows))
    return np.array(out, dtype=np.uint64)


# --- ModelInfo <-> JSON (exact: arrays as base64 of their bytes) ------------------------------

def _encode(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        return {"__ndarray__": base64.b64encode(a.tobytes()).decode("ascii"),
                "dtype": a.dtype.str, "shape": list(a.shape)}
    if isinstance(x, dict):
        return {str(k): _encode(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_encode(v) for v in x]
    if isinstance(x, np.generic):
        return _encode(x.item())
    if isinstance(x, float) and not np.isfinite(x):
        return {"__float__": repr(x)}
    return x


def _decode(x: Any) -> Any:
    if isinstance(x, dict):
        if "__ndarray__" in x:
            raw = base64.b64decode(x["__ndarray__"])
            return np.frombuffer(raw, dtype=np.dtype(x["dtype"])).reshape(x["shape"]).copy()
        if "__float__" in x:
            return float(x["__float__"])
        return {k: _decode(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_decode(v) for v in x]
    return x


def model_info_to_json(info: Any) -> str:
    """Serialize a :class:`~attitude_lab.sim.capture.ModelInfo` except its ``xml`` (stored
    separately as a text document). Arrays are stored as their bytes, so the round trip is
    exact."""
    d = {k: v for k, v in vars(info).items() if k != "xml"}   # fields + attached extras
    return json.dumps(_encode(d), separators=(",", ":"))


def model_info_from_json(text: str, xml: str) -> Any:
    """Inverse of :func:`model_info_to_json`; raises ``KeyError`` naming a missing field."""
    from attitude_lab.sim.capture import ModelInfo

    d = _decode(json.loads(text))
    kwargs = {}
    for f in dataclasses.fields(ModelInfo):
        if f.name == "xml":
            kwargs["xml"] = xml
        elif f.name in d:
            kwargs[f.name] = d[f.name]
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise KeyError(f.name)
    info = ModelInfo(**kwargs)
    declared = {f.name for f in dataclasses.fields(ModelInfo)}
    for k, v in d.items():
        if k not in declared:   # extras the harness attaches (qpos0, torque_free, ...)
            object.__setattr__(info, k, v)
    return info


def parse_rrd_header(head: bytes) -> tuple[str, tuple[int, int, int, int]] | None:
    """Rerun version of an .rrd stream header, or None if ``head`` is not one.

    An .rrd file starts with the FourCC ``b"RRF2"``, then the writing rerun's version as four
    bytes (major, minor, patch, build flags), then four bytes of encoding options.
    """
    if len(head) < 12 or head[:4] != b"RRF2":
        return None
    major, minor, patch, meta = head[4], head[5], head[6], head[7]
    text = f"{major}.{minor}.{patch}"
    if meta:
        text += f" (pre-release flag {meta:#04x})"
    return text, (major, minor, patch, meta)
