"""Every lab: the reference solution (plain NumPy, as a student writes it) scores full
marks, the untouched starter scores 0 with "not implemented", typical buggy solutions score
partially with the matching feedback; inputs are seeded per run; the instructor commands
work end to end."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from attitude_lab.grading import grader
from attitude_lab.grading.labs import find_lab, list_labs
from attitude_lab.grading.sandbox import Limits

SUBS = Path(__file__).parent / "lab_submissions"
LABS = ["01", "02", "03", "04", "05", "06", "07", "08", "09", "10"]
LIMITS = Limits(call_timeout=20.0, import_timeout=20.0, total_timeout=120.0)

# lab -> buggy file -> {check name prefix: mistake key(s) the feedback must name}
BUGGY = {
    "01": {"lab01_buggy.py": {"rotation_from_axes": "transposed",
                              "world_to_body": "transposed",
                              "is_rotation_matrix": "reflection_accepted"},
           "lab01_det_only.py": {"is_rotation_matrix": "no_orthogonality_check"},
           "lab01_allclose.py": {"is_rotation_matrix": "tolerance"}},
    "02": {"lab02_buggy.py": {"rot_y": "transposed",
                              "compose_intrinsic: gimbal": "intrinsic_extrinsic",
                              "compose_intrinsic: all": "intrinsic_extrinsic"}},
    "03": {"lab03_buggy.py": {"zyx_from_matrix: away": "angle_order",
                              "zyx_from_matrix: at and near": ("gimbal_nan", "gimbal_branch",
                                                               "angle_order"),
                              "is_gimbal_locked": "gimbal_tolerance"},
           "lab03_no_branch.py": {"zyx_from_matrix: at and near": "gimbal_branch"},
           "lab03_noclip.py": {"zyx_from_matrix: at and near": "gimbal_nan",
                               "is_gimbal_locked": "gimbal_nan"},
           "lab03_atan.py": {"zyx_from_matrix": "atan", "zxz_from_matrix": "atan"},
           "lab03_degrees.py": {"matrix_from_zyx": "degrees", "zyx_from_matrix": "degrees",
                                "zxz_from_matrix": "degrees"}},
    "04": {"lab04_buggy.py": {"quat_multiply: gimbal": "product_order",
                              "quat_multiply: non-unit": "product_order",
                              "quat_inverse": "conjugate_not_inverse"},
           "lab04_buggy_xyzw.py": {"quat_multiply": "xyzw_order",
                                   "quat_product_matrix": "xyzw_order",
                                   "quat_conjugate": "xyzw_order",
                                   "quat_inverse": "xyzw_order"}},
    "05": {"lab05_buggy.py": {"body_to_world": "eq19_literal",
                              "compose_fixed_axes": "product_order"}},
    "06": {"lab06_buggy.py": {"quat_from_axis_angle: vs": "missing_half",
                              "axis_angle_from_quat": "angle_over_pi",
                              "slerp: the short way": "long_way"}},
    "07": {"lab07_buggy.py": {"transform_inverse": "inverse_translation",
                              "chain": "product_order"}},
    "08": {"lab08_buggy.py": {"integrate_step": "world_frame_omega",
                              "integrate_trajectory": "euler_forward"},
           "lab08_buggy_half.py": {"quat_derivative": "missing_half",
                                   "integrate_step": "missing_half"}},
    "09": {"lab09_buggy.py": {"attitude_error": "long_way",
                              "attitude_torque": "no_gyro"}},
    "10": {"lab10_buggy.py": {"expected_accel": "gravity_sign",
                              "complementary_update": "body_correction",
                              "estimate_attitude": "body_correction"}},
}


@pytest.fixture(scope="module")
def runs() -> dict[str, grader.GradingRun]:
    return {n: grader.prepare(find_lab(n), seed=1234 + int(n)) for n in LABS}


def test_all_labs_are_listed():
    ids = [lab.id for lab in list_labs()]
    assert ids[: len(LABS)] == LABS
    for lab in list_labs():
        assert lab.readme.is_file() and lab.starter.is_file()


@pytest.mark.parametrize("lab", LABS)
def test_reference_solution_full_marks(runs, lab):
    res = grader.grade(runs[lab], SUBS / f"lab{lab}_solution.py", LIMITS)
    failed = [(o.name, o.feedback) for o in res.outcomes if not o.passed]
    assert not failed, failed
    assert res.score == res.max_score > 0


@pytest.mark.parametrize("lab", LABS)
def test_untouched_starter_scores_zero_not_implemented(runs, lab):
    run = runs[lab]
    res = grader.grade(run, find_lab(lab).starter, LIMITS)
    assert res.score == 0
    assert res.missing == []  # the starter defines every graded function
    assert all(o.status == "not_implemented" for o in res.outcomes)
    assert all("Not implemented" in o.feedback for o in res.outcomes)
    # every function of the starter is graded by at least one check
    assert {c.func for c in run.checks} == set(run.functions)


@pytest.mark.parametrize("lab,file", [(lab, f) for lab, d in BUGGY.items() for f in d])
def test_buggy_solutions_partial_with_matching_feedback(runs, lab, file):
    res = grader.grade(runs[lab], SUBS / file, LIMITS)
    assert 0 < res.score < res.max_score, grader.format_text(runs[lab], res)
    for prefix, keys in BUGGY[lab][file].items():
        keys = (keys,) if isinstance(keys, str) else keys
        hits = [o for o in res.outcomes if o.name.startswith(prefix)]
        assert hits, f"no check named {prefix!r}"
        for o in hits:
            assert not o.passed
            assert o.mistake in keys, (o.name, o.mistake, o.feedback)
            assert "Likely mistake" in o.feedback


def test_inputs_are_seeded_per_run():
    lab = find_lab("05")
    a, b, c = (grader.prepare(lab, seed=s) for s in (1, 1, 2))
    ca, cb, cc = (r.checks[1].cases[0][0] for r in (a, b, c))
    np.testing.assert_array_equal(ca, cb)
    assert not np.allclose(ca, cc)
    assert grader.prepare(lab).seed != grader.prepare(lab).seed  # fresh seed by default


def test_hard_coded_answers_fail(tmp_path, runs):
    """Answers recorded from one seed do not pass a run with another seed."""
    run = runs["04"]
    first = run.checks[0]
    table = {tuple(np.round(np.concatenate([np.ravel(a) for a in c]), 12)): e.tolist()
             for c, e in zip(first.cases, first.expected, strict=True)}
    sub = tmp_path / "hardcoded.py"
    sub.write_text("import numpy as np\nTABLE = " + repr(table) + "\n"
                   "def quat_multiply(p, q):\n"
                   "    k = tuple(np.round(np.concatenate([p, q]), 12))\n"
                   "    return np.array(TABLE.get(k, [1.0, 0, 0, 0]))\n")
    same = grader.grade(run, sub, LIMITS)
    assert same.outcomes[0].passed  # the recorded answers are right for that seed...
    other = grader.prepare(find_lab("04"), seed=99)
    assert not grader.grade(other, sub, LIMITS).outcomes[0].passed  # ...not for another


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "attitude_lab", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_instructor_commands_end_to_end(tmp_path):
    out = _cli("lab", "list", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "05" in out.stdout and "labs/08_quaternion_kinematics" in out.stdout

    out = _cli("lab", "start", "05", "work", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    starter = tmp_path / "work" / "starter.py"
    assert starter.is_file() and (tmp_path / "work" / "README.md").is_file()
    starter.write_text("# my work\n")
    out = _cli("lab", "start", "05", "work", cwd=tmp_path)
    assert out.returncode == 0 and "not overwritten" in out.stdout
    assert starter.read_text() == "# my work\n"

    subs = tmp_path / "submissions"
    subs.mkdir()
    for name in ("lab05_solution.py", "lab05_buggy.py"):
        (subs / name).write_text((SUBS / name).read_text())
    (subs / "starter.py").write_text(find_lab("05").starter.read_text())
    out = _cli("grade", "05", str(subs), "--csv", "grades.csv", "--seed", "7", "-q",
               cwd=tmp_path)  # a folder: every .py file in it
    assert out.returncode == 1, out.stderr  # not everybody has full marks
    rows = (tmp_path / "grades.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("submission,score,max_score")
    by_file = {Path(r.split(",")[0]).name: r.split(",") for r in rows[1:]}
    assert by_file["lab05_solution.py"][1] == by_file["lab05_solution.py"][2] == "12"
    assert by_file["starter.py"][1] == "0"
    assert "eq19_literal" in ",".join(by_file["lab05_buggy.py"])

    out = _cli("grade", "05", str(subs / "lab05_buggy.py"), "--results", "results.json",
               "--record", "ghost.rrd", "--seed", "7", cwd=tmp_path)
    assert out.returncode == 1, out.stderr
    assert "Likely mistake" in out.stdout and "Score: 7/12" in out.stdout
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["score"] == 7 and res["max_score"] == 12
    assert res["extra_data"]["seed"] == 7
    for t in res["tests"]:
        assert set(t) >= {"name", "score", "max_score", "output", "visibility"}
    rrd = tmp_path / "ghost.rrd"
    assert rrd.is_file() and rrd.stat().st_size > 1000

    out = _cli("grade", "05", str(subs / "lab05_solution.py"), "--seed", "7", cwd=tmp_path)
    assert out.returncode == 0 and "Score: 12/12" in out.stdout

    for bad in (["grade", "42", str(subs / "starter.py")],
                ["grade", "05", "missing.py"],
                ["grade", "05", str(subs / "starter.py"), str(subs / "lab05_buggy.py"),
                 "--results", "r.json"],
                ["lab", "start", "77"]):
        out = _cli(*bad, cwd=tmp_path)
        assert out.returncode == 2, (bad, out.stdout, out.stderr)
        assert out.stderr.startswith("attitude-lab: error:") and "Traceback" not in out.stderr


def test_ghost_recording_holds_both_bodies(tmp_path, runs):
    rr = pytest.importorskip("rerun")
    del rr
    from attitude_lab.cli.lab_cmd import _record

    run = runs["08"]
    res = grader.grade(run, SUBS / "lab08_buggy.py", LIMITS)
    msg = _record(str(tmp_path / "g.rrd"), run, res)
    assert "max angle error" in msg
    from rerun.chunk import RrdReader

    paths = set()
    for chunk in RrdReader(str(tmp_path / "g.rrd")).stream().to_chunks():
        paths.add(str(chunk.entity_path))
    assert any("mujoco" in p for p in paths) and any("student" in p for p in paths)


def test_closed_loop_flight_fails_a_destabilising_controller(runs, tmp_path):
    """Lab 09's closed loop flies MuJoCo with the student's torque: positive feedback
    tumbles the quadrotor and the check says what each flight did."""
    sub = tmp_path / "unstable.py"
    text = (SUBS / "lab09_solution.py").read_text()
    text = text.replace("u = -np.asarray(kp)", "u = np.asarray(kp)")
    sub.write_text(text.replace("- np.asarray(kd) * w", "+ np.asarray(kd) * w"))
    res = grader.grade(runs["09"], sub, LIMITS)
    loop = res.outcomes[-1]
    assert loop.name.startswith("closed loop") and loop.status == "failed"
    assert "flight 1: start" in loop.feedback and "needed <= 1°" in loop.feedback
    assert res.outcomes[1].mistake == "positive_feedback"
