"""Bad input and the contract of every math function (issue 2, "Tests 4").

Every bad input raises ``ValueError`` (``TypeError`` for non-numeric input or a wrong
argument type) whose message names the argument, what was expected and what was found —
each test checks the message, not only the exception type. Also: inputs are never modified
or aliased, outputs are float64, the unit-norm tolerance is where the docs say it is, and
``import attitude_lab`` does not import mujoco, rerun or scipy.
"""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import attitude_lab as al

ID = np.array([1.0, 0.0, 0.0, 0.0])
Q1 = al.quat_normalize([0.9, 0.1, -0.3, 0.2])
Q2 = al.quat_normalize([-0.2, 0.5, 0.4, -0.7])
R1 = al.matrix_from_quat(Q1)
T1 = al.transform_from_quat(Q1, [1.0, 2.0, 3.0])
V = np.array([0.3, -1.0, 2.0])


def raises(exc: type[Exception], message: str, fn: Callable[[], Any]) -> str:
    """Assert ``fn()`` raises ``exc`` with ``message`` (literal text) in its message, and
    emits no warning on the way (e.g. a NumPy RuntimeWarning from computing on bad data
    before checking it: the user should see one clear message, nothing else).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(exc) as info:
            fn()
    text = str(info.value)
    assert message in text, f"expected {message!r} in {text!r}"
    return text


# ----------------------------------------------------------------------------- wrong shape
SHAPE_CASES: list[tuple[str, Callable[[], Any], str]] = [
    ("quat_multiply p", lambda: al.quat_multiply([1.0, 0.0, 0.0], ID),
     "p must have shape (..., 4), got (3,)"),
    ("quat_multiply q", lambda: al.quat_multiply(ID, [1.0, 0.0, 0.0]),
     "q must have shape (..., 4), got (3,)"),
    ("quat_multiply scalar", lambda: al.quat_multiply(1.0, ID),
     "p must have shape (..., 4), got ()"),
    ("quat_product_matrix", lambda: al.quat_product_matrix(np.zeros((2, 3))),
     "p must have shape (..., 4), got (2, 3)"),
    ("quat_conjugate", lambda: al.quat_conjugate([1.0, 0.0, 0.0]),
     "q must have shape (..., 4), got (3,)"),
    ("quat_norm", lambda: al.quat_norm(np.ones((4, 5))), "q must have shape (..., 4), got (4, 5)"),
    ("quat_inverse", lambda: al.quat_inverse([1.0, 0.0]), "q must have shape (..., 4), got (2,)"),
    ("quat_normalize", lambda: al.quat_normalize(np.ones(5)),
     "q must have shape (..., 4), got (5,)"),
    ("quat_canonical", lambda: al.quat_canonical([1.0, 0.0, 0.0]),
     "q must have shape (..., 4), got (3,)"),
    ("matrix_from_quat", lambda: al.matrix_from_quat([1.0, 0.0, 0.0]),
     "q must have shape (..., 4), got (3,)"),
    ("matrix_from_quat 3x3", lambda: al.matrix_from_quat(np.eye(3)),
     "q must have shape (..., 4), got (3, 3)"),
    ("quat_rotate q", lambda: al.quat_rotate([1.0, 0.0, 0.0], V),
     "q must have shape (..., 4), got (3,)"),
    ("quat_rotate v", lambda: al.quat_rotate(ID, [1.0, 2.0]),
     "v must have shape (..., 3), got (2,)"),
    ("quat_rotate_inverse v", lambda: al.quat_rotate_inverse(ID, ID),
     "v must have shape (..., 3), got (4,)"),
    ("quat_log", lambda: al.quat_log(V), "q must have shape (..., 4), got (3,)"),
    ("rotvec_from_quat", lambda: al.rotvec_from_quat(V), "q must have shape (..., 4), got (3,)"),
    ("quat_exp", lambda: al.quat_exp(ID), "rotvec must have shape (..., 3), got (4,)"),
    ("quat_from_rotvec", lambda: al.quat_from_rotvec([1.0]),
     "rotvec must have shape (..., 3), got (1,)"),
    ("quat_from_axis_angle", lambda: al.quat_from_axis_angle([1.0, 0.0], 0.3),
     "axis must have shape (..., 3), got (2,)"),
    ("axis_angle_from_quat", lambda: al.axis_angle_from_quat(V),
     "q must have shape (..., 4), got (3,)"),
    ("quat_angle_between", lambda: al.quat_angle_between(ID, V),
     "q must have shape (..., 4), got (3,)"),
    ("quat_slerp", lambda: al.quat_slerp(V, ID, 0.5), "p must have shape (..., 4), got (3,)"),
    ("quat_integrate q", lambda: al.quat_integrate(V, V, 0.1),
     "q must have shape (..., 4), got (3,)"),
    ("quat_integrate omega", lambda: al.quat_integrate(ID, ID, 0.1),
     "omega must have shape (..., 3), got (4,)"),
    ("quat_from_matrix", lambda: al.quat_from_matrix(np.eye(4)),
     "R must have shape (..., 3, 3), got (4, 4)"),
    ("quat_from_matrix flat", lambda: al.quat_from_matrix(np.eye(3).ravel()),
     "R must have shape (..., 3, 3), got (9,)"),
    ("check_rotation_matrix", lambda: al.check_rotation_matrix(np.ones((3, 4))),
     "R must have shape (..., 3, 3), got (3, 4)"),
    ("is_rotation_matrix", lambda: al.is_rotation_matrix(np.eye(4)),
     "R must have shape (..., 3, 3), got (4, 4)"),
    ("orthonormalize", lambda: al.orthonormalize(np.eye(2)),
     "R must have shape (..., 3, 3), got (2, 2)"),
    ("rotation_angle_between", lambda: al.rotation_angle_between(np.eye(3), np.eye(2)),
     "R2 must have shape (..., 3, 3), got (2, 2)"),
    ("skew", lambda: al.skew([1.0, 2.0]), "v must have shape (..., 3), got (2,)"),
    ("quat_from_euler", lambda: al.quat_from_euler([1.0, 2.0], "zyx", intrinsic=True),
     "angles must have shape (..., 3), got (2,)"),
    ("matrix_from_euler", lambda: al.matrix_from_euler(np.zeros((5, 4)), "zyx", intrinsic=True),
     "angles must have shape (..., 3), got (5, 4)"),
    ("euler_from_quat", lambda: al.euler_from_quat(V, "zyx", intrinsic=True),
     "q must have shape (..., 4), got (3,)"),
    ("euler_from_matrix", lambda: al.euler_from_matrix(np.eye(4), "zyx", intrinsic=True),
     "R must have shape (..., 3, 3), got (4, 4)"),
    ("gimbal_lock_mask", lambda: al.gimbal_lock_mask(V, "zyx", intrinsic=True),
     "q must have shape (..., 4), got (3,)"),
    ("transform_from R", lambda: al.transform_from(np.eye(2), V),
     "R must have shape (..., 3, 3), got (2, 2)"),
    ("transform_from p", lambda: al.transform_from(np.eye(3), ID),
     "p must have shape (..., 3), got (4,)"),
    ("transform_from_quat", lambda: al.transform_from_quat(V, V),
     "q must have shape (..., 4), got (3,)"),
    ("transform_inverse", lambda: al.transform_inverse(np.eye(3)),
     "T must have shape (..., 4, 4), got (3, 3)"),
    ("transform_points T", lambda: al.transform_points(np.eye(3), V),
     "T must have shape (..., 4, 4), got (3, 3)"),
    ("transform_points points", lambda: al.transform_points(T1, [[1.0, 2.0]]),
     "points must have shape (..., 3), got (1, 2)"),
    ("check_transform", lambda: al.check_transform(np.eye(4)[:3]),
     "T must have shape (..., 4, 4), got (3, 4)"),
    ("quat_wxyz_to_xyzw", lambda: al.quat_wxyz_to_xyzw(V),
     "q_wxyz must have shape (..., 4), got (3,)"),
    ("quat_xyzw_to_wxyz", lambda: al.quat_xyzw_to_wxyz(V),
     "q_xyzw must have shape (..., 4), got (3,)"),
]


@pytest.mark.parametrize(("fn", "message"), [c[1:] for c in SHAPE_CASES],
                         ids=[c[0] for c in SHAPE_CASES])
def test_wrong_shape_names_argument_expected_and_found(fn: Callable, message: str) -> None:
    raises(ValueError, message, fn)


def test_batch_shapes_that_do_not_broadcast() -> None:
    raises(ValueError, "cannot broadcast p with batch shape (3,) against q with batch shape (2,)",
           lambda: al.quat_multiply(np.tile(ID, (3, 1)), np.tile(ID, (2, 1))))
    raises(ValueError, "cannot broadcast q with batch shape (3,) against v with batch shape (2,)",
           lambda: al.quat_rotate(np.tile(ID, (3, 1)), np.zeros((2, 3))))
    raises(ValueError, "cannot broadcast", lambda: al.transform_points(np.tile(T1, (3, 1, 1)),
                                                                       np.zeros((2, 3))))


# ----------------------------------------------------------------------------- zero norm
def test_zero_quaternion_names_its_index() -> None:
    q = np.tile(Q1, (10, 1))
    q[7] = 0.0
    for fn in (al.quat_normalize, al.quat_inverse, al.matrix_from_quat,
               lambda x: al.quat_rotate(x, V), al.quat_log, al.axis_angle_from_quat,
               lambda x: al.quat_integrate(x, V, 0.1),
               lambda x: al.euler_from_quat(x, "zyx", intrinsic=True)):
        raises(ValueError, "q has zero norm at index 7", lambda fn=fn: fn(q))


def test_zero_quaternion_multi_dimensional_index_and_scalar() -> None:
    q = np.tile(Q1, (2, 5, 1))
    q[1, 2] = 0.0
    raises(ValueError, "q has zero norm at index (1, 2)", lambda: al.quat_normalize(q))
    text = raises(ValueError, "q has zero norm", lambda: al.quat_normalize(np.zeros(4)))
    assert "index" not in text  # a single quaternion has no index to name


def test_zero_quaternion_never_becomes_the_identity() -> None:
    """Several libraries map a zero quaternion to the identity; here every path raises."""
    for fn in (al.quat_normalize, al.matrix_from_quat, al.quat_log, al.quat_inverse,
               lambda x: al.quat_multiply(al.quat_normalize(x), ID)):
        raises(ValueError, "zero norm", lambda fn=fn: fn(np.zeros(4)))


def test_zero_rotation_axis_names_its_index() -> None:
    axis = np.tile([0.0, 0.0, 1.0], (5, 1))
    axis[3] = 0.0
    raises(ValueError, "axis has zero norm at index 3",
           lambda: al.quat_from_axis_angle(axis, 0.5))


# ----------------------------------------------------------------------------- NaN / Inf
def test_nan_and_inf_name_argument_and_index() -> None:
    q = np.tile(Q1, (10, 1))
    q[7, 2] = np.nan
    raises(ValueError, "q contains NaN at index 7", lambda: al.quat_multiply(ID, q))
    raises(ValueError, "p contains NaN at index 7", lambda: al.quat_multiply(q, ID))
    angles = np.zeros((5, 3))
    angles[2, 1] = np.nan
    raises(ValueError, "angles contain NaN at index 2",
           lambda: al.matrix_from_euler(angles, "zyx", intrinsic=True))
    raises(ValueError, "angles contain NaN at index 2",
           lambda: al.quat_from_euler(angles, "xyx", intrinsic=False))
    R = np.tile(np.eye(3), (2, 3, 1, 1))
    R[1, 0, 2, 2] = np.inf
    raises(ValueError, "R contains Inf at index (1, 0)", lambda: al.quat_from_matrix(R))
    omega = np.zeros((6, 3))
    omega[4, 0] = -np.inf
    raises(ValueError, "omega contains Inf at index 4", lambda: al.quat_integrate(ID, omega, 0.1))
    raises(ValueError, "dt contains NaN", lambda: al.quat_integrate(ID, V, np.nan))
    raises(ValueError, "t contains NaN at index 1", lambda: al.quat_slerp(ID, Q1, [0.0, np.nan]))
    pts = np.zeros((3, 3))
    pts[0, 0] = np.nan
    raises(ValueError, "points contain NaN at index 0", lambda: al.transform_points(T1, pts))
    raises(ValueError, "rotvec contains NaN", lambda: al.quat_exp([np.nan, 0.0, 0.0]))
    raises(ValueError, "axis contains NaN", lambda: al.quat_from_axis_angle([np.nan, 0, 1], 1.0))
    raises(ValueError, "angle contains NaN at index 1",
           lambda: al.quat_from_axis_angle([0, 0, 1.0], [0.0, np.nan]))


def test_basic_rotation_nan_message() -> None:
    """rot_x/rot_y/rot_z take one angle (singular noun): 'angle contains NaN'."""
    for fn in (al.rot_x, al.rot_y, al.rot_z):
        raises(ValueError, "angle contains NaN at index 1", lambda fn=fn: fn([0.0, np.nan]))


def test_nan_never_becomes_the_identity() -> None:
    nan_q = np.array([np.nan, 0.0, 0.0, 0.0])
    for fn in (al.quat_normalize, al.matrix_from_quat, al.quat_canonical, al.quat_log):
        with pytest.raises(ValueError, match="q contains NaN"):
            fn(nan_q)
    with pytest.raises(ValueError, match="R contains NaN"):
        al.quat_from_matrix(np.full((3, 3), np.nan))
    # the non-raising predicate says "no"
    assert not al.is_rotation_matrix(np.full((3, 3), np.nan))


# ----------------------------------------------------------------------------- not a rotation
REFLECTION = np.diag([1.0, 1.0, -1.0])


@pytest.mark.parametrize("fn", [
    al.check_rotation_matrix,
    al.quat_from_matrix,
    lambda R: al.euler_from_matrix(R, "zyx", intrinsic=True),
    lambda R: al.transform_from(R, V),
], ids=["check_rotation_matrix", "quat_from_matrix", "euler_from_matrix", "transform_from"])
def test_reflection_is_named_and_never_fixed(fn: Callable) -> None:
    raises(ValueError, "R is not a rotation matrix: det = -1.0 (a reflection",
           lambda: fn(REFLECTION))
    batch = np.tile(np.eye(3), (5, 1, 1))
    batch[3] = -np.eye(3)
    raises(ValueError, "R is not a rotation matrix at index 3: det = -1.0 (a reflection",
           lambda: fn(batch))


def test_reflection_in_transform_and_orthonormalize() -> None:
    T = np.eye(4)
    T[:3, :3] = REFLECTION
    raises(ValueError, "T[..., :3, :3] is not a rotation matrix: det = -1.0 (a reflection",
           lambda: al.check_transform(T))
    raises(ValueError, "(a reflection", lambda: al.transform_inverse(T))
    raises(ValueError, "R cannot be orthonormalized: det = -1",
           lambda: al.orthonormalize(REFLECTION))
    assert not al.is_rotation_matrix(REFLECTION)


def test_non_orthonormal_matrix_reports_measured_value() -> None:
    R = np.diag([1.0, 1.0, 1.02])  # RᵀR − I = diag(0, 0, 0.0404)
    raises(ValueError, "R is not a rotation matrix: max |RᵀR − I| = 0.0404 (tolerance 1e-06)",
           lambda: al.check_rotation_matrix(R))
    # SciPy projects 2·I to the identity; here it is an error
    raises(ValueError, "max |RᵀR − I| = 3", lambda: al.quat_from_matrix(2.0 * np.eye(3)))
    raises(ValueError, "max |RᵀR − I| = 1", lambda: al.quat_from_matrix(np.zeros((3, 3))))
    # a custom tolerance appears in the message
    drift = R1 + 1e-4
    raises(ValueError, "(tolerance 1e-05)", lambda: al.check_rotation_matrix(drift, atol=1e-5))


def test_rotation_tolerance_accepts_rounding_and_orthonormalize_repairs_drift() -> None:
    assert np.array_equal(al.check_rotation_matrix(R1 + 1e-9), R1 + 1e-9)
    drifted = R1 + 1e-3 * np.arange(9.0).reshape(3, 3)
    with pytest.raises(ValueError, match="use orthonormalize"):
        al.check_rotation_matrix(drifted)
    fixed = al.orthonormalize(drifted)
    assert al.is_rotation_matrix(fixed, atol=1e-13)
    assert al.rotation_angle_between(fixed, R1) < 1e-2


def test_not_a_transform_last_row() -> None:
    T = T1.copy()
    T[3, 0] = 0.5
    raises(ValueError, "T is not a homogeneous transform: last row is [0.5 0.  0.  1. ], "
           "expected [0 0 0 1]", lambda: al.check_transform(T))
    raises(ValueError, "T is not a homogeneous transform", lambda: al.transform_points(T, V))
    batch = np.tile(T1, (4, 1, 1))
    batch[2, 3, 3] = 2.0
    raises(ValueError, "T is not a homogeneous transform at index 2",
           lambda: al.transform_inverse(batch))


# ----------------------------------------------------------------------------- unit norm
UNIT_FUNCS: dict[str, Callable[[np.ndarray], Any]] = {
    "matrix_from_quat": al.matrix_from_quat,
    "quat_rotate": lambda q: al.quat_rotate(q, V),
    "quat_rotate_inverse": lambda q: al.quat_rotate_inverse(q, V),
    "quat_log": al.quat_log,
    "axis_angle_from_quat": al.axis_angle_from_quat,
    "quat_slerp": lambda q: al.quat_slerp(q, Q1, 0.3),
    "quat_integrate": lambda q: al.quat_integrate(q, V, 0.1),
    "quat_angle_between": lambda q: al.quat_angle_between(Q1, q),
    "euler_from_quat": lambda q: al.euler_from_quat(q, "zyx", intrinsic=True),
    "gimbal_lock_mask": lambda q: al.gimbal_lock_mask(q, "zyx", intrinsic=True),
    "transform_from_quat": lambda q: al.transform_from_quat(q, V),
}


@pytest.mark.parametrize("name", list(UNIT_FUNCS))
def test_non_unit_quaternion_beyond_tolerance_raises(name: str) -> None:
    fn = UNIT_FUNCS[name]
    tol = al.UNIT_NORM_TOL
    for factor in (1.0 + 3 * tol, 1.0 - 3 * tol, 2.0, 0.5):
        raises(ValueError, "is not a unit quaternion", lambda f=factor: fn(Q2 * f))
    text = raises(ValueError, "norm = 2 (expected 1 within 1e-06)", lambda: fn(Q2 * 2.0))
    assert "quat_normalize" in text  # says what to do
    batch = np.tile(Q2, (6, 1))
    batch[4] *= 1.1
    raises(ValueError, "is not a unit quaternion at index 4: norm = 1.1", lambda: fn(batch))


@pytest.mark.parametrize("name", list(UNIT_FUNCS))
def test_near_unit_quaternion_within_tolerance_is_normalized(name: str) -> None:
    fn = UNIT_FUNCS[name]
    tol = al.UNIT_NORM_TOL
    exact = fn(Q2)
    for factor in (1.0 + 0.5 * tol, 1.0 - 0.5 * tol):
        got = fn(Q2 * factor)
        for a, b in zip(np.atleast_1d(got) if not isinstance(got, tuple) else got,
                        np.atleast_1d(exact) if not isinstance(exact, tuple) else exact,
                        strict=True):
            assert np.allclose(a, b, rtol=0, atol=1e-13), name


def test_functions_of_any_quaternion_accept_non_unit() -> None:
    p, q = 2.0 * Q1, 0.5 * Q2
    assert np.isclose(al.quat_norm(al.quat_multiply(p, q)), 1.0)
    assert np.allclose(al.quat_multiply(q, al.quat_inverse(q)), ID, atol=1e-15)
    assert np.allclose(al.quat_product_matrix(p) @ q, al.quat_multiply(p, q), atol=1e-15)
    assert np.allclose(al.quat_normalize(3.0 * Q1), Q1, atol=1e-16)
    assert Q2[0] < 0
    assert np.array_equal(al.quat_canonical(2.0 * Q2), -2.0 * Q2)  # w >= 0, not normalized
    assert np.allclose(al.quat_conjugate(p), [p[0], -p[1], -p[2], -p[3]])


# ----------------------------------------------------------------------------- Euler seq
EULER_FUNCS: dict[str, Callable[..., Any]] = {
    "quat_from_euler": lambda seq, **kw: al.quat_from_euler(V, seq, **kw),
    "matrix_from_euler": lambda seq, **kw: al.matrix_from_euler(V, seq, **kw),
    "euler_from_quat": lambda seq, **kw: al.euler_from_quat(Q1, seq, **kw),
    "euler_from_matrix": lambda seq, **kw: al.euler_from_matrix(R1, seq, **kw),
    "gimbal_lock_mask": lambda seq, **kw: al.gimbal_lock_mask(Q1, seq, **kw),
    "euler_seq_to_scipy": lambda seq, **kw: al.euler_seq_to_scipy(seq, **kw),
}


@pytest.mark.parametrize("name", list(EULER_FUNCS))
@pytest.mark.parametrize("seq", ["ZYX", "XYZ", "Zyx", "zYX"])
def test_uppercase_seq_explains_scipy_vs_mujoco(name: str, seq: str) -> None:
    text = raises(ValueError, f"seq must be lowercase, got {seq!r}",
                  lambda: EULER_FUNCS[name](seq, intrinsic=True))
    assert "SciPy" in text and "MuJoCo" in text and "intrinsic" in text
    assert "euler_seq_from_mujoco" in text


@pytest.mark.parametrize("name", list(EULER_FUNCS))
def test_invalid_seq_letters(name: str) -> None:
    fn = EULER_FUNCS[name]
    for seq in ("xyw", "xy", "xyzx", "", "abc", "x y"):
        raises(ValueError,
               f"seq must be three letters from 'x', 'y', 'z' such as 'zyx', got {seq!r}",
               lambda s=seq: fn(s, intrinsic=True))
    for seq in ("xxy", "xyy", "zzz"):
        raises(ValueError, f"seq {seq!r} rotates twice in a row about the same axis",
               lambda s=seq: fn(s, intrinsic=False))
    raises(TypeError, "seq must be a string", lambda: fn(3, intrinsic=True))
    raises(TypeError, "seq must be a string", lambda: fn(["z", "y", "x"], intrinsic=True))


@pytest.mark.parametrize("name", list(EULER_FUNCS))
def test_intrinsic_is_a_required_keyword_bool(name: str) -> None:
    fn = EULER_FUNCS[name]
    with pytest.raises(TypeError, match="intrinsic"):
        fn("zyx")
    for bad in (1, 0, "True", None):
        raises(TypeError, "intrinsic must be True (rotating axes) or False (fixed axes), got",
               lambda b=bad: fn("zyx", intrinsic=b))
    fn("zyx", intrinsic=np.True_)  # a NumPy bool is a bool


def test_intrinsic_cannot_be_passed_positionally() -> None:
    with pytest.raises(TypeError):
        al.quat_from_euler(V, "zyx", True)  # type: ignore[misc]


def test_euler_seq_from_mujoco_errors() -> None:
    raises(ValueError, "eulerseq 'xYz' mixes lowercase (rotating) and uppercase (fixed) axes",
           lambda: al.euler_seq_from_mujoco("xYz"))
    raises(ValueError, "eulerseq must be three letters such as 'xyz' or 'ZYX', got 'xy'",
           lambda: al.euler_seq_from_mujoco("xy"))
    raises(ValueError, "rotates twice in a row", lambda: al.euler_seq_from_mujoco("XXY"))
    raises(ValueError, "seq must be three letters", lambda: al.euler_seq_from_mujoco("abc"))
    assert al.euler_seq_from_mujoco("ZYX") == ("zyx", False)
    assert al.euler_seq_from_mujoco("zyx") == ("zyx", True)
    assert al.euler_seq_to_scipy("zyx", intrinsic=True) == "ZYX"
    assert al.euler_seq_to_scipy("zyx", intrinsic=False) == "zyx"


# ----------------------------------------------------------------------------- other arguments
def test_integrate_frame_must_be_body_or_world() -> None:
    raises(ValueError, "frame must be 'body' or 'world', got 'inertial'",
           lambda: al.quat_integrate(ID, V, 0.1, frame="inertial"))
    raises(ValueError, "frame must be 'body' or 'world', got 'Body'",
           lambda: al.quat_integrate(ID, V, 0.1, frame="Body"))
    with pytest.raises(TypeError):
        al.quat_integrate(ID, V, 0.1, "world")  # type: ignore[misc]  # keyword-only


@pytest.mark.parametrize("bad", ["abcd", None, [1.0, "a", 0.0, 0.0], {"w": 1.0},
                                 np.array([1, 0, 0, 0], dtype=object)],
                         ids=["str", "None", "list-with-str", "dict", "object-array"])
def test_non_numeric_input_is_a_type_error(bad: Any) -> None:
    raises(TypeError, "p must be numeric", lambda: al.quat_multiply(bad, ID))
    raises(TypeError, "q must be numeric", lambda: al.matrix_from_quat(bad))
    raises(TypeError, "R must be numeric", lambda: al.quat_from_matrix(bad))
    raises(TypeError, "angles must be numeric",
           lambda: al.quat_from_euler(bad, "zyx", intrinsic=True))


def test_complex_and_ragged_input() -> None:
    raises(TypeError, "q must be real-valued, got complex dtype complex128",
           lambda: al.quat_normalize(np.array([1j, 0, 0, 0])))
    raises(ValueError, "p must be a numeric array, got list",
           lambda: al.quat_multiply([[1.0, 0.0, 0.0, 0.0], [1.0, 0.0]], ID))


# ----------------------------------------------------------------------------- contract
def _calls() -> dict[str, tuple[Callable[..., Any], tuple[np.ndarray, ...]]]:
    """Every public function with valid array inputs (batched, near-unit, negative w)."""
    rng = np.random.default_rng(3)
    q = al.quat_normalize(rng.normal(size=(5, 4))) * (1.0 + 1e-7)  # normalized inside
    q[0] = -q[0]
    p = al.quat_normalize(rng.normal(size=(5, 4)))
    v = rng.normal(size=(5, 3))
    R = al.matrix_from_quat(p)
    T = al.transform_from(R, v)
    ang = rng.uniform(-3, 3, size=(5, 3))
    t = np.linspace(0, 1, 5)
    scal = rng.uniform(-3, 3, size=5)
    return {
        "quat_multiply": (al.quat_multiply, (p, q)),
        "quat_product_matrix": (al.quat_product_matrix, (q,)),
        "quat_conjugate": (al.quat_conjugate, (q,)),
        "quat_norm": (al.quat_norm, (q,)),
        "quat_inverse": (al.quat_inverse, (q,)),
        "quat_normalize": (al.quat_normalize, (q,)),
        "quat_canonical": (al.quat_canonical, (q,)),
        "quat_rotate": (al.quat_rotate, (q, v)),
        "quat_rotate_inverse": (al.quat_rotate_inverse, (q, v)),
        "matrix_from_quat": (al.matrix_from_quat, (q,)),
        "quat_from_matrix": (al.quat_from_matrix, (R,)),
        "quat_from_axis_angle": (al.quat_from_axis_angle, (v, scal)),
        "axis_angle_from_quat": (al.axis_angle_from_quat, (q,)),
        "quat_exp": (al.quat_exp, (v,)),
        "quat_log": (al.quat_log, (q,)),
        "quat_angle_between": (al.quat_angle_between, (p, q)),
        "quat_slerp": (al.quat_slerp, (p, q, t)),
        "quat_integrate": (lambda a, b: al.quat_integrate(a, b, 0.1, frame="world"), (q, v)),
        "rot_x": (al.rot_x, (scal,)),
        "rot_y": (al.rot_y, (scal,)),
        "rot_z": (al.rot_z, (scal,)),
        "skew": (al.skew, (v,)),
        "orthonormalize": (al.orthonormalize, (R + 1e-4,)),
        "rotation_angle_between": (al.rotation_angle_between, (R, R[::-1])),
        "matrix_from_euler": (lambda a: al.matrix_from_euler(a, "zxz", intrinsic=False), (ang,)),
        "quat_from_euler": (lambda a: al.quat_from_euler(a, "yxz", intrinsic=True), (ang,)),
        "euler_from_quat": (lambda a: al.euler_from_quat(a, "zyx", intrinsic=True), (q,)),
        "euler_from_matrix": (lambda a: al.euler_from_matrix(a, "xzx", intrinsic=False), (R,)),
        "gimbal_lock_mask": (lambda a: al.gimbal_lock_mask(a, "zyx", intrinsic=True), (q,)),
        "transform_from": (al.transform_from, (R, v)),
        "transform_from_quat": (al.transform_from_quat, (q, v)),
        "transform_inverse": (al.transform_inverse, (T,)),
        "transform_points": (al.transform_points, (T, v)),
        "quat_wxyz_to_xyzw": (al.quat_wxyz_to_xyzw, (q,)),
        "quat_xyzw_to_wxyz": (al.quat_xyzw_to_wxyz, (q,)),
    }


CALLS = _calls()
# validators return their (valid) input as float64, like np.asarray: aliasing is the point
VALIDATORS = {"check_rotation_matrix", "check_transform"}


def _outputs(result: Any) -> list[np.ndarray]:
    return list(result) if isinstance(result, tuple) else [result]


@pytest.mark.parametrize("name", list(CALLS))
def test_inputs_are_never_modified_nor_aliased(name: str) -> None:
    fn, args = CALLS[name]
    frozen = [a.copy() for a in args]
    for a in frozen:
        a.setflags(write=False)  # an in-place write would raise
    before = [a.copy() for a in args]
    result = fn(*frozen)
    for a, b in zip(frozen, before, strict=True):
        assert np.array_equal(a, b)
    for out in _outputs(result):
        for a in frozen:
            assert not np.shares_memory(out, a), f"{name} returns a view of its input"
        if out.dtype != bool:
            out[...] = 0.0  # writable, and writing does not touch the inputs
    for a, b in zip(frozen, before, strict=True):
        assert np.array_equal(a, b)


def _as_int(a: np.ndarray) -> np.ndarray:
    """An integer array of the same shape that is still a valid input of its kind."""
    rz90 = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    if a.shape[-2:] == (3, 3):
        return np.broadcast_to(rz90, a.shape).copy()
    if a.shape[-2:] == (4, 4):
        T = np.eye(4, dtype=np.int64)
        T[:3, :3] = rz90
        T[:3, 3] = (1, -2, 3)
        return np.broadcast_to(T, a.shape).copy()
    if a.shape[-1:] == (4,):
        return np.broadcast_to(np.array([0, 0, 1, 0]), a.shape).copy()
    return np.round(a).astype(np.int64)


@pytest.mark.parametrize("name", list(CALLS))
@pytest.mark.parametrize("kind", ["float32", "int64", "list"])
def test_outputs_are_float64(name: str, kind: str) -> None:
    fn, args = CALLS[name]
    if kind == "list":
        converted = [a.tolist() for a in args]
    elif kind == "int64":
        converted = [_as_int(a) for a in args]
        if name == "orthonormalize":
            converted = [np.broadcast_to(np.diag([2, 2, 2]), (5, 3, 3))]
    else:
        converted = [a.astype(np.float32) for a in args]  # rounding ~1e-7: within tolerance
    for out in _outputs(fn(*converted)):
        assert isinstance(out, np.ndarray), (name, type(out))
        if out.dtype == bool:  # lock masks
            assert name in ("gimbal_lock_mask",)
        else:
            assert out.dtype == np.float64, (name, out.dtype)


def test_single_items_give_unbatched_outputs() -> None:
    assert al.quat_multiply(Q1, Q2).shape == (4,)
    assert al.matrix_from_quat(Q1).shape == (3, 3)
    assert np.shape(al.quat_norm(Q1)) == ()
    assert np.shape(al.quat_angle_between(Q1, Q2)) == ()
    axis, angle = al.axis_angle_from_quat(Q1)
    assert axis.shape == (3,) and np.shape(angle) == ()
    assert al.quat_identity().shape == (4,)
    assert al.quat_identity((2, 3)).shape == (2, 3, 4)
    assert al.quat_identity(5).shape == (5, 4)
    assert np.shape(al.gimbal_lock_mask(Q1, "zyx", intrinsic=True)) == ()


def test_gimbal_lock_warning_is_a_filterable_user_warning() -> None:
    assert issubclass(al.GimbalLockWarning, UserWarning)
    locked = al.quat_from_euler([0.3, np.pi / 2, 0.2], "zyx", intrinsic=True)
    with pytest.warns(al.GimbalLockWarning, match=re.escape("return_lock=True")):
        al.euler_from_quat(locked, "zyx", intrinsic=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", al.GimbalLockWarning)
        al.euler_from_quat(locked, "zyx", intrinsic=True)  # filtered by class: no error


# ----------------------------------------------------------------------------- import
def test_import_loads_only_numpy_math() -> None:
    """``import attitude_lab`` must not pull in mujoco, rerun, scipy or the other layers.

    The import time is a benchmark number (bench/bench_math.py), not a timed test.
    """
    code = ("import sys, attitude_lab, json; "
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('mujoco', 'rerun', 'scipy', 'pyarrow', 'rich') or m.startswith("
            "('attitude_lab.sim', 'attitude_lab.record', 'attitude_lab.checks', "
            "'attitude_lab.cli', 'attitude_lab.grading', 'attitude_lab.flight')))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stdout


# ----------------------------------------------------------------------------- issue 11
def test_tolerance_must_be_a_number_at_least_zero() -> None:
    """A NaN tolerance used to accept anything (every comparison with NaN is False)."""
    two = 2.0 * np.eye(3)
    for fn in (lambda a: al.check_rotation_matrix(two, atol=a),
               lambda a: al.is_rotation_matrix(two, atol=a),
               lambda a: al.check_transform(T1, atol=a)):
        raises(ValueError, "atol must be a number >= 0 (a tolerance), got nan",
               lambda fn=fn: fn(np.nan))
        raises(ValueError, "atol must be a number >= 0 (a tolerance), got -1e-06",
               lambda fn=fn: fn(-1e-6))
        raises(TypeError, "atol must be a real number >= 0, got str '1e-6'",
               lambda fn=fn: fn("1e-6"))
    T = T1.copy()
    T[:3, :3] *= 2.0
    raises(ValueError, "atol must be a number >= 0", lambda: al.check_transform(T, atol=np.nan))
    assert al.is_rotation_matrix(R1, atol=np.float32(1e-6)) and al.is_rotation_matrix(R1, 1)
    assert np.array_equal(al.check_rotation_matrix(R1, atol=np.inf), R1)


def test_rotation_angle_between_validates_both_arguments() -> None:
    """(−I, I) used to give π and (2I, I) gave 0: neither is a pair of rotations."""
    eye = np.eye(3)
    raises(ValueError, "R1 is not a rotation matrix: det = -1.0 (a reflection",
           lambda: al.rotation_angle_between(-eye, eye))
    raises(ValueError, "R2 is not a rotation matrix: det = -1.0 (a reflection",
           lambda: al.rotation_angle_between(eye, -eye))
    raises(ValueError, "R1 is not a rotation matrix: max |RᵀR − I| = 3 (tolerance 1e-06)",
           lambda: al.rotation_angle_between(2.0 * eye, eye))
    batch = np.tile(eye, (4, 1, 1))
    batch[2] *= 1.01
    raises(ValueError, "R2 is not a rotation matrix at index 2: max |RᵀR − I| = 0.0201",
           lambda: al.rotation_angle_between(eye, batch))
    raises(ValueError, "R1 contains NaN", lambda: al.rotation_angle_between(eye * np.nan, eye))
    assert al.rotation_angle_between(R1, R1) < 1e-7


def _nearest_rotation_quaternion(M: np.ndarray) -> np.ndarray:
    """The quaternion of the rotation nearest to M (Frobenius): the eigenvector of the
    largest eigenvalue of Bar-Itzhack's symmetric 4x4 K (J. Guid. Control Dyn. 23(6),
    2000), an oracle independent of SVD and of Shepperd's method."""
    (a, b, c), (d, e, f), (g, h, i) = M
    K = np.array([[a - e - i, d + b, g + c, h - f],
                  [d + b, e - a - i, h + f, c - g],
                  [g + c, h + f, i - a - e, d - b],
                  [h - f, c - g, d - b, a + e + i]]) / 3.0
    _, vecs = np.linalg.eigh(K)
    x, y, z, w = vecs[:, -1]
    q = np.array([w, x, y, z])
    return q if w >= 0 else -q


def test_quat_from_matrix_projects_a_drifted_matrix_onto_so3() -> None:
    """Accepted within 1e-6 but off SO(3) above rounding: the result is the quaternion of the
    nearest rotation (it used to be 2e-8 away, SciPy 1.7e-8); exact matrices are unchanged."""
    rng = np.random.default_rng(11)
    q = al.quat_canonical(al.quat_normalize(rng.normal(size=(200, 4))))
    R = al.matrix_from_quat(q)
    drifted = R + 3e-7 * rng.uniform(-1, 1, size=R.shape)
    assert al.is_rotation_matrix(drifted).all()                 # accepted by the tolerance
    want = np.array([_nearest_rotation_quaternion(m) for m in drifted])
    got = al.quat_from_matrix(drifted)
    single = np.array([al.quat_from_matrix(m) for m in drifted])
    assert np.array_equal(got, single)                          # one path, same bits
    err = np.abs(got - want).max()
    assert err < 1e-14, err
    # far from what Shepperd's method gives without the projection (~1e-7)
    assert np.abs(al.quat_from_matrix(al.orthonormalize(drifted)) - got).max() < 1e-15
    # rotations within rounding are not touched: the same bits as before the projection
    assert np.abs(al.quat_from_matrix(R) - q).max() < 1e-15


def test_norms_do_not_overflow_or_underflow() -> None:
    """Squares of 1e200 overflow and of 1e-200 underflow: the functions of any quaternion
    scale by a power of two first (as hypot does) and give the exact answer."""
    h = np.sqrt(0.5)
    np.testing.assert_allclose(al.quat_normalize([1e200, 1e200, 0, 0]), [h, h, 0, 0],
                               rtol=2e-16)
    np.testing.assert_array_equal(al.quat_normalize([-1e-200, 0, 0, 0]), [-1, 0, 0, 0])
    np.testing.assert_allclose(al.quat_normalize([3e-320, 0, 0, 4e-320]), [0.6, 0, 0, 0.8],
                               atol=1e-3)   # subnormal inputs: their own rounding
    assert al.quat_norm([1e200, 1e200, 0, 0]) == pytest.approx(np.sqrt(2) * 1e200, rel=1e-15)
    assert al.quat_norm([1e-200, 0, 1e-200, 0]) == pytest.approx(np.sqrt(2) * 1e-200,
                                                                 rel=1e-15)
    inv = al.quat_inverse([1e200, 0, 0, 0])
    np.testing.assert_array_equal(inv, [1e-200, -0.0, -0.0, -0.0])
    q = np.array([3e150, -4e150, 1e150, 2e150])
    np.testing.assert_allclose(al.quat_multiply(q / 1e150, al.quat_inverse(q) * 1e150),
                               [1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(al.quat_inverse([1e-200, 0, 0, 0]), [1e200, 0, 0, 0],
                               rtol=1e-15)
    big_axis = al.quat_from_axis_angle([0, 0, 1e200], 1.0)
    np.testing.assert_array_equal(big_axis, al.quat_from_axis_angle([0, 0, 1.0], 1.0))
    tiny_axis = al.quat_from_axis_angle([1e-200, 1e-200, 0], 0.5)
    np.testing.assert_allclose(tiny_axis, al.quat_from_axis_angle([1.0, 1.0, 0], 0.5),
                               atol=1e-16)
    # |θ| = 1e155: θ² overflows; the rotation by 1e155 rad about z is still a unit quaternion
    e = al.quat_exp([0, 0, 1e155])
    half = np.float64(0.5e155)
    np.testing.assert_allclose(e, [np.cos(half), 0, 0, np.sin(half)], atol=1e-15)
    assert abs(np.linalg.norm(e) - 1.0) < 1e-15
    np.testing.assert_allclose(al.quat_exp([1e-200, 0, 0]), [1, 5e-201, 0, 0], rtol=1e-15)


def test_quat_inverse_that_overflows_is_an_error() -> None:
    raises(ValueError, "q is too small to invert: norm = 3e-320, and the inverse's norm "
           "1/3e-320 is beyond the float64 range",
           lambda: al.quat_inverse([3e-320, 0.0, 0.0, 0.0]))
    batch = np.tile(Q1, (4, 1))
    batch[3] = [0, 0, 5e-324, 0]
    raises(ValueError, "q is too small to invert at index 3: norm = 4.94e-324",
           lambda: al.quat_inverse(batch))


def test_quat_integrate_names_omega_when_omega_dt_overflows() -> None:
    """It used to say 'q contains NaN' (from an inner call) although q was fine."""
    raises(ValueError, "omega * dt overflows: omega = (1e+200, 0, 0) rad/s times dt = 1e+200 s "
           "is not a finite rotation angle",
           lambda: al.quat_integrate(Q1, [1e200, 0.0, 0.0], 1e200))
    omega = np.zeros((5, 3))
    omega[3, 2] = -1e300
    raises(ValueError, "omega * dt overflows at index 3",
           lambda: al.quat_integrate(Q1, omega, 1e10))
    # a huge but finite angle is a rotation like any other: no NaN
    q = al.quat_integrate(Q1, [1e200, 0.0, 0.0], 1.0)
    assert np.isfinite(q).all() and abs(np.linalg.norm(q) - 1.0) < 1e-15
    raises(ValueError, "t is too large: t = 1e+308 times the angle between p and q overflows",
           lambda: al.quat_slerp(ID, al.quat_from_axis_angle([0, 0, 1], 3.0), 1e308))


def test_quat_identity_shape_errors() -> None:
    raises(TypeError, "shape must be an int or a tuple of ints, got float 2.5",
           lambda: al.quat_identity(2.5))
    raises(TypeError, "shape must be an int or a tuple of ints, got tuple (2, 'a')",
           lambda: al.quat_identity((2, "a")))
    raises(TypeError, "shape must be an int or a tuple of ints, got NoneType None",
           lambda: al.quat_identity(None))
    raises(ValueError, "shape must not contain negative sizes, got (2, -1)",
           lambda: al.quat_identity((2, -1)))
    assert al.quat_identity(np.int64(3)).shape == (3, 4)
    assert al.quat_identity([2, 1]).shape == (2, 1, 4)


def test_gimbal_lock_warning_text_starts_like_scipys() -> None:
    """Filters written for SciPy's "Gimbal lock detected..." keep working; the category is
    still GimbalLockWarning (a UserWarning)."""
    locked = al.quat_from_euler([0.3, np.pi / 2, 0.2], "zyx", intrinsic=True)
    with pytest.warns(al.GimbalLockWarning) as caught:
        al.euler_from_quat(locked, "zyx", intrinsic=True)
    assert str(caught[0].message).startswith("Gimbal lock detected in 1 of 1 rotation(s) for "
                                             "seq='zyx'")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message="Gimbal lock detected")  # SciPy's filter
        al.euler_from_quat(np.tile(locked, (3, 1)), "zyx", intrinsic=True)
        al.euler_from_matrix(al.matrix_from_quat(locked), "zyx", intrinsic=True)
