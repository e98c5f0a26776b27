"""The rerun sink: streams a checked run to a .rrd file and/or a viewer, chunk by chunk.

:class:`RerunSink` is what :func:`attitude_lab.record.outputs.open_recorder` returns. The
pipeline calls ``add(chunk, checks)`` for every chunk, then ``finish(report)`` or
``abort(reason, partial_report)``.
Every chunk goes out with a handful of ``send_columns`` calls (one per entity), never one
``log`` call per step. ``add`` packs the chunk (its stored fields into one dense matrix) and
sends it on the caller's thread: rerun encodes and writes on its own threads, and a worker
thread of ours (as until December 2026) only contended with the checks for the GIL and the
two cores (measured: recorded / floor 1.67 / 1.42 with it, 1.42 / 1.35 without). Memory
stays bounded on long runs: nothing is kept per chunk. The layout of the recording is
documented in :mod:`attitude_lab.record.schema`.

Cost (``bench/bench_record.py``, 100,000 steps, 2-core machine, December 2026): the goal
is stated against a floor measured in the same run (the run writing only one Transform3D per
body and the float64 state straight to rerun): recorded / floor at most 1.3. Measured
1.41-1.46 (free body) and 1.33-1.36 (quadrotor): NOT met (issue 14 is open on it). Per
step (a 100,000-step run minus a one-chunk run) it is 1.30-1.36 and 1.26-1.30; the rest is a
fixed ~36 / ~50 ms, nearly all of it the one stored layout (built ~10 ms, serialised by
rerun ~20 ms, however many views the model needs). The work of a chunk is on the caller's
thread (the checking thread): packing the stored fields and the row hash, the plots, the
events; rerun's file encoder (Arrow IPC, LZ4) runs on its own thread, on the core the
simulation shares. Format 2 keeps plots from repeating the MuJoCo data (the blueprint maps
them onto ``MujocoState:dense``), does not store xmat and the site poses (the reader
rebuilds and hash-checks them), and uses one wide float64 column: ~284 / 537 kB per 1,000
steps (the layout stored once: ~280 / 536 kB on a 300,000-step run).

Quaternions: the project's (w, x, y, z) become rerun's (x, y, z, w) only in this layer
(``record/``), with :func:`attitude_lab.quat_wxyz_to_xyzw`.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr

import attitude_lab as al
from attitude_lab.checks.report import ChunkCheck, Report
from attitude_lab.errors import RecordingError
from attitude_lab.record import schema as sc
from attitude_lab.record.blueprint import (
    default_blueprint,
    framing,
    is_conservation,
    reframe_needed,
    scene_size,
)
from attitude_lab.record.columns import (
    fixed_size_lists,
    list_column,
    pose_columns,
    raw_column,
    row_lists,
    scalars,
    text_log_columns,
    time_columns,
)
from attitude_lab.record.flight import FlightRecorder
from attitude_lab.record.geometry import geom_archetypes, geom_body
from attitude_lab.record.hashing import HashPlan
from attitude_lab.record.layout import Layout
from attitude_lab.record.packing import Packed, pack
from attitude_lab.record.paths import PathWriter
from attitude_lab.record.properties import run_properties
from attitude_lab.record.scene import log_labels
from attitude_lab.record.spells import FlagSpells
from attitude_lab.record.target import RecordingTarget, bytes_per_step, flush_or_fail
from attitude_lab.record.verdict import failed_objectives, verdict_text
from attitude_lab.sim.versions import versions

#: Failure events logged per check before further ones are only counted.
MAX_FAILURE_EVENTS = 20
#: log10 floor for plotting zero errors.
LOG10_FLOOR = -20.0


def _shared_euler(checks: list[ChunkCheck], n: int, nbody: int) -> np.ndarray | None:
    """The ZYX Euler angles of bodies 1..nbody-1 if a check already computed them.

    A check may hand derived per-step values to the recorder as ``check.values`` (a dict);
    ``values["euler_zyx"]`` must be ``al.euler_from_quat(chunk.xquat[:, 1:], "zyx",
    intrinsic=True)``, shape (n, nbody - 1, 3) (yaw, pitch, roll) — what the Euler
    round-trip check computes anyway — so that the recorder does not compute them a second
    time. None when no check provides them.
    """
    for c in checks:
        e = (getattr(c, "values", None) or {}).get("euler_zyx")
        if e is not None:
            e = np.asarray(e, dtype=np.float64)
            if e.shape == (n, nbody - 1, 3):
                return e
    return None


class RerunSink:
    """Record a checked run with rerun (see :mod:`attitude_lab.record.schema` for the layout).

    Parameters
    ----------
    info : ModelInfo
        The model being simulated.
    run_info : dict
        The run's settings and versions as the pipeline made them
        (:func:`attitude_lab.pipeline.run_info`), stored in the recording properties. A
        missing ``versions`` entry is filled in here.
    save : path or RecordingTarget, optional
        Write the recording to this .rrd file, through a partial file renamed at the end
        and under its lock (:mod:`attitude_lab.record.target`); a path is made into a
        :class:`RecordingTarget` here (which refuses a file another live run writes).
    grpc_url : str, optional
        Also stream to the viewer or proxy at this ``rerun+http://.../proxy`` URL.
    description : str, optional
        Where the stream goes, for the messages of ``finish``/``abort``.
    flight : FlightSeries, optional
        The series of a flight flown in this run (:attr:`attitude_lab.flight.flight.Flight.
        series`): recorded too, with the estimated attitude as a ghost beside the true body
        and the set-points (:mod:`attitude_lab.record.flight`).
    """

    def __init__(self, info: Any, run_info: dict[str, Any], *,
                 save: Path | RecordingTarget | None = None,
                 grpc_url: str | None = None, description: str | None = None,
                 flight: Any | None = None) -> None:
        if save is None and grpc_url is None:
            raise ValueError("RerunSink needs a file to save to or a viewer URL")
        self.info = info
        self.run_info = dict(run_info)
        self.run_info.setdefault("versions", versions())
        self.target = (save if isinstance(save, RecordingTarget) or save is None
                       else RecordingTarget(save))
        self.path = self.target.path if self.target is not None else None
        self.grpc_url = grpc_url
        self.description = description
        self._closed = False
        self._steps = 0
        self._last_step = -1
        self._last_time = math.nan
        self._time0 = 0.0
        self._flag_spells: dict[tuple[str, str], FlagSpells] = {}
        self._fail_state: dict[str, bool] = {}
        self._fail_events: dict[str, int] = {}
        self._paths = PathWriter()
        self._over_info: set[str] = set()
        self._tolerance_end: int | None = None   # last step of the tolerance lines sent
        self._check_names: list[str] | None = None
        self._created = _dt.datetime.now(_dt.UTC)
        self.layout = Layout.from_model(
            info, flight_widths=getattr(flight, "widths", None),
            flight_root=getattr(flight, "root", None))
        self._hash = HashPlan(info)
        self.flight = FlightRecorder(flight, self.layout, self._paths) \
            if flight is not None else None
        # bytes one step adds to the file (an upper estimate), to stop before the disk fills
        self.step_bytes = bytes_per_step(self.layout.dense_width,
                                         sum((getattr(flight, "widths", None) or {}).values()),
                                         len(self.layout.plot_bodies), 16)

        self.rec = rr.RecordingStream(sc.APPLICATION_ID, recording_id=str(uuid.uuid4()))
        sinks: list[Any] = []
        if self.target is not None:
            sinks.append(rr.FileSink(str(self.target.partial)))
        if grpc_url is not None:
            sinks.append(rr.GrpcSink(grpc_url))
        # the layout goes into the file once the first chunk says what it holds (checks,
        # drift, the scene's extent): see _send_blueprint; a live viewer gets one now
        self._blueprint_sent: tuple[Any, ...] | None = None
        self.rec.set_sinks(*sinks, default_blueprint=default_blueprint(self.layout)
                           if grpc_url is not None else None)
        self._log_static()
        self._send_properties(status="running")
        # static data goes through rerun's batcher: write it out now, so that even a run that
        # is killed (no footer, no final properties) leaves a file that names its model
        flush_or_fail(self.rec.flush, self.target, str(self.path or grpc_url))

    # --- static content -----------------------------------------------------------------------

    def _log_static(self) -> None:
        rec = self.rec
        info = self.info
        lay = self.layout
        name = f"{info.name} {self._created.strftime('%Y-%m-%d %H:%M:%S')} UTC"
        rec.send_recording_name(name)
        rec.log(sc.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for b in range(1, info.nbody):
            rec.log(lay.body_paths[b], rr.TransformAxes3D(lay.axis_length(b)), static=True)
        self._log_geoms()
        palette = [[230, 120, 40, 255], [40, 160, 230, 255], [120, 200, 60, 255],
                   [200, 60, 160, 255]]
        for i, (b, _) in enumerate(lay.free_bodies):
            rec.log(f"{sc.PATHS}/{lay.body_label[b]}",
                    # colour and width only: static strips would hide the temporal ones
                    rr.LineStrips3D.from_fields(colors=[palette[i % len(palette)]],
                                                radii=rr.Radius.ui_points(2.0)),
                    static=True)
        log_labels(rec, lay)
        if self.flight is not None:
            self.flight.log_static(rec)
        rec.log(sc.MODEL, rr.AnyValues(**{sc.INFO_JSON: sc.model_info_to_json(info),
                                         "format": sc.RECORDING_FORMAT}), static=True)
        rec.log(sc.MODEL_XML, rr.TextDocument(info.xml or "", media_type="text/plain"),
                static=True)

    def _log_geoms(self) -> None:
        rec = self.rec
        info = self.info
        for i, g in enumerate(info.geoms):
            b = geom_body(g, info)
            gname = g.get("name") or f"geom{i}"
            path = f"{self.layout.body_paths[b]}/geoms/{rr.escape_entity_path_part(gname)}"
            drawn = geom_archetypes(g)
            if drawn is None:
                continue   # hfield, sdf, mesh without vertices: not drawn
            for a in drawn:
                rec.log(path, a, static=True)

    def _send_properties(self, status: str, report: Report | None = None,
                         reason: str | None = None) -> None:
        props = run_properties(self.info, self.run_info, status=status, report=report,
                               reason=reason, steps_recorded=self._steps,
                               created_utc=self._created.isoformat())
        if self.flight is not None:
            props.update(self.flight.properties())
        self.rec.send_property(sc.PROPERTY_NAME, rr.AnyValues(**props))

    # --- per chunk ----------------------------------------------------------------------------

    def add(self, chunk: Any, checks: list[ChunkCheck]) -> None:
        """Send one chunk: the float64 data, poses, plots and events (see schema)."""
        if self._closed:
            raise RecordingError("recording already closed")
        if len(chunk) == 0:
            return
        packed = self._pack(chunk)
        if self.flight is not None:
            packed.flight = self.flight.copy(chunk)
        if self.target is not None:   # DiskFull now, while the file is still whole
            self.target.ensure_room(len(chunk), self.step_bytes, steps=self._steps,
                                    last_step=self._last_step, flush=self.rec.flush)
        self._process(packed, checks)

    def _pack(self, chunk: Any) -> Packed:
        """The chunk's stored fields in one dense matrix, the sparse fields and the row hash
        (:func:`~attitude_lab.record.packing.pack`)."""
        return pack(chunk, self.layout, self._hash)

    def _process(self, p: Packed, checks: list[ChunkCheck]) -> None:
        idx = time_columns(p.step, p.time)
        self._send_raw(p, idx)       # the float64 data first: what the reader re-checks
        if self._steps == 0:
            self._time0 = float(p.time[0]) - int(p.step[0]) * float(self.info.timestep)
        self._steps += len(p)
        self._last_step = int(p.step[-1])
        self._last_time = float(p.time[-1])
        self._send_poses(p, idx)
        errors = self._send_plots(p, checks, idx)
        self._send_paths(p, p.step, p.time)
        self._send_events(checks, errors, p.step, p.time)
        if self.flight is not None:
            self.flight.send(self.rec, p.flight, p.xpos_all, idx, p.step, p.time)
        if self._blueprint_sent is None:
            self._send_blueprint()      # the checks and the scene's extent are known now

    def _send_raw(self, p: Packed, idx: list[rr.TimeColumn]) -> None:
        n = len(p)
        first_only = np.zeros(n, dtype=np.int32)
        first_only[0] = 1
        rows = row_lists(p.dense)
        cols = [raw_column(sc.CHUNK_ROWS_FIELD, pa.array(np.array([n], dtype=np.uint64)),
                            first_only),
                raw_column(sc.ROW_HASH_FIELD, pa.array(p.row_hash)),
                raw_column(sc.DENSE_FIELD, rows)]
        for f in (sc.WORLD_FIELD, *sc.NEXT_FIELDS):
            vals, lengths = p.sparse[f]
            if vals.shape[1]:
                cols.append(raw_column(f, fixed_size_lists(vals), lengths))
        self.rec.send_columns(sc.RAW, indexes=idx, columns=cols, strict=True)

    def _send_poses(self, p: Packed, idx: list[rr.TimeColumn]) -> None:
        """One Transform3D column per body: its pose in its PARENT body's frame, float32,
        quaternion x, y, z, w (rerun's order, converted here and only here)."""
        parent = self.layout.body_parent
        for i in range(self.info.nbody - 1):      # body i + 1
            q = p.xquat[:, i]
            pos = p.xpos[:, i]
            par = int(parent[i + 1]) - 1
            if par >= 0:
                # q_parent_body = q_world_parent* ⊗ q_world_body,
                # p_parent_body = R_world_parentᵀ (p_world_body - p_world_parent)
                q_world_parent = p.xquat[:, par]
                pos = al.quat_rotate_inverse(q_world_parent, pos - p.xpos[:, par])
                q = al.quat_multiply(al.quat_conjugate(q_world_parent), q)
            # children of the world body (whose pose is the identity) keep their world pose
            self.rec.send_columns(self.layout.body_paths[i + 1], indexes=idx,
                                  columns=pose_columns(pos, al.quat_wxyz_to_xyzw(q)),
                                  strict=True)

    def _send_plots(self, p: Packed, checks: list[ChunkCheck], idx: list[rr.TimeColumn]
                    ) -> np.ndarray | None:
        """The derived plot columns (``/plots/derived``, float32, one send for all) and the
        tolerance lines. Quaternions, rates, controls and sensors are plotted straight from
        ``/raw/mujoco`` (component mappings in the blueprint). Returns the (n, k) errors of
        the checks (for the events), or None without checks."""
        n = len(p)
        cols: list[rr.ComponentColumn] = []
        if self.layout.plot_bodies:
            pb = np.asarray(self.layout.plot_bodies)
            euler = _shared_euler(checks, n, self.info.nbody)
            if euler is not None:
                euler = euler[:, pb - 1]         # plotted bodies are never the world
            else:
                euler, _ = al.euler_from_quat(p.xquat[:, pb - 1], "zyx", intrinsic=True,
                                              return_lock=True)
            cols.append(list_column(sc.plots_component("euler_zyx"), sc.PLOTS_ARCHETYPE,
                                     euler.reshape(n, -1), np.float32))
        errors = None
        if checks:
            names = [c.name for c in checks]
            if self._check_names is None:
                self._first_checks(checks)
            elif names != self._check_names:
                raise RecordingError(f"the checks changed between chunks: {names} after "
                                     f"{self._check_names}")
            errors = np.empty((n, len(checks)))
            for i, c in enumerate(checks):
                errors[:, i] = c.errors
            # log10 in float32 (plot-only): NaN stays NaN, zero shows at the floor
            # the conservation checks are plotted linearly in the drift tab only
            log_e = np.maximum(errors[:, self._logged], 10.0 ** LOG10_FLOOR
                               ).astype(np.float32)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                np.log10(log_e, out=log_e)
            cols.append(list_column(sc.plots_component("log10_errors"), sc.PLOTS_ARCHETYPE,
                                     log_e, np.float32))
            cons = self._conservation
            if cons and self._drift:   # n/a (NaN) for driven bodies: not recorded
                cols.append(list_column(sc.plots_component("drift"), sc.PLOTS_ARCHETYPE,
                                         errors[:, cons], np.float32))
            if self.grpc_url is not None or self._tolerance_end is None:
                ends = np.asarray(sorted({0, n - 1}))
                self._send_tolerances(p.step[ends], p.time[ends])
        if cols:
            self.rec.send_columns(sc.PLOTS_DERIVED, indexes=idx, columns=cols, strict=True)
        return errors

    @property
    def check_names(self) -> list[str] | None:
        """Names of the checks recorded (None before the first chunk)."""
        return self._check_names

    def _first_checks(self, checks: list[ChunkCheck]) -> None:
        """First chunk: remember the checks, name the tolerance lines, decide whether drift
        is recorded (the conservation checks apply: not NaN) and which errors are plotted:
        every check that applies to this run (a check that is n/a, no items and no value,
        e.g. the RK4 step under Euler, would be an empty legend entry and a column of NaN in
        every row)."""
        names = [c.name for c in checks]
        self._check_names = names
        self._conservation = [i for i, c in enumerate(checks) if is_conservation(c.name)]
        self._logged = [i for i, c in enumerate(checks) if not is_conservation(c.name)
                        and (c.items or not np.isnan(np.asarray(c.errors)).all())]
        self._drift = any(np.isfinite(np.asarray(checks[i].errors)).any()
                          for i in self._conservation)
        self._tolerance = np.asarray([float(c.tolerance) for c in checks])
        self._informational = np.asarray([bool(c.informational) for c in checks], dtype=bool)
        logged = [names[i] for i in self._logged]
        self.rec.log(sc.TOLERANCES, rr.SeriesLines(names=logged, widths=[0.75] * len(logged)),
                     static=True)

    def _framing(self) -> tuple[np.ndarray, float] | None:
        extent = self._paths.extent
        return None if extent is None else framing(*extent, scene_size(self.layout))

    def _send_blueprint(self, failed: tuple[str, ...] = (), *, if_changed: bool = False
                        ) -> None:
        """Store the default blueprint for the run's checks, drift, failures and the extent
        of the scene so far (the last one stored is the file's default).

        ``if_changed``: only if it would differ from the one stored (checks failed that it
        does not draw red, or the scene outgrew its framing, :func:`reframe_needed`). A
        blueprint is ~0.4 MB of the file and ~15 ms: stored once where once will do."""
        drift = getattr(self, "_drift", None)
        frame = self._framing()
        shown = None if self._check_names is None else [
            self._check_names[i] for i in sorted(self._logged + self._conservation)]
        sent = self._blueprint_sent
        if if_changed and sent is not None and sent[:3] == (self._check_names, drift,
                                                            failed) \
                and not reframe_needed(sent[3], frame):
            return
        self.rec.send_blueprint(
            default_blueprint(self.layout, shown, drift=drift, failed=failed,
                              extent=self._paths.extent),
            make_active=False, make_default=True)
        self._blueprint_sent = (self._check_names, drift, failed, frame)

    def _send_tolerances(self, step: np.ndarray, time: np.ndarray) -> None:
        """log10 tolerances as lines through the given steps: a constant line needs only its
        ends, so a file gets the first chunk's first and last step and the run's last one
        (at :meth:`finish`); a live viewer gets each chunk's ends, to draw the line as far
        as the run has come."""
        self._tolerance_end = int(step[-1])
        tol = self._tolerance[self._logged]
        with np.errstate(divide="ignore", invalid="ignore"):
            log_t = np.where((tol > 0) & np.isfinite(tol), np.log10(tol), np.nan)
        ends = np.arange(len(step))
        idx = time_columns(step, time)
        self.rec.send_columns(sc.TOLERANCES, indexes=idx,
                              columns=scalars(np.broadcast_to(log_t, (ends.size, log_t.size))),
                              strict=True)
        if self._drift:
            tol_c = self._tolerance[self._conservation]
            self.rec.send_columns(sc.DRIFT_TOLERANCES, indexes=idx,
                                  columns=scalars(np.broadcast_to(tol_c, (ends.size,
                                                                          tol_c.size))),
                                  strict=True)

    def _tolerances_to_end(self) -> None:
        """Draw the tolerance lines to the last step recorded."""
        if self._check_names is not None and self._tolerance_end != self._last_step:
            self._send_tolerances(np.asarray([self._last_step]), np.asarray([self._last_time]))

    def _send_paths(self, p: Packed, step: np.ndarray, time: np.ndarray) -> None:
        if not self.layout.free_bodies:
            return
        rows = np.flatnonzero(step % self.layout.path_stride == 0)
        if rows.size == 0:
            return
        idx = time_columns(step[rows], time[rows])
        for b, _ in self.layout.free_bodies:
            self._paths.send(self.rec, f"{sc.PATHS}/{self.layout.body_label[b]}", idx,
                             p.xpos[rows, b - 1])          # bodies 1..nbody-1

    def _send_events(self, checks: list[ChunkCheck], errors: np.ndarray | None,
                     step: np.ndarray, time: np.ndarray) -> None:
        events: list[tuple[int, str, str]] = []      # (row, level, text)
        timed: list[tuple[int, float, str, str]] = []   # (step, time, level, text)
        for c in checks:
            for flag, mask in c.step_flags.items():
                key = (c.name, flag)
                spells = self._flag_spells.get(key)
                if spells is None:
                    spells = self._flag_spells[key] = FlagSpells(flag.replace("_", " "),
                                                                 c.name)
                timed += spells.feed(mask, step, time)
        fail = None
        if errors is not None and errors.size:
            info = self._informational
            # an informational check over its reference: said once per run (its columns
            # are compared only until then)
            watch = info & ~np.asarray([c.name in self._over_info for c in checks])
            if watch.any():
                with np.errstate(invalid="ignore"):
                    info_over = errors[:, watch] > self._tolerance[watch]
                for j in np.flatnonzero(info_over.any(axis=0)):
                    i = int(np.flatnonzero(watch)[j])
                    c = checks[i]
                    self._over_info.add(c.name)
                    r = int(np.argmax(info_over[:, j]))
                    unit = f" {c.unit}" if c.unit else ""
                    events.append((r, "WARN", f"{c.name} (informational) exceeds its "
                                              f"reference {c.tolerance:.4g}{unit}: "
                                              f"{errors[r, i]:.4g}{unit} at step "
                                              f"{int(step[r])}"))
            with np.errstate(invalid="ignore"):
                fail = errors > np.where(info, np.inf, self._tolerance)   # NaN never fails
            if not fail.any() and not any(self._fail_state.values()):
                fail = None                                # the usual case: nothing failed
        if fail is not None:
            prev = np.asarray([self._fail_state.get(c.name, False) for c in checks])
            starts = fail & ~np.vstack([prev[None], fail[:-1]])
            for r, i in zip(*np.nonzero(starts), strict=True):
                c = checks[i]
                k = self._fail_events.get(c.name, 0)
                self._fail_events[c.name] = k + 1
                if k < MAX_FAILURE_EVENTS:
                    wi = int(c.worst_item[r]) if len(c.worst_item) else -1
                    item = c.items[wi] if 0 <= wi < len(c.items) else "?"
                    unit = f" {c.unit}" if c.unit else ""
                    events.append((int(r), "ERROR",
                                   f"check {c.name} failed: error {errors[r, i]:.3g}{unit} > "
                                   f"tolerance {c.tolerance:.3g} at {item} (step "
                                   f"{int(step[r])}, t = {time[r]:.6g} s)"))
                elif k == MAX_FAILURE_EVENTS:
                    events.append((int(r), "ERROR", f"check {c.name}: further failures are "
                                                    f"not logged as events"))
            for i, c in enumerate(checks):
                self._fail_state[c.name] = bool(fail[-1, i])
            self._send_failures(fail[:, self._logged], errors[:, self._logged], step, time)
        timed += [(int(step[r]), float(time[r]), level, text) for r, level, text in events]
        if timed:
            self._send_text(timed)

    def _send_failures(self, fail: np.ndarray, errors: np.ndarray, step: np.ndarray,
                       time: np.ndarray) -> None:
        """Red marks on the error plot: log10 of each failing check's error at the steps
        where it fails (NaN for the checks that do not fail there); the plotted checks'
        columns, in their order."""
        rows = np.flatnonzero(fail.any(axis=1))
        if not rows.size:
            return                                   # the usual case
        with np.errstate(divide="ignore", invalid="ignore"):
            vals = np.where(fail[rows], np.log10(np.maximum(errors[rows], 10.0 ** LOG10_FLOOR)),
                            np.nan)
        self.rec.send_columns(sc.FAILURES, indexes=time_columns(step[rows], time[rows]),
                              columns=scalars(vals), strict=True)

    def _send_text(self, events: list[tuple[int, float, str, str]]) -> None:
        """Events ``(step, time, level, text)``, sent in step order."""
        events.sort(key=lambda ev: ev[0])
        # the step leads the text: the viewer's step column is too narrow to read
        self.rec.send_columns(
            sc.EVENTS,
            indexes=time_columns(np.asarray([ev[0] for ev in events], dtype=np.int64),
                                 np.asarray([ev[1] for ev in events], dtype=np.float64)),
            columns=text_log_columns([f"step {ev[0]}: {ev[3]}" for ev in events],
                                     [ev[2] for ev in events]),
            strict=True)

    # --- the end --------------------------------------------------------------------------------

    def _where(self) -> str:
        """'saved to FILE', 'streamed to VIEWER' or both."""
        parts = []
        if self.path is not None:
            parts.append(f"saved to {self.path}")
        if self.description:
            parts.append(f"streamed to {self.description}")
        return " and ".join(parts)

    def _close(self) -> None:
        """Flush (a dead writer raises, never blocks), disconnect, rename the partial file
        onto the target; a failed writer leaves both as they are."""
        self._closed = True
        try:
            flush_or_fail(self.rec.flush, self.target, str(self.path or self.grpc_url))
        except Exception:
            if self.target is not None:
                self.target.release()      # the partial file stays: what reached the disk
            raise
        self.rec.disconnect()
        if self.target is not None:
            self.target.commit()

    def _event_at_end(self, level: str, text: str) -> None:
        if self._last_step < 0:
            return
        self._send_text([(self._last_step, self._last_time, level, text)])

    def _event_at(self, step: int | None, level: str, text: str) -> None:
        """An event at a recorded step (its sim_time from the timestep), else at the end."""
        if step is None or not 0 <= step <= self._last_step:
            self._event_at_end(level, text)
            return
        self._send_text([(step, self._time0 + step * float(self.info.timestep), level, text)])

    def _flush_spells(self) -> None:
        """The "left" events still held back (see :mod:`attitude_lab.record.spells`)."""
        timed = [ev for sp in self._flag_spells.values() for ev in sp.flush()]
        if timed:
            self._send_text(timed)

    def finish(self, report: Report) -> str | None:
        """Store the final report, close the stream; returns what was written where."""
        if self._closed:
            return None
        self._flush_spells()
        diverged = report.info.get("diverged")
        if diverged:
            self._event_at_end("CRITICAL", f"simulation diverged: {diverged.get('message', '')}")
        objectives = failed_objectives(report.info)
        for text, step in objectives:
            self._event_at(step, "ERROR", text)
        failed = tuple(c.name for c in report.checks
                       if not c.passed and not c.informational and c.name != "divergence")
        self._event_at_end("INFO" if report.passed and not objectives else "ERROR",
                           verdict_text(report, failed, objectives))
        self._tolerances_to_end()
        # the whole run's extent and failures in red, where the stored layout lacks them
        self._send_blueprint(failed, if_changed=True)
        self._send_properties(status="diverged" if diverged else "complete", report=report,
                              reason=diverged.get("message") if diverged else None)
        self._close()
        return f"recording {self._where()}" + self._size_note()

    def abort(self, reason: str, partial_report: Report | None = None) -> str | None:
        """Close the stream after an interruption or a failure, keeping every chunk sent.

        Parameters
        ----------
        reason : str
            Why the run stopped (stored as ``reason``, and as an event at the last step).
        partial_report : Report, optional
            The report of the steps checked before the stop (the pipeline's: every chunk
            passed to :meth:`add` before the stop is in it, and in the file); stored with
            ``status = "interrupted"``.
        """
        if self._closed:
            return None
        self._flush_spells()
        self._event_at_end("CRITICAL", f"run stopped: {reason}")
        self._tolerances_to_end()
        if self._blueprint_sent is None:
            self._send_blueprint()        # stopped before its first chunk: a layout anyway
        self._send_properties(status="interrupted", report=partial_report, reason=reason)
        self._close()
        if self._steps == 0:
            return f"recording (no steps) {self._where()}"
        return (f"recording of steps 0-{self._last_step} {self._where()} "
                f"(run stopped: {reason})" + self._size_note())

    def _size_note(self) -> str:
        if self.path is None or not self.path.exists():
            return ""
        size = os.path.getsize(self.path)
        return f" ({size / 1e6:.1f} MB)"
