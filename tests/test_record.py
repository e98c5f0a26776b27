"""Recording: record -> read back -> re-check, file contents, bad files, interruption.

No viewer and no display: recordings are saved to files and read with rerun's chunk reader.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import childproc
import mujoco
import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

import attitude_lab as al
from attitude_lab.checks.report import ChunkCheck, Report, ReportBuilder, compare_reports
from attitude_lab.checks.suite import CHECKS, LIVE_ONLY_CHECKS
from attitude_lab.cli import main
from attitude_lab.cli.record_cmd import recheck
from attitude_lab.errors import RecordingError
from attitude_lab.flight.metrics import Objective, judge_objectives
from attitude_lab.pipeline import execute, run_info
from attitude_lab.record import hashing, rebuild
from attitude_lab.record import schema as sc
from attitude_lab.record.blueprint import CHECKS_ROW_SHARE
from attitude_lab.record.layout import Layout, body_entity_paths
from attitude_lab.record.reader import read_recording
from attitude_lab.record.sink import RerunSink
from attitude_lab.record.target import lock_path, partial_path
from attitude_lab.sim.capture import Chunk
from attitude_lab.sim.harness import Simulation, chunk_plan, copy_chunk
from attitude_lab.sim.models import load_model, load_model_string

ROOT = Path(__file__).resolve().parents[1]

# ball, hinge and slide joints, a rotated site, a weld child, a mesh and every primitive
CHAIN_XML = """
<mujoco model="chain">
  <option gravity="0 0 -9.81" timestep="0.002"/>
  <asset>
    <mesh name="tet" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="base" pos="0 0 1" euler="10 20 30">
      <joint name="ball" type="ball"/>
      <geom name="cap" type="capsule" size="0.03 0.1" pos="0 0 -0.1"/>
      <site name="tip" pos="0.1 0 -0.2" euler="0 45 0"/>
      <body name="arm" pos="0 0 -0.2" quat="0.9 0.1 0.3 0.2">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom name="cyl" type="cylinder" size="0.02 0.1" pos="0 0 -0.1"/>
        <geom name="ell" type="ellipsoid" size="0.03 0.02 0.01"/>
        <body name="slider" pos="0 0 -0.2">
          <joint name="slide" type="slide" axis="1 0 0"/>
          <geom name="sph" type="sphere" size="0.03"/>
          <body name="welded" pos="0.05 0 0" euler="0 0 90">
            <geom name="tetra" type="mesh" mesh="tet"/>
            <geom name="cube" type="box" size="0.01 0.02 0.03"/>
          </body>
        </body>
      </body>
    </body>
    <body name="free" pos="1 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.05 0.02"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" name="hinge_motor"/></actuator>
  <sensor><gyro site="tip" name="tip_gyro"/><jointpos joint="hinge" name="hinge_pos"/></sensor>
</mujoco>
"""


class Keep:
    """A sink that keeps copies of every chunk and check list (to compare with the file)."""

    def __init__(self) -> None:
        self.chunks: list[Chunk] = []

    def add(self, chunk, checks):
        self.chunks.append(copy_chunk(chunk))

    def finish(self, report):
        return None

    def abort(self, reason):
        return None


def _sim(model: str, keyframe: str | None = None, chunk_size: int = 256, **kw) -> Simulation:
    if model == "chain":
        m, name = load_model_string(CHAIN_XML, "chain")
        kw.setdefault("random_state", True)
    else:
        m, name = load_model(model)
    return Simulation(m, name=name, keyframe=keyframe, chunk_size=chunk_size, **kw)


def _record(tmp_path: Path, model: str, keyframe: str | None = None, steps: int = 700,
            **kw) -> tuple[Path, Report, Keep, Simulation]:
    sim = _sim(model, keyframe, **kw)
    path = tmp_path / f"{model}.rrd"
    keep = Keep()
    sink = RerunSink(sim.info, run_info(sim), save=path)
    report = execute(sim, steps, sinks=[keep, sink])
    return path, report, keep, sim


@pytest.fixture(scope="module")
def quad(tmp_path_factory):
    return _record(tmp_path_factory.mktemp("quad"), "quadrotor", "hover", steps=700)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint8)


def _assert_same_chunks(written: list[Chunk], read: list[Chunk]) -> None:
    assert sum(len(c) for c in written) == sum(len(c) for c in read)
    for f in dataclasses.fields(Chunk):
        a = np.concatenate([getattr(c, f.name) for c in written])
        b = np.concatenate([getattr(c, f.name) for c in read])
        assert a.dtype == b.dtype and a.shape == b.shape, f.name
        assert np.array_equal(_bits(a), _bits(b)), f"{f.name} differs"


# ----------------------------------------------------------------------------- round trip
@pytest.mark.parametrize("model,keyframe", [("free_body", "spin_intermediate"),
                                            ("chain", None)])
def test_float64_data_round_trips_bit_exactly(tmp_path, model, keyframe):
    path, _, keep, sim = _record(tmp_path, model, keyframe, steps=600)
    rec = read_recording(path)
    got = list(rec.chunks)
    assert [len(c) for c in got] == [len(c) for c in keep.chunks]     # same chunking
    _assert_same_chunks(keep.chunks, got)
    for f in dataclasses.fields(rec.info):           # the model without its XML file
        a, b = getattr(sim.info, f.name), getattr(rec.info, f.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), f.name
        elif f.name == "geoms":
            assert len(a) == len(b)
            for ga, gb in zip(a, b, strict=True):
                for k in ga:
                    assert np.array_equal(np.asarray(ga[k]), np.asarray(gb[k])), (k, ga["name"])
        else:
            assert a == b, f.name
    mujoco.MjModel.from_xml_string(rec.info.xml)      # the stored XML compiles


def test_quadrotor_round_trip_and_report(quad):
    path, report, keep, _ = quad
    rec = read_recording(path)
    _assert_same_chunks(keep.chunks, list(rec.chunks))
    want = json.loads(json.dumps(report.to_dict()))
    want["info"].pop("messages")        # added by the pipeline after the sinks finished
    assert rec.report.to_dict() == want


def test_sparse_rows_are_stored_where_the_redundancy_breaks(tmp_path):
    """qpos_next that is NOT the next row's qpos (and an odd world pose) survive exactly."""
    sim = _sim("free_body", "spin_intermediate", chunk_size=100)
    chunks = [copy_chunk(c) for c in sim.run(300)]
    chunks[1].qpos_next[17] += 1e-9          # break qpos_next[k] == qpos[k+1]
    chunks[2].qvel_next[5, 2] = -0.0 if chunks[2].qvel_next[5, 2] == 0 else np.nan
    chunks[0].xquat[3, 0] = [-1.0, 0.0, 0.0, 0.0]   # world body not the identity pose
    chunks[0].xmat[3, 0] = -chunks[0].xmat[3, 0]
    path = tmp_path / "sparse.rrd"
    sink = RerunSink(sim.info, {}, save=path)
    for c in chunks:
        sink.add(c, [])
    sink.finish(Report(sim.info.name, 300, []))
    _assert_same_chunks(chunks, list(read_recording(path).chunks))


@pytest.mark.parametrize("field,index", [("site_xpos", (30, 2, 1)), ("site_xmat", (40, 0, 1, 0)),
                                         ("xmat", (41, 1, 2, 0)), ("site_xmat", (7, 3, 2, 2))])
def test_poses_mujoco_would_not_produce_are_detected(tmp_path, field, index):
    """xmat and the site poses are not stored: they are rebuilt when read and certified by
    the row hash. A captured value that neither the rebuild nor MuJoCo reproduces (here one
    ulp off, or a sign of zero) is reported with its step, never silently replaced."""
    sim = _sim("free_body", "spin_intermediate", chunk_size=100)
    chunks = [copy_chunk(c) for c in sim.run(300)]
    c, row = chunks[index[0] // 100], index[0] % 100
    arr = getattr(c, field)
    v = arr[(row, *index[1:])]
    arr[(row, *index[1:])] = np.nextafter(v, np.inf) if v != 0 else -v   # -v: sign of zero
    path = tmp_path / "odd.rrd"
    sink = RerunSink(sim.info, {}, save=path)
    for ch in chunks:
        sink.add(ch, [])
    sink.finish(Report(sim.info.name, 300, []))
    with pytest.raises(RecordingError, match=rf"step {index[0]} does not match the hash"):
        list(read_recording(path).chunks)


@pytest.mark.parametrize("model,keyframe", [("free_body", "spin_intermediate"),
                                            ("chain", None)])
def test_rebuilt_kinematics_are_verified(tmp_path, monkeypatch, model, keyframe):
    """xmat and the site poses are rebuilt from xpos/xquat when read: bit for bit what the
    harness captured. A rebuild off by one bit anywhere is caught by the row hash, and the
    reader then asks MuJoCo (mj_kinematics on the recorded qpos) for those rows: the round
    trip stays exact. With MuJoCo unable to help (no model XML), the error names the rows."""
    path, _, keep, sim = _record(tmp_path, model, keyframe, steps=300)
    right = rebuild.predict_kinematics
    for c in keep.chunks:
        got = right(sim.info, c.xpos, c.xquat)
        for f, a in zip(sc.REBUILT_FIELDS, got, strict=True):
            assert np.array_equal(_bits(a), _bits(getattr(c, f))), f     # the capture's bits
    for k in range(3):
        def off_by_one_ulp(info, xpos, xquat, k=k):
            out = list(right(info, xpos, xquat))
            out[k][5, -1, 0] = np.nextafter(out[k][5, -1, 0], np.inf)
            return tuple(out)

        monkeypatch.setattr(rebuild, "predict_kinematics", off_by_one_ulp)
        rec = read_recording(path)
        _assert_same_chunks(keep.chunks, list(rec.chunks))
        assert rec.chunks.regenerated_rows == len(keep.chunks)    # row 5 of every chunk
        rec = read_recording(path)
        object.__setattr__(rec.info, "xml", "")
        with pytest.raises(RecordingError, match="need MuJoCo to rebuild xmat"):
            list(rec.chunks)


# ------------------------------------------------------------------------------- inspect
def test_inspect_gives_the_same_report(tmp_path, capsys):
    path, report, _, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=900)
    new, _stored, props, diffs = recheck(path)
    assert diffs == [] and props["status"] == "complete"
    assert compare_reports(report, new) == []
    for a, b in zip(report.checks, new.checks, strict=True):
        assert (a.name, a.step, a.body, a.samples) == (b.name, b.step, b.body, b.samples)
        assert a.max_error == b.max_error or (np.isnan(a.max_error) and np.isnan(b.max_error))
    out = tmp_path / "inspect.json"
    assert main(["inspect", str(path), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "quat_propagation" in text and "agrees with the report stored" in text
    payload = json.loads(out.read_text())
    assert payload["agrees_with_stored_report"] is True and payload["steps"] == 900


def test_inspect_reports_a_disagreeing_stored_report(tmp_path, capsys):
    """A stored report that the data does not support is caught (exit 1)."""
    sim = _sim("free_body", "spin_intermediate")
    path = tmp_path / "forged.rrd"

    class Forge(RerunSink):
        def finish(self, report):
            row = report.check("quat_propagation")
            row.max_error *= 0.5      # a forged maximum error
            return super().finish(report)

    execute(sim, 500, sinks=[Forge(sim.info, run_info(sim), save=path)])
    _, _, _, diffs = recheck(path)
    assert any(d.startswith("quat_propagation.max_error") for d in diffs), diffs
    assert main(["inspect", str(path)]) == 1
    assert "DISAGREES" in capsys.readouterr().out


def test_inspect_recomputes_with_the_current_math(tmp_path, capsys, monkeypatch):
    """Inspecting with a wrong convention injected (transposed matrix) fails the check at
    the step named, and disagrees with the report the correct math stored."""
    import attitude_lab as al

    path, report, _, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=400)
    assert report.passed
    right = al.matrix_from_quat
    monkeypatch.setattr(al, "matrix_from_quat", lambda q: np.swapaxes(right(q), -1, -2))
    new, _, _, diffs = recheck(path)
    row = new.check("matrix_from_quat")
    assert not row.passed and row.step >= 0 and row.body == "box"
    assert any(d.startswith("matrix_from_quat.") for d in diffs), diffs
    assert main(["inspect", str(path)]) == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "DISAGREES" in out


@pytest.mark.parametrize("how", ["sigint", "sigterm"])
def test_interrupted_inspect_prints_what_it_rechecked(tmp_path, capsys, monkeypatch, how):
    """Ctrl-C (or SIGTERM) during the re-check: the checks of the steps re-checked so far,
    the same as a live run of those steps; a partial --json that does not pass; 130/143."""
    import attitude_lab.checks.checker as checker_module

    path, _, keep, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=3000,
                               chunk_size=512)
    first = sum(len(c) for c in keep.chunks[:2])           # rows of the chunks re-checked
    real, calls = checker_module.run_all, []

    def stopping(*a, **kw):
        calls.append(1)
        if len(calls) == 3:                                # during the third chunk
            if how == "sigterm":
                # inspect's handler must be in place (else the signal would end pytest)
                assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN)
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1.0)                            # the handler raises in here
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(checker_module, "run_all", stopping)
    out = tmp_path / "partial.json"
    code = main(["inspect", str(path), "--json", str(out)])
    assert code == (143 if how == "sigterm" else 130)
    cap = capsys.readouterr()
    assert f"partial re-check: interrupted after {first:,} of 3,000 recorded steps" in cap.out
    assert "on the steps checked before the re-check stopped" in cap.out
    assert "quat_propagation" in cap.out                   # the table of those steps
    assert cap.err.strip().endswith("interrupted" + (" (SIGTERM)" if how == "sigterm"
                                                     else ""))
    payload = json.loads(out.read_text())
    assert payload["passed"] is False and payload["info"]["partial"] is True
    assert payload["steps"] == first and payload["agrees_with_stored_report"] is None
    assert "wall_time_s" not in payload["info"]             # the whole run's, not this
    # what it printed is what a live run of those steps reports, check for check (but for
    # the checks against MuJoCo data that only a live run captures: n/a in a recording)
    monkeypatch.undo()
    live = execute(_sim("free_body", "spin_intermediate", chunk_size=512), first)
    rechecked = Report.from_dict(payload)
    assert rechecked.steps == live.steps == first
    keep_rows = [c.name for c in live.checks if c.name not in LIVE_ONLY_CHECKS]
    assert len(keep_rows) >= 9
    for r in (live, rechecked):
        r.checks = [c for c in r.checks if c.name in keep_rows]
    assert compare_reports(live, rechecked) == []


def test_diverged_run_is_recorded_and_inspected(tmp_path, capsys):
    path = tmp_path / "d.rrd"
    assert main(["run", str(ROOT / "tests/models/diverges.xml"), "--keyframe", "stretched",
                 "--save", str(path)]) == 1
    capsys.readouterr()
    rec = read_recording(path)
    assert rec.properties["status"] == "diverged" and "step 18" in rec.properties["reason"]
    assert sum(len(c) for c in rec.chunks) == 18          # everything before the blow-up
    texts = [v[0] for r in _temporal(path)["/events"]
             for v in r.column("TextLog:text").to_pylist()]
    assert any(t.split(": ", 1)[1].startswith("simulation diverged") for t in texts), texts
    assert main(["inspect", str(path)]) == 1
    out = capsys.readouterr().out
    assert "divergence" in out and "agrees with the report stored" in out


# ---------------------------------------------------------------------- what is in the file
def test_properties_are_in_the_file(quad):
    path, report, _, sim = quad
    p = read_recording(path).properties
    assert p["project"] == "attitude-lab" and p["model"] == "quadrotor"
    assert p["mujoco_version"] == mujoco.__version__ and p["rerun_version"] == rr.__version__
    assert p["xml_sha256"] == sim.info.xml_hash and len(p["xml_sha256"]) == 64
    assert p["integrator"] == sim.info.integrator and p["timestep"] == sim.info.timestep
    assert json.loads(p["seed"]) == 0 and json.loads(p["keyframe"]) == "hover"
    assert "tolerances" in p and p["status"] == "complete"
    assert json.loads(p["report"])["checks"] == json.loads(json.dumps(report.to_dict()))["checks"]


def _default_blueprint_store(path: Path) -> tuple[RrdReader, object]:
    """A reader of the file and its default blueprint store: the last one stored."""
    reader = RrdReader(str(path))

    def latest_row(store) -> bytes:      # rerun row ids grow with time
        return max(bytes(r) for c in reader.stream(store=store).to_chunks()
                   for r in c.to_record_batch().column(0).to_pylist())

    return reader, max(reader.blueprints(), key=latest_row)


def _blueprint(path: Path) -> dict[str, dict]:
    """The file's default blueprint (the last one stored): per view title, its class, its
    properties (``{archetype: {component: value}}``) and every line-plot visualizer as
    (names, selector, component, visible, colors)."""
    reader, bp = _default_blueprint_store(path)
    per_entity: dict[str, dict] = {}
    for c in reader.stream(store=bp).to_chunks():
        rb = c.to_record_batch()
        got = per_entity.setdefault(c.entity_path, {})
        for n in rb.schema.names:
            if ":" in n and not n.startswith("rerun."):
                v = next((v for v in rb.column(n).to_pylist() if v is not None), None)
                if v is not None:
                    got[n] = v
    views: dict[str, dict] = {}
    by_id: dict[str, dict] = {}
    for path_, first in per_entity.items():
        parts = path_.split("/")
        if len(parts) == 3 and parts[1] == "view" and "ViewBlueprint:display_name" in first:
            v = {"class": first["ViewBlueprint:class_identifier"][0], "props": {},
                 "series": []}
            views[first["ViewBlueprint:display_name"][0]] = v
            by_id[parts[2]] = v
    for path_, first in per_entity.items():
        parts = path_.split("/")
        if len(parts) < 4 or parts[1] != "view" or parts[2] not in by_id:
            continue
        v = by_id[parts[2]]
        if len(parts) == 4:
            v["props"][parts[3]] = first
        elif "VisualizerInstruction:component_map" in first:
            (m,) = first["VisualizerInstruction:component_map"]
            v["series"].append((first.get("SeriesLines:names", [None]), m["selector"],
                                m["source_component"],
                                first.get("SeriesLines:visible_series", [True]),
                                first.get("SeriesLines:colors")))
        elif "SeriesLines:names" in first:     # a visualizer of Scalars without mapping
            v["series"].append((first["SeriesLines:names"], None, "Scalars:scalars",
                                first.get("SeriesLines:visible_series"),
                                first.get("SeriesLines:colors")))
    return views


def _blueprint_views(path: Path) -> tuple[set, dict[str, list]]:
    """View classes, and per view title its mapped line-plot visualizers."""
    views = _blueprint(path)
    return ({v["class"] for v in views.values()},
            {t: [s[:4] for s in v["series"]] for t, v in views.items()})


def test_blueprint_is_in_the_file(quad):
    """The stored layout plots the float64 MuJoCo columns directly: every selector of the
    quaternion and rate views points at the column holding that series; only the vehicle is
    in them (the camera gimbal has its own tab)."""
    path, report, _, sim = quad
    classes, views = _blueprint_views(path)
    assert {"3D", "TimeSeries", "TextLog"} <= classes
    cols = sc.dense_columns(sim.info)
    quat = next(v for t, v in views.items() if t.startswith("attitude: q_world_body"))
    want = {f"quadrotor q{c}": f".[{cols['xquat'][0] + k}]" for k, c in enumerate("wxyz")}
    assert {names[0]: sel for names, sel, comp, _ in quat
            if comp == "MujocoState:dense"} == want
    rates = next(v for t, v in views.items() if t.startswith("rates"))
    assert {names[0] for names, *_ in rates} == {f"quadrotor ω{c} (body)" for c in "xyz"}
    other = next(v for t, v in views.items() if t.startswith("other bodies"))
    other_names = {names[0] for names, *_ in other}
    assert {"gimbal_yaw", "gimbal_pitch", "quadrotor vx (world)", "gimbal_yaw qw"} \
        <= other_names
    errors = next(v for t, v in views.items() if t.startswith("check errors"))
    lines = [s for s in errors if s[2] == "Plots:log10_errors"]
    names = [nm for _, group in CHECKS for nm in group]
    drifts = [nm for nm in names if nm.endswith("_drift")]
    assert len(drifts) == 2
    # every check that applies to the run but the two drifts is a log10 error line; the RK4
    # step checks (n/a under Euler) would be empty legend entries and are left out
    applies = [c.name for c in report.checks if " — n/a: " not in c.description]
    assert {"rk4_quat_step", "rk4_qvel_step"}.isdisjoint(applies)
    assert len(lines) == 1 and lines[0][0] == [nm for nm in applies if nm not in drifts]
    sensors = next(v for t, v in views.items() if t == "sensors")
    a, b = cols["sensordata"]
    assert sorted(int(sel[2:-1]) for _, sel, _, _ in sensors) == list(range(a, b))


def _whole_run(props: dict) -> bool:
    """Whether a time series view's stored properties show the whole step timeline."""
    # Arrow reads a TimeRangeBoundary union as its payload: None for Infinite, the offset
    # (an int) for CursorRelative / Absolute
    (rng,) = props["VisibleTimeRanges"]["VisibleTimeRanges:ranges"]
    (axis,) = props["TimeAxis"]["TimeAxis:view_range"]
    return (rng["timeline"] == "step" and rng["range"]["start"] is None
            and rng["range"]["end"] is None and axis["start"] is None and axis["end"] is None)


@pytest.mark.parametrize("model,keyframe,scenario", [
    ("free_body", "spin_intermediate", None), ("quadrotor", "hover", None),
    (None, None, "figure-eight"), ("chain", None, None)])
def test_stored_blueprint_tells_the_story(tmp_path, capsys, model, keyframe, scenario):
    """Read back from the file: every plot shows the whole run; tabs exist only for data the
    recording holds (drift for the torque-free body only, with its tolerance line); the
    tolerance lines share their check's name and colour; the moving bodies are labelled in
    3D; the 3D view's eye is set from the scene; the events table hides the entity path."""
    path = tmp_path / "r.rrd"
    argv = ["run", "--duration", "0.6", "--save", str(path)]
    if model == "chain":
        (tmp_path / "chain.xml").write_text(CHAIN_XML)
        model = str(tmp_path / "chain.xml")
    argv += [model] if model else ["--scenario", scenario]
    argv += ["--keyframe", keyframe] if keyframe else []
    assert main(argv) == 0
    capsys.readouterr()
    views = _blueprint(path)
    series_views = {t: v for t, v in views.items() if v["class"] == "TimeSeries"}
    assert series_views and all(_whole_run(v["props"]) for v in series_views.values()), \
        [t for t, v in series_views.items() if not _whole_run(v["props"])]
    drift = [t for t in series_views if t.startswith("energy / momentum drift")]
    model = model or ""
    assert bool(drift) == (model == "free_body")
    temporal = _temporal(path)
    if drift:
        (d,) = [views[t] for t in drift]
        lines = {s[2]: s for s in d["series"]}
        assert set(lines) == {"Plots:drift", "Scalars:scalars"}
        assert lines["Plots:drift"][0] == lines["Scalars:scalars"][0]   # one legend entry
        assert sc.DRIFT_TOLERANCES in temporal
    else:
        assert sc.DRIFT_TOLERANCES not in temporal
    errors = next(v for t, v in views.items() if t.startswith("check errors"))
    err = {s[2]: s for s in errors["series"]}
    assert err["Plots:log10_errors"][0] == err["Scalars:scalars"][0]
    assert err["Plots:log10_errors"][4] == err["Scalars:scalars"][4]    # same colours
    assert "fk_body_rot" in err["Plots:log10_errors"][0]
    assert "kinetic_energy_drift" not in err["Plots:log10_errors"][0]     # in the drift tab
    (view3d,) = [v for v in views.values() if v["class"] == "3D"]
    eye = view3d["props"].get("EyeControls3D", {})
    # paths: from the start up to the time cursor
    (rng,) = view3d["props"]["VisibleTimeRanges"]["VisibleTimeRanges:ranges"]
    assert rng["range"]["start"] is None and rng["range"]["end"] == 0
    (log,) = [v for v in views.values() if v["class"] == "TextLog"]
    cols = log["props"]["TextLogColumns"]["TextLogColumns:text_log_columns"]
    assert {c["kind"]: c["visible"] for c in cols}[1] is False      # 1: EntityPath
    labels, at = {}, {}
    for c in RrdReader(str(path)).stream().filter(is_static=True).to_chunks():
        rb = c.to_record_batch()
        for n in rb.schema.names:
            if n.endswith(":labels"):
                labels[c.entity_path] = rb.column(n).to_pylist()[0]
            if n == "Points3D:positions":
                at[c.entity_path] = rb.column(n).to_pylist()[0][0]
    assert "EyeControls3D:position" in eye and "EyeControls3D:look_target" in eye
    # a body's name sits below it (clear of its axes' labels), a ghost's above
    for k, p in at.items():
        if k.endswith("/label"):
            above = k == f"{sc.ESTIMATE_GHOST}/label"
            assert p[:2] == [0.0, 0.0] and (p[2] > 0 if above else p[2] < 0), (k, p)
    bodies = {"free_body": {"box"}, "": {"quadrotor"}, "quadrotor": {"quadrotor"}}.get(
        model, {"free", "base"})                 # the chain: a free and a ball body
    assert {v[0].removesuffix(" (MuJoCo)") for k, v in labels.items()
            if k.endswith("/label") and not k.startswith(sc.FLIGHT_3D)} == bodies, labels
    if model == "free_body":
        axes = next(v for k, v in labels.items() if k.endswith("principal_axes"))
        assert [a.split()[0] for a in axes] == ["minor", "intermediate", "major"]
    if scenario:
        assert labels[f"{sc.SETPOINT_AXES}"] == ["set-point"]
        assert labels[f"{sc.ESTIMATE_GHOST}/label"] == ["estimate (ghost)"]
        assert sc.REFERENCE_PATH in temporal         # the figure-eight's reference path


def _temporal(path: Path) -> dict[str, list]:
    out: dict[str, list] = {}
    for c in RrdReader(str(path)).stream().filter(is_static=False).to_chunks():
        out.setdefault(c.entity_path, []).append(c.to_record_batch())
    return out


DRIFTING_BOX = """<mujoco><option gravity="0 0 0" timestep="0.002"/><worldbody>
<body name="box"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body></worldbody>
<keyframe><key name="drift" qvel="{v} 0 0 0.3 0.2 0.1"/></keyframe></mujoco>"""


def _stored_layouts(monkeypatch, sim: Simulation, path: Path, steps: int,
                    make_fail: bool = False) -> list[dict]:
    """Record ``sim`` to a file; return the failures and extent of every blueprint the sink
    made (a file-only sink makes one only to store it)."""
    stored: list[dict] = []
    from attitude_lab.record import sink as sink_module

    real_bp = sink_module.default_blueprint

    def spy(*a, **k):
        stored.append({"failed": set(k.get("failed", ())), "extent": k.get("extent")})
        return real_bp(*a, **k)

    monkeypatch.setattr(sink_module, "default_blueprint", spy)
    if make_fail:
        monkeypatch.setattr(al, "matrix_from_quat",
                            lambda q, _m=al.matrix_from_quat: np.swapaxes(_m(q), -1, -2))
    sink = RerunSink(sim.info, run_info(sim), save=path)
    report = execute(sim, steps, sinks=[sink])
    assert report.passed != make_fail
    return stored


@pytest.mark.parametrize("speed,fail,want", [
    (0.0, False, 1),     # stays in frame: the layout of the first chunk is the file's
    (3.0, False, 2),     # flies out of the first chunk's frame: framed again at the end
    (0.0, True, 2),      # a check fails: stored again with it drawn red
])
def test_the_layout_is_stored_once_unless_the_end_changes_it(tmp_path, monkeypatch, speed,
                                                             fail, want):
    """A blueprint is ~0.4 MB of a file: the sink stores it after the first chunk and again
    at the end only where the end changes it (failures, a scene that outgrew its frame)."""
    m, name = load_model_string(DRIFTING_BOX.format(v=speed), "box")
    sim = Simulation(m, name=name, keyframe="drift", chunk_size=256)
    stored = _stored_layouts(monkeypatch, sim, tmp_path / "r.rrd", 2000, make_fail=fail)
    assert len(stored) == want, stored
    assert stored[0]["extent"] is not None and not stored[0]["failed"]   # first chunk's
    if fail:
        assert "matrix_from_quat" in stored[-1]["failed"]
    if speed:
        lo, hi = stored[-1]["extent"]
        assert hi[0] - lo[0] > 5 * (stored[0]["extent"][1][0] - stored[0]["extent"][0][0])
    monkeypatch.undo()
    views = _blueprint(tmp_path / "r.rrd")      # the file's default: the last one stored
    (view3d,) = [v for v in views.values() if v["class"] == "3D"]
    assert "EyeControls3D:position" in view3d["props"].get("EyeControls3D", {})


def test_entity_tree_mirrors_the_body_tree(tmp_path):
    path, _, keep, sim = _record(tmp_path, "chain", steps=300)
    info = sim.info
    paths = body_entity_paths(info)
    assert paths[info.body_names.index("welded")] == "/world/base/arm/slider/welded"
    assert paths[info.body_names.index("free")] == "/world/free"
    temporal = _temporal(path)
    static = {c.entity_path for c in RrdReader(str(path)).stream()
              .filter(is_static=True).to_chunks()}
    for b in range(1, info.nbody):
        assert paths[b] in temporal, paths[b]                        # a pose per step
    assert "/world/base/arm/slider/welded/geoms/tetra" in static      # the mesh
    for g in ("cap", "cyl", "ell", "sph", "cube"):
        assert any(s.endswith(f"/geoms/{g}") for s in static), g
    assert "/world/paths/free" in temporal and "/world/paths/base" not in temporal
    for c in RrdReader(str(path)).stream().filter(content="/world/paths/**",
                                                   is_static=True).to_chunks():
        # static strips would win over the temporal ones and hide the path in the viewer
        assert "LineStrips3D:strips" not in c.to_record_batch().schema.names
    # composing the recorded parent-relative poses (x, y, z, w) gives MuJoCo's world pose
    xquat = np.concatenate([c.xquat for c in keep.chunks])
    xpos = np.concatenate([c.xpos for c in keep.chunks])
    import attitude_lab as al

    q_world = {0: np.tile([1.0, 0, 0, 0], (300, 1))}
    p_world = {0: np.zeros((300, 3))}
    for b in range(1, info.nbody):
        rb = temporal[paths[b]]
        t = np.concatenate([r.column("Transform3D:translation").flatten().flatten().to_numpy(
            zero_copy_only=False) for r in rb]).reshape(-1, 3)
        q = np.concatenate([r.column("Transform3D:quaternion").flatten().flatten().to_numpy(
            zero_copy_only=False) for r in rb]).reshape(-1, 4)
        q_pb = al.quat_xyzw_to_wxyz(q.astype(np.float64))
        parent = int(info.body_parentid[b])
        q_world[b] = al.quat_multiply(q_world[parent], q_pb)
        p_world[b] = p_world[parent] + al.quat_rotate(q_world[parent], t.astype(np.float64))
        assert np.max(al.quat_angle_between(q_world[b], xquat[:, b])) < 1e-5, info.body_names[b]
        assert np.max(np.abs(p_world[b] - xpos[:, b])) < 1e-5, info.body_names[b]


def test_time_series_and_events(tmp_path):
    sim = _sim("quadrotor", "hover", chunk_size=100)
    path = tmp_path / "events.rrd"
    sink = RerunSink(sim.info, {}, save=path)
    n_log = 0
    original = rr.RecordingStream.log

    def counting_log(self, *a, **k):
        nonlocal n_log
        n_log += 1
        return original(self, *a, **k)

    rr.RecordingStream.log = counting_log
    kept = []
    try:
        for c in sim.run(1000):
            kept.append(copy_chunk(c))
            n = len(c)
            lock = (c.step >= 250) & (c.step < 260)
            err = np.where(c.step == 420, 1.0, 1e-14)
            checks = [ChunkCheck("euler_zyx_roundtrip", "d", 1e-10, np.full(n, 1e-15),
                                 np.zeros(n, int), ["box"], step_flags={"gimbal_lock": lock}),
                      ChunkCheck("fake", "d", 1e-12, err, np.zeros(n, int), ["box"], unit="rad")]
            sink.add(c, checks)
            if len(kept) == 1:
                logs_after_first = n_log
    finally:
        rr.RecordingStream.log = original
    assert n_log == logs_after_first   # static names on the first chunk only, never per step
    # judged as the pipeline judges them (judge_objectives: a missed one carries its text)
    objectives = judge_objectives(
        (Objective("hover_position_error_max_m", high=0.01, unit="m"),
         Objective("landing_speed_m_s", high=0.5, unit="m/s"),
         Objective("flips_completed", required=True)),
        {"hover_position_error_max_m": 0.03, "landing_speed_m_s": 2.0, "flips_completed": True})
    objectives[0]["step"] = 600
    sink.finish(Report(sim.info.name, 1000, [], info={"objectives": objectives}))
    temporal = _temporal(path)
    # the failing step is marked in red on the error plot, and only that step
    (fails,) = temporal[sc.FAILURES]
    assert fails.column("step").to_pylist() == [420]
    (marks,) = fails.column("Scalars:scalars").to_pylist()
    assert np.isnan(marks[0]) and marks[1] == 0.0          # only "fake" fails; log10(1) = 0
    for entity in (sc.RAW, sc.PLOTS_DERIVED, sc.TOLERANCES):
        assert entity in temporal, entity
    derived = temporal[sc.PLOTS_DERIVED]
    assert sum(r.num_rows for r in derived) == 1000
    errs = np.concatenate([r.column("Plots:log10_errors").flatten().to_numpy(
        zero_copy_only=False) for r in derived]).reshape(1000, 2)
    assert errs.dtype == np.float32
    assert errs[420, 1] == 0.0 and errs[421, 1] == pytest.approx(-14)   # log10 errors
    euler = np.concatenate([r.column("Plots:euler_zyx").flatten().to_numpy(
        zero_copy_only=False) for r in derived]).reshape(1000, -1, 3)
    steps = np.concatenate([r.column("step").to_numpy() for r in derived])
    q = np.concatenate([c.xquat for c in kept])[:, 1:2]    # the vehicle only (shown body)
    e_ref = al.euler_from_quat(q, "zyx", intrinsic=True, return_lock=True)[0]
    assert np.allclose(euler[np.argsort(steps)], e_ref, atol=1e-6)    # float32 of the angles
    texts = []
    for r in temporal["/events"]:
        steps = r.column("step").to_pylist()
        texts += list(zip(steps, [v[0] for v in r.column("TextLog:text").to_pylist()],
                          strict=True))
    assert (250, "step 250: gimbal lock entered (euler_zyx_roundtrip)") in texts
    assert (260, "step 260: gimbal lock left (euler_zyx_roundtrip)") in texts
    levels = {}
    for r in temporal["/events"]:
        for st, t, lv in zip(r.column("step").to_pylist(), r.column("TextLog:text").to_pylist(),
                             r.column("TextLog:level").to_pylist(), strict=True):
            levels[t[0]] = (st, lv[0])
    # missed flight objectives (report.info["objectives"], judged by the pipeline): an
    # error event each, at its step when it has one; the final event has both verdicts
    assert levels["step 600: flight objective failed: hover_position_error_max_m = 0.03 m, "
                  "bound <= 0.01 m (0.02 m outside)"] == (600, "ERROR")
    assert levels["step 999: flight objective failed: landing_speed_m_s = 2 m/s, bound "
                  "<= 0.5 m/s (1.5 m/s outside)"] == (999, "ERROR")
    assert not any("flips_completed" in t for t in levels)          # met: no event
    assert levels["step 999: run finished after 1000 steps: checks passed, flight "
                  "objectives FAILED (2 missed)"] == (999, "ERROR")
    fail = [t for s, t in texts if s == 420]
    assert fail and fail[0].startswith(
        "step 420: check fake failed: error 1 rad > tolerance 1e-12 at box")


def test_an_informational_check_over_its_reference_is_said_once(tmp_path):
    """Over its reference in two chunks: one WARN event, at the first step; it never counts
    as a failure (no red mark)."""
    sim = _sim("free_body", "spin_intermediate", chunk_size=100)
    path = tmp_path / "info.rrd"
    sink = RerunSink(sim.info, {}, save=path)
    for c in sim.run(1000):
        n = len(c)
        drift = np.where(np.isin(c.step, (130, 131, 700)), 0.5, 1e-6)
        sink.add(c, [ChunkCheck("drifty", "d", 1e-3, drift, np.zeros(n, int), ["box"],
                                informational=True),
                     ChunkCheck("fine", "d", 1e-9, np.full(n, 1e-15), np.zeros(n, int),
                                ["box"])])
    sink.finish(Report(sim.info.name, 1000, []))
    temporal = _temporal(path)
    events = [(st, t[0], lv[0]) for r in temporal["/events"]
              for st, t, lv in zip(r.column("step").to_pylist(),
                                   r.column("TextLog:text").to_pylist(),
                                   r.column("TextLog:level").to_pylist(), strict=True)]
    said = [e for e in events if "drifty" in e[1]]
    assert said == [(130, "step 130: drifty (informational) exceeds its reference 0.001: "
                          "0.5 at step 130", "WARN")]
    assert sc.FAILURES not in temporal


# ----------------------------------------------------------------------------- bad files
@pytest.fixture(scope="module")
def good_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("good")
    path, _, keep, _ = _record(d, "free_body", "spin_intermediate", steps=2000,
                               chunk_size=512)
    return path, keep


def _inspect_error(capsys, path: Path, *needles: str) -> str:
    assert main(["inspect", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and err.count("\n") == 0, err
    for n in needles:
        assert n in err, (n, err)
    return err


def test_truncated_file(tmp_path, good_file, capsys):
    """A file cut mid-record (issue 13 item 11): read up to its last complete chunk, say how
    many steps that is, exit 1 (incomplete), and the steps read are the recorded ones, bit
    for bit."""
    path, keep = good_file
    data = path.read_bytes()
    ends = set(np.cumsum([len(c) for c in keep.chunks]).tolist())
    assert ends == set(np.cumsum([k for _, k in chunk_plan(0, 2000, 512, ramp=True)]))
    seen = set()
    for frac in (0.35, 0.5, 0.9, 0.999):
        bad = tmp_path / f"cut{frac}.rrd"
        bad.write_bytes(data[:int(len(data) * frac)])
        rec = read_recording(bad)
        chunks = list(rec.chunks)
        steps = sum(len(c) for c in chunks)
        seen.add(steps)
        assert rec.properties["truncated"]["bytes"] == int(len(data) * frac)
        assert steps in ends                    # whole chunks of the run's plan
        for c, k in zip(chunks, keep.chunks, strict=False):
            assert np.array_equal(c.qpos, k.qpos) and np.array_equal(c.step, k.step)
        status = main(["inspect", str(bad), "--json", str(tmp_path / "cut.json")])
        out, err = capsys.readouterr()
        assert "Traceback" not in err and "error" not in err, err
        payload = json.loads((tmp_path / "cut.json").read_text())
        if steps == 2000 and rec.report is not None:     # only the footer was cut off
            assert status == 0, out
            continue
        assert status == 1, out
        assert "incomplete recording (truncated" in " ".join(out.split())
        assert f"read up to its last complete chunk, {steps} steps" in " ".join(out.split())
        assert payload["incomplete"] is True and payload["info"]["recheck"]["steps"] == steps
        # the run's metadata survives (issue 13 item 10): from the recording's properties
        assert payload["info"]["integrator"] == "euler" and payload["info"]["timestep"] > 0
    assert len(seen) >= 3            # the cuts left different numbers of whole chunks
    bad = tmp_path / "cut_header.rrd"
    bad.write_bytes(data[:7])
    _inspect_error(capsys, bad, "truncated")


def test_corrupt_data_fails_its_row_hash(tmp_path, good_file, capsys):
    path, keep = good_file
    data = bytearray(path.read_bytes())
    c = keep.chunks[2]
    # float64 velocities are incompressible: LZ4 stores them as literals, verbatim (from
    # row 1: row 0's velocity is also stored as the previous chunk's last next state)
    k, at = next((k, i) for k, i in ((k, data.find(c.qvel[k, 3:].tobytes()))
                                     for k in range(1, len(c))) if i > 0)
    data[at + 3] ^= 0x01                  # flip one bit of an angular velocity
    bad = tmp_path / "flipped.rrd"
    bad.write_bytes(bytes(data))
    err = _inspect_error(capsys, bad, "corrupt", "does not match the hash")
    # the velocity of step s is also step s - 1's next state (rebuilt from it): both rows
    # fail their hash, and no other row does
    s = int(c.step[k])
    assert f"of step {s - 1}, {s} does not match" in err, err


def test_corrupt_structure(tmp_path, good_file, capsys):
    data = bytearray(good_file[0].read_bytes())
    data[40:80] = bytes(40)
    bad = tmp_path / "zeroed.rrd"
    bad.write_bytes(bytes(data))
    _inspect_error(capsys, bad, "corrupt")


def test_not_an_rrd_file(tmp_path, capsys):
    bad = tmp_path / "notes.rrd"
    bad.write_text("these are my lab notes\n")
    _inspect_error(capsys, bad, "not a rerun recording")
    empty = tmp_path / "empty.rrd"
    empty.write_bytes(b"")
    _inspect_error(capsys, empty, "empty file")
    _inspect_error(capsys, tmp_path / "missing.rrd", "no such file")


def test_other_rerun_version(tmp_path, good_file, capsys):
    """rerun writes its version into the .rrd header; a 0.40 file names both versions."""
    data = bytearray(good_file[0].read_bytes())
    assert data[:4] == b"RRF2" and (data[4], data[5]) == (0, 41)
    data[5] = 40
    bad = tmp_path / "old.rrd"
    bad.write_bytes(bytes(data))
    err = _inspect_error(capsys, bad, "rerun 0.40.0", f"rerun {rr.__version__}")
    assert "re-record" in err


def test_rrd_from_another_program(tmp_path, capsys):
    path = tmp_path / "other.rrd"
    rec = rr.RecordingStream("someone_else")
    rec.save(str(path))
    rec.log("points", rr.Points3D([[0, 0, 0]]))
    rec.flush()
    rec.disconnect()
    _inspect_error(capsys, path, "not an attitude-lab recording")


# ------------------------------------------------------------------------- output options
def test_unwritable_output_is_an_error_before_simulating(tmp_path, capsys, monkeypatch):
    import attitude_lab.sim.harness as harness

    def no_run(self, n):
        raise AssertionError("simulated although the output path is bad")

    monkeypatch.setattr(harness.Simulation, "run", no_run)
    for bad, needle in ((tmp_path / "nodir" / "x.rrd", "does not exist"),
                        (tmp_path / "x.txt", "must end in .rrd"),
                        (tmp_path, "must end in .rrd")):
        assert main(["run", "--duration", "0.01", "--save", str(bad)]) == 2
        err = capsys.readouterr().err
        assert needle in err and "Traceback" not in err, err
    d = tmp_path / "dir.rrd"
    d.mkdir()
    assert main(["run", "--duration", "0.01", "--save", str(d)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_default_output_goes_to_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--duration", "0.05"]) == 0
    out = capsys.readouterr().out
    (f,) = (tmp_path / "runs").glob("quadrotor-*.rrd")      # the default demo: the flip
    assert f"recording saved to {Path('runs') / f.name}" in out
    assert read_recording(f).properties["status"] == "complete"


def test_viewer_options_need_a_display(monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "--duration", "0.01", "--spawn"]) == 2
    assert "--spawn needs a display" in capsys.readouterr().err
    path, _, _, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=50)
    assert main(["replay", str(path)]) == 2
    assert "--web" in capsys.readouterr().err
    assert main(["run", "--duration", "0.01", "--no-record", "--save", "x.rrd"]) == 2
    capsys.readouterr()
    import socket

    with socket.socket() as s:          # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main(["run", "--duration", "0.01", "--connect",
                 f"rerun+http://127.0.0.1:{port}/proxy"]) == 2
    assert "no rerun viewer is listening" in capsys.readouterr().err
    assert main(["run", "--duration", "0.01", "--connect", "http://x"]) == 2
    assert "rerun+http://HOST:PORT/proxy" in capsys.readouterr().err


# ---------------------------------------------------------------------------- interruption
@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_run_leaves_a_readable_recording(tmp_path, sig, code, capsys):
    path = tmp_path / "long.rrd"
    # default signal dispositions: under nohup the child would inherit SIGINT ignored
    proc = childproc.attitude_lab("run", "free_body",
                                  # RK4: the Euler integrator's energy growth makes the
                                  # spinning box diverge after ~1.3M steps (a fast machine)
                                  "--integrator", "rk4", "--duration", "100000", "--save",
                                  str(path), cwd=ROOT, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True,
                                  env={**os.environ, "PYTHONUNBUFFERED": "1"})
    partial = partial_path(path, proc.pid)   # the run writes here, renamed at the end
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not partial.exists()
                                               or partial.stat().st_size < 3_000_000):
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.2)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert not partial.exists() and not lock_path(path).exists()
    rec = read_recording(path)
    assert rec.properties["status"] == "interrupted" and rec.properties["has_footer"]
    assert "interrupted" in rec.properties["reason"]
    steps = sum(len(c) for c in rec.chunks)
    ends = np.cumsum([k for _, k in chunk_plan(0, steps + 4096, 4096, ramp=True)])
    assert steps >= 4096 and steps in ends                 # whole chunks only
    assert rec.report is not None and rec.report.steps == steps
    assert main(["inspect", str(path)]) == 0
    out = capsys.readouterr().out
    assert "status interrupted" in out and "agrees with the partial report" in out
    assert "before the run stopped" in out and "re-check stopped" not in out


def test_killed_run_leaves_a_file_that_names_its_model(tmp_path, capsys):
    """SIGKILL: no footer, no final report; what reached the disk is still re-checkable up
    to its last complete chunk (also when the kill cut a record in half)."""
    path = tmp_path / "killed.rrd"
    proc = subprocess.Popen([sys.executable, "-m", "attitude_lab", "run", "free_body",
                             # RK4: the Euler integrator's energy growth makes the spinning
                             # box diverge after ~1.3M steps, which a fast machine reaches
                             "--integrator", "rk4", "--duration", "100000", "--save",
                             str(path)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    partial = partial_path(path, proc.pid)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not partial.exists()
                                               or partial.stat().st_size < 3_000_000):
            time.sleep(0.2)
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    # the target was never written (a killed run cannot rename); its partial file is there
    assert not path.exists()
    status = main(["inspect", str(partial)])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and not err, err
    # incomplete (exit 1), read up to its last complete chunk, even if the kill cut a record
    steps = sum(len(c) for c in read_recording(partial).chunks)
    assert steps >= 4096
    assert status == 1 and "status incomplete" in out and "no report stored" in out
    assert f"read up to its last complete chunk, {steps} steps" in " ".join(out.split())


# ------------------------------------------------------------------------------- snapshot
def test_snapshot_without_vulkan_names_the_packages(tmp_path, monkeypatch, capsys):
    import attitude_lab.record.viewer as viewer

    path, _, _, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=50)
    monkeypatch.setattr(viewer, "software_vulkan_missing", lambda: "the Vulkan loader")
    assert main(["snapshot", str(path), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "mesa-vulkan-drivers libvulkan1" in err and "Traceback" not in err
    assert main(["snapshot", str(path), "-o", str(tmp_path / "x.png"), "--step", "99"]) == 2
    assert "outside the recording" in capsys.readouterr().err


def _plot_coverage(png: Path, shares: tuple[float, ...] = (1.0, 1.0, CHECKS_ROW_SHARE)
                   ) -> tuple[float, list[list[float]]]:
    """The image's pixel standard deviation, and for each plot row of the plot column (the
    right half; rows as tall as the layout's ``shares``: a flight's tabs, attitude, checks),
    the fraction of pixel columns holding a coloured (plotted) pixel in its left, middle and
    right third."""
    from PIL import Image

    a = np.asarray(Image.open(png).convert("RGB")).astype(np.int16)
    h, w, _ = a.shape
    right = a[int(0.08 * h):int(0.93 * h), int(0.52 * w):int(0.99 * w)]
    coloured = (right.max(axis=2) - right.min(axis=2)) > 60     # lines; grid and text are grey
    edges = np.round(np.cumsum((0.0, *shares)) / sum(shares) * coloured.shape[0]).astype(int)
    out = []
    for band in (coloured[a0:b0] for a0, b0 in itertools.pairwise(edges)):
        cols = band.any(axis=0)
        out.append([float(t.mean()) for t in np.array_split(cols, 3)])
    return float(a.std()), out


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The demo's recording (the quadrotor flip, 10 s)."""
    path = tmp_path_factory.mktemp("demo") / "demo.rrd"
    assert main(["run", "--save", str(path)]) == 0
    return path


def _right_column_shares(path: Path) -> list[float]:
    """Row shares of the stored layout's right column (the Vertical holding the "checks"
    tabs), top to bottom."""
    reader, bp = _default_blueprint_store(path)
    props: dict[str, dict] = {}
    for c in reader.stream(store=bp).to_chunks():
        rb = c.to_record_batch()
        for n in rb.schema.names:
            if not n.startswith("ContainerBlueprint:"):
                continue
            v = next((v for v in rb.column(n).to_pylist() if v is not None), None)
            if v is not None:
                props.setdefault(c.entity_path.strip("/"), {})[n.split(":")[1]] = v
    checks = [k for k, v in props.items() if v.get("display_name") in ("checks", ["checks"])]
    (column,) = [v for v in props.values() if any(f"{k}" in v.get("contents", [])
                                                  for k in checks)]
    return [float(x) for x in column.get("row_shares") or [1.0] * len(column["contents"])]


def test_the_check_errors_get_the_most_height_under_a_flight(demo, tmp_path):
    """Three plot rows (a flight's tabs, attitude, checks): the check-error row is the
    tallest, so that its dozen-entry legend sits above a passing run's errors; two rows
    share the height equally."""
    shares = _right_column_shares(demo)
    assert len(shares) == 3 and shares[0] == shares[1]                  # float32 in rerun
    assert shares[2] == pytest.approx(CHECKS_ROW_SHARE * shares[0], rel=1e-6)
    assert shares[2] > shares[1]
    path, _, _, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=300)
    two = _right_column_shares(path)
    assert len(two) == 2 and two[0] == two[1]


def test_the_flips_gimbal_lock_is_told_once_per_pass(demo):
    """The flip wobbles about pitch ±90° (the near-lock flag goes on and off every few
    steps): the events table gets one entered/left pair per pass, alternating, never two
    entries less than MERGE_STEPS apart."""
    from attitude_lab.record.spells import MERGE_STEPS

    ev = []
    for r in _temporal(demo)["/events"]:
        ev += [(s, t[0]) for s, t in zip(r.column("step").to_pylist(),
                                          r.column("TextLog:text").to_pylist(), strict=True)
               if "gimbal lock" in t[0]]
    ev.sort()
    kinds = ["entered" if "entered" in t else "left" for _, t in ev]
    assert kinds and kinds == ["entered", "left"] * (len(kinds) // 2), ev
    enters = [s for (s, _), k in zip(ev, kinds, strict=True) if k == "entered"]
    leaves = [s for (s, _), k in zip(ev, kinds, strict=True) if k == "left"]
    assert all(b - a >= MERGE_STEPS for a, b in zip(leaves, enters[1:], strict=False)), ev
    assert any("spells from step" in t for _, t in ev)     # the wobble was merged


def test_snapshot_shows_the_whole_run(demo, tmp_path, capsys):
    """Rendered headless (software Vulkan, as in CI) at the start, the middle and the end:
    the image is not blank and every plot band has lines across its full width — a plot of
    the whole run fills its width at step 0 too (a window around the cursor leaves its left
    half empty there)."""
    from attitude_lab.record.viewer import software_vulkan_missing

    missing = software_vulkan_missing()
    if missing:
        pytest.skip(f"headless snapshot needs software Vulkan: {missing} missing "
                    f"(apt-get install mesa-vulkan-drivers libvulkan1)")
    capsys.readouterr()
    for step in (0, 2500, 4999):
        out = tmp_path / f"shot{step}.png"
        assert main(["snapshot", str(demo), "-o", str(out), "--step", str(step)]) == 0
        assert f"step {step}" in capsys.readouterr().out
        std, bands = _plot_coverage(out)
        assert std > 10, f"blank image at step {step}"
        for i, thirds in enumerate(bands):
            assert min(thirds) > 0.5, (step, i, thirds)      # a legend covers a little


def test_snapshot_report_is_a_page_of_whole_run_plots(demo, tmp_path, capsys):
    """``snapshot --report`` (software Vulkan, as in CI): an A4-shaped page, the 3D view at
    the step above the attitude and check-error plots; the 3D view is not blank and every
    plot has lines across its full width (the panels' boxes are in the PNG's text chunk)."""
    import json

    from PIL import Image

    from attitude_lab.record.figure import PANELS_KEY
    from attitude_lab.record.viewer import software_vulkan_missing

    missing = software_vulkan_missing()
    if missing:
        pytest.skip(f"headless snapshot needs software Vulkan: {missing} missing "
                    f"(apt-get install mesa-vulkan-drivers libvulkan1)")
    out = tmp_path / "report.png"
    capsys.readouterr()
    assert main(["snapshot", str(demo), "-o", str(out), "--step", "1100", "--report"]) == 0
    assert "report figure" in capsys.readouterr().out
    img = Image.open(out)
    w, h = img.size
    assert w == 1240 and 1.3 < h / w < 1.6, img.size                # reads on an A4 page
    boxes = json.loads(img.text[PANELS_KEY])
    titles = [b["title"] for b in boxes]
    assert titles[0].startswith("3D") and titles[1].startswith("attitude: q_world_body")
    assert titles[2].startswith("attitude: ZYX Euler") and titles[3].startswith("check errors")
    a = np.asarray(img.convert("RGB")).astype(np.int16)
    assert a.std() > 10
    for b in boxes:
        region = a[b["y"]:b["y"] + b["height"], b["x"]:b["x"] + b["width"]]
        assert b["height"] > 150 and region.std() > 10, b           # drawn, not blank
        if b["title"].startswith("3D"):
            continue
        coloured = ((region.max(axis=2) - region.min(axis=2)) > 60).any(axis=0)
        thirds = [float(t.mean()) for t in np.array_split(coloured, 3)]
        assert min(thirds) > 0.5, (b["title"], thirds)              # the whole run, no legend


def test_plot_coverage_tells_a_window_from_the_whole_run(tmp_path):
    """The measure above on two synthetic pictures: lines over the whole plot width pass,
    lines over its right half only (a window around the cursor at step 0) fail."""
    from PIL import Image

    h, w = 1080, 1920
    for frac, ok in ((0.0, True), (0.5, False)):
        img = np.full((h, w, 3), 20, dtype=np.uint8)
        x0 = int(0.52 * w + frac * 0.47 * w)
        for y in (200, 550, 900):
            img[y:y + 3, x0:int(0.99 * w)] = (240, 140, 40)
        png = tmp_path / f"synthetic{frac}.png"
        Image.fromarray(img).save(png)
        _, bands = _plot_coverage(png)
        assert (min(min(t) for t in bands) > 0.5) is ok, bands


def test_sink_rejects_use_after_close(tmp_path):
    sim = _sim("free_body", "spin_intermediate")
    sink = RerunSink(sim.info, {}, save=tmp_path / "c.rrd")
    assert "saved to" in sink.finish(ReportBuilder(sim.info.name).finish())
    chunk = next(iter(sim.run(10)))
    with pytest.raises(RecordingError, match="closed"):
        sink.add(chunk, [])


def test_schema_model_json_is_exact():
    sim = _sim("chain")
    info2 = sc.model_info_from_json(sc.model_info_to_json(sim.info), sim.info.xml)
    assert np.array_equal(info2.ctrl_range, sim.info.ctrl_range)        # with infinities
    assert info2.body_quat.tobytes() == sim.info.body_quat.tobytes()


def test_validate_several_models_to_one_save_keeps_each(tmp_path, capsys):
    models = [str(ROOT / "tests/models" / f) for f in ("nested_euler_degrees.xml",
                                                        "extrinsic_radians_ball.xml")]
    out = tmp_path / "val.rrd"
    assert main(["validate", *models, "--duration", "0.1", "--save", str(out)]) == 0
    files = sorted(tmp_path.glob("val*.rrd"))
    assert [f.name for f in files] == ["val-extrinsic_radians_ball.rrd", "val.rrd"]
    names = {read_recording(f).info.name for f in files}
    assert names == {"nested_euler_degrees", "extrinsic_radians_ball"}
    capsys.readouterr()
    for f in files:
        assert main(["inspect", str(f)]) == 0


# ------------------------------------------------------------------ derived series sharing
def test_euler_angles_from_the_checks_are_reused(tmp_path):
    """A check that hands ``values["euler_zyx"]`` to the recorder spares it the second
    computation: what it hands over is what gets plotted; without it the recorder computes
    ``euler_from_quat`` itself."""
    import attitude_lab as al
    from attitude_lab.checks.suite import run_all
    from attitude_lab.record.reader import read_series

    sim = _sim("free_body", "spin_intermediate", chunk_size=100)
    chunks = [copy_chunk(c) for c in sim.run(200)]
    recorded = {}
    for shared in (False, True):
        path = tmp_path / f"shared{shared}.rrd"
        sink = RerunSink(sim.info, {}, save=path)
        context: dict = {}
        for c in chunks:
            checks = run_all(sim.info, c, context=context)
            if shared:
                marker = np.full((len(c), sim.info.nbody - 1, 3), 7.0)   # bodies 1..
                marker[:, :, 0] = c.step[:, None]       # recognisable, not Euler angles
                checks[0].values = {"euler_zyx": marker}
            sink.add(c, checks)
        sink.finish(Report(sim.info.name, 200, []))
        recorded[shared] = read_series(path, sc.PLOTS_DERIVED,
                                       sc.plots_component("euler_zyx"))[1]
    xq = np.concatenate([c.xquat for c in chunks])[:, 1]
    want, _ = al.euler_from_quat(xq, "zyx", intrinsic=True, return_lock=True)
    assert np.array_equal(recorded[False], want.astype(np.float32))     # plot-only: float32
    assert np.array_equal(recorded[True][:, 0], np.arange(200))
    assert (recorded[True][:, 1:] == 7).all()


@pytest.mark.parametrize("model,keyframe", [("free_body", "spin_intermediate"),
                                            ("quadrotor", "hover"), ("chain", None)])
def test_packed_row_hash_is_the_row_hash(model, keyframe):
    """The recorder hashes its packed arrays (HashPlan); the reader hashes the Chunk it
    rebuilds (row_hash): the two must agree on every row, and differ when one word does."""
    sim = _sim(model, keyframe, chunk_size=150)
    plan = hashing.HashPlan(sim.info)
    sink_like = RerunSink.__new__(RerunSink)
    sink_like.info = sim.info
    sink_like.layout = Layout.from_model(sim.info)
    sink_like._hash = plan
    for c in sim.run(300):
        packed = sink_like._pack(c)
        want = hashing.row_hash(c)
        assert np.array_equal(packed.row_hash, want)
        c2 = copy_chunk(c)
        c2.site_xmat[7, -1, 1, 2] = np.nextafter(c2.site_xmat[7, -1, 1, 2], 2.0)
        assert np.flatnonzero(hashing.row_hash(c2) != want).tolist() == [7]


def test_big_models_get_readable_plots(tmp_path):
    """A model with many bodies and sensors: each view maps at most MAX_SERIES_PER_VIEW
    series (one visualizer each), the shown ones first, every selector in range."""
    from attitude_lab.record.blueprint import MAX_SERIES_PER_VIEW

    bodies = "".join(f'<body name="b{i}" pos="{i} 0 1"><freejoint/><geom size="0.1"/>'
                     f'<site name="s{i}"/></body>' for i in range(20))
    sensors = "".join(f'<gyro site="s{i}"/><accelerometer site="s{i}"/>' for i in range(20))
    m, name = load_model_string(f"<mujoco><worldbody>{bodies}</worldbody>"
                                f"<sensor>{sensors}</sensor></mujoco>", "many")
    sim = Simulation(m, name=name, chunk_size=50)
    path = tmp_path / "many.rrd"
    execute(sim, 50, sinks=[RerunSink(sim.info, run_info(sim), save=path)])
    _, views = _blueprint_views(path)
    width = sum(w for _, w in sc.dense_layout(sim.info))
    cols = sc.dense_columns(sim.info)
    quat = next(v for t, v in views.items() if t.startswith("attitude: q_world_body"))
    shown = {names[0] for names, *_ in quat}                 # the first 4 free bodies
    assert {f"b{i} q{c}" for i in range(4) for c in "wxyz"} == shown
    other = next(v for t, v in views.items() if t.startswith("other bodies"))
    assert len(other) == MAX_SERIES_PER_VIEW      # of 64 quaternion + 120 velocity series
    for title, items in views.items():
        assert len(items) <= MAX_SERIES_PER_VIEW, title
        for _, sel, comp, _ in items:
            if comp == "MujocoState:dense":
                assert 0 <= int(sel[2:-1]) < width, (title, sel)
    sensors = next(v for t, v in views.items() if t == "sensors")
    a = cols["sensordata"][0]
    assert sorted(int(sel[2:-1]) for _, sel, _, _ in sensors) == list(range(a, a + 64))
    # 32 sensors shown first: 64 numbers (gyro, accelerometer: 3 each) -> capped at 64


def test_recording_of_another_format_is_named(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sc, "RECORDING_FORMAT", 1)
    path, *_ = _record(tmp_path, "free_body", "spin_intermediate", steps=50)
    monkeypatch.setattr(sc, "RECORDING_FORMAT", 2)
    err = _inspect_error(capsys, path, "recording format 1 (made by attitude-lab",
                         "reads format 2; re-record it")
    assert str(path) in err


def test_the_recordings_doc_example_runs(tmp_path):
    """docs/recordings.md's Python example runs as written on a fresh recording."""
    import re

    text = (ROOT / "docs" / "recordings.md").read_text(encoding="utf-8")
    (code,) = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    path, report, keep, _ = _record(tmp_path, "free_body", "spin_intermediate", steps=300)
    env = {"path": path}
    exec(compile(code, "recordings.md", "exec"), env)
    assert np.array_equal(env["q_world_body"], keep.chunks[-1].xquat[:, 1])
    assert env["euler"].shape == (300, 3) and env["rec"].report.passed == report.passed
