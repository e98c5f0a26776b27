"""Faults and bad input (issue 13): no traceback, no hang, no corrupt file reported as saved,
no silent "passed". One test (or more) per numbered item of the issue, each reproducing it
and asserting the wanted outcome; children that a test signals start with default signal
dispositions (:mod:`childproc`), so these pass under ``nohup`` too.
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import childproc
import numpy as np
import pytest

from attitude_lab.cli import main
from attitude_lab.errors import RecordingError, UsageError
from attitude_lab.flight.metrics import Objective, objective_failure_text
from attitude_lab.interrupts import launched_as_command
from attitude_lab.pipeline import failed_objectives, run, run_passed
from attitude_lab.record.reader import read_recording
from attitude_lab.record.target import (
    DiskFull,
    RecordingTarget,
    flush_or_fail,
    lock_path,
    partial_path,
)
from attitude_lab.settings import (
    MAX_FLIGHT_STEPS,
    MAX_STEPS,
    FlightSettings,
    RecordSettings,
    RunSettings,
    check_steps,
)
from attitude_lab.sim.harness import chunk_plan

ROOT = Path(__file__).resolve().parents[1]
FREE_BODY = ROOT / "models" / "free_body" / "free_body.xml"
ENV = {**os.environ, "PYTHONUNBUFFERED": "1"}


def _cli(*args: str, cwd: Path = ROOT, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "attitude_lab", *args], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=timeout,
                          preexec_fn=childproc.default_signals)


def _one_line(err: str) -> str:
    """The single line of ``err`` (warnings aside), asserting there is no traceback."""
    assert "Traceback" not in err, err
    lines = [ln for ln in err.strip().splitlines() if "warning:" not in ln]
    assert len(lines) == 1, err
    return lines[0]


def _main_error(capsys, *argv: str) -> str:
    """``main(argv)`` in-process: exit 2 and one line on stderr (returned)."""
    assert main(list(argv)) == 2
    _, err = capsys.readouterr()
    return _one_line(err)


# ------------------------------------------------------------------- 1. full disk
def _tmpfs(tmp_path: Path, size: str) -> Path:
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs (to fill it) needs root")
    if not shutil.which("mount"):
        pytest.skip("no mount command")
    d = tmp_path / f"small-{size}"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    return d


@pytest.fixture
def small_disk(tmp_path):
    made: list[Path] = []

    def make(size: str) -> Path:
        d = _tmpfs(tmp_path, size)
        made.append(d)
        return d

    yield make
    for d in made:
        subprocess.run(["umount", "-l", str(d)], capture_output=True)


@pytest.mark.parametrize("size", ["1m", "3m"])
def test_full_disk_stops_in_one_line_with_the_steps_in_a_whole_file(small_disk, size):
    d = small_disk(size)
    target = d / "r.rrd"
    p = _cli("run", "free_body", "--duration", "40", "--save", str(target), timeout=60)
    assert p.returncode == 2, (p.stdout, p.stderr)
    line = _one_line(p.stderr)
    assert line.startswith(f"attitude-lab: error: disk full while writing {target}:"), line
    assert "needs about" in p.stderr and "warning:" in p.stderr   # warned before starting
    # the file is whole (renamed in place; no partial file, no lock left) and holds what the
    # line says
    assert sorted(x.name for x in d.iterdir()) == ["r.rrd"]
    rec = read_recording(target)
    steps = sum(len(c) for c in rec.chunks)
    assert rec.properties["has_footer"] and rec.properties["status"] == "interrupted"
    if steps:
        assert f"{steps} steps recorded up to step {steps - 1} are in the file" in line
    else:
        assert "no steps were recorded" in line and size == "1m"
    assert main(["inspect", str(target)]) == 0      # agrees with its partial report


def test_full_disk_behind_the_runs_back_is_one_line_within_seconds(small_disk):
    """Another program fills the disk while the run writes: rerun's file writer then fails
    (in rerun 0.41 a flush or disconnect can then block forever, deaf to SIGINT/SIGTERM)."""
    d = small_disk("30m")
    target = d / "r.rrd"
    proc = childproc.attitude_lab("run", "free_body", "--integrator", "rk4", "--duration",
                                  "1000", "--save", str(target), cwd=ROOT, env=ENV,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        partial = partial_path(target, proc.pid)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not partial.exists()
                                               or partial.stat().st_size < 3_000_000):
            time.sleep(0.05)
        try:
            with open(d / "filler", "wb") as f:
                while True:
                    f.write(bytes(1 << 16))
        except OSError:
            # full: by the filler, or already by the run itself (a fast run can reach its
            # guard's reserve before the filler starts; then even its open() fails)
            pass
        _, err = proc.communicate(timeout=30)     # no hang
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 2, err
    line = _one_line(err)
    assert f"disk full while writing {target}" in line
    assert "ERROR" not in err and "os error 28" not in err     # rerun's own log lines
    (d / "filler").unlink(missing_ok=True)
    if target.exists():          # our guard stopped it in time: a whole file
        assert read_recording(target).properties["has_footer"]
    else:                        # rerun's writer failed: its partial file, named in the line
        kept = next(d.glob("r.partial-*.rrd"))
        assert str(kept) in line
        assert main(["inspect", str(kept)]) == 1     # read up to its last complete chunk


def test_a_dead_rerun_writer_raises_instead_of_blocking(tmp_path, monkeypatch):
    import attitude_lab.record.target as rt

    stuck = []
    monkeypatch.setattr(rt, "mark_writer_stuck", stuck.append)   # not this test process
    target = RecordingTarget(tmp_path / "x.rrd")
    try:
        def dead(timeout_sec):
            raise RuntimeError("File-writer thread shut down prematurely")

        with pytest.raises(RecordingError, match="rerun could not write") as e:
            flush_or_fail(dead, target, "x.rrd")
        assert not isinstance(e.value, DiskFull) and str(target.partial) in str(e.value)
        assert stuck == ["x.rrd"]          # the command would leave with os._exit

        calls = []

        def slow(timeout_sec):        # a slow disk: times out while the file still grows
            calls.append(timeout_sec)
            if len(calls) < 3:
                with open(target.partial, "ab") as f:
                    f.write(b"x")
                raise RuntimeError("Flush timed out - not all log messages were sent")

        flush_or_fail(slow, target, "x.rrd")
        assert len(calls) == 3
    finally:
        target.discard()
    assert not lock_path(tmp_path / "x.rrd").exists()


# ------------------------------------------------------------- 2. the same --save target
def test_a_second_run_on_a_live_runs_target_is_refused(tmp_path):
    target = tmp_path / "same.rrd"
    first = childproc.attitude_lab("run", "free_body", "--integrator", "rk4", "--duration",
                                   "300", "--save", str(target), cwd=ROOT, env=ENV,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        partial = partial_path(target, first.pid)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not partial.exists()
                                               or partial.stat().st_size < 1_000_000):
            time.sleep(0.05)
        second = _cli("run", "gimbal", "--duration", "150", "--save", str(target))
        assert second.returncode == 2, second.stdout
        line = _one_line(second.stderr)
        assert f"another run (pid {first.pid}) is writing {target}" in line
        assert "quadrotor" not in second.stdout and "gimbal:" not in second.stdout  # no run
        first.send_signal(signal.SIGINT)
        _, err = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 130, err
    rec = read_recording(target)                     # readable, the first run's
    assert rec.info.name == "free_body" and rec.properties["status"] == "interrupted"
    assert not lock_path(target).exists() and not partial.exists()
    # the lock is the live run's only: once it ended, the file can be written again
    assert main(["run", "gimbal", "--duration", "0.05", "--save", str(target)]) == 0
    assert read_recording(target).info.name == "gimbal"


def test_a_killed_run_leaves_the_previous_recording_untouched(tmp_path):
    target = tmp_path / "keep.rrd"
    assert main(["run", "gimbal", "--duration", "0.05", "--save", str(target)]) == 0
    before = target.read_bytes()
    proc = childproc.attitude_lab("run", "free_body", "--integrator", "rk4", "--duration",
                                  "300", "--save", str(target), cwd=ROOT, env=ENV,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    partial = partial_path(target, proc.pid)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not partial.exists()
                                               or partial.stat().st_size < 1_000_000):
            time.sleep(0.05)
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert target.read_bytes() == before             # never half-overwritten
    assert read_recording(partial).info.name == "free_body"   # what it had is kept aside
    # the kernel released the dead run's lock: a new run may take the target
    RecordingTarget(target).discard()


def test_a_run_that_fails_before_simulating_leaves_no_file(tmp_path, capsys):
    target = tmp_path / "none.rrd"
    assert main(["run", "free_body", "--keyframe", "nope", "--save", str(target)]) == 2
    capsys.readouterr()
    assert list(tmp_path.iterdir()) == []


# -------------------------------------------------------------------- 3. numbers
@pytest.mark.parametrize("argv,needle", [
    (["run", "free_body", "--duration", "1e300"], "--duration 1e+300 s at --timestep"),
    (["run", "free_body", "--duration", "1e12"], "at most 1,000,000,000"),
    (["run", "free_body", "--duration", "nan"], "--duration must be a positive number"),
    (["run", "free_body", "--duration", "inf"], "--duration must be a positive number"),
    (["run", "free_body", "--duration", "-1"], "--duration must be a positive number"),
    (["run", "free_body", "--duration", "1e-9"], "shorter than one timestep"),
    (["run", "free_body", "--timestep", "1e-300"], "at --timestep 1e-300 s"),
    (["run", "free_body", "--timestep", "nan"], "--timestep must be a positive number"),
    (["run", "free_body", "--chunk-size", "0"], "--chunk-size"),
    (["run", "free_body", "--chunk-size", "1000000000"], "--chunk-size"),
    (["run", "--scenario", "hover", "--timestep", "1e-6"], "a flight keeps every step"),
    (["run", "--scenario", "hover", "--duration", "1e6"], "too long for a flight"),
    (["run", "--scenario", "hover", "--gyro-noise", "nan"], "--gyro-noise"),
    (["run", "--scenario", "hover", "--gyro-noise", "-1"], "--gyro-noise"),
    (["run", "--scenario", "hover", "--accel-bias", "inf"], "--accel-bias"),
    (["run", "free_body", "--seed", "-1"], "--seed"),
    (["validate", str(FREE_BODY), "--seed", "-1"], "--seed"),
    (["validate", str(FREE_BODY), "--duration", "1e300"], "--duration"),
])
def test_bad_numbers_of_run_and_validate(capsys, argv, needle):
    line = _main_error(capsys, *argv, "--no-record")
    assert line.startswith("attitude-lab: error:") and needle in line, line


@pytest.mark.parametrize("option,value", [
    ("--seed", "-1"), ("--seed", str(2**63)), ("--timeout", "nan"), ("--timeout", "0"),
    ("--timeout", "inf"), ("--total-timeout", "inf"), ("--total-timeout", "nan"),
    ("--memory", "0"), ("--jobs", "0")])
def test_bad_numbers_of_grade(capsys, option, value):
    starter = next((ROOT / "labs").glob("01_*/starter.py"))
    line = _main_error(capsys, "grade", "01", str(starter), option, value)
    assert option in line, line


def test_step_limits():
    assert check_steps(10.0, 0.001) == 10_000
    assert check_steps(MAX_STEPS * 0.001, 0.001) == MAX_STEPS
    with pytest.raises(UsageError, match="at most"):
        check_steps(MAX_STEPS * 0.001 * 1.01, 0.001)
    with pytest.raises(UsageError, match="flight"):
        check_steps((MAX_FLIGHT_STEPS + 1) * 0.002, 0.002, flight=True)
    with pytest.raises(UsageError, match="--duration"):
        check_steps(1e300, 1e-300)
    with pytest.raises(UsageError, match="chunk size"):
        RunSettings(chunk_size=10**9)


# ------------------------------------------------------------- 4. Ctrl-C at any instant
def test_ctrl_c_at_any_instant_exits_130_without_a_traceback():
    """From the first imports to the simulation: exit 130 and one line. (Before Python has
    run any of attitude-lab's code, ~50 ms, a SIGINT kills the interpreter like any Python
    program: -SIGINT, no traceback, or Python's own traceback of its startup.)"""
    bad = []
    for delay in (0.08, 0.12, 0.16, 0.2, 0.25, 0.3, 0.4, 0.6, 0.9, 1.5):
        # its own process group, signalled as a whole: what Ctrl-C in a terminal does (a
        # child process of the run gets the SIGINT too)
        proc = childproc.attitude_lab("run", "free_body", "--integrator", "rk4",
                                      "--duration", "100000", "--no-record", cwd=ROOT,
                                      env=ENV, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True,
                                      start_new_session=True)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
        lines = err.strip().splitlines()
        if proc.returncode == -signal.SIGINT and not err.strip():
            continue             # killed before the interpreter installed any handler
        if not (proc.returncode == 130 and "Traceback" not in err and lines
                and lines[-1].startswith("attitude-lab: interrupted")):
            bad.append((delay, proc.returncode, err[-500:]))
    assert not bad, bad


def test_the_quiet_handler_is_for_the_command_only():
    assert launched_as_command(["python", "-m", "attitude_lab", "run"])
    assert launched_as_command(["/venv/bin/python", "/venv/bin/attitude-lab", "run"])
    assert launched_as_command(["python", "-X", "dev", "-mattitude_lab"])
    assert not launched_as_command(["python", "-m", "pytest"])
    assert not launched_as_command(["python", "-c", "import attitude_lab"])
    assert not launched_as_command(["python", "script.py"])
    # importing attitude_lab keeps Python's own KeyboardInterrupt (this process: pytest)
    assert signal.getsignal(signal.SIGINT) is not None
    code = ("import signal, attitude_lab; "
            "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         preexec_fn=childproc.default_signals, env=ENV)
    assert out.stdout.strip() == "True", out.stderr


# ---------------------------------------------------------- 5. --json/--save probed first
@pytest.mark.parametrize("argv,needle", [
    (["--json", "/proc/x.json", "--no-record"], "cannot write --json /proc/x.json"),
    (["--save", "/proc/x.rrd"], "cannot write recording to /proc/x.rrd"),
    (["--json", "/dev/null/x.json", "--no-record"], "cannot write --json /dev/null/x.json"),
])
def test_unwritable_outputs_fail_before_simulating(capsys, monkeypatch, argv, needle):
    import attitude_lab.pipeline as pipeline

    def no_simulation(*a, **k):
        raise AssertionError("simulated before checking the outputs")

    monkeypatch.setattr(pipeline, "execute", no_simulation)
    line = _main_error(capsys, "run", "free_body", "--duration", "1000", *argv)
    assert needle in line, line


def test_json_is_written_whole(tmp_path, capsys):
    out = tmp_path / "deep" / "r.json"
    assert main(["run", "free_body", "--duration", "0.05", "--no-record", "--json",
                 str(out)]) == 0
    capsys.readouterr()
    assert json.loads(out.read_text())["passed"] is True
    assert sorted(p.name for p in out.parent.iterdir()) == ["r.json"]   # no probe, no tmp
    assert out.stat().st_mode & 0o777 == 0o666 & ~_umask()


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


# ------------------------------------------------------------- 6. validate --keyframe K
KEYED = """<mujoco model="keyed">
  <worldbody>
    <body name="box" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.2 0.3" mass="1"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="thrown" qpos="0.1 -0.2 1.3 0.9238795325112867 0 0.3826834323650898 0"
         qvel="0.5 -0.25 2 1 2 3"/>
  </keyframe>
</mujoco>
"""


@pytest.mark.parametrize("model,key", [(None, "thrown"), (FREE_BODY, "spin_intermediate")])
def test_validate_keyframe_starts_exactly_from_the_keyframe(tmp_path, capsys, model, key):
    import mujoco

    if model is None:
        model = tmp_path / "keyed.xml"
        model.write_text(KEYED)
    m = mujoco.MjModel.from_xml_path(str(model))
    k = m.key(key)
    rec_path = tmp_path / "v.rrd"
    assert main(["validate", str(model), "--keyframe", key, "--duration", "0.01",
                 "--save", str(rec_path)]) == 0
    out = capsys.readouterr().out
    assert f"keyframe {key}" in out
    rec = read_recording(rec_path)
    first = next(iter(rec.chunks))
    assert np.array_equal(first.qpos[0], k.qpos) and np.array_equal(first.qvel[0], k.qvel)
    meta = json.loads(rec.properties["meta"])
    assert meta["keyframe"] == key and meta["random_state"] is False
    assert meta["policy"] == "RandomPolicy"              # validate: random controls still
    # --randomize: randomized after loading the keyframe (and said so)
    assert main(["validate", str(model), "--keyframe", key, "--randomize", "--duration",
                 "0.01", "--save", str(rec_path)]) == 0
    capsys.readouterr()
    rec = read_recording(rec_path)
    first = next(iter(rec.chunks))
    assert not np.array_equal(first.qvel[0], k.qvel)
    assert json.loads(rec.properties["meta"])["random_state"] is True


# ------------------------------------------------------- 7. flight objectives, two verdicts
def test_a_failed_flip_exits_1_and_says_which_objective_by_how_much(tmp_path):
    rec_path, js = tmp_path / "flip.rrd", tmp_path / "flip.json"
    p = _cli("run", "quadrotor", "--scenario", "flip", "--controller", "euler", "--save",
             str(rec_path), "--json", str(js))
    assert p.returncode == 1, (p.stdout, p.stderr)
    out = " ".join(p.stdout.split())
    assert "all checks passed" in out                          # the math verdict
    assert "flight objectives FAILED" in out                   # the flight's
    assert "flip_pitch_recovery_error_deg = " in out and "bound <= 5 deg" in out
    assert "outside)" in out
    payload = json.loads(js.read_text())
    assert payload["checks_passed"] is True and payload["objectives_passed"] is False
    assert payload["passed"] is False
    rec_obj = {o["metric"]: o for o in payload["info"]["objectives"]}
    o = rec_obj["flip_pitch_recovery_error_deg"]
    assert not o["passed"] and o["value"] > 20 and o["excess"] == pytest.approx(o["value"] - 5)
    # the recording's events say it too
    from rerun.chunk import RrdReader
    texts = []
    for c in RrdReader(str(rec_path)).stream().filter(content="/events").to_chunks():
        rb = c.to_record_batch()
        for name in rb.schema.names:
            if name.endswith("TextLog:text"):
                texts += [t[0] for t in rb.column(name).to_pylist() if t]
    assert any("flight objective failed: flip_pitch_recovery_error_deg" in t
               for t in texts), texts
    assert any("checks passed, flight objectives FAILED" in t for t in texts), texts


def test_a_good_flip_meets_its_objectives(capsys):
    report = run(RunSettings(flight=FlightSettings("flip"), record=RecordSettings(False)))
    assert report.passed and run_passed(report) and not failed_objectives(report)
    assert len(report.info["objectives"]) == 10


def test_a_shortened_scenario_is_not_judged(capsys):
    assert main(["run", "--scenario", "flip", "--duration", "0.1", "--no-record"]) == 0
    assert "flight objectives not judged" in capsys.readouterr().out


def test_a_missed_objective_reads_the_same_in_the_recording_as_in_the_terminal():
    """The judge's own words (4 significant digits, the unit, how far outside) go into the
    recording's event, not the raw float (43.97021000485233)."""
    from attitude_lab.flight.metrics import judge_objectives
    from attitude_lab.record.verdict import failed_objectives as events

    judged = judge_objectives((Objective("recovery_deg", high=5.0, unit="deg"),
                               Objective("done", required=True)),
                              {"recovery_deg": 43.97021000485233, "done": False})
    texts = [t for t, _ in events({"objectives": judged})]
    assert texts == ["flight objective failed: recovery_deg = 43.97 deg, bound <= 5 deg "
                     "(39 deg outside)",
                     "flight objective failed: done = False (required True)"]
    assert texts == ["flight objective failed: " + objective_failure_text(r) for r in judged]


def test_objective_judgement():
    o = Objective("e", high=5.0, unit="deg")
    r = o.judge({"e": 44.0})
    assert not r["passed"] and r["excess"] == 39.0
    assert objective_failure_text(r) == "e = 44 deg, bound <= 5 deg (39 deg outside)"
    assert o.judge({"e": 5.0})["passed"] and o.judge({"e": 5.0})["excess"] == 0.0
    assert not o.judge({"e": float("nan")})["passed"]           # not measured: fails
    assert not o.judge({})["passed"]
    band = Objective("rot", low=315.0, high=405.0, absolute=True)
    assert band.judge({"rot": -360.0})["passed"]
    assert band.judge({"rot": 1441.0})["excess"] == 1036.0
    assert band.judge({"rot": 300.0})["excess"] == 15.0
    flag = Objective("done", required=True)
    assert flag.judge({"done": True})["passed"] and not flag.judge({"done": False})["passed"]
    assert not flag.judge({"done": 1.0})["passed"]             # a number is not a verdict


# ------------------------------------------------------------- 8. scenario on another model
@pytest.mark.parametrize("model", ["free_body", "gimbal", str(FREE_BODY)])
def test_a_scenario_is_for_the_quadrotor(capsys, model):
    line = _main_error(capsys, "run", model, "--scenario", "flip", "--no-record")
    assert "scenarios are for the quadrotor" in line and "hover" not in line


# --------------------------------------------------------- 9. signals inherited as ignored
def test_children_start_with_default_signals_even_if_ours_are_ignored():
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        code = "import signal; print(signal.getsignal(signal.SIGINT) is signal.default_int_handler)"
        plain = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        reset = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               preexec_fn=childproc.default_signals)
    finally:
        signal.signal(signal.SIGINT, old)
    assert plain.stdout.strip() == "False"     # what nohup does to an unprepared child
    assert reset.stdout.strip() == "True"


# ---------------------------------------------- 10. an interrupted run's metadata, inspected
class _StopAt:
    """A sink that delivers SIGINT to this process while chunk ``k`` is being added: the
    pipeline holds it until the chunk has gone through every sink and the report."""

    def __init__(self, k: int) -> None:
        self.k, self.n, self.rows = k, 0, 0

    def add(self, chunk, checks):
        self.n += 1
        if self.n == self.k:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)      # the signal arrives while this chunk is being added
        self.rows += len(chunk)

    def finish(self, report):
        return None

    def abort(self, reason, partial_report):
        self.partial = partial_report
        return None


def test_an_interrupted_recording_keeps_its_metadata_and_agrees(tmp_path, capsys):
    path = tmp_path / "stopped.rrd"
    stop = _StopAt(3)
    # Python's own SIGINT handling, also when this process inherited SIGINT ignored (nohup)
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            run(RunSettings(model="free_body", duration=5.0, chunk_size=256,
                            record=RecordSettings(save=path)), sinks=[stop])
    finally:
        signal.signal(signal.SIGINT, old)
    # every chunk a sink received is in the partial report, and only those: the first
    # three chunks of the run's (ramped) plan
    three = sum(k for _, k in itertools.islice(chunk_plan(0, 10**6, 256, ramp=True), 3))
    assert stop.rows == three == stop.partial.steps
    samples = {c.name: c.samples for c in stop.partial.checks}
    assert samples["matrix_from_quat"] == samples["quat_propagation"] == stop.rows
    assert samples["euler_zyx_roundtrip"] + samples["euler_zyx_near_lock"] == stop.rows
    js = tmp_path / "stopped.json"
    assert main(["inspect", str(path), "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert f"free_body: {three} steps, euler, dt = 0.001 s" in out
    assert "agrees with the partial report" in out
    info = json.loads(js.read_text())["info"]
    for key in ("integrator", "timestep", "seed", "keyframe", "model", "versions", "partial",
                "reason"):
        assert key in info, key
    assert info["keyframe"] == "spin_intermediate" and info["integrator"] == "euler"


# ---------------------------------------------------------------- 11, 12. bad files
def test_corrupt_file_is_one_line_with_rerun_behind_verbose(tmp_path, capsys):
    good = tmp_path / "good.rrd"
    assert main(["run", "free_body", "--duration", "0.5", "--save", str(good)]) == 0
    capsys.readouterr()
    data = bytearray(good.read_bytes())
    data[40:80] = bytes(40)           # inside the first messages: rerun cannot decode them
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(bytes(data))
    line = _main_error(capsys, "inspect", str(bad))
    assert "corrupt recording" in line and "re-record it" in line and "--verbose" in line
    for technical in ("Arrow", "IPC", "lz4", "Codec", "decompress"):
        assert technical not in line, line
    assert main(["inspect", str(bad), "--verbose"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    said = [ln for ln in err.splitlines() if ln.startswith("attitude-lab: rerun says: ")]
    assert len(said) == 1 and err.strip().splitlines()[-1] == line
    detail = said[0].removeprefix("attitude-lab: rerun says: ")
    assert len(detail) > 20 and detail not in line      # rerun's text, only with --verbose


def test_grade_outputs_are_probed_before_grading(capsys, monkeypatch):
    import attitude_lab.grading.batch as batch

    def no_grading(*a, **k):
        raise AssertionError("graded before checking the outputs")

    monkeypatch.setattr(batch, "grade_many", no_grading)
    starter = next((ROOT / "labs").glob("01_*/starter.py"))
    for option, target in (("--results", "/proc/r.json"), ("--record", "/proc/r.rrd")):
        line = _main_error(capsys, "grade", "01", str(starter), option, target)
        assert f"cannot write {option} {target}" in line, line


def test_out_of_memory_is_one_line(capsys, monkeypatch):
    import attitude_lab.pipeline as pipeline

    def huge(*a, **k):
        raise MemoryError

    monkeypatch.setattr(pipeline, "execute", huge)
    line = _main_error(capsys, "run", "free_body", "--no-record")
    assert "not enough memory" in line
