"""Flight scenarios in a recording: the estimator's and controller's per-step series.

The recorder (:class:`~attitude_lab.record.sink.RerunSink`, given the flight's series as
``flight=``) copies the rows of every chunk's steps with ``flight.rows(chunk.step)`` and
logs, with one ``send_columns`` call per entity:

- ``/plots/flight``: every series in one float64 list per row (``FlightSeries:dense``,
  bit-exact; the series side by side in the order of the ``flight_series`` property, which
  gives their widths; :func:`attitude_lab.record.schema.series_columns`). The blueprint plots
  each component through a ``.[i]`` selector, named per component (``estimate/q_world_body``
  -> ``qw qx qy qz``; ``estimate/error_deg`` is the angle between the estimated and MuJoCo's
  true attitude, degrees);
- ``/world/flight/estimate``: the estimated attitude as a ghost of the vehicle (its geoms as
  wireframes, and its axes), placed beside the true body (:data:`GHOST_OFFSET` axis lengths
  along world +y) at the true position, so the two can be compared in the 3D view;
- ``/world/flight/setpoint``: the attitude set-point as a set of axes on the true body.

The flight's series are filled by the pipeline before any sink sees the chunk
(:meth:`attitude_lab.flight.flight.Flight.observe`), so what is recorded does not depend on
the order of the sinks. Quaternions are converted to rerun's (x, y, z, w) order here (with
:func:`attitude_lab.quat_wxyz_to_xyzw`) and nowhere else in this module.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import rerun as rr

import attitude_lab as al
from attitude_lab.record import schema as sc
from attitude_lab.record.columns import component_column, pose_columns, row_lists, time_columns
from attitude_lab.record.geometry import geom_archetypes, geom_body
from attitude_lab.record.layout import Layout
from attitude_lab.record.paths import PathWriter
from attitude_lab.record.scene import LABEL_OFFSET

#: The ghost sits this many axis lengths of the vehicle to the side (+y world).
GHOST_OFFSET = 1.5
ESTIMATE_KEY = "estimate/q_world_body"
SETPOINT_KEY = "setpoint/q_world_body"
#: The position set-point: drawn as the reference path beside the flown path.
REFERENCE_KEY = "setpoint/p_world"
ERROR_KEY = "estimate/error_deg"
GHOST_COLOR = [80, 160, 255, 160]
SETPOINT_COLOR = [250, 200, 40, 255]


class FlightRecorder:
    """Copies a flight's series per chunk and logs them (used by the recorder).

    Parameters
    ----------
    series : FlightSeries
        ``rows(step) -> (n, width)`` float64 copy of those steps' series side by side (in
        ``layout.flight_widths`` order), and ``config`` (JSON-able dict).
    layout : Layout
        Made with the series' widths and the vehicle's body.
    """

    def __init__(self, series: Any, layout: Layout, paths: PathWriter | None = None) -> None:
        self.paths = paths if paths is not None else PathWriter()
        self.series = series
        self.layout = layout
        self.widths = dict(layout.flight_widths)
        self.columns = layout.flight_columns
        self.width = sum(self.widths.values())
        self.root = int(layout.flight_root)
        self.axis_length = layout.axis_length(self.root)
        self.offset = np.array([0.0, GHOST_OFFSET * self.axis_length, 0.0])

    # --- static ---------------------------------------------------------------------------
    def log_static(self, rec: rr.RecordingStream) -> None:
        """The ghost's geoms and axes (the series are named by the blueprint)."""
        info = self.layout.info
        if ESTIMATE_KEY in self.widths:
            rec.log(sc.ESTIMATE_GHOST, rr.TransformAxes3D(self.axis_length), static=True)
            rec.log(f"{sc.ESTIMATE_GHOST}/label", rr.Points3D(
                [[0.0, 0.0, LABEL_OFFSET * self.axis_length]], labels=["estimate (ghost)"],
                colors=[GHOST_COLOR],
                radii=rr.Radius.ui_points(3.0), show_labels=True), static=True)
            for i, g in enumerate(info.geoms):
                if geom_body(g, info) != self.root:
                    continue
                drawn = geom_archetypes(g, color=GHOST_COLOR,
                                        fill=rr.components.FillMode.MajorWireframe)
                if drawn is None:
                    continue
                gname = g.get("name") or f"geom{i}"
                for a in drawn:
                    rec.log(f"{sc.ESTIMATE_GHOST}/geoms/{rr.escape_entity_path_part(gname)}",
                            a, static=True)
        if SETPOINT_KEY in self.widths:
            rec.log(sc.SETPOINT_AXES, rr.TransformAxes3D(1.3 * self.axis_length), static=True)
            rec.log(sc.SETPOINT_AXES, rr.Points3D([[0.0, 0.0, 0.0]], colors=[SETPOINT_COLOR],
                                                  radii=rr.Radius.ui_points(4.0),
                                                  labels=["set-point"], show_labels=True),
                    static=True)
        if REFERENCE_KEY in self.widths:
            rec.log(sc.REFERENCE_PATH, rr.LineStrips3D.from_fields(
                colors=[SETPOINT_COLOR], radii=rr.Radius.ui_points(1.5)), static=True)

    def properties(self) -> dict[str, Any]:
        """Recording properties describing the flight (JSON strings)."""
        cfg = getattr(self.series, "config", {}) or {}
        return {"flight_config": json.dumps(cfg, default=str),
                "flight_series": json.dumps(self.widths)}

    # --- per chunk ------------------------------------------------------------------------
    def copy(self, chunk: Any) -> np.ndarray:
        """(caller's thread) the rows of ``chunk.step`` of every series, side by side: one
        (n, width) float64 matrix."""
        rows = np.asarray(self.series.rows(np.asarray(chunk.step, dtype=np.int64)),
                          dtype=np.float64)
        if rows.shape != (len(chunk.step), self.width):
            raise ValueError(f"flight series rows of shape {rows.shape}, expected "
                             f"({len(chunk.step)}, {self.width})")
        return rows

    def send(self, rec: rr.RecordingStream, rows: np.ndarray, xpos: np.ndarray,
             idx: list[rr.TimeColumn], step: np.ndarray | None = None,
             time: np.ndarray | None = None) -> None:
        """(worker thread) the series, the estimate ghost and the set-point axes.

        Parameters
        ----------
        rows : (n, width) array
            From :meth:`copy`.
        xpos : (n, nbody, 3) array
            MuJoCo's body positions (the ghost is drawn at the true position).
        step, time : (n,) arrays, optional
            The rows' steps and times: with them, the position set-point is drawn as the
            reference path (every ``layout.path_stride`` steps).
        """
        rec.send_columns(sc.FLIGHT_PLOTS, indexes=idx,
                         columns=[component_column(sc.FLIGHT_COMPONENT, sc.FLIGHT_ARCHETYPE,
                                                   row_lists(rows))],
                         strict=True)
        p_true = xpos[:, self.root]
        if REFERENCE_KEY in self.columns:
            a, b = self.columns[REFERENCE_KEY]
            keep = np.flatnonzero(step % self.layout.path_stride == 0) if step is not None \
                else np.zeros(0, dtype=np.int64)
            ref = rows[keep, a:b]
            ok = np.all(np.isfinite(ref), axis=1)
            keep, ref = keep[ok], ref[ok]
            if keep.size and time is not None:
                self.paths.send(rec, sc.REFERENCE_PATH, time_columns(step[keep], time[keep]),
                                ref)
        for path, key, off in ((sc.ESTIMATE_GHOST, ESTIMATE_KEY, self.offset),
                               (sc.SETPOINT_AXES, SETPOINT_KEY, None)):
            if key not in self.columns:
                continue
            a, b = self.columns[key]
            q = rows[:, a:b]
            ok = np.all(np.isfinite(q), axis=1)
            if not ok.all():    # rows the policy has not written (never in a normal run)
                q = np.where(ok[:, None], q, np.array([1.0, 0.0, 0.0, 0.0]))
            q = al.quat_normalize(q)
            p = p_true + off if off is not None else p_true
            rec.send_columns(path, indexes=idx,
                             columns=pose_columns(p, al.quat_wxyz_to_xyzw(q)), strict=True)
