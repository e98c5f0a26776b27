"""The default layout stored in every recording: a 3D view beside plots of the whole run.

Left: the 3D view of the body tree (each free body's path drawn up to the time cursor, the
initial eye set from the scene's extent) above the event log (step, level, text). Right:
tabs of time series, each showing the WHOLE run (an explicit visible time range and time
axis, with the time cursor as a vertical line): attitude (quaternion, ZYX Euler, body rates
of the bodies moved by a free or ball joint; the other bodies in their own tab), check
errors (log10, each check's tolerance a thin line of its colour, under the same name so
that the legend has one entry per check), energy / momentum drift with its tolerance (only
for a torque-free body), controls and sensors where the model has them. A flight scenario
adds a row of tabs for the estimator and the controller. Only tabs for data the recording
holds are added. A failed check is drawn red and thick, named ``... FAILED``.

The recorder stores this blueprint after the first chunk (the run's checks, the scene's
extent so far; a live viewer gets one when the stream opens) and again at the end only
where it changed: checks failed (drawn red), or the scene outgrew the first framing
(:func:`reframe_needed`). A blueprint is ~0.4 MB of the file: storing it once where one
will do keeps a 100,000-step recording from growing by 1-3 %. The last one stored is the
file's default.

Quaternions, rates, controls and sensors are drawn straight from the float64 columns of
``/raw/mujoco`` (rerun's component mappings: a line-plot visualizer told which component
to read), so the recording stores them once; the views name and colour the series.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import (
    ComponentSourceKind,
    TextLogColumn,
    TimelineColumn,
    VisualizerComponentMapping,
)

from attitude_lab.checks.suite import CHECKS
from attitude_lab.record import schema as sc
from attitude_lab.record.layout import Layout, series_labels

#: Checks whose names end so measure conservation over the run (the drift tab): the
#: torque-free body's ``angular_momentum_drift`` and ``kinetic_energy_drift``. (The
#: per-step ``kinetic_energy`` / ``subtree_angmom`` comparisons with MuJoCo are ordinary
#: checks, plotted with the others.)
DRIFT_SUFFIX = "_drift"
#: A failed check's series: this colour, this width, its name with this suffix.
FAILED_COLOR = (255, 40, 40)
FAILED_WIDTH = 3.0
FAILED_SUFFIX = " FAILED"
#: Where the legends go: top right, over the end of the run (the check errors' legend is
#: top left, above the tolerances, in a fixed log10 range).
LEGEND = rrb.PlotLegend(corner=rrb.Corner2D.RightTop)
#: Height of the check-error row against the other rows of the right column when there
#: are three (a flight's tabs, attitude, checks); 1 with two.
CHECKS_ROW_SHARE = 1.6
ERROR_PLOT_RANGE = (-20.0, 2.0)
#: Time series views show the whole run on the step timeline.
WHOLE_RUN = rrb.VisibleTimeRange(sc.TIMELINE_STEP, start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.infinite())
#: Paths in the 3D view: from the start up to the time cursor.
UP_TO_CURSOR = rrb.VisibleTimeRange(sc.TIMELINE_STEP, start=rrb.TimeRangeBoundary.infinite(),
                                    end=rrb.TimeRangeBoundary.cursor_relative())

#: Series colours, cycled (Tableau 10: distinct, readable on the dark background).
PALETTE = [(78, 121, 167), (242, 142, 43), (225, 87, 89), (118, 183, 178), (89, 161, 79),
           (237, 201, 72), (176, 122, 161), (255, 157, 167), (156, 117, 95), (186, 176, 172)]


def _mapping(component: str, selector: str | None = None) -> Any:
    return VisualizerComponentMapping(target="Scalars:scalars",
                                      source_kind=ComponentSourceKind.SourceComponent,
                                      source_component=component, selector=selector)


def whole_run_view(name: str, contents: Sequence[str], overrides: dict[str, Any], *,
                   legend: Any = LEGEND, y_range: tuple[float, float] | None = None) -> Any:
    """A time series view of the whole run (explicit visible time range and x axis), the
    time cursor drawn as a vertical line."""
    axis_y = rrb.ScalarAxis(range=y_range) if y_range is not None else None
    return rrb.TimeSeriesView(
        origin="/", contents=list(contents), name=name, overrides=overrides,
        time_ranges=[WHOLE_RUN], plot_legend=legend, axis_y=axis_y,
        axis_x=rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                                     end=rrb.TimeRangeBoundary.infinite())))


def series_lines(component: str, names: list[str], visible: list[bool] | None = None
                 ) -> Any:
    """A line-plot visualizer reading all its series from ``component`` (a list of numbers
    per row) instead of ``Scalars``: rerun's component mapping."""
    colors = [PALETTE[i % len(PALETTE)] for i in range(len(names))]
    return rr.SeriesLines(names=names, colors=colors, visible_series=visible).visualizer(
        mappings=[_mapping(component)])


def dense_series(start: int, names: list[str], visible: list[bool] | None = None, *,
                 component: str | None = None, palette_start: int = 0,
                 colors: Sequence[tuple[int, int, int]] | None = None,
                 widths: Sequence[float] | None = None,
                 indices: Sequence[int] | None = None) -> list[Any]:
    """One line-plot visualizer per series ``start + indices[i]`` (default ``start + i``) of
    a list-per-row column (``MujocoState:dense`` unless ``component`` is given): the
    ``.[i]`` selector picks one number out of each row's list."""
    comp = component or sc.raw_component(sc.DENSE_FIELD)
    out = []
    for i, name in enumerate(names):
        color = colors[i] if colors is not None else PALETTE[(palette_start + i) % len(PALETTE)]
        k = indices[i] if indices is not None else i
        lines = rr.SeriesLines(names=[name], colors=[color],
                               widths=[widths[i]] if widths is not None else None,
                               visible_series=[visible[i]] if visible is not None else None)
        out.append(lines.visualizer(mappings=[_mapping(comp, f".[{start + k}]")]))
    return out


#: A view maps at most this many series (one visualizer each).
MAX_SERIES_PER_VIEW = 64


def dense_view(info: Any, field: str, title: str, names: list[str],
               keep: Iterable[int] | None = None) -> Any | None:
    """A whole-run view of the series ``keep`` (default all) of one field of
    ``MujocoState:dense``, at most :data:`MAX_SERIES_PER_VIEW`; None if none."""
    start = sc.dense_columns(info)[field][0]
    idx = list(keep if keep is not None else range(len(names)))[:MAX_SERIES_PER_VIEW]
    if not idx:
        return None
    vis = dense_series(start, [names[i] for i in idx], indices=idx)
    return whole_run_view(title, [sc.RAW], {sc.RAW: vis})


def framing(lo: Sequence[float], hi: Sequence[float], size: float) -> tuple[np.ndarray, float]:
    """``(center, radius)`` of a scene inside the box ``lo``..``hi`` (world, metres) holding
    bodies of about ``size`` metres: what :func:`eye_for_extent` frames."""
    lo_a, hi_a = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    center = 0.5 * (lo_a + hi_a)
    radius = 0.5 * float(np.linalg.norm(hi_a - lo_a)) + float(size)
    return center, max(radius, 1e-3)


def reframe_needed(old: tuple[np.ndarray, float] | None,
                   new: tuple[np.ndarray, float] | None) -> bool:
    """Whether a view framed for ``old`` (``(center, radius)``, or None: no eye) shows the
    scene ``new`` badly enough to store the layout again: the scene grew by more than 20 %
    or its centre moved by more than a tenth of the old radius."""
    if new is None:
        return False
    if old is None:
        return True
    (c0, r0), (c1, r1) = old, new
    return r1 > 1.2 * r0 or float(np.linalg.norm(c1 - c0)) > 0.1 * r0


def eye_for_extent(lo: Sequence[float], hi: Sequence[float], size: float) -> Any:
    """The 3D view's initial eye for a scene inside the box ``lo``..``hi`` (world, metres)
    holding bodies of about ``size`` metres: looking at the box centre from the front left,
    a little above, far enough that the whole box plus ``size`` fits in the view."""
    center, radius = framing(lo, hi, size)
    direction = np.array([1.0, -1.6, 0.8])
    direction /= np.linalg.norm(direction)
    # rerun's default vertical field of view is ~55 deg: at 2 radii the box fills most of it
    eye = center + 2.0 * radius * direction
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=eye.tolist(),
                             look_target=center.tolist(), eye_up=[0.0, 0.0, 1.0])


def scene_size(layout: Layout) -> float:
    """The size (metres) the 3D view leaves around the scene's extent: three axis lengths of
    the largest free body."""
    return 3.0 * max((layout.axis_length(b) for b, _ in layout.free_bodies), default=0.2)


def events_view() -> Any:
    """The event log: level and text, which starts with the step (rerun's step column is
    too narrow to read; no entity-path column)."""
    return rrb.TextLogView(
        origin=sc.EVENTS, name="events",
        columns=rrb.TextLogColumns(
            timeline_columns=[TimelineColumn(sc.TIMELINE_STEP, visible=False),
                              TimelineColumn(sc.TIMELINE_TIME, visible=False)],
            text_log_columns=[TextLogColumn("LogLevel"), TextLogColumn("Body"),
                              TextLogColumn("EntityPath", visible=False)]))


def suite_check_names() -> list[str]:
    """The names of the suite's checks, in its order (what a run's error plot shows unless
    the run's checks differ)."""
    return [nm for _, group in CHECKS for nm in group]


def is_conservation(name: str) -> bool:
    """Whether check ``name`` measures conservation (plotted in the drift tab)."""
    return name.lower().endswith(DRIFT_SUFFIX)


def default_blueprint(layout: Layout, checks: list[str] | None = None, *,
                      full: bool = True, drift: bool | None = None,
                      failed: Iterable[str] = (), extent: tuple[Any, Any] | None = None
                      ) -> rrb.Blueprint:
    """The blueprint for a recording laid out as ``layout``.

    Parameters
    ----------
    layout : Layout
        The recording's layout: series names, which series are in the first plots, the
        flight series.
    checks : list[str], optional
        The checks whose errors are recorded, in column order (default: the suite's).
    full : bool
        False: only the 3D view, the events and the check errors.
    drift : bool, optional
        Whether the recording holds energy / momentum drift (default ``layout.drift``).
    failed : iterable of str
        Checks that failed: drawn red and thick.
    extent : (lo, hi), optional
        World box (metres) holding the scene: the 3D view's initial eye is set from it.
    """
    info = layout.info
    names = layout.series if full else {}
    checks = list(checks) if checks is not None else suite_check_names()
    failed = set(failed)
    drift = layout.drift if drift is None else drift
    eye = None
    if extent is not None:
        eye = eye_for_extent(extent[0], extent[1], scene_size(layout))
    view3d = rrb.Spatial3DView(origin=sc.WORLD, name="3D: MuJoCo's bodies",
                               time_ranges=[UP_TO_CURSOR] if layout.free_bodies else None,
                               eye_controls=eye)
    left = rrb.Vertical(view3d, events_view(), row_shares=[3, 1])

    rows: list[Any] = []
    if full and layout.flight_widths:
        rows.append(_flight_tabs(layout))
    if full:
        attitude = attitude_views(layout)
        if attitude:
            rows.append(rrb.Tabs(*attitude, active_tab=0, name="attitude"))
    lower = [check_error_view(checks, failed)]
    cons = [nm for nm in checks if is_conservation(nm)]
    if cons and drift:
        lower.append(drift_view(cons, failed))
    if full:
        for field, title in (("ctrl", "controls"), ("sensordata", "sensors")):
            if field in names:
                shown = layout.visible.get(field)
                keep = [i for i in range(len(names[field])) if shown is None or shown[i]]
                v = dense_view(info, field, title, names[field], keep)
                if v is not None:
                    lower.append(v)
    rows.append(rrb.Tabs(*lower, active_tab=0, name="checks"))
    # under a flight's tabs the check errors get the most height: their legend (a dozen
    # checks) then sits above the errors of a passing run instead of over them
    right = rrb.Vertical(*rows, row_shares=[1.0] * (len(rows) - 1) + [
        CHECKS_ROW_SHARE if len(rows) >= 3 else 1.0])
    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[1, 1]),
        rrb.TimePanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


def attitude_views(layout: Layout) -> list[Any]:
    """Quaternion, ZYX Euler and rate views of the shown bodies, then one tab for the other
    bodies' quaternions and joint rates (if there are others)."""
    info, names, visible = layout.info, layout.series, layout.visible
    out: list[Any] = []

    def split(field: str) -> tuple[list[int], list[int]]:
        n = len(names.get(field, []))
        vis = visible.get(field) or [True] * n
        return [i for i in range(n) if vis[i]], [i for i in range(n) if not vis[i]]

    body = ", ".join(info.body_names[b] for b in layout.shown_bodies)
    if "xquat" in names:
        shown, _ = split("xquat")
        v = dense_view(info, "xquat", f"attitude: q_world_body of {body} (w, x, y, z)",
                       names["xquat"], shown)
        if v is not None:
            out.append(v)
    if "euler_zyx" in names:
        labels = names["euler_zyx"]     # float32: the whole list, one visualizer
        vis = [series_lines(sc.plots_component("euler_zyx"), labels)] if labels else []
        if vis:
            out.append(whole_run_view(f"attitude: ZYX Euler (yaw, pitch, roll) of {body} [rad]",
                                      [sc.PLOTS_DERIVED], {sc.PLOTS_DERIVED: vis}))
    if "qvel" in names:
        shown, _ = split("qvel")
        v = dense_view(info, "qvel", "rates: ω in the body frame, joint rates [rad/s]",
                       names["qvel"], shown)
        if v is not None:
            out.append(v)
    # the rest: other bodies' quaternions, free-joint linear velocities, other joints
    _, q_other = split("xquat")
    _, v_other = split("qvel")
    if q_other or v_other:
        vis = []
        if q_other:
            start = sc.dense_columns(info)["xquat"][0]
            vis += dense_series(start, [names["xquat"][i] for i in q_other], indices=q_other)
        if v_other:
            start = sc.dense_columns(info)["qvel"][0]
            vis += dense_series(start, [names["qvel"][i] for i in v_other], indices=v_other,
                                palette_start=len(vis))
        out.append(whole_run_view("other bodies: quaternions, velocities [m/s], joint rates",
                                  [sc.RAW], {sc.RAW: vis[:MAX_SERIES_PER_VIEW]}))
    return out


def _styles(checks: list[str], failed: set[str]
            ) -> tuple[list[str], list[tuple[int, int, int]], list[float]]:
    """Series names, colours and widths of the checks (failed ones red, thick)."""
    labels = [nm + (FAILED_SUFFIX if nm in failed else "") for nm in checks]
    colors = [FAILED_COLOR if nm in failed else PALETTE[i % len(PALETTE)]
              for i, nm in enumerate(checks)]
    widths = [FAILED_WIDTH if nm in failed else 1.5 for nm in checks]
    return labels, colors, widths


def check_error_view(checks: list[str], failed: Iterable[str] = ()) -> Any:
    """log10 of each check's error (``/plots/derived``, ``Plots:log10_errors``) with its
    tolerance (``/plots/checks/tolerances``) as a thin line of the same colour and name.
    The conservation checks are not in these columns (the drift view plots them)."""
    checks = [nm for nm in checks if not is_conservation(nm)]
    labels, colors, widths = _styles(checks, set(failed))
    # float32 plot columns: one visualizer for the whole list (rerun 0.41 draws nothing for
    # a ``.[i]`` selector on a float32 list)
    errors = [rr.SeriesLines(names=labels, colors=colors, widths=widths).visualizer(
        mappings=[_mapping(sc.plots_component("log10_errors"))])]
    # the tolerances: one Scalars instance per check (all checks, in column order)
    tol = rr.SeriesLines(names=labels, colors=colors, widths=[0.75] * len(checks))
    fails = rr.SeriesPoints(names=[f"{nm}{FAILED_SUFFIX}" for nm in checks],
                            colors=[FAILED_COLOR] * len(checks), marker_sizes=[4.0] * len(checks),
                            markers=["cross"] * len(checks))
    # a fixed range keeps the top free for the legend (errors of a passing run lie low);
    # with failures the range follows the data
    return whole_run_view("check errors, log10 (thin: tolerance; crosses: failed steps)",
                          [sc.PLOTS_DERIVED, sc.TOLERANCES, sc.FAILURES],
                          {sc.PLOTS_DERIVED: errors, sc.TOLERANCES: [tol.visualizer()],
                           sc.FAILURES: [fails.visualizer()]},
                          legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop),
                          y_range=None if set(failed) else ERROR_PLOT_RANGE)


def drift_view(cons: list[str], failed: Iterable[str] = ()) -> Any:
    """Relative energy / momentum drift (``Plots:drift``, linear, no unit) with each
    check's tolerance (``/plots/checks/drift_tolerances``) as a thin line."""
    labels, colors, widths = _styles(cons, set(failed))
    rel = {"kinetic_energy_drift": " |ΔE|/E0", "angular_momentum_drift": " |ΔL|/|L0|"}
    labels = [lb + rel.get(nm, "") for lb, nm in zip(labels, cons, strict=True)]
    lines = [rr.SeriesLines(names=labels, colors=colors, widths=widths).visualizer(
        mappings=[_mapping(sc.plots_component("drift"))])]
    tol = [rr.SeriesLines(names=labels, colors=colors, widths=[0.75] * len(cons)
                          ).visualizer()]
    return whole_run_view("energy / momentum drift, relative [1] (thin: tolerance)",
                          [sc.PLOTS_DERIVED, sc.DRIFT_TOLERANCES],
                          {sc.PLOTS_DERIVED: lines, sc.DRIFT_TOLERANCES: tol})


def _flight_tabs(layout: Layout) -> Any:
    """Tabs for a flight scenario's series (only those the run has)."""
    info = layout.info
    raw_names, raw_visible = layout.series, layout.visible
    have = set(layout.flight_widths)
    columns = layout.flight_columns

    def view(title: str, keys: list[str], with_true_quat: bool = False) -> Any | None:
        present = [k for k in keys if k in have]
        if not present:
            return None
        vis = []
        for k in present:
            a, b = columns[k]
            vis += dense_series(a, series_labels(k, b - a), component=sc.FLIGHT_COMPONENT,
                                palette_start=len(vis))
        overrides = {sc.FLIGHT_PLOTS: vis}
        contents = [sc.FLIGHT_PLOTS]
        if with_true_quat and "xquat" in raw_names:
            start = sc.dense_columns(info)["xquat"][0]
            shown = [i for i, v in enumerate(raw_visible.get("xquat")
                                             or [True] * len(raw_names["xquat"])) if v]
            overrides[sc.RAW] = dense_series(start, [f"true {raw_names['xquat'][i]}"
                                                     for i in shown], indices=shown,
                                             palette_start=len(vis))
            contents.append(sc.RAW)
        return whole_run_view(title, contents, overrides)
    tabs = [
        view("estimator: attitude error vs MuJoCo [deg]",
             ["estimate/error_deg", "estimate/tilt_error_deg"]),
        view("estimator: estimated vs true quaternion", ["estimate/q_world_body"],
             with_true_quat=True),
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


# ------------------------------------------------------------------------ the report layout
#: ``snapshot --report``: the viewer's window, in logical points (A4 portrait, 1:√2), and
#: its UI zoom, so that the figure's text reads at about 7 pt when printed 17 cm wide
#: (the page adds a caption and the legends: about 1240 x 1754 px, A4 at 150 dpi).
REPORT_WINDOW = (1240, 1690)
REPORT_ZOOM_STEPS = 5        # egui's zoom-in command: +0.1 each, so 1.5x
#: The time-series views of a report, by the start of their titles, in page order: the
#: attitude (quaternion, ZYX Euler angles), a grading ghost's angle error, the check errors,
#: a torque-free body's energy / momentum drift (its conservation checks).
REPORT_PLOTS = ("attitude: q_world_body", "attitude: ZYX Euler", "your error",
                "check errors", "energy / momentum drift")
#: Heights of the report's rows, relative to one plot.
REPORT_SHARE_3D = 1.9
REPORT_SHARE_TEXT = 0.45
#: The check errors get more: their legend (one entry per check) sits above the errors.
REPORT_SHARE_ERRORS = 1.5


def report_blueprint(stored: dict[str, Any], new_id: Any = None) -> dict[str, Any]:
    """The report layout, made from a recording's layout as the viewer reads it.

    ``stored`` is the JSON form of a blueprint (rerun's
    :meth:`rerun.experimental.ViewerClient.get_blueprint`: entity path -> archetype ->
    field). The report keeps the recording's own views with all their settings (the whole
    run, the eye, failed checks in red) and stacks, top to bottom: the 3D view, the
    :data:`REPORT_PLOTS` that the recording has, and a text document (a grading ghost's
    "what was graded"); the other views, tabs and panels are left out.

    Parameters
    ----------
    stored : dict
        The recording's blueprint (not modified).
    new_id : callable, optional
        Makes the new container's id (default: a random UUID string).

    Returns
    -------
    dict
        The blueprint to hand to ``ViewerClient.set_blueprint``.

    Raises
    ------
    ValueError
        The blueprint has no 3D view and no plot of the report (not an attitude-lab layout).
    """
    import uuid

    views: dict[str, dict[str, Any]] = {}
    for key, value in stored.items():
        parts = key.strip("/").split("/")
        if len(parts) == 2 and parts[0] == "view" and "ViewBlueprint" in value:
            views[parts[1]] = value["ViewBlueprint"]

    def find(pred: Any) -> list[str]:
        return sorted((vid for vid, v in views.items() if pred(v)),
                      key=lambda vid: str(views[vid].get("display_name", "")))

    space = find(lambda v: v.get("class_identifier") == "3D")[:1]
    plots: list[str] = []
    for prefix in REPORT_PLOTS:
        plots += find(lambda v, p=prefix: v.get("class_identifier") == "TimeSeries"
                      and str(v.get("display_name", "")).startswith(p))
    text = find(lambda v: v.get("class_identifier") == "TextDocument")[:1]
    keep = space + plots + text
    if not space and not plots:
        raise ValueError("the recording's layout has no 3D view and none of the report's "
                         "plots")
    shares = ([REPORT_SHARE_3D] * len(space)
              + [REPORT_SHARE_ERRORS if str(views[v].get("display_name", "")).startswith(
                  "check errors") else 1.0 for v in plots]
              + [REPORT_SHARE_TEXT] * len(text))
    root = str((new_id or uuid.uuid4)())
    out: dict[str, Any] = {}
    for key, value in stored.items():
        parts = key.strip("/").split("/")
        if parts[0] == "container" or (parts[0] == "view" and parts[1] not in keep):
            continue
        out[key] = value
    out[f"/container/{root}"] = {"ContainerBlueprint": {
        "container_kind": "Vertical", "contents": [f"view/{vid}" for vid in keep],
        "row_shares": shares}}
    viewport = dict(stored.get("/viewport", {}).get("ViewportBlueprint", {}))
    viewport["root_container"] = root
    out["/viewport"] = {"ViewportBlueprint": viewport}
    for vid in plots:     # the page draws the legends above the plots (they hide no data)
        out[f"/view/{vid}/PlotLegend"] = {"PlotLegend": {"visible": False}}
    for panel in ("/blueprint_panel", "/selection_panel"):
        out[panel] = {"PanelBlueprint": {"state": "Hidden"}}
    time_panel = dict(stored.get("/time_panel", {}).get("TimePanelBlueprint", {}))
    time_panel["state"] = "Hidden"
    out["/time_panel"] = {"TimePanelBlueprint": time_panel}
    return out


def report_panels(layout: dict[str, Any]
                  ) -> list[tuple[str, str, list[tuple[str, tuple[int, int, int]]]]]:
    """The views of a report layout (:func:`report_blueprint`), top to bottom, with the
    legend of each time-series view.

    Returns
    -------
    list of (view id, title, legend)
        ``legend``: ``(series name, (r, g, b))`` of each visible line series, in the view's
        order, each name once (a check's tolerance line shares its error's name); empty
        for a view that is not a plot.
    """
    root = layout["/viewport"]["ViewportBlueprint"]["root_container"]
    contents = layout[f"/container/{root}"]["ContainerBlueprint"]["contents"]
    out = []
    for ref in contents:
        vid = ref.split("/", 1)[1]
        view = layout[f"/view/{vid}"]["ViewBlueprint"]
        out.append((vid, str(view.get("display_name", "")), _legend(layout, vid)))
    return out


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list) else ([] if value is None else [value])


def _rgb(color: Any) -> tuple[int, int, int]:
    """``"#rrggbb"`` / ``"#rrggbbaa"`` or a packed 0xRRGGBBAA integer to (r, g, b)."""
    if isinstance(color, str) and color.startswith("#") and len(color) >= 7:
        return int(color[1:3], 16), int(color[3:5], 16), int(color[5:7], 16)
    if isinstance(color, int):
        return (color >> 24) & 255, (color >> 16) & 255, (color >> 8) & 255
    return (200, 200, 200)


def _legend(layout: dict[str, Any], vid: str) -> list[tuple[str, tuple[int, int, int]]]:
    prefix = f"/view/{vid}/ViewContents/overrides/"
    entries: list[tuple[str, tuple[int, int, int]]] = []
    seen: set[str] = set()
    for key, value in layout.items():
        if not key.startswith(prefix) or not key.endswith("/visualizers"):
            continue
        for iid in _as_list(value.get("ActiveVisualizers", {}).get("instruction_ids")):
            lines = layout.get(f"{key}/{iid}", {}).get("SeriesLines")
            if not lines:
                continue
            names = _as_list(lines.get("names"))
            colors = _as_list(lines.get("colors"))
            visible = _as_list(lines.get("visible_series"))
            for i, name in enumerate(names):
                if (i < len(visible) and visible[i] is False) or name in seen:
                    continue
                seen.add(name)
                entries.append((str(name), _rgb(colors[i] if i < len(colors) else None)))
    return entries
