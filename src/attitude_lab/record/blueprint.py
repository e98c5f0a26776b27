"""The default layout stored in every recording: a 3D view beside plots.

Left: the 3D view of the body tree (with each free body's path drawn up to the time cursor)
above the event log. Right: tabs of time series — attitude (quaternion, ZYX Euler), rates
(body angular velocity, joint rates), check errors (log10, with tolerances), conservation
(energy / angular-momentum drift), controls and sensors where the model has them.
"""

from __future__ import annotations

from typing import Any

import rerun.blueprint as rrb

from attitude_lab.record import schema as sc


def default_blueprint(info: Any, sink: Any | None = None) -> rrb.Blueprint:
    """The blueprint for a recording of ``info`` (a ModelInfo).

    Parameters
    ----------
    info : ModelInfo
    sink : RerunSink, optional
        Used to leave out tabs for things the sink does not log (no controls, no sensors).
    """
    everything = rrb.VisibleTimeRange(
        sc.TIMELINE_STEP,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    view3d = rrb.Spatial3DView(origin=sc.WORLD, name="3D (body tree)",
                               time_ranges=[everything] if getattr(sink, "free_bodies", [])
                               else None)
    left = rrb.Vertical(view3d, rrb.TextLogView(origin=sc.EVENTS, name="events"),
                        row_shares=[4, 1])
    attitude = rrb.Tabs(
        rrb.TimeSeriesView(origin=f"{sc.PLOTS}/attitude/quat",
                           name="attitude: quaternion (w, x, y, z)"),
        rrb.TimeSeriesView(origin=f"{sc.PLOTS}/attitude/euler_zyx",
                           name="attitude: ZYX Euler (yaw, pitch, roll) [rad]"),
    )
    rates = rrb.TimeSeriesView(origin=f"{sc.PLOTS}/rates", name="rates [rad/s]")
    lower: list[Any] = [
        rrb.TimeSeriesView(origin=f"{sc.PLOTS}/checks", name="check errors (log10) and tolerances"),
        rrb.TimeSeriesView(origin=f"{sc.PLOTS}/conservation", name="energy / momentum drift"),
    ]
    if info.nu:
        lower.append(rrb.TimeSeriesView(origin=f"{sc.PLOTS}/controls", name="controls"))
    if info.sensor_names:
        lower.append(rrb.TimeSeriesView(origin=f"{sc.PLOTS}/sensors", name="sensors"))
    right = rrb.Vertical(attitude, rates, rrb.Tabs(*lower, active_tab=0))
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        rrb.TimePanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )
