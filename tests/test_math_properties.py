"""Property tests of the attitude math (issue 2, "Tests 3"), with hypothesis and SciPy.

Every property runs over the batch shapes ``()``, ``(1,)`` and ``(3, 1, 2, 1)``. Inputs
mix random values with the hard ones (0, ±1, ±½, ±√½, ±π/2, ±π), so identity, 180° and
gimbal-lock cases come up. Covered: round trips of every conversion, the group axioms,
``Q(p) q = p ⊗ q``, ``(p ⊗ q)* = q* ⊗ p*``, 0° and 180° rotations, the middle Euler angle at
its singular values for every sequence (angles still reproduce R to ~1e-12, one
``GimbalLockWarning`` per call, ``return_lock`` without a warning), ``q`` vs ``−q``, slerp's
shortest path and both ``quat_integrate`` frames. SciPy is an independent oracle; note that
its UPPERCASE Euler sequences are intrinsic (MuJoCo's lowercase). Conventions:
docs/conventions.md.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

import attitude_lab as al
from attitude_lab.math.euler import GIMBAL_LOCK_TOL

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
FEW = settings(SETTINGS, max_examples=25)  # for tests parametrized over 24 sequences

BATCH_SHAPES = [(), (1,), (3, 1, 2, 1)]
SEQUENCES = al.EULER_SEQUENCES
TAIT_BRYAN = tuple(s for s in SEQUENCES if s[0] != s[2])
CLASSIC = tuple(s for s in SEQUENCES if s[0] == s[2])
ALL_SEQS = [(s, i) for s in SEQUENCES for i in (True, False)]
SEQ_IDS = [f"{s}-{'intrinsic' if i else 'extrinsic'}" for s, i in ALL_SEQS]
ID = np.array([1.0, 0.0, 0.0, 0.0])
TOL = 1e-12

shapes = st.sampled_from(BATCH_SHAPES)
_special = [0.0, 1.0, -1.0, 0.5, -0.5, np.sqrt(0.5), -np.sqrt(0.5)]
components = st.one_of(st.sampled_from(_special),
                       st.floats(-1.0, 1.0, allow_nan=False, allow_subnormal=False))
_special_angles = [0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi, np.pi / 4]
angle_values = st.one_of(st.sampled_from(_special_angles),
                         st.floats(-4.0, 4.0, allow_nan=False, allow_subnormal=False))


@st.composite
def raw_quats(draw, shape=None) -> np.ndarray:
    """Any non-zero quaternions (not unit); an all-zero row becomes the identity."""
    shape = draw(shapes) if shape is None else shape
    q = draw(hnp.arrays(np.float64, (*shape, 4), elements=components))
    small = np.linalg.norm(q, axis=-1) < 1e-3
    return np.where(small[..., None], ID, q)


@st.composite
def unit_quats(draw, shape=None) -> np.ndarray:
    q = draw(raw_quats(shape))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


@st.composite
def same_shape(draw, *strategies) -> tuple[np.ndarray, ...]:
    shape = draw(shapes)
    return tuple(draw(s(shape)) for s in strategies)


def vectors(shape, scale: float = 3.0):
    return hnp.arrays(np.float64, (*shape, 3),
                      elements=st.one_of(st.sampled_from([0.0, 1.0, -1.0]),
                                         st.floats(-scale, scale, allow_nan=False,
                                                   allow_subnormal=False)))


def euler_angles(shape):
    return hnp.arrays(np.float64, (*shape, 3), elements=angle_values)


def assert_close(a, b, atol: float = TOL) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    err = np.max(np.abs(a - b)) if a.size else 0.0
    assert err <= atol, f"max error {err:.3e} > {atol:.1e}"


def assert_same_rotation(q1, q2, atol: float = TOL) -> None:
    """Quaternions equal up to sign, row by row."""
    q1, q2 = np.asarray(q1), np.asarray(q2)
    assert q1.shape == q2.shape
    err = np.minimum(np.abs(q1 - q2).max(axis=-1), np.abs(q1 + q2).max(axis=-1))
    assert np.all(err <= atol), f"max error {np.max(err):.3e} (up to sign)"


def assert_float64(*arrays) -> None:
    for a in arrays:
        assert isinstance(a, np.ndarray) and a.dtype == np.float64


def scipy_rot(q: np.ndarray) -> Rotation:
    return Rotation.from_quat(np.reshape(q, (-1, 4)), scalar_first=True)


@contextlib.contextmanager
def no_warnings() -> Iterator[None]:
    """Context in which any warning is an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# ============================================================================ round trips
@SETTINGS
@given(unit_quats())
def test_quat_matrix_round_trip(q: np.ndarray) -> None:
    R = al.matrix_from_quat(q)
    assert R.shape == (*q.shape[:-1], 3, 3)
    assert_float64(R)
    assert np.all(al.is_rotation_matrix(R, atol=1e-13))
    q_back = al.quat_from_matrix(R)
    assert_same_rotation(q_back, q)
    assert np.all(q_back[..., 0] >= 0)  # documented: w >= 0
    assert_close(al.matrix_from_quat(q_back), R, 1e-15 * 8)


@SETTINGS
@given(unit_quats())
def test_axis_angle_round_trip(q: np.ndarray) -> None:
    axis, angle = al.axis_angle_from_quat(q)
    assert axis.shape == (*q.shape[:-1], 3) and angle.shape == q.shape[:-1]
    assert np.all((angle >= 0) & (angle <= np.pi))
    assert_close(np.linalg.norm(axis, axis=-1), np.ones(q.shape[:-1]), 1e-15)
    assert_same_rotation(al.quat_from_axis_angle(axis, angle), q)
    # unnormalized axes are normalized; scaling the axis changes nothing
    assert_close(al.quat_from_axis_angle(3.0 * axis, angle), al.quat_from_axis_angle(axis, angle))


@SETTINGS
@given(unit_quats())
def test_log_exp_round_trip(q: np.ndarray) -> None:
    r = al.quat_log(q)
    assert r.shape == (*q.shape[:-1], 3)
    assert np.all(np.linalg.norm(r, axis=-1) <= np.pi + 1e-15)
    assert_same_rotation(al.quat_exp(r), q)
    assert_close(al.quat_exp(r), al.quat_from_rotvec(r), 0.0)


@SETTINGS
@given(st.data())
def test_exp_log_round_trip_below_pi(data) -> None:
    shape = data.draw(shapes)
    r = data.draw(vectors(shape, scale=1.8))  # |r| <= 1.8·√3 < π
    q = al.quat_exp(r)
    assert_close(np.linalg.norm(q, axis=-1), np.ones(shape), 1e-15)
    assert_close(al.quat_log(q), r, 4e-15)
    assert_close(al.rotvec_from_quat(q), r, 4e-15)


@pytest.mark.parametrize(("seq", "intrinsic"), ALL_SEQS, ids=SEQ_IDS)
@FEW
@given(st.data())
def test_euler_round_trips(seq: str, intrinsic: bool, data) -> None:
    shape = data.draw(shapes)
    angles = data.draw(euler_angles(shape))
    R = al.matrix_from_euler(angles, seq, intrinsic=intrinsic)
    q = al.quat_from_euler(angles, seq, intrinsic=intrinsic)
    assert R.shape == (*shape, 3, 3) and q.shape == (*shape, 4)
    assert_close(al.matrix_from_quat(q), R)
    with no_warnings():
        back, lock = al.euler_from_matrix(R, seq, intrinsic=intrinsic, return_lock=True)
        back_q, lock_q = al.euler_from_quat(q, seq, intrinsic=intrinsic, return_lock=True)
    assert back.shape == (*shape, 3) and lock.shape == shape and lock.dtype == bool
    assert_float64(back, back_q)
    assert_close(al.matrix_from_euler(back, seq, intrinsic=intrinsic), R)
    assert_same_rotation(al.quat_from_euler(back_q, seq, intrinsic=intrinsic), q)
    # the matrix and quaternion paths agree on the lock flag, except for rotations whose
    # middle angle sits on the tolerance boundary itself (there rounding decides)
    dist = np.min([np.abs(back_q[..., 1] - v) for v in _lock_values(seq)], axis=0)
    on_edge = np.abs(dist - GIMBAL_LOCK_TOL) < 1e-12
    assert np.array_equal(lock[~on_edge], lock_q[~on_edge])
    # angles that are already in range and away from lock and from ±π come back unchanged
    middle_ok = ((np.abs(angles[..., 1]) < np.pi / 2 - 1e-6) if seq[0] != seq[2]
                 else ((angles[..., 1] > 1e-6) & (angles[..., 1] < np.pi - 1e-6)))
    ends_ok = (np.abs(angles[..., 0]) < np.pi - 1e-6) & (np.abs(angles[..., 2]) < np.pi - 1e-6)
    same = middle_ok & ends_ok
    assert_close(back[same], angles[same], 1e-11)


@SETTINGS
@given(unit_quats())
def test_xyzw_round_trip_and_scipy_order(q: np.ndarray) -> None:
    xyzw = al.quat_wxyz_to_xyzw(q)
    assert np.array_equal(xyzw[..., 3], q[..., 0]) and np.array_equal(xyzw[..., :3], q[..., 1:])
    assert np.array_equal(al.quat_xyzw_to_wxyz(xyzw), q)
    assert_close(np.reshape(xyzw, (-1, 4)), Rotation.from_quat(np.reshape(xyzw, (-1, 4)))
                 .as_quat(canonical=False), 1e-15)


@SETTINGS
@given(same_shape(unit_quats, vectors, vectors))
def test_transform_round_trips(args) -> None:
    q, p, x = args
    T = al.transform_from_quat(q, p)
    assert T.shape == (*q.shape[:-1], 4, 4)
    assert_close(T, al.transform_from(al.matrix_from_quat(q), p), 0.0)
    assert_close(T[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], T[..., 3, :].shape), 0.0)
    T_inv = al.transform_inverse(T)
    assert_close(T_inv, np.linalg.inv(T), 1e-14)
    assert_close(T_inv @ T, np.broadcast_to(np.eye(4), T.shape), 1e-14)
    # eq. (24): p_a = R p_b + p; and back
    x_a = al.transform_points(T, x)
    assert_close(x_a, al.quat_rotate(q, x) + p, 1e-14)
    assert_close(al.transform_points(T_inv, x_a), x, 1e-13)
    assert_close(al.check_transform(T), T, 0.0)


@SETTINGS
@given(unit_quats())
def test_orthonormalize_keeps_rotations_and_repairs_drift(q: np.ndarray) -> None:
    R = al.matrix_from_quat(q)
    assert_close(al.orthonormalize(R), R, 1e-14)
    drifted = R + 1e-5 * np.sin(np.arange(9.0)).reshape(3, 3)
    fixed = al.orthonormalize(drifted)
    assert np.all(al.is_rotation_matrix(fixed, atol=1e-13))
    assert np.all(al.rotation_angle_between(fixed, R) < 1e-4)


# ============================================================================ group axioms
@SETTINGS
@given(same_shape(raw_quats, raw_quats, raw_quats))
def test_multiplication_is_associative_with_identity_and_inverse(args) -> None:
    p, q, r = args
    scale = np.max(np.linalg.norm(p, axis=-1) * np.linalg.norm(q, axis=-1)
                   * np.linalg.norm(r, axis=-1), initial=1.0)
    assert_close(al.quat_multiply(al.quat_multiply(p, q), r),
                 al.quat_multiply(p, al.quat_multiply(q, r)), 1e-15 * 8 * scale)
    e = al.quat_identity(p.shape[:-1])
    assert_close(al.quat_multiply(p, e), p, 0.0)
    assert_close(al.quat_multiply(e, p), p, 0.0)
    assert_close(al.quat_multiply(p, al.quat_inverse(p)), e, 1e-15 * 4)  # eq. (17)
    assert_close(al.quat_multiply(al.quat_inverse(p), p), e, 1e-15 * 4)
    # the norm is multiplicative (eq. 15): unit quaternions are closed under ⊗
    assert_close(al.quat_norm(al.quat_multiply(p, q)),
                 al.quat_norm(p) * al.quat_norm(q), 1e-15 * 4 * scale)


@SETTINGS
@given(same_shape(raw_quats, raw_quats))
def test_product_matrix_and_conjugate_of_product(args) -> None:
    p, q = args
    # eq. (13)-(14): p ⊗ q = Q(p) q
    Q = al.quat_product_matrix(p)
    assert Q.shape == (*p.shape[:-1], 4, 4)
    assert_close(np.einsum("...ij,...j->...i", Q, q), al.quat_multiply(p, q), 1e-15 * 4)
    # eq. (21): (p ⊗ q)* = q* ⊗ p*
    scale = np.max(np.linalg.norm(p, axis=-1) * np.linalg.norm(q, axis=-1), initial=1.0)
    assert_close(al.quat_conjugate(al.quat_multiply(p, q)),
                 al.quat_multiply(al.quat_conjugate(q), al.quat_conjugate(p)), 4e-16 * scale)
    # eq. (11), (15), (16)
    assert_close(al.quat_conjugate(al.quat_conjugate(q)), q, 0.0)
    n2 = al.quat_norm(q) ** 2
    assert_close(al.quat_multiply(q, al.quat_conjugate(q))[..., 0], n2, 1e-15 * 4)
    assert_close(al.quat_inverse(q), al.quat_conjugate(q) / n2[..., None], 1e-15 * 4 / n2.min())


@SETTINGS
@given(same_shape(unit_quats, unit_quats, vectors))
def test_rotation_homomorphism(args) -> None:
    p, q, v = args
    # R(p ⊗ q) = R(p) R(q), and rotating by p ⊗ q = rotating by q, then by p
    assert_close(al.matrix_from_quat(al.quat_multiply(p, q)),
                 al.matrix_from_quat(p) @ al.matrix_from_quat(q), 1e-15 * 8)
    assert_close(al.quat_rotate(al.quat_multiply(p, q), v),
                 al.quat_rotate(p, al.quat_rotate(q, v)), 1e-14)
    # eq. (2)/(4): R v and Rᵀ v; eq. (18)/(19 as printed)
    R = al.matrix_from_quat(q)
    assert_close(al.quat_rotate(q, v), np.einsum("...ij,...j->...i", R, v), 1e-14)
    assert_close(al.quat_rotate_inverse(q, v), np.einsum("...ji,...j->...i", R, v), 1e-14)
    assert_close(al.quat_rotate_inverse(q, al.quat_rotate(q, v)), v, 1e-14)
    assert_close(np.linalg.norm(al.quat_rotate(q, v), axis=-1), np.linalg.norm(v, axis=-1),
                 1e-14)
    # eq. (18) written out: [0, v'] = q ⊗ [0, v] ⊗ q*
    v4 = np.concatenate([np.zeros((*v.shape[:-1], 1)), v], axis=-1)
    full = al.quat_multiply(al.quat_multiply(q, v4), al.quat_conjugate(q))
    assert_close(full[..., 1:], al.quat_rotate(q, v), 1e-14)
    assert_close(full[..., 0], np.zeros(v.shape[:-1]), 1e-14)


@SETTINGS
@given(same_shape(vectors, vectors))
def test_skew_is_the_cross_product(args) -> None:
    a, b = args
    assert_close(np.einsum("...ij,...j->...i", al.skew(a), b), np.cross(a, b), 1e-14)
    S = al.skew(a)
    assert_close(S, -np.swapaxes(S, -1, -2), 0.0)


@SETTINGS
@given(st.data())
def test_basic_rotations_and_eq7(data) -> None:
    shape = data.draw(shapes)
    a = data.draw(euler_angles(shape))
    psi, theta, phi = a[..., 0], a[..., 1], a[..., 2]
    for rot, axis in ((al.rot_x, [1.0, 0, 0]), (al.rot_y, [0, 1.0, 0]), (al.rot_z, [0, 0, 1.0])):
        assert_close(rot(psi), al.matrix_from_quat(al.quat_from_axis_angle(axis, psi)), 1e-15 * 4)
    # eq. (7), entry by entry
    c, s = np.cos, np.sin
    R7 = np.stack([
        np.stack([c(psi) * c(theta), c(psi) * s(theta) * s(phi) - s(psi) * c(phi),
                  c(psi) * s(theta) * c(phi) + s(psi) * s(phi)], -1),
        np.stack([s(psi) * c(theta), s(psi) * s(theta) * s(phi) + c(psi) * c(phi),
                  s(psi) * s(theta) * c(phi) - c(psi) * s(phi)], -1),
        np.stack([-s(theta), c(theta) * s(phi), c(theta) * c(phi)], -1)], -2)
    R = al.matrix_from_euler(a, "zyx", intrinsic=True)
    assert_close(R, R7, 1e-15 * 8)
    assert_close(R, al.rot_z(psi) @ al.rot_y(theta) @ al.rot_x(phi), 1e-15 * 8)
    # extrinsic xyz with (φ, θ, ψ) is intrinsic zyx with (ψ, θ, φ)
    assert_close(al.matrix_from_euler(a[..., ::-1], "xyz", intrinsic=False), R, 1e-15 * 8)


@pytest.mark.parametrize(("seq", "intrinsic"), ALL_SEQS, ids=SEQ_IDS)
@FEW
@given(st.data())
def test_euler_composition_order(seq: str, intrinsic: bool, data) -> None:
    """Intrinsic: q0 ⊗ q1 ⊗ q2 (eq. 6); extrinsic: q2 ⊗ q1 ⊗ q0 (eq. 20)."""
    shape = data.draw(shapes)
    a = data.draw(euler_angles(shape))
    axes = {"x": [1.0, 0, 0], "y": [0, 1.0, 0], "z": [0, 0, 1.0]}
    q0, q1, q2 = (al.quat_from_axis_angle(axes[seq[i]], a[..., i]) for i in range(3))
    expected = (al.quat_multiply(al.quat_multiply(q0, q1), q2) if intrinsic
                else al.quat_multiply(al.quat_multiply(q2, q1), q0))
    assert_close(al.quat_from_euler(a, seq, intrinsic=intrinsic), expected, 1e-15 * 4)


# ============================================================================ 0° and 180°
def test_zero_rotation_edge_cases() -> None:
    for shape in BATCH_SHAPES:
        e = al.quat_identity(shape)
        axis, angle = al.axis_angle_from_quat(e)
        assert np.all(angle == 0.0) and np.all(np.isfinite(axis))
        assert_close(np.linalg.norm(axis, axis=-1), np.ones(shape), 1e-15)
        assert_close(al.quat_log(e), np.zeros((*shape, 3)), 0.0)
        assert_close(al.quat_exp(np.zeros((*shape, 3))), e, 0.0)
        assert_close(al.quat_from_matrix(np.broadcast_to(np.eye(3), (*shape, 3, 3))), e, 0.0)
        assert_close(al.quat_angle_between(e, e), np.zeros(shape), 0.0)
        assert_close(al.quat_integrate(e, np.zeros((*shape, 3)), 0.01), e, 0.0)
        assert_close(al.quat_from_axis_angle(np.broadcast_to([0, 0, 1.0], (*shape, 3)), 0.0), e,
                     0.0)
    # tiny angles keep full relative accuracy in log and angle_between
    r = np.array([1e-10, -2e-10, 3e-12])
    assert_close(al.quat_log(al.quat_exp(r)), r, 1e-24)
    assert abs(al.quat_angle_between(ID, al.quat_exp(r)) - np.linalg.norm(r)) < 1e-24


@SETTINGS
@given(st.data())
def test_180_degree_rotations(data) -> None:
    shape = data.draw(shapes)
    v = data.draw(vectors(shape))
    v = np.where((np.linalg.norm(v, axis=-1) < 1e-3)[..., None], [0.0, 1.0, 0.0], v)
    a = v / np.linalg.norm(v, axis=-1, keepdims=True)
    q = np.concatenate([np.zeros((*shape, 1)), a], axis=-1)  # w = 0
    R = al.matrix_from_quat(q)
    # R = 2 a aᵀ − I, symmetric, trace −1
    assert_close(R, 2 * a[..., :, None] * a[..., None, :] - np.eye(3), 1e-15 * 4)
    assert_same_rotation(al.quat_from_matrix(R), q)
    axis, angle = al.axis_angle_from_quat(q)
    assert_close(angle, np.full(shape, np.pi), 1e-15 * 4)
    assert_same_rotation(np.concatenate([np.zeros((*shape, 1)), axis], -1), q)
    assert_close(np.linalg.norm(al.quat_log(q), axis=-1), np.full(shape, np.pi), 1e-15 * 4)
    assert_close(al.quat_angle_between(np.broadcast_to(ID, q.shape), q), np.full(shape, np.pi),
                 1e-15 * 4)
    assert_close(al.rotation_angle_between(np.broadcast_to(np.eye(3), R.shape), R),
                 np.full(shape, np.pi), 1e-7)
    # just below 180°: quat_from_matrix stays accurate (no division by a small trace term)
    near = al.quat_from_axis_angle(a, np.pi - 1e-8)
    assert_same_rotation(al.quat_from_matrix(al.matrix_from_quat(near)), near, 1e-14)


# ============================================================================ gimbal lock
def _lock_values(seq: str) -> tuple[float, ...]:
    return (np.pi / 2, -np.pi / 2) if seq[0] != seq[2] else (0.0, np.pi)


@pytest.mark.parametrize(("seq", "intrinsic"), ALL_SEQS, ids=SEQ_IDS)
@FEW
@given(st.data())
def test_gimbal_lock_for_every_sequence(seq: str, intrinsic: bool, data) -> None:
    shape = data.draw(st.sampled_from([(1,), (3, 1, 2, 1)]))
    a = data.draw(hnp.arrays(np.float64, (*shape, 3),
                             elements=st.floats(-np.pi, np.pi, allow_subnormal=False)))
    locks = data.draw(hnp.arrays(np.float64, shape, elements=st.sampled_from(_lock_values(seq))))
    a[..., 1] = locks
    R = al.matrix_from_euler(a, seq, intrinsic=intrinsic)
    q = al.quat_from_euler(a, seq, intrinsic=intrinsic)
    for fn, x in ((al.euler_from_matrix, R), (al.euler_from_quat, q)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            angles = fn(x, seq, intrinsic=intrinsic)
        lock_warnings = [w for w in caught if issubclass(w.category, al.GimbalLockWarning)]
        assert len(lock_warnings) == 1, [str(w.message) for w in caught]  # once per call
        assert len(caught) == 1
        assert np.all(angles[..., 2] == 0.0)  # the third angle is set to 0
        # the angles still reproduce the rotation
        assert_close(al.matrix_from_euler(angles, seq, intrinsic=intrinsic), R)
        with no_warnings():
            angles2, mask = fn(x, seq, intrinsic=intrinsic, return_lock=True)
            assert np.array_equal(al.gimbal_lock_mask(q, seq, intrinsic=intrinsic), mask)
        assert mask.shape == shape and mask.all()
        assert_close(angles2, angles, 0.0)


@pytest.mark.parametrize(("seq", "intrinsic"), ALL_SEQS, ids=SEQ_IDS)
def test_near_gimbal_lock_mask_and_accuracy(seq: str, intrinsic: bool) -> None:
    """Middle angle at lock + offset: flagged within GIMBAL_LOCK_TOL (1e-7, conventions),
    not beyond, and R is reproduced to ~1e-12 either way (conventions: "the angles still
    reproduce R" — also for the rows flagged inside the tolerance band, not only exactly at
    the singular value).
    """
    rng = np.random.default_rng(1)
    offsets = np.array([0.0, 1e-12, -1e-9, 5e-8, -5e-8, 1e-6, -1e-6, 1e-4, 0.1])
    for lock in _lock_values(seq):
        a = rng.uniform(-np.pi, np.pi, size=(len(offsets), 3))
        a[:, 1] = lock + offsets
        R = al.matrix_from_euler(a, seq, intrinsic=intrinsic)
        with no_warnings():
            back, mask = al.euler_from_matrix(R, seq, intrinsic=intrinsic, return_lock=True)
        assert np.array_equal(mask, np.abs(offsets) < 1e-7), (lock, mask)
        err = np.abs(al.matrix_from_euler(back, seq, intrinsic=intrinsic) - R).max(axis=(1, 2))
        assert np.all(err < 1e-11), (f"middle angle = {lock:+.6f} + offset: R reproduced only to "
                                   + ", ".join(f"{e:.1e} at offset {o:g}"
                                               for o, e in zip(offsets, err, strict=True)
                                               if e >= 1e-11))
    # a batch mixing locked and free rows: one warning, mask only on the locked rows
    a = rng.uniform(-1, 1, size=(6, 3))
    a[::2, 1] = _lock_values(seq)[0]
    q = al.quat_from_euler(a, seq, intrinsic=intrinsic)
    with pytest.warns(al.GimbalLockWarning, match="3 of 6"):
        al.euler_from_quat(q, seq, intrinsic=intrinsic)
    assert np.array_equal(al.gimbal_lock_mask(q, seq, intrinsic=intrinsic),
                          [True, False] * 3)


@pytest.mark.parametrize(("seq", "intrinsic"), ALL_SEQS, ids=SEQ_IDS)
def test_euler_output_ranges_match_conventions(seq: str, intrinsic: bool) -> None:
    """docs/conventions.md: first and third angle in (−π, π]; middle in [−π/2, π/2]
    (Tait–Bryan) or [0, π] (classic). Includes inputs at ±π, where −π must come out as π.
    """
    rng = np.random.default_rng(2)
    a = rng.uniform(-4, 4, size=(2000, 3))
    specials = np.array(np.meshgrid(*[[-np.pi, -np.pi / 2, 0.0, 0.3, np.pi / 2, np.pi]] * 3)
                        ).reshape(3, -1).T
    a = np.concatenate([a, specials])
    with no_warnings():
        back, _ = al.euler_from_quat(al.quat_from_euler(a, seq, intrinsic=intrinsic), seq,
                                     intrinsic=intrinsic, return_lock=True)
    lo_mid, hi_mid = (-np.pi / 2, np.pi / 2) if seq[0] != seq[2] else (0.0, np.pi)
    assert np.all((back[:, 1] >= lo_mid) & (back[:, 1] <= hi_mid))
    for k in (0, 2):
        bad = ~((back[:, k] > -np.pi) & (back[:, k] <= np.pi))
        assert not bad.any(), f"angle {k} out of (−π, π] for input {a[bad][0]}: {back[bad][0]}"


# ============================================================================ q vs −q
@SETTINGS
@given(same_shape(unit_quats, unit_quats, vectors))
def test_q_and_minus_q_are_the_same_rotation(args) -> None:
    q, p, v = args
    assert_close(al.matrix_from_quat(-q), al.matrix_from_quat(q), 0.0)
    assert_close(al.quat_rotate(-q, v), al.quat_rotate(q, v), 1e-15 * 8)
    assert_close(al.quat_rotate_inverse(-q, v), al.quat_rotate_inverse(q, v), 1e-15 * 8)
    assert_close(al.quat_angle_between(q, -q), np.zeros(q.shape[:-1]), 1e-15 * 4)
    assert_close(al.quat_angle_between(p, -q), al.quat_angle_between(p, q), 1e-15 * 4)
    assert_close(al.quat_canonical(-q), al.quat_canonical(q), 0.0)
    assert np.all(al.quat_canonical(q)[..., 0] >= 0)
    ax1, an1 = al.axis_angle_from_quat(q)
    ax2, an2 = al.axis_angle_from_quat(-q)
    assert_close(an1, an2, 1e-15 * 4)
    off_pi = np.abs(q[..., 0]) > 1e-12  # at exactly π, ±axis are the same rotation
    assert_close(ax1[off_pi], ax2[off_pi], 1e-15 * 4)
    assert_close(al.quat_log(-q)[off_pi], al.quat_log(q)[off_pi], 1e-15 * 8)
    # nothing flips signs behind your back: products and integration keep the sign
    assert_close(al.quat_multiply(p, -q), -al.quat_multiply(p, q), 0.0)
    assert_close(al.quat_integrate(-q, v, 0.1), -al.quat_integrate(q, v, 0.1), 1e-15 * 4)
    for seq in ("zyx", "zxz"):
        with no_warnings():
            e1, _ = al.euler_from_quat(q, seq, intrinsic=True, return_lock=True)
            e2, _ = al.euler_from_quat(-q, seq, intrinsic=True, return_lock=True)
        assert_close(al.matrix_from_euler(e1, seq, intrinsic=True),
                     al.matrix_from_euler(e2, seq, intrinsic=True))


# ============================================================================ slerp
@SETTINGS
@given(same_shape(unit_quats, unit_quats), st.floats(0.0, 1.0))
def test_slerp_shortest_path(args, t: float) -> None:
    p, q = args
    s = al.quat_slerp(p, q, t)
    assert s.shape == p.shape
    assert_close(np.linalg.norm(s, axis=-1), np.ones(p.shape[:-1]), 1e-15 * 4)
    assert_same_rotation(al.quat_slerp(p, q, 0.0), p, 1e-15 * 4)
    assert_same_rotation(al.quat_slerp(p, q, 1.0), q, 1e-14)
    # the same for q and −q (double cover), never the long way round
    assert_same_rotation(al.quat_slerp(p, -q, t), s, 1e-14)
    total = al.quat_angle_between(p, q)
    assert np.all(total <= np.pi + 1e-15)
    # constant angular speed along the geodesic: angle(p, s) = t·angle(p, q)
    far = np.abs(total - np.pi) > 1e-6  # at exactly 180° the shortest path is not unique
    assert_close(al.quat_angle_between(p, s)[far], (t * total)[far], 1e-12)
    assert_close(al.quat_angle_between(s, q)[far], ((1 - t) * total)[far], 1e-12)


@SETTINGS
@given(unit_quats(shape=()), unit_quats(shape=()))
def test_slerp_matches_scipy_and_broadcasts_t(p: np.ndarray, q: np.ndarray) -> None:
    t = np.linspace(0.0, 1.0, 7)
    ours = al.quat_slerp(p, q, t)
    assert ours.shape == (7, 4)
    if al.quat_angle_between(p, q) < np.pi - 1e-6:
        ref = Slerp([0.0, 1.0], scipy_rot(np.stack([p, q])))(t).as_quat(scalar_first=True)
        assert_same_rotation(ours, ref, 1e-12)


# ============================================================================ integrate
@SETTINGS
@given(same_shape(unit_quats, vectors), st.floats(1e-4, 1.0))
def test_integrate_body_and_world_frames(args, dt: float) -> None:
    q, omega_body = args
    omega_world = al.quat_rotate(q, omega_body)
    body = al.quat_integrate(q, omega_body, dt, frame="body")
    world = al.quat_integrate(q, omega_world, dt, frame="world")
    assert_close(body, world, 1e-14)
    assert_close(body, al.quat_multiply(q, al.quat_exp(omega_body * dt)), 1e-15 * 4)
    assert_close(world, al.quat_multiply(al.quat_exp(omega_world * dt), q), 1e-15 * 4)
    # the default frame is "body" (MuJoCo's free joint)
    assert_close(al.quat_integrate(q, omega_body, dt), body, 0.0)
    # two half steps are one step (constant ω), and -ω undoes it
    half = al.quat_integrate(al.quat_integrate(q, omega_body, dt / 2), omega_body, dt / 2)
    assert_close(half, body, 1e-14)
    assert_close(al.quat_integrate(body, -omega_body, dt), q, 1e-14)


@SETTINGS
@given(same_shape(unit_quats, vectors))
def test_integrate_derivative_has_the_half(args) -> None:
    """q̇ = ½ q ⊗ [0, ω_body]: the finite difference of a tiny step shows the factor ½."""
    q, omega = args
    h = 1e-7
    qdot = (al.quat_integrate(q, omega, h) - q) / h
    omega4 = np.concatenate([np.zeros((*omega.shape[:-1], 1)), omega], axis=-1)
    assert_close(qdot, 0.5 * al.quat_multiply(q, omega4), 1e-6)


def test_integrate_accepts_a_dt_per_row() -> None:
    rng = np.random.default_rng(4)
    q = al.quat_normalize(rng.normal(size=(5, 4)))
    omega = rng.normal(size=(5, 3))
    dt = np.linspace(0.01, 0.05, 5)
    got = al.quat_integrate(q, omega, dt)
    for i in range(5):
        assert_close(got[i], al.quat_integrate(q[i], omega[i], dt[i]), 0.0)


# ============================================================================ broadcasting
def test_broadcasting_between_batch_shapes() -> None:
    rng = np.random.default_rng(5)
    p = al.quat_normalize(rng.normal(size=(3, 1, 2, 1, 4)))
    q = al.quat_normalize(rng.normal(size=(2, 5, 4)))
    pq = al.quat_multiply(p, q)
    assert pq.shape == (3, 1, 2, 5, 4)
    assert_close(pq[2, 0, 1, 3], al.quat_multiply(p[2, 0, 1, 0], q[1, 3]), 0.0)
    v = rng.normal(size=(5, 3))
    assert al.quat_rotate(p, v).shape == (3, 1, 2, 5, 3)
    T = al.transform_from_quat(p[..., 0, :], rng.normal(size=(3,)))
    assert T.shape == (3, 1, 2, 4, 4)
    assert al.transform_points(T[..., None, :, :], v).shape == (3, 1, 2, 5, 3)
    assert al.quat_slerp(p, q, 0.5).shape == (3, 1, 2, 5, 4)


# ============================================================================ SciPy oracle
@SETTINGS
@given(same_shape(unit_quats, unit_quats, vectors))
def test_against_scipy_rotation(args) -> None:
    p, q, v = args
    shape = q.shape[:-1]
    rp, rq = scipy_rot(p), scipy_rot(q)
    assert_close(al.matrix_from_quat(q).reshape(-1, 3, 3), rq.as_matrix(), 1e-15 * 8)
    assert_same_rotation(al.quat_from_matrix(rq.as_matrix()).reshape(-1, 4),
                         rq.as_quat(scalar_first=True), 1e-14)
    # SciPy's p * q applies q first, then p: our p ⊗ q
    assert_same_rotation(al.quat_multiply(p, q).reshape(-1, 4),
                         (rp * rq).as_quat(scalar_first=True), 1e-15 * 8)
    assert_close(al.quat_rotate(q, v).reshape(-1, 3), rq.apply(v.reshape(-1, 3)), 1e-14)
    assert_close(al.quat_rotate_inverse(q, v).reshape(-1, 3),
                 rq.apply(v.reshape(-1, 3), inverse=True), 1e-14)
    off_pi = np.abs(q.reshape(-1, 4)[:, 0]) > 1e-9
    assert_close(al.quat_log(q).reshape(-1, 3)[off_pi], rq.as_rotvec()[off_pi], 1e-14)
    assert_close(al.quat_angle_between(p, q).reshape(-1), (rp.inv() * rq).magnitude(), 1e-12)
    assert al.quat_angle_between(p, q).shape == shape


@pytest.mark.parametrize(("seq", "intrinsic"), ALL_SEQS, ids=SEQ_IDS)
@FEW
@given(st.data())
def test_euler_against_scipy(seq: str, intrinsic: bool, data) -> None:
    """SciPy reads UPPERCASE as intrinsic: our (seq, intrinsic=True) is SciPy's seq.upper()."""
    shape = data.draw(shapes)
    a = data.draw(euler_angles(shape))
    scipy_seq = seq.upper() if intrinsic else seq
    assert al.euler_seq_to_scipy(seq, intrinsic=intrinsic) == scipy_seq
    ref = Rotation.from_euler(scipy_seq, a.reshape(-1, 3))
    assert_same_rotation(al.quat_from_euler(a, seq, intrinsic=intrinsic).reshape(-1, 4),
                         ref.as_quat(scalar_first=True), 1e-15 * 4)
    assert_close(al.matrix_from_euler(a, seq, intrinsic=intrinsic).reshape(-1, 3, 3),
                 ref.as_matrix(), 1e-15 * 8)
    # decomposition: same angles as SciPy away from gimbal lock (SciPy warns there)
    with no_warnings():
        ours, lock = al.euler_from_matrix(ref.as_matrix(), seq, intrinsic=intrinsic,
                                          return_lock=True)
    middle = ours[:, 1]
    clear = ~lock & ((np.abs(np.abs(middle) - np.pi / 2) > 1e-5) if seq[0] != seq[2]
                     else ((middle > 1e-5) & (middle < np.pi - 1e-5)))
    if clear.any():
        theirs = Rotation.from_matrix(ref.as_matrix()[clear]).as_euler(scipy_seq)
        diff = np.angle(np.exp(1j * (ours[clear] - theirs)))  # compare modulo 2π
        assert_close(diff, np.zeros_like(diff), 1e-11)
