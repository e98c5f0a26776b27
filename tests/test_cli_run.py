"""End to end: ``python -m attitude_lab run/validate/models`` as a subprocess."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import childproc
import pytest

ROOT = Path(__file__).resolve().parents[1]
MODELS = Path(__file__).parent / "models"
GOOD_MODELS = [str(MODELS / f) for f in ("nested_euler_degrees.xml",
                                         "extrinsic_radians_ball.xml",
                                         "intrinsic_zyz_branching.xml",
                                         "extrinsic_xyz_mixed.xml")]


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "attitude_lab", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def _one_line_error(p: subprocess.CompletedProcess, *needles: str) -> None:
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "Traceback" not in p.stderr
    err = p.stderr.strip()
    assert err.count("\n") <= 2, err     # argparse adds a usage line
    for n in needles:
        assert n in err, (n, err)


def test_run_default_is_the_quadrotor_flip_demo(tmp_path):
    out = tmp_path / "report.json"
    p = cli("run", "--duration", "0.4", "--no-record", "--json", str(out))
    assert p.returncode == 0, p.stderr
    r = json.loads(out.read_text())
    assert r["model"] == "quadrotor" and r["passed"] is True
    assert r["info"]["metrics"]["scenario"] == "flip"
    assert r["info"]["metrics"]["estimator"] in ("mahony", "complementary")


def test_the_demo_ends_with_both_verdicts_then_where_to_watch_it(tmp_path):
    """The demo's last lines: the checks' verdict, the flight's, then the command that shows
    the recording (make demo leads to the picture)."""
    rec = tmp_path / "demo.rrd"
    p = cli("run", "--save", str(rec))
    assert p.returncode == 0, p.stderr
    lines = [ln.strip() for ln in p.stdout.splitlines() if ln.strip()]
    assert lines[-3] == "all checks passed"
    assert lines[-2].startswith("flight objectives met")
    assert lines[-1].startswith(f"watch it: attitude-lab replay {rec}")


def test_run_free_body_writes_json(tmp_path):
    out = tmp_path / "report.json"
    p = cli("run", "free_body", "--duration", "0.5", "--no-record", "--json", str(out))
    assert p.returncode == 0, p.stderr
    assert "all checks passed" in p.stdout and "quat_propagation" in p.stdout
    r = json.loads(out.read_text())
    assert r["model"] == "free_body" and r["steps"] == 500 and r["passed"] is True
    assert r["info"]["keyframe"] == "spin_intermediate" and r["info"]["integrator"] == "euler"
    names = {c["name"] for c in r["checks"]}
    assert {"matrix_from_quat", "quat_from_matrix", "fk_body_pos", "quat_propagation",
            "euler_zyx_roundtrip", "angular_momentum_drift"} <= names
    for c in r["checks"]:
        assert {"name", "max_error", "rms_error", "tolerance", "passed", "step", "time",
                "body"} <= set(c)
    c = next(c for c in r["checks"] if c["name"] == "matrix_from_quat")
    assert c["passed"] and 0 <= c["max_error"] < c["tolerance"] and c["body"] == "box"
    assert r["info"]["steps_per_s"] > 0 and "mujoco" in r["info"]["versions"]


def test_run_options(tmp_path):
    out = tmp_path / "q.json"
    p = cli("run", "quadrotor", "--keyframe", "hover", "--duration", "0.2", "--timestep",
            "0.001", "--integrator", "rk4", "--seed", "3", "--no-record", "--json", str(out))
    assert p.returncode == 0, p.stderr
    r = json.loads(out.read_text())
    assert r["steps"] == 200 and r["info"]["integrator"] == "rk4"
    assert r["info"]["timestep"] == 0.001 and r["info"]["seed"] == 3


def test_models_lists_bundled():
    p = cli("models")
    assert p.returncode == 0
    lines = p.stdout.strip().splitlines()
    assert {ln.split()[0] for ln in lines} >= {"free_body", "quadrotor", "gimbal"}
    assert all(len(ln.split(maxsplit=1)) == 2 for ln in lines)


def test_validate_user_models(tmp_path):
    out = tmp_path / "v.json"
    p = cli("validate", *GOOD_MODELS, "--duration", "0.3", "--no-record", "--json", str(out))
    assert p.returncode == 0, p.stdout + p.stderr
    r = json.loads(out.read_text())
    assert r["passed"] is True and len(r["reports"]) == 4
    assert all(x["info"]["random_state"] for x in r["reports"])


@pytest.mark.parametrize("args,needles", [
    (("run", "tests/models/does_not_exist.xml"), ("not found", "does_not_exist.xml")),
    (("run", "tests/models/malformed.xml"), ("malformed.xml:4", "bogus")),
    (("run", "no_such_model"), ("unknown model", "free_body", "quadrotor")),
    (("run", "free_body", "--keyframe", "nope"), ("unknown keyframe", "spin_major")),
    (("run", "--integrator", "leapfrog"), ("unknown integrator", "rk4")),
    (("run", "--duration", "0"), ("--duration", "positive")),
    (("run", "--duration", "-1"), ("--duration", "positive")),
    (("run", "--timestep", "0"), ("--timestep", "positive")),
    (("run", "--timestep", "abc"), ("--timestep", "number")),
    (("run", "tests/models/static_only.xml"), ("no moving body",)),
    (("validate", "tests/models/static_only.xml"), ("no moving body",)),
    (("run", "--json", "tests"), ("--json tests", "folder")),
])
def test_bad_input_exits_2_with_one_message(args, needles):
    _one_line_error(cli(*args, "--no-record"), *needles)


def test_malformed_xml_names_file_and_line(tmp_path):
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco>\n  <worldbody>\n    <body>\n  </worldbody>\n</mujoco>\n")
    _one_line_error(cli("run", str(bad), "--no-record"), "broken.xml:3", "malformed XML")


def _falling_boxes(tmp_path, start_height: float) -> str:
    """20 boxes and a 60 kB arena: their contacts overflow it when they land."""
    boxes = "".join(f'<body pos="{(i % 5) * 0.25} {(i // 5) * 0.25} '
                    f'{start_height + 0.3 * i}"><freejoint/><geom type="box" '
                    f'size="0.1 0.1 0.1"/></body>' for i in range(20))
    path = tmp_path / "boxes.xml"
    path.write_text(f'<mujoco model="boxes"><size memory="60K"/><option timestep="0.002"/>'
                    f'<worldbody><geom type="plane" size="5 5 0.1"/>{boxes}</worldbody>'
                    f'</mujoco>')
    return str(path)


def test_a_mujoco_error_mid_run_ends_it_like_a_divergence(tmp_path):
    """MuJoCo's own errors (mujoco.FatalError: here its arena overflows when the boxes
    land, in the chunk from step 512) used to end the run with a Python traceback. The run
    now ends there like a divergence: the steps before are kept, checked and recorded."""
    out, rrd = tmp_path / "r.json", tmp_path / "r.rrd"
    p = cli("run", _falling_boxes(tmp_path, 10.0), "--duration", "4", "--save", str(rrd),
            "--json", str(out))
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    assert "stopped in the chunk from step 512: MuJoCo error: mj_stackAlloc" in p.stderr
    assert "increase <size memory" in p.stderr
    r = json.loads(out.read_text())
    assert r["steps"] == 512 and r["info"]["diverged"]["step"] == 512
    assert r["info"]["diverged"]["time"] == pytest.approx(512 * 0.002)
    assert [c["name"] for c in r["checks"] if not c["passed"]] == ["divergence"]
    i = cli("inspect", str(rrd))
    assert "data of 512 steps verified" in i.stdout, (i.stdout, i.stderr)


def test_a_model_mujoco_cannot_start_is_one_clear_error(tmp_path):
    """A flex plate with bending elasticity compiles under Euler; under implicitfast,
    MuJoCo refuses it at the first mj_forward (mujoco.FatalError, a traceback before): one
    line naming the integrator and MuJoCo's reason."""
    plate = tmp_path / "plate.xml"
    plate.write_text('<mujoco model="plate"><option timestep="0.002"/><worldbody>'
                     '<flexcomp name="plate" type="grid" count="4 4 1" spacing=".1 .1 .1" '
                     'pos="0 0 1" radius=".01" dim="2" mass="0.1"><elasticity young="1e4" '
                     'poisson="0.2" thickness="8e-3" elastic2d="bend"/></flexcomp>'
                     '</worldbody></mujoco>')
    p = cli("run", str(plate), "--integrator", "implicitfast", "--no-record")
    _one_line_error(p, "plate: MuJoCo cannot simulate this model with the implicitfast "
                    "integrator", "flex elasticity")


def test_divergence_exits_1_naming_step_and_time(tmp_path):
    out = tmp_path / "d.json"
    p = cli("run", "tests/models/diverges.xml", "--keyframe", "stretched", "--no-record",
            "--json", str(out))
    assert p.returncode == 1, p.stderr
    assert "Traceback" not in p.stderr
    assert "diverged at step 18 (t = 0.9 s)" in p.stderr and "BADQACC" in p.stderr
    r = json.loads(out.read_text())
    assert r["passed"] is False and r["steps"] == 18
    assert r["info"]["diverged"]["step"] == 18
    assert r["info"]["diverged"]["time"] == pytest.approx(0.9)
    div = next(c for c in r["checks"] if c["name"] == "divergence")
    assert div["passed"] is False and div["step"] == 18
    fk = next(c for c in r["checks"] if c["name"] == "fk_body_pos")
    assert fk["passed"] and fk["samples"] == 18   # what came before was checked


def test_failing_check_exits_1(tmp_path):
    out = tmp_path / "f.json"
    code = (
        "import sys, numpy as np, attitude_lab as al\n"
        "orig = al.matrix_from_quat\n"
        "al.matrix_from_quat = lambda q: np.swapaxes(orig(q), -1, -2)\n"
        "from attitude_lab.cli import main\n"
        f"sys.exit(main(['run', 'free_body', '--duration', '1', '--no-record', '--json', "
        f"{str(out)!r}]))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 1, p.stderr
    assert "FAILED" in p.stdout and "matrix_from_quat" in p.stdout
    r = json.loads(out.read_text())
    c = next(c for c in r["checks"] if c["name"] == "matrix_from_quat")
    assert c["passed"] is False and c["step"] > 0 and c["body"] == "box"


@pytest.mark.parametrize("delay", [2.5, 3.1])
@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_exit_codes(sig, code, delay, tmp_path):
    """Exit 130/143 with one line, and no crash at exit: an interrupted wait for the
    simulation thread once let it run into interpreter shutdown (a segfault, exit -11).
    What was checked before the signal is not lost: its table is printed and --json gets
    the partial report, which is not a pass."""
    out = tmp_path / "partial.json"
    # started with default signal dispositions: under nohup SIGINT would be inherited ignored
    proc = childproc.attitude_lab("run", "free_body",
                                  # RK4: the Euler integrator's energy growth makes the
                                  # spinning box diverge after ~1.3M steps (a fast machine)
                                  "--integrator", "rk4", "--duration", "100000", "--no-record",
                                  "--json", str(out),
                                  cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    stdout, err = childproc.signal_after(proc, sig, delay)   # imports done, simulating
    assert proc.returncode == code, err
    assert "interrupted" in err and "Traceback" not in err
    r = json.loads(out.read_text())
    assert r["info"]["partial"] is True and r["passed"] is False
    assert r["checks_passed"] is True and r["steps"] > 0
    assert r["info"]["reason"] == f"interrupted after {r['steps']} steps"
    assert all(c["samples"] > 0 for c in r["checks"] if c["name"] == "fk_body_rot")
    assert f"free_body: {r['steps']} steps" in stdout
    assert f"partial report: interrupted after {r['steps']} steps" in stdout


def test_an_interrupted_validate_keeps_the_models_already_checked(tmp_path):
    """validate of two models, interrupted in the second: --json holds the first model's
    whole report (it diverges within a second of simulated time) and the second's partial
    one, and the run is not a pass."""
    out = tmp_path / "v.json"
    proc = childproc.attitude_lab("validate", str(MODELS / "diverges.xml"),
                                  str(MODELS / "grounded_contacts.xml"),
                                  "--duration", "100000", "--no-record", "--json", str(out),
                                  cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    stdout, err = childproc.signal_after(proc, signal.SIGINT, 6.0)
    assert proc.returncode == 130, err
    r = json.loads(out.read_text())
    assert r["passed"] is False and r["partial"] is True and len(r["reports"]) == 2, r
    first, second = r["reports"]
    assert first["model"] == "diverges" and not first["info"].get("partial")
    assert first["info"]["diverged"]["step"] > 0
    assert second["info"]["partial"] is True and second["steps"] > 0
    assert f"partial report: interrupted after {second['steps']} steps" in stdout
