"""Labs 01-05: the mark does not depend on the seed (issue 10, points 6 and 7).

- Wrong solutions that used to get full marks on some or all seeds (blind spots) lose marks
  on every one of 10 seeds, and the feedback names their mistake on every seed.
- Correct solutions in unusual but valid styles (lists, (3, 1) / (4, 1) columns, loops or
  reduce, rotation-matrix routes, the other sign of q, asin instead of atan2) keep full
  marks on every seed.
- Recognisers fire where their mistake explains the answer, and no longer where it does not
  (lab 03's "handle gimbal lock" and "+90° only").
- Every check has fixed inputs, the same on every seed; lab 03's lock inputs are nowhere
  near the documented lock tolerance, so the right answer at each of them is unambiguous.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import attitude_lab as al
from attitude_lab.grading import grader
from attitude_lab.grading.labs import find_lab
from attitude_lab.grading.sandbox import Limits

SUBS = Path(__file__).parent / "lab_submissions"
LABS = ["01", "02", "03", "04", "05"]
SEEDS = [3, 17, 101, 2024, 31337, 424242, 7777777, 123456789, 987654321, 2**31 - 1]
STYLE_SEEDS = SEEDS[:5]
LIMITS = Limits(call_timeout=20.0, import_timeout=20.0, total_timeout=120.0)

# Wrong solutions, each below full marks on every seed: {(lab, file): {check name prefix:
# mistake key(s) the feedback must name on every seed}}. Before issue 10 (the old checks),
# over the same 10 seeds: lab01_allclose 10/10 on every seed; lab03_lock_isclose 9/9 on
# every seed; lab03_lock_sloppy and lab03_wide_lock 9/9 on 7 seeds; lab03_noclip 6 or 7 (a
# lottery of its own); the others lost marks but were not told atan, degrees, range or
# "+90° only" correctly.
BLIND = {
    ("01", "lab01_allclose.py"): {"is_rotation_matrix": "tolerance"},
    ("03", "lab03_lock_isclose.py"): {"is_gimbal_locked": "gimbal_tolerance"},
    ("03", "lab03_lock_sloppy.py"): {"is_gimbal_locked": "gimbal_tolerance",
                                     "zyx_from_matrix": "gimbal_tolerance"},
    ("03", "lab03_wide_lock.py"): {"zyx_from_matrix": "gimbal_tolerance"},
    ("03", "lab03_tol1e6.py"): {"is_gimbal_locked": "gimbal_tolerance"},
    ("03", "lab03_atan.py"): {"zyx_from_matrix": "atan", "zxz_from_matrix": "atan"},
    ("03", "lab03_degrees.py"): {"matrix_from_zyx": "degrees", "zyx_from_matrix": "degrees",
                                 "zxz_from_matrix": "degrees"},
    ("03", "lab03_range.py"): {"zyx_from_matrix: away": "range", "zxz_from_matrix": "range"},
    ("03", "lab03_plus90.py"): {"zyx_from_matrix: at and near": "gimbal_one_sign",
                                "is_gimbal_locked": "gimbal_one_sign"},
    ("03", "lab03_noclip.py"): {"zyx_from_matrix: at and near": "gimbal_nan",
                                "is_gimbal_locked": "gimbal_nan"},
}

# Correct solutions: full marks on every seed.
CORRECT = [("01", "lab01_solution.py"), ("01", "lab01_style_lists.py"),
           ("02", "lab02_solution.py"), ("02", "lab02_style_lists.py"),
           ("03", "lab03_solution.py"), ("03", "lab03_style_asin.py"),
           ("03", "lab03_style_cos.py"),
           ("04", "lab04_solution.py"), ("04", "lab04_style_matrix.py"),
           ("05", "lab05_solution.py"), ("05", "lab05_style_matrix.py")]


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, int], grader.GradingRun]:
    return {(lab, s): grader.prepare(find_lab(lab), seed=s) for lab in LABS for s in SEEDS}


def _named(res: grader.SubmissionResult, prefix: str) -> list:
    hits = [o for o in res.outcomes if o.name.startswith(prefix)]
    assert hits, f"no check named {prefix!r}"
    return hits


def test_reference_solutions_are_plain_numpy():
    """The solutions are what a student can hand in: NumPy and the standard library only."""
    for lab in LABS:
        text = (SUBS / f"lab{lab}_solution.py").read_text()
        assert "attitude_lab" not in text and "scipy" not in text and "mujoco" not in text


@pytest.mark.slow
@pytest.mark.parametrize("lab,file", sorted(BLIND))
def test_blind_spot_loses_marks_on_every_seed(runs, lab, file):
    for seed in SEEDS:
        run = runs[lab, seed]
        res = grader.grade(run, SUBS / file, LIMITS)
        assert res.score < res.max_score, (seed, grader.format_text(run, res))
        for prefix, keys in BLIND[lab, file].items():
            keys = (keys,) if isinstance(keys, str) else keys
            for o in _named(res, prefix):
                assert not o.passed, (seed, o.name, o.feedback)
                assert o.mistake in keys, (seed, o.name, o.mistake, o.feedback)
                assert "Likely mistake" in o.feedback


@pytest.mark.slow
@pytest.mark.parametrize("lab,file", CORRECT)
def test_correct_styles_full_marks_on_every_seed(runs, lab, file):
    for seed in STYLE_SEEDS:
        run = runs[lab, seed]
        res = grader.grade(run, SUBS / file, LIMITS)
        assert res.score == res.max_score > 0, (seed, grader.format_text(run, res))


def test_same_score_on_every_seed_for_a_partly_wrong_solution(runs):
    """A solution with a mistake in one function gets the same mark on all 10 seeds (the
    sloppy lock test used to cost 2 points on some seeds and 5 on others)."""
    scores = {grader.grade(runs["03", s], SUBS / "lab03_lock_sloppy.py", LIMITS).score
              for s in SEEDS}
    assert len(scores) == 1, scores


# ---- recognisers that misfired before ------------------------------------------------------

def test_gimbal_branch_only_when_the_singular_branch_is_missing(runs):
    """A lock branch that is right at +90° and wrong at -90° is told so, not "handle gimbal
    lock" (which fired on any wrong answer at lock); a missing branch is still told that."""
    run = runs["03", SEEDS[0]]
    (o,) = _named(grader.grade(run, SUBS / "lab03_lock_sign.py", LIMITS),
                  "zyx_from_matrix: at and near")
    assert o.mistake == "gimbal_one_sign", o.feedback
    (o,) = _named(grader.grade(run, SUBS / "lab03_no_branch.py", LIMITS),
                  "zyx_from_matrix: at and near")
    assert o.mistake == "gimbal_branch", o.feedback
    # a wrong tolerance in the branch is not a missing branch either
    (o,) = _named(grader.grade(run, SUBS / "lab03_wide_lock.py", LIMITS),
                  "zyx_from_matrix: at and near")
    assert o.mistake == "gimbal_tolerance", o.feedback


def test_never_locked_is_not_told_plus_90_only(runs):
    """is_gimbal_locked that never says True is told so; "+90° only" is kept for a test that
    finds +90° and misses -90° (it used to fire on a test that finds neither)."""
    run = runs["03", SEEDS[0]]
    res = grader.grade(run, SUBS / "lab03_never_locked.py", LIMITS)
    (o,) = _named(res, "is_gimbal_locked")
    assert o.mistake == "gimbal_never", o.feedback
    (o,) = _named(res, "zyx_from_matrix: at and near")
    assert o.mistake == "gimbal_branch", o.feedback  # no lock found: no singular branch
    (o,) = _named(grader.grade(run, SUBS / "lab03_plus90.py", LIMITS), "is_gimbal_locked")
    assert o.mistake == "gimbal_one_sign", o.feedback


def test_scalar_last_throughout_is_named_in_every_check(runs):
    """Lab 05 written in (x, y, z, w) order: every check says so."""
    for seed in SEEDS[:2]:
        res = grader.grade(runs["05", seed], SUBS / "lab05_buggy_xyzw.py", LIMITS)
        assert res.score == 0
        for o in res.outcomes:
            assert o.mistake == "xyzw_order", (o.name, o.mistake, o.feedback)


def test_degrees_named_in_lab02(runs):
    res = grader.grade(runs["02", SEEDS[0]], SUBS / "lab02_degrees.py", LIMITS)
    assert res.score == 0
    assert {o.mistake for o in res.outcomes} == {"degrees"}, grader.format_text(
        runs["02", SEEDS[0]], res)


def test_lab05_does_not_name_the_erratum_before_a_wrong_answer(runs):
    """Check names, descriptions and the README's table and feedback list do not say which
    equation is wrong; the feedback on the wrong answer does."""
    run = runs["05", SEEDS[0]]
    for c in run.checks:
        for text in (c.name, c.description):
            assert "erratum" not in text.lower() and "19" not in text, text
    readme = find_lab("05").readme.read_text()
    assert "(19)" not in readme and "eq. 19" not in readme.lower()
    starter = find_lab("05").starter.read_text()
    assert "(19)" not in starter and "erratum" not in starter.lower()
    passed = [o for o in grader.grade(run, SUBS / "lab05_solution.py", LIMITS).outcomes]
    assert all("19" not in o.feedback for o in passed)
    (o,) = _named(grader.grade(run, SUBS / "lab05_buggy.py", LIMITS), "body_to_world")
    assert o.mistake == "eq19_literal" and "eq. (19)" in o.feedback


# ---- fixed inputs -----------------------------------------------------------------------

def _case_key(case: tuple) -> bytes:
    return b"|".join(np.asarray(a, dtype=np.float64).tobytes() if not isinstance(a, str)
                     else a.encode() for a in case)


@pytest.mark.parametrize("lab", LABS)
def test_every_check_has_fixed_inputs(runs, lab):
    """The same worst-case inputs (with the same expected answers) in every run, besides
    the random ones that differ between runs."""
    a, b = runs[lab, SEEDS[0]], runs[lab, SEEDS[1]]
    for ca, cb in zip(a.checks, b.checks, strict=True):
        assert ca.name == cb.name
        ka = [_case_key(c) for c in ca.cases]
        kb = {_case_key(c): i for i, c in enumerate(cb.cases)}
        common = [(i, kb[k]) for i, k in enumerate(ka) if k in kb]
        assert len(common) >= 4, (ca.name, len(common))
        assert len(common) < len(ka), ca.name  # and random ones
        for i, j in common:
            np.testing.assert_array_equal(np.asarray(ca.expected[i], dtype=object).astype(float),
                                          np.asarray(cb.expected[j], dtype=object).astype(float))


def _lab03_module():
    path = find_lab("03").path / "checks.py"
    spec = importlib.util.spec_from_file_location("lab03_checks", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_lab03_lock_inputs_are_far_from_the_tolerance(runs):
    """Every is_gimbal_locked input is a factor of 3 inside the documented lock tolerance
    (1e-7 rad) or a factor of 3 outside it (3e-7 rad, to rounding), measured on the matrix
    (MuJoCo's xmat) with an accurate pitch; the expected answer agrees; all distances and
    both signs are there."""
    mod = _lab03_module()
    assert mod.LOCK_TOL == 1e-7
    run = runs["03", SEEDS[0]]
    (check,) = [c for c in run.checks if c.func == "is_gimbal_locked"]
    R = np.array([c[0] for c in check.cases])
    pitch = np.arctan2(-R[:, 2, 0], np.hypot(R[:, 0, 0], R[:, 1, 0]))
    dist = np.abs(np.abs(pitch) - np.pi / 2)
    truth = np.array([bool(e) for e in check.expected])
    assert np.all(dist[truth] <= mod.LOCK_TOL / 3)
    assert np.all(dist[~truth] >= mod.LOCK_TOL * 2.9)
    for d in (0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3):
        for s in (1.0, -1.0):
            near = (np.abs(dist - d) <= max(3e-8, 0.01 * d)) & (np.sign(pitch) == s)
            assert near.sum() >= (2 if d else 1), (d, s)
    # the lock check of zyx_from_matrix: its poses span the same distances, and the
    # careful solution's angles reproduce them with room to spare
    (lock,) = [c for c in run.checks if c.name.startswith("zyx_from_matrix: at and near")]
    assert lock.tol == mod.NEAR_TOL == 1e-6
    RL = np.array([c[0] for c in lock.cases])
    pl = np.arctan2(-RL[:, 2, 0], np.hypot(RL[:, 0, 0], RL[:, 1, 0]))
    assert np.max(np.abs(np.abs(pl) - np.pi / 2)) <= mod.NEAR * 1.01
    # away from lock: nothing within 1e-3 rad of ±90°
    (away,) = [c for c in run.checks if c.name.startswith("zyx_from_matrix: away")]
    pa = np.array([e[1] for e in away.expected])
    assert np.min(np.abs(np.abs(pa) - np.pi / 2)) >= mod.NEAR * 0.99


def test_lab03_fixed_poses_show_atan_and_missing_clip(runs):
    """The fixed poses contain yaw and roll in the quadrants where atan and atan2 differ,
    and lock poses where MuJoCo's |R20| rounds past 1 (asin without a clip is NaN)."""
    run = runs["03", SEEDS[0]]
    (away,) = [c for c in run.checks if c.name.startswith("zyx_from_matrix: away")]
    exp = np.array([e for e in away.expected])
    fixed = set(_case_key(c) for c in runs["03", SEEDS[1]].checks[1].cases)
    is_fixed = np.array([_case_key(c) in fixed for c in away.cases])
    for col in (0, 2):
        a = exp[is_fixed, col]
        for lo, hi in ((0, np.pi / 2), (np.pi / 2, np.pi), (-np.pi, -np.pi / 2),
                       (-np.pi / 2, 0)):
            assert np.any((a > lo + 0.1) & (a < hi - 0.1)), (col, lo, hi)
    (lock,) = [c for c in run.checks if c.name.startswith("zyx_from_matrix: at and near")]
    R20 = np.array([c[0][2, 0] for c in lock.cases])
    over = np.abs(R20) > 1
    assert np.any(over & (R20 > 0)) and np.any(over & (R20 < 0))
    # and the grader's own reference agrees with MuJoCo there
    for c, e in zip(lock.cases, lock.expected, strict=True):
        err = al.rotation_angle_between(al.matrix_from_euler(np.array(e), "zyx",
                                                             intrinsic=True), c[0])
        assert err <= 1e-12
