"""What the 3D view says about itself: labels on the moving bodies and, on a free body, its
principal axes of inertia (minor, intermediate, major) as labelled arrows.

Everything here is static (logged once, carried along by the bodies' transforms).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

import attitude_lab as al
from attitude_lab.record.layout import Layout

#: Principal moments closer than this (relative) are not told apart: no arrows.
DISTINCT_MOMENTS = 1e-3
AXIS_COLORS = [[230, 60, 60], [60, 200, 60], [70, 110, 240]]
AXIS_NAMES = ("minor", "intermediate", "major")
#: A body's name label sits this many axis lengths from its origin along its z axis (below
#: for MuJoCo's bodies, above for a flight's estimate ghost), so that labels do not overlap.
LABEL_OFFSET = 0.9
#: Principal-axis names sit this far along their arrows (1: at the tip).
TIP_LABEL_AT = 1.08


def principal_axes(info: Any, body: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The principal axes of ``body`` in its body frame, sorted by moment.

    Returns
    -------
    (moments, axes) or None
        ``moments`` (3,) ascending, kg m²; ``axes`` (3, 3) whose ROWS are the unit axes
        (body frame). None when two moments are equal (the axes are not unique).
    """
    moments = np.asarray(info.body_inertia[body], dtype=np.float64)
    if not np.all(np.isfinite(moments)) or moments.max() <= 0:
        return None
    order = np.argsort(moments)
    m = moments[order]
    if np.min(np.diff(m)) <= DISTINCT_MOMENTS * m[-1]:
        return None
    R_body_inertial = al.matrix_from_quat(np.asarray(info.body_iquat[body], dtype=np.float64))
    return m, R_body_inertial.T[order]


def log_labels(rec: rr.RecordingStream, layout: Layout) -> None:
    """Label every body moved by a free or ball joint with its name, and draw a free body's
    principal axes of inertia (if its three moments differ)."""
    info = layout.info
    for b, _ in layout.free_bodies + layout.ball_bodies:
        path = layout.body_paths[b]
        # below the body's origin: clear of its axes' labels and of a ghost's label above
        at = [0.0, 0.0, -LABEL_OFFSET * layout.axis_length(b)]
        rec.log(f"{path}/label", rr.Points3D([at], labels=[
            f"{info.body_names[b]} (MuJoCo)"], radii=rr.Radius.ui_points(3.0),
            colors=[[255, 255, 255]], show_labels=True), static=True)
    for b, _ in layout.free_bodies:
        pa = principal_axes(info, b)
        if pa is None:
            continue
        moments, axes = pa
        length = 1.35 * layout.axis_length(b)
        origin = np.asarray(info.body_ipos[b], dtype=np.float64)
        labels = [f"{nm} axis, I = {m:.3g} kg m²" for nm, m in zip(AXIS_NAMES, moments,
                                                                   strict=True)]
        rec.log(f"{layout.body_paths[b]}/principal_axes", rr.Arrows3D(
            origins=np.broadcast_to(origin, (3, 3)), vectors=axes * length,
            colors=AXIS_COLORS, radii=rr.Radius.ui_points(1.5), show_labels=False,
            labels=labels), static=True)
        # the names at the arrows' tips, where the three point apart (drawn at the arrows'
        # middles they overlap each other and the body)
        rec.log(f"{layout.body_paths[b]}/principal_axes/tips", rr.Points3D(
            origin + axes * length * TIP_LABEL_AT, labels=labels, colors=AXIS_COLORS,
            radii=rr.Radius.ui_points(0.0), show_labels=True), static=True)
