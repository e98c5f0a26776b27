"""The default layout stored in every recording: a 3D view beside plots.

Left: the 3D view of the body tree (with each free body's path drawn up to the time cursor)
above the event log. Right: tabs of time series — attitude (quaternion, ZYX Euler), rates
(body angular velocity, joint rates), check errors (log10, with tolerances), conservation
(energy / angular-momentum drift), controls and sensors where the model has them. A flight
scenario adds a row of tabs for the estimator and the controller: the estimate's error
against MuJoCo's attitude (degrees), estimated vs true quaternion, set-points and attitude
error, thrust and torque, IMU readings; the 3D view shows the estimate as a ghost beside the
vehicle (see :mod:`attitude_lab.record.flight`).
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
    rows: list[Any] = [attitude, rates, rrb.Tabs(*lower, active_tab=0)]
    flight = getattr(sink, "flight", None)
    if flight is not None:
        rows.insert(0, _flight_tabs(flight.names))
    right = rrb.Vertical(*rows)
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        rrb.TimePanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


def _flight_tabs(names: list[str]) -> Any:
    """Tabs for a flight scenario's series (only those present in ``names``)."""
    from attitude_lab.record.flight import series_entity

    have = set(names)

    def view(title: str, keys: list[str], extra: tuple[str, ...] = ()) -> Any | None:
        present = [series_entity(k) for k in keys if k in have]
        if not present:
            return None
        return rrb.TimeSeriesView(origin=f"{sc.PLOTS}/flight", name=title,
                                  contents=[*present, *extra])

    tabs = [
        view("estimator: attitude error vs MuJoCo [deg]",
             ["estimate/error_deg", "estimate/tilt_error_deg"]),
        view("estimator: estimated vs true quaternion", ["estimate/q_world_body"],
             (f"{sc.PLOTS}/attitude/quat",)),
        view("controller: set-point quaternion, attitude error [deg]",
             ["setpoint/q_world_body", "control/attitude_error_deg"]),
        view("controller: thrust [N], torque [N m], saturation",
             ["control/thrust_N", "control/torque_body_Nm", "control/saturated"]),
        view("position set-point [m]", ["setpoint/p_world"]),
        view("Euler controller: angles and set-points [deg]",
             ["euler/angles_deg", "euler/setpoint_deg"]),
        view("IMU: gyro [rad/s], accelerometer [m/s²], estimated gyro bias",
             ["imu/gyro_body", "imu/accel_body", "estimate/gyro_bias_body"]),
    ]
    known = {"estimate/error_deg", "estimate/tilt_error_deg", "estimate/q_world_body",
             "setpoint/q_world_body", "control/attitude_error_deg", "control/thrust_N",
             "control/torque_body_Nm", "control/saturated", "setpoint/p_world",
             "euler/angles_deg", "euler/setpoint_deg", "imu/gyro_body", "imu/accel_body",
             "estimate/gyro_bias_body"}
    tabs.append(view("other flight series", sorted(have - known)))
    return rrb.Tabs(*[t for t in tabs if t is not None], active_tab=0, name="flight")
