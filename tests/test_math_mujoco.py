"""attitude-lab's math against MuJoCo's own ``mju_*`` functions (issue 2, "Tests 1").

Every test draws at least 10,000 inputs (random rotations plus the hard cases: identity,
180° rotations, tiny angles, rotations just short of 180°, one dominant quaternion component)
and compares the vectorized attitude-lab result with a loop of MuJoCo's C function, one call
per row. Agreement is required to ~1e-12; quaternions are compared up to sign only where the
two sides may legitimately differ in sign (matrix → quaternion). Conventions:
docs/conventions.md.

Each oracle comparison is paired with a test that feeds the same comparison a known mistake
(swapped product order, the wrong Euler letter case, world- instead of body-frame ω, the
wrong difference order) and checks that the error becomes large: the comparison can fail.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
import pytest

import attitude_lab as al

N = 10_000
TOL = 1e-12  # MuJoCo agreement on unit-scale quantities

TAIT_BRYAN = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")
CLASSIC = ("xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
SEQUENCES = TAIT_BRYAN + CLASSIC
MUJOCO_SEQS = tuple(s for s in SEQUENCES) + tuple(s.upper() for s in SEQUENCES)


# ----------------------------------------------------------------------------- inputs
def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _special_quats(rng: np.random.Generator) -> np.ndarray:
    """Hard cases for every quaternion function, (w, x, y, z), unit norm."""
    rows = [
        [1.0, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],  # 180° about x
        [0.0, 0.0, 1.0, 0.0],  # 180° about y
        [0.0, 0.0, 0.0, 1.0],  # 180° about z
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
        [0.0, 0.0, 0.0, -1.0],
    ]
    special = [np.array(rows)]
    # 180° about random axes (w = 0): the negative-trace branch of matrix → quaternion
    special.append(np.concatenate([np.zeros((200, 1)), _normalize(rng.normal(size=(200, 3)))], 1))
    # tiny and almost-180° rotations about random axes
    for half in (1e-12, 1e-9, 1e-6, 1e-3, np.pi / 2 - 1e-3, np.pi / 2 - 1e-7, np.pi / 2 - 1e-10):
        axis = _normalize(rng.normal(size=(100, 3)))
        sign = rng.choice([-1.0, 1.0], size=(100, 1))
        special.append(sign * np.concatenate([np.full((100, 1), np.cos(half)),
                                              np.sin(half) * axis], 1))
    # one dominant component (each branch of a largest-component method), both signs
    for k in range(4):
        q = rng.normal(scale=0.05, size=(100, 4))
        q[:, k] = rng.choice([-1.0, 1.0], size=100)
        special.append(_normalize(q))
    return np.concatenate(special)


def random_quats(rng: np.random.Generator, n: int = N) -> np.ndarray:
    """``n`` unit quaternions (w, x, y, z): the hard cases, then uniform random rotations."""
    special = _special_quats(rng)[: n // 2]
    uniform = _normalize(rng.normal(size=(n - len(special), 4)))
    out = np.concatenate([special, uniform])
    rng.shuffle(out)
    return np.ascontiguousarray(out)


def mj_loop(fn: Callable, out_dim: int, *args) -> np.ndarray:
    """Call a MuJoCo ``mju_*(out, *row_args)`` once per row; scalars are broadcast.

    The row arguments are C-contiguous float64 (MuJoCo's bindings need that); the result has
    shape ``(n, out_dim)``.
    """
    arrays = [np.ascontiguousarray(a, dtype=np.float64) if isinstance(a, np.ndarray) else a
              for a in args]
    n = next(len(a) for a in arrays if isinstance(a, np.ndarray))
    out = np.empty((n, out_dim))
    per_row = [isinstance(a, np.ndarray) for a in arrays]
    for i in range(n):
        fn(out[i], *[a[i] if r else a for a, r in zip(arrays, per_row, strict=True)])
    return out


def max_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def max_err_up_to_sign(q1: np.ndarray, q2: np.ndarray) -> float:
    """Largest component error after choosing, per row, the sign of q2 closest to q1."""
    plus = np.max(np.abs(q1 - q2), axis=-1)
    minus = np.max(np.abs(q1 + q2), axis=-1)
    return float(np.max(np.minimum(plus, minus)))


def rotvec_err(r1: np.ndarray, r2: np.ndarray) -> float:
    """Largest component error between rotation vectors; within 1e-9 of |r| = π, where r and
    −r are the same rotation and rounding decides which one comes out, either sign counts.
    """
    plus = np.max(np.abs(r1 - r2), axis=-1)
    minus = np.max(np.abs(r1 + r2), axis=-1)
    at_pi = np.linalg.norm(r2, axis=-1) > np.pi - 1e-9
    return float(np.max(np.where(at_pi, np.minimum(plus, minus), plus)))


def report(name: str, err: float) -> None:
    """Printed with ``pytest -s``; the numbers go into docs/equations.md."""
    print(f"\n[max error vs MuJoCo] {name}: {err:.3e}")


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


# ----------------------------------------------------------------------------- mju_mulQuat
def test_multiply_matches_mju_mulQuat(rng: np.random.Generator) -> None:
    p = random_quats(rng)
    q = random_quats(rng)
    expected = mj_loop(mujoco.mju_mulQuat, 4, p, q)
    got = al.quat_multiply(p, q)
    assert got.shape == (N, 4) and got.dtype == np.float64
    err = max_err(got, expected)  # the product has a definite sign: no sign freedom
    report("quat_multiply / mju_mulQuat", err)
    assert err < TOL


def test_product_matrix_matches_mju_mulQuat(rng: np.random.Generator) -> None:
    """Eq. (13)-(14): Q(p) q equals MuJoCo's product."""
    p = random_quats(rng)
    q = random_quats(rng)
    expected = mj_loop(mujoco.mju_mulQuat, 4, p, q)
    Q = al.quat_product_matrix(p)
    assert Q.shape == (N, 4, 4)
    err = max_err(np.einsum("nij,nj->ni", Q, q), expected)
    report("quat_product_matrix @ q / mju_mulQuat", err)
    assert err < TOL


def test_multiply_comparison_catches_swapped_order(rng: np.random.Generator) -> None:
    p = random_quats(rng, 1000)
    q = random_quats(rng, 1000)
    expected = mj_loop(mujoco.mju_mulQuat, 4, p, q)
    assert max_err(al.quat_multiply(q, p), expected) > 0.5


def test_conjugate_matches_mju_negQuat(rng: np.random.Generator) -> None:
    q = random_quats(rng)
    expected = mj_loop(mujoco.mju_negQuat, 4, q)
    err = max_err(al.quat_conjugate(q), expected)
    report("quat_conjugate / mju_negQuat", err)
    assert err == 0.0


def test_hamilton_basis_matches_mju_mulQuat() -> None:
    """Eq. (9): i² = j² = k² = ijk = −1, and the whole 4x4 table of basis products."""
    basis = np.eye(4)  # 1, i, j, k as (w, x, y, z)
    for a in basis:
        for b in basis:
            expected = np.empty(4)
            mujoco.mju_mulQuat(expected, a, b)
            assert np.array_equal(al.quat_multiply(a, b), expected)
    one, i, j, k = basis
    minus_one = -one
    for u in (i, j, k):
        assert np.array_equal(al.quat_multiply(u, u), minus_one)
    assert np.array_equal(al.quat_multiply(al.quat_multiply(i, j), k), minus_one)
    assert np.array_equal(al.quat_multiply(i, j), k)  # ij = k, not −k (Hamilton, not JPL)


def test_conjugate_of_product_matches_mujoco(rng: np.random.Generator) -> None:
    """Eq. (21): (p ⊗ q)* = q* ⊗ p*, the left side computed by MuJoCo."""
    p = random_quats(rng)
    q = random_quats(rng)
    expected = mj_loop(mujoco.mju_negQuat, 4, mj_loop(mujoco.mju_mulQuat, 4, p, q))
    got = al.quat_multiply(al.quat_conjugate(q), al.quat_conjugate(p))
    err = max_err(got, expected)
    report("q* ⊗ p* / mju_negQuat(mju_mulQuat(p, q))", err)
    assert err < TOL


def test_norm_normalize_inverse_match_mju_normalize4(rng: np.random.Generator) -> None:
    """Eqs. (15)–(17) on NON-unit quaternions: the norm, q/|q|, and q ⊗ q⁻¹ = 1."""
    q = random_quats(rng) * 10.0 ** rng.uniform(-3, 3, size=(N, 1))
    normalized = q.copy()
    norms = np.array([mujoco.mju_normalize4(row) for row in normalized])
    got_norm = al.quat_norm(q)
    err = float(np.max(np.abs(got_norm - norms) / norms))
    report("quat_norm / mju_normalize4 (relative)", err)
    assert err < TOL
    assert max_err(al.quat_normalize(q), normalized) < TOL
    identity = mj_loop(mujoco.mju_mulQuat, 4, q, al.quat_inverse(q))
    assert max_err(identity, np.broadcast_to([1.0, 0.0, 0.0, 0.0], identity.shape)) < TOL
    identity = mj_loop(mujoco.mju_mulQuat, 4, al.quat_inverse(q), q)
    assert max_err(identity, np.broadcast_to([1.0, 0.0, 0.0, 0.0], identity.shape)) < TOL


def test_basic_rotations_match_mujoco(rng: np.random.Generator) -> None:
    """Eq. (5): rot_x/rot_y/rot_z equal MuJoCo's matrix of an axis-angle quaternion."""
    angle = rng.uniform(-2 * np.pi, 2 * np.pi, size=N)
    worst = 0.0
    for rot, axis in ((al.rot_x, [1.0, 0.0, 0.0]), (al.rot_y, [0.0, 1.0, 0.0]),
                      (al.rot_z, [0.0, 0.0, 1.0])):
        axes = np.broadcast_to(np.array(axis), (N, 3))
        q = mj_loop(mujoco.mju_axisAngle2Quat, 4, axes, angle)
        expected = mj_loop(mujoco.mju_quat2Mat, 9, q).reshape(N, 3, 3)
        worst = max(worst, max_err(rot(angle), expected))
    report("rot_x/rot_y/rot_z / mju_quat2Mat(mju_axisAngle2Quat)", worst)
    assert worst < TOL


# ----------------------------------------------------------------------------- mju_quat2Mat
def test_matrix_from_quat_matches_mju_quat2Mat(rng: np.random.Generator) -> None:
    q = random_quats(rng)
    expected = mj_loop(mujoco.mju_quat2Mat, 9, q).reshape(N, 3, 3)
    got = al.matrix_from_quat(q)
    assert got.shape == (N, 3, 3) and got.dtype == np.float64
    err = max_err(got, expected)
    report("matrix_from_quat / mju_quat2Mat", err)
    assert err < TOL
    # q and -q are the same rotation: the matrix must not depend on the sign
    assert max_err(al.matrix_from_quat(-q), expected) < TOL


def test_matrix_comparison_catches_transpose(rng: np.random.Generator) -> None:
    """A passive (transposed) matrix is a classic mistake; the comparison sees it."""
    q = random_quats(rng, 1000)
    expected = mj_loop(mujoco.mju_quat2Mat, 9, q).reshape(-1, 3, 3)
    assert max_err(np.swapaxes(al.matrix_from_quat(q), -1, -2), expected) > 0.5


# ----------------------------------------------------------------------------- mju_mat2Quat
def test_quat_from_matrix_matches_mju_mat2Quat(rng: np.random.Generator) -> None:
    q_in = random_quats(rng)
    R = mj_loop(mujoco.mju_quat2Mat, 9, q_in)  # MuJoCo's own matrices, row-major
    expected = mj_loop(mujoco.mju_mat2Quat, 4, R)
    got = al.quat_from_matrix(R.reshape(N, 3, 3))
    assert got.shape == (N, 4) and got.dtype == np.float64
    assert np.allclose(np.linalg.norm(got, axis=-1), 1.0, rtol=0, atol=1e-14)
    err = max_err_up_to_sign(got, expected)
    report("quat_from_matrix / mju_mat2Quat (up to sign)", err)
    assert err < TOL
    # and the original quaternion is recovered up to sign, including at 180°
    assert max_err_up_to_sign(got, q_in) < TOL


def test_quat_from_matrix_180_degrees_exactly() -> None:
    """Negative trace, exactly 180°: where trace-based formulas lose all accuracy."""
    R = np.array([np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
                  np.diag([-1.0, -1.0, 1.0])])
    expected = mj_loop(mujoco.mju_mat2Quat, 4, R.reshape(3, 9))
    got = al.quat_from_matrix(R)
    assert max_err_up_to_sign(got, expected) < TOL
    assert max_err_up_to_sign(got, np.eye(4)[1:]) < TOL


# ----------------------------------------------------------------------------- mju_rotVecQuat
def test_rotate_matches_mju_rotVecQuat(rng: np.random.Generator) -> None:
    q_world_body = random_quats(rng)
    v_body = rng.normal(size=(N, 3)) * rng.choice([1e-3, 1.0, 100.0], size=(N, 1))
    expected = mj_loop(mujoco.mju_rotVecQuat, 3, v_body, q_world_body)
    got = al.quat_rotate(q_world_body, v_body)
    assert got.shape == (N, 3) and got.dtype == np.float64
    scale = np.maximum(np.linalg.norm(v_body, axis=-1, keepdims=True), 1.0)
    err = max_err(got / scale, expected / scale)
    report("quat_rotate / mju_rotVecQuat (relative to |v|)", err)
    assert err < TOL
    # the matrix route agrees (v_world = R_world_body @ v_body, eq. 2)
    R = al.matrix_from_quat(q_world_body)
    assert max_err(np.einsum("nij,nj->ni", R, v_body) / scale, expected / scale) < TOL


def test_rotate_inverse_matches_mju_rotVecQuat_with_conjugate(rng: np.random.Generator) -> None:
    q_world_body = random_quats(rng)
    v_world = rng.normal(size=(N, 3))
    q_conj = mj_loop(mujoco.mju_negQuat, 4, q_world_body)
    expected = mj_loop(mujoco.mju_rotVecQuat, 3, v_world, q_conj)
    err = max_err(al.quat_rotate_inverse(q_world_body, v_world), expected)
    report("quat_rotate_inverse / mju_rotVecQuat(q*)", err)
    assert err < TOL


def test_rotate_comparison_catches_inverse_rotation(rng: np.random.Generator) -> None:
    """Eq. (19) as printed (q* ⊗ r ⊗ q) is not what MuJoCo computes for body → world."""
    q = random_quats(rng, 1000)
    v = rng.normal(size=(1000, 3))
    expected = mj_loop(mujoco.mju_rotVecQuat, 3, v, q)
    assert max_err(al.quat_rotate_inverse(q, v), expected) > 0.5


# ----------------------------------------------------------------------------- mju_axisAngle2Quat
def test_axis_angle_matches_mju_axisAngle2Quat(rng: np.random.Generator) -> None:
    axis = _normalize(rng.normal(size=(N, 3)))
    angle = rng.uniform(-2 * np.pi, 2 * np.pi, size=N)
    angle[:8] = [0.0, np.pi, -np.pi, 2 * np.pi, -2 * np.pi, 1e-12, np.pi - 1e-9, 1e-300]
    axis[:3] = np.eye(3)
    expected = mj_loop(mujoco.mju_axisAngle2Quat, 4, axis, angle)
    got = al.quat_from_axis_angle(axis, angle)
    assert got.shape == (N, 4) and got.dtype == np.float64
    # eq. (22) has a definite sign: w = cos(angle/2), no canonicalisation
    err = max_err(got, expected)
    report("quat_from_axis_angle / mju_axisAngle2Quat", err)
    assert err < TOL


def test_axis_angle_from_quat_inverts_mju_axisAngle2Quat(rng: np.random.Generator) -> None:
    axis = _normalize(rng.normal(size=(N, 3)))
    angle = rng.uniform(1e-6, np.pi, size=N)
    q = mj_loop(mujoco.mju_axisAngle2Quat, 4, axis, angle)
    axis_got, angle_got = al.axis_angle_from_quat(q)
    assert axis_got.shape == (N, 3) and np.shape(angle_got) == (N,)
    err = max(max_err(angle_got, angle), max_err(axis_got, axis))
    report("axis_angle_from_quat / mju_axisAngle2Quat (inverse)", err)
    # atan2(|v|, w) keeps full accuracy at both ends; arccos(w) would lose ~1e-8 near 0
    assert err < TOL


# ----------------------------------------------------------------------------- mju_euler2Quat
def _euler_angles(rng: np.random.Generator) -> np.ndarray:
    angles = rng.uniform(-np.pi, np.pi, size=(N, 3))
    angles[:1000] *= 4.0  # beyond one turn: no wrapping assumptions
    angles[1000:1100, 1] = np.pi / 2  # gimbal lock of every Tait–Bryan sequence
    angles[1100:1200, 1] = -np.pi / 2
    angles[1200:1300, 1] = 0.0  # gimbal lock of every classic sequence
    angles[1300:1400, 1] = np.pi
    angles[1400:1500] = 0.0
    return angles


@pytest.mark.parametrize("mj_seq", MUJOCO_SEQS)
def test_quat_from_euler_matches_mju_euler2Quat(rng: np.random.Generator, mj_seq: str) -> None:
    angles = _euler_angles(rng)
    expected = mj_loop(mujoco.mju_euler2Quat, 4, angles, mj_seq)
    seq, intrinsic = al.euler_seq_from_mujoco(mj_seq)
    assert seq == mj_seq.lower() and intrinsic is mj_seq.islower()
    got = al.quat_from_euler(angles, seq, intrinsic=intrinsic)
    assert got.shape == (N, 4) and got.dtype == np.float64
    err = max_err(got, expected)  # a product of half-angle quaternions: definite sign
    report(f"quat_from_euler / mju_euler2Quat {mj_seq!r}", err)
    assert err < TOL
    # the matrix route (eq. 5-7) agrees with MuJoCo's quaternion
    R_expected = mj_loop(mujoco.mju_quat2Mat, 9, expected).reshape(N, 3, 3)
    err_R = max_err(al.matrix_from_euler(angles, seq, intrinsic=intrinsic), R_expected)
    report(f"matrix_from_euler / quat2Mat(euler2Quat) {mj_seq!r}", err_R)
    assert err_R < TOL


@pytest.mark.parametrize("mj_seq", MUJOCO_SEQS)
def test_euler_from_quat_reproduces_mju_euler2Quat(rng: np.random.Generator,
                                                   mj_seq: str) -> None:
    """MuJoCo has no quaternion → Euler: our angles must map back to MuJoCo's rotation."""
    angles = _euler_angles(rng)
    q = mj_loop(mujoco.mju_euler2Quat, 4, angles, mj_seq)
    seq, intrinsic = al.euler_seq_from_mujoco(mj_seq)
    back, lock = al.euler_from_quat(q, seq, intrinsic=intrinsic, return_lock=True)
    assert back.shape == (N, 3) and lock.shape == (N,)
    q_again = mj_loop(mujoco.mju_euler2Quat, 4, back, mj_seq)
    err = max_err_up_to_sign(q_again, q)
    report(f"euler_from_quat → mju_euler2Quat {mj_seq!r} (up to sign)", err)
    assert err < TOL
    # the rows built at gimbal lock are flagged, and only those near it
    middle = angles[:, 1]
    distance = np.abs(np.sin(middle)) if seq[0] == seq[2] else np.abs(np.cos(middle))
    assert lock[distance < 1e-12].all()
    assert not lock[distance > 1e-5].any()
    assert lock[1200:1400].all() if seq[0] == seq[2] else lock[1000:1200].all()


def test_euler_comparison_catches_wrong_letter_case(rng: np.random.Generator) -> None:
    """Reading MuJoCo's 'xyz' as extrinsic (SciPy's reading) is detected."""
    angles = rng.uniform(-np.pi, np.pi, size=(1000, 3))
    expected = mj_loop(mujoco.mju_euler2Quat, 4, angles, "xyz")
    wrong = al.quat_from_euler(angles, "xyz", intrinsic=False)
    assert max_err_up_to_sign(wrong, expected) > 0.1


def test_mujoco_extrinsic_is_reversed_intrinsic(rng: np.random.Generator) -> None:
    """MuJoCo's 'XYZ' with (a, b, c) equals 'zyx' with (c, b, a) (conventions page)."""
    angles = rng.uniform(-np.pi, np.pi, size=(N, 3))
    expected = mj_loop(mujoco.mju_euler2Quat, 4, angles, "XYZ")
    got = al.quat_from_euler(angles[:, ::-1], "zyx", intrinsic=True)
    assert max_err(got, expected) < TOL


# ----------------------------------------------------------------------------- mju_quatIntegrate
DTS = (1e-4, 2e-3, 0.01, 0.1, 1.0)


def test_integrate_body_frame_matches_mju_quatIntegrate(rng: np.random.Generator) -> None:
    worst = 0.0
    per = N // len(DTS)
    for dt in DTS:
        q = random_quats(rng, per)
        omega_body = rng.normal(scale=5.0, size=(per, 3))
        omega_body[:20] = 0.0  # no rotation at all: no NaN, no identity shortcut mistakes
        omega_body[20:40] *= 1e-14  # rotation angle far below float resolution
        expected = np.empty((per, 4))
        for i in range(per):
            expected[i] = q[i]
            mujoco.mju_quatIntegrate(expected[i], omega_body[i], dt)
        got = al.quat_integrate(q, omega_body, dt, frame="body")
        assert got.shape == (per, 4) and got.dtype == np.float64
        worst = max(worst, max_err(got, expected))  # definite sign: q ⊗ exp(ω dt/2)
    report("quat_integrate(frame='body') / mju_quatIntegrate", worst)
    assert worst < TOL


def test_integrate_world_frame_is_mju_quatIntegrate_of_rotated_omega(
        rng: np.random.Generator) -> None:
    """exp(ω_w dt/2) ⊗ q = q ⊗ exp(ω_b dt/2) with ω_b = q* ⊗ ω_w ⊗ q (MuJoCo on ω_b)."""
    q = random_quats(rng)
    omega_world = rng.normal(scale=5.0, size=(N, 3))
    dt = 0.01
    q_conj = mj_loop(mujoco.mju_negQuat, 4, q)
    omega_body = mj_loop(mujoco.mju_rotVecQuat, 3, omega_world, q_conj)
    expected = np.empty((N, 4))
    for i in range(N):
        expected[i] = q[i]
        mujoco.mju_quatIntegrate(expected[i], omega_body[i], dt)
    got = al.quat_integrate(q, omega_world, dt, frame="world")
    err = max_err(got, expected)
    report("quat_integrate(frame='world') / mju_quatIntegrate(q* ω q)", err)
    assert err < TOL


def test_integrate_comparison_catches_frame_mixup(rng: np.random.Generator) -> None:
    """Body-frame ω integrated as world-frame ω (a real simulator bug) is detected."""
    q = random_quats(rng, 1000)
    omega_body = rng.normal(scale=5.0, size=(1000, 3))
    expected = np.empty((1000, 4))
    for i in range(1000):
        expected[i] = q[i]
        mujoco.mju_quatIntegrate(expected[i], omega_body[i], 0.1)
    wrong = al.quat_integrate(q, omega_body, 0.1, frame="world")
    assert max_err(wrong, expected) > 0.05


# ----------------------------------------------------------------------------- mju_subQuat
def _pairs_for_difference(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(qa, qb) pairs: random, nearly equal (tiny differences), and nearly opposite."""
    qb = random_quats(rng)
    qa = random_quats(rng)
    # qa = qb ⊗ exp(r/2) with |r| tiny or up to just below π, with both signs of qa
    k = 3000
    axis = _normalize(rng.normal(size=(k, 3)))
    angle = np.concatenate([10.0 ** rng.uniform(-10, -2, size=k // 2),
                            np.pi - 10.0 ** rng.uniform(-6, -1, size=k - k // 2)])
    d = mj_loop(mujoco.mju_axisAngle2Quat, 4, axis, angle)
    qa[:k] = mj_loop(mujoco.mju_mulQuat, 4, qb[:k], d)
    qa[: k // 4] *= -1.0
    return qa, qb


def test_subquat_is_log_of_body_frame_difference(rng: np.random.Generator) -> None:
    """``mju_subQuat(res, qa, qb)``: qb ⊗ exp(res/2) = qa, i.e. res = log(qb* ⊗ qa), the
    rotation vector (in qb's frame) of the SHORTEST rotation from qb to qa: |res| ≤ π, and
    res is the same for qa and −qa.
    """
    qa, qb = _pairs_for_difference(rng)
    expected = mj_loop(mujoco.mju_subQuat, 3, qa, qb)
    assert np.max(np.linalg.norm(expected, axis=-1)) <= np.pi + 1e-15
    got = al.quat_log(al.quat_multiply(al.quat_conjugate(qb), qa))
    assert got.shape == (N, 3) and got.dtype == np.float64
    err = rotvec_err(got, expected)
    report("quat_log(qb* ⊗ qa) / mju_subQuat(qa, qb)", err)
    assert err < TOL
    # the alias names compute the same thing
    assert np.array_equal(al.rotvec_from_quat(al.quat_multiply(al.quat_conjugate(qb), qa)), got)


def test_subquat_is_inverted_by_integrate(rng: np.random.Generator) -> None:
    """qb ⊗ exp(res/2) = qa up to sign: quat_exp / quat_integrate undo mju_subQuat."""
    qa, qb = _pairs_for_difference(rng)
    res = mj_loop(mujoco.mju_subQuat, 3, qa, qb)
    err = max_err_up_to_sign(al.quat_multiply(qb, al.quat_exp(res)), qa)
    report("qb ⊗ quat_exp(mju_subQuat(qa, qb)) vs qa (up to sign)", err)
    assert err < TOL
    assert max_err_up_to_sign(al.quat_integrate(qb, res, 1.0, frame="body"), qa) < TOL
    # quat_from_rotvec is the same function as quat_exp
    assert np.array_equal(al.quat_from_rotvec(res), al.quat_exp(res))


def test_quat_exp_matches_mju_quatIntegrate_from_identity(rng: np.random.Generator) -> None:
    rotvec = rng.normal(scale=2.0, size=(N, 3))
    rotvec[:10] = 0.0
    expected = np.empty((N, 4))
    for i in range(N):
        expected[i] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mju_quatIntegrate(expected[i], rotvec[i], 1.0)
    err = max_err(al.quat_exp(rotvec), expected)
    report("quat_exp / mju_quatIntegrate(identity, r, 1)", err)
    assert err < TOL


def test_quat_log_matches_mju_quat2Vel(rng: np.random.Generator) -> None:
    """``mju_quat2Vel(q, dt)`` = log(q) / dt for the SHORTEST rotation: log(q) = log(−q)."""
    q = random_quats(rng)
    q = q[np.abs(q[:, 0]) > 0.0]  # exactly 180°: +π·e and −π·e are both right
    dt = 0.002
    expected = mj_loop(mujoco.mju_quat2Vel, 3, q, dt) * dt
    err = rotvec_err(al.quat_log(q), expected)
    report("quat_log / mju_quat2Vel * dt", err)
    assert err < TOL
    assert max_err(al.quat_log(-q), expected) < TOL


def test_quat_log_of_tiny_rotations_keeps_relative_accuracy(rng: np.random.Generator) -> None:
    """Same input quaternion on both sides: |log| down to 1e-12 rad agrees RELATIVELY to
    1e-12 with MuJoCo's atan2-based ``mju_quat2Vel`` (an arccos(w) would lose it all).
    """
    axis = _normalize(rng.normal(size=(N, 3)))
    angle = 10.0 ** rng.uniform(-12, -1, size=N)
    q = mj_loop(mujoco.mju_axisAngle2Quat, 4, axis, angle)
    expected = mj_loop(mujoco.mju_quat2Vel, 3, q, 1.0)
    got = al.quat_log(q)
    rel = np.linalg.norm(got - expected, axis=-1) / np.linalg.norm(expected, axis=-1)
    report("quat_log / mju_quat2Vel, relative, |r| in [1e-12, 0.1]", float(np.max(rel)))
    assert np.max(rel) < 1e-12


def test_subquat_comparison_catches_wrong_order(rng: np.random.Generator) -> None:
    """log(qa ⊗ qb*) is the world-frame difference, not MuJoCo's: detected."""
    qa, qb = _pairs_for_difference(rng)
    expected = mj_loop(mujoco.mju_subQuat, 3, qa, qb)
    wrong = al.quat_log(al.quat_multiply(qa, al.quat_conjugate(qb)))
    assert max_err(wrong, expected) > 0.1
