"""``attitude-lab grade --record FILE.rrd``: the student's orientation as a ghost beside
MuJoCo's body.

Two boxes of the body's size are logged over simulation time: ``world/mujoco/<body>`` at
MuJoCo's pose (xquat, xpos) and ``world/student/<body>`` with the student's orientation, set
``GHOST_OFFSET`` body widths to the side so that both are visible; ``plots/angle_error_deg``
is the angle between the two orientations. One ``send_columns`` call per entity.
Quaternions are converted to rerun's (x, y, z, w) order here and nowhere else.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

import attitude_lab as al
from attitude_lab.errors import RecordingError

GHOST_OFFSET = 3.0  # the ghost sits this many body half-diagonals to the side (+y world)


def write_ghost(path: str | os.PathLike[str], *, body: str, time: np.ndarray,
                q_reference: np.ndarray, p_reference: np.ndarray, q_student: np.ndarray,
                half_size: tuple[float, float, float], title: str = "") -> str:
    """Write the ghost recording; return a one-line message for the user.

    Parameters
    ----------
    path : path
        ``.rrd`` file to write.
    body : str
        Body name (entity path component).
    time : (N,) array
        Simulation time, seconds.
    q_reference, q_student : (N, 4) arrays
        MuJoCo's and the student's ``q_world_body`` (w, x, y, z); NaN rows of
        ``q_student`` (failed calls) are left out of the ghost.
    p_reference : (N, 3) array
        MuJoCo's ``p_world_body``.
    half_size : (3,) floats
        Box half extents, metres.
    title : str
        Shown as a text entry at the start.
    """
    import rerun as rr

    path = Path(path)
    if path.suffix != ".rrd":
        raise RecordingError(f"--record needs a .rrd file name, got {path}")
    t = np.asarray(time, dtype=np.float64)
    order = np.argsort(t, kind="stable")
    t = t[order]
    q_ref = al.quat_normalize(np.asarray(q_reference, dtype=np.float64)[order])
    p_ref = np.asarray(p_reference, dtype=np.float64)[order]
    q_stu = np.asarray(q_student, dtype=np.float64)[order]
    ok = np.all(np.isfinite(q_stu), axis=1) & (np.linalg.norm(np.nan_to_num(q_stu),
                                                              axis=1) > 1e-9)
    hs = np.asarray(half_size, dtype=np.float64)
    offset = np.array([0.0, GHOST_OFFSET * float(np.linalg.norm(hs)), 0.0])

    rec = rr.RecordingStream(application_id="attitude_lab_grade")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        rec.save(str(path))
    except Exception as e:
        raise RecordingError(f"cannot write {path}: {e}") from None
    base = f"world/mujoco/{body}"
    ghost = f"world/student/{body}"
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(base, rr.Boxes3D(half_sizes=[hs], colors=[[200, 160, 60]],
                             fill_mode="solid", labels=["MuJoCo"]), static=True)
    rec.log(ghost, rr.Boxes3D(half_sizes=[hs], colors=[[80, 160, 255]],
                              labels=["your code"]), static=True)
    if title:
        rec.log("notes", rr.TextDocument(title), static=True)
    idx = [rr.TimeColumn("sim_time", duration=t)]
    rec.send_columns(base, indexes=idx, columns=rr.Transform3D.columns(
        translation=p_ref, quaternion=al.quat_wxyz_to_xyzw(q_ref)))
    if ok.any():
        idx_ok = [rr.TimeColumn("sim_time", duration=t[ok])]
        q_ok = al.quat_normalize(q_stu[ok])
        rec.send_columns(ghost, indexes=idx_ok, columns=rr.Transform3D.columns(
            translation=p_ref[ok] + offset, quaternion=al.quat_wxyz_to_xyzw(q_ok)))
        err = np.degrees(al.quat_angle_between(q_ok, q_ref[ok]))
        rec.send_columns("plots/angle_error_deg", indexes=idx_ok,
                         columns=rr.Scalars.columns(scalars=err))
        worst = f"max angle error {float(err.max()):.3g} deg"
    else:
        worst = "no usable orientation from your code"
    rec.flush()
    rec.disconnect()
    return f"wrote {path}: MuJoCo's {body} and your ghost over {len(t)} samples ({worst})"
