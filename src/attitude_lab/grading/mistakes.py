"""Common mistakes the grader recognises, with the feedback a student gets for each.

A lab's check lists, for every input, what a student who made mistake ``key`` would have
returned (computed with the library by the grader, e.g. the transpose of the right matrix, or
``q ⊗ p`` instead of ``p ⊗ q``). When a wrong answer matches one of them the feedback names
the mistake instead of just saying "wrong". The messages are here, in one place, so that the
same mistake reads the same in every lab.
"""

from __future__ import annotations

MESSAGES: dict[str, str] = {
    "transposed": (
        "your matrix is the TRANSPOSE of the right one. The columns of R_a_b are b's axes "
        "in a's coordinates (eq. 1): stack the axes as columns (np.column_stack), not rows; "
        "and v_a = R_a_b @ v_b, v_b = R_a_b.T @ v_a (eqs. 2 and 4)."),
    "xyzw_order": (
        "your quaternion components are in (x, y, z, w) order. attitude-lab, MuJoCo and the "
        "handout's eq. (10) put the scalar FIRST: (w, x, y, z). SciPy and rerun use "
        "(x, y, z, w) - convert only at such a boundary."),
    "intrinsic_extrinsic": (
        "you composed the rotations about FIXED (extrinsic) axes where rotating (intrinsic) "
        "axes were asked for, or the other way round. Intrinsic a-b-c is "
        "R = Ra @ Rb @ Rc (eq. 6 and 7); extrinsic a-b-c is R = Rc @ Rb @ Ra."),
    "product_order": (
        "the product order is reversed. Quaternion and matrix products do not commute: "
        "p ⊗ q != q ⊗ p (eq. 12-14), and frames compose with the inner letters cancelling: "
        "q_a_c = q_a_b ⊗ q_b_c, T_a_c = T_a_b @ T_b_c."),
    "world_frame_omega": (
        "you treated the angular velocity as WORLD-frame. MuJoCo's free joint qvel[3:6] is "
        "in the BODY frame: q_dot = ½ q ⊗ [0, ω_body] and q_next = q ⊗ exp(ω_body dt / 2); "
        "exp(ω dt / 2) ⊗ q is the update for a world-frame ω."),
    "missing_half": (
        "a factor ½ is missing. A rotation by angle θ is the quaternion "
        "[cos(θ/2), ê sin(θ/2)] (eq. 22), and q_dot = ½ q ⊗ [0, ω]; forgetting the ½ "
        "rotates twice as far."),
    "eq19_literal": (
        "you applied eq. (19) as printed: q⁻¹ ⊗ [0, r] ⊗ q. With q as in eq. (18) (the "
        "body's orientation, MuJoCo's xquat) that gives the BODY coordinates of a world "
        "vector, not the world coordinates of a body vector - the handout's erratum. "
        "Compare with MuJoCo's site_xpos - xpos: world coordinates are q ⊗ [0, r] ⊗ q⁻¹."),
    "conjugate": (
        "you returned the inverse (conjugate) rotation: the answer rotates the wrong way. "
        "Check which frame maps to which (docs/conventions.md: q_a_b maps b to a)."),
    "angle_order": (
        "your angles are in the reverse order. Angles come in the order of the sequence: "
        "for ZYX that is (yaw ψ, pitch θ, roll φ)."),
    "degrees": (
        "you used degrees; every angle in attitude-lab is in radians."),
    "not_normalized": (
        "the result is not normalized: normalize the axis (or the quaternion) first."),
    "conjugate_not_inverse": (
        "you returned the conjugate. For a quaternion that is not of unit norm the inverse "
        "is q* / ||q||² (eq. 16); only unit quaternions have q⁻¹ = q*."),
    "divided_by_norm": (
        "you divided the conjugate by ||q||, not by ||q||² (eq. 16)."),
    "long_way": (
        "slerp took the LONG way round. q and -q are the same rotation; when p · q < 0 "
        "negate q first so the interpolation follows the shorter arc."),
    "nlerp": (
        "you interpolated linearly and normalized (nlerp). That follows the right arc but "
        "not at constant angular speed; slerp is p ⊗ (p⁻¹ ⊗ q)^t."),
    "reflection_accepted": (
        "you accepted a reflection. A rotation matrix needs Rᵀ R = I AND det(R) = +1; a "
        "matrix with det = -1 is orthogonal but mirrors space."),
    "no_orthogonality_check": (
        "you accepted a matrix that is not orthogonal. Check Rᵀ R = I (within the "
        "tolerance), not only det(R) = 1."),
    "inverse_translation": (
        "the translation of the inverse is wrong. The inverse of [R p; 0 1] is "
        "[Rᵀ  -Rᵀ p; 0 1]: the translation must be rotated back too."),
    "translation_in_row": (
        "the translation is in the bottom ROW. In eq. (23) p is the last COLUMN and the "
        "bottom row is [0 0 0 1]."),
    "euler_forward": (
        "you used a first-order (Euler) step q + dt q_dot and normalized. MuJoCo's update "
        "is the exact exponential q ⊗ exp(ω dt / 2); the first-order step drifts by O(dt²) "
        "each step."),
    "integration_not_normalized": (
        "your integrated quaternion is not of unit norm: normalize it after every step. "
        "Rounding, a first-order step q + dt q_dot (whose norm grows by a factor "
        "√(1 + (|ω| dt / 2)²) each step) or a start that is a little off unit all make "
        "the norm drift, and a quaternion that is not unit is no rotation."),
    "atan_quadrant": (
        "you used atan(y / x) where atan2(y, x) is needed. atan only returns angles in "
        "(-π/2, π/2): when x < 0 the answer is off by 180° (a roll read from an "
        "accelerometer, for one, when a_z < 0: the vehicle past its side), and x = 0 divides "
        "by zero. Use np.arctan2(y, x)."),
    "old_velocity": (
        "you used the angular velocity from BEFORE the step. MuJoCo's mj_step updates the "
        "orientation with the NEW velocity: q_{k+1} = q_k ⊗ exp(ω_{k+1} dt / 2)."),
    "gimbal_nan": (
        "you returned NaN at gimbal lock (pitch = ±90°): rounding puts the asin/arccos "
        "argument slightly outside [-1, 1]. Clip it, and handle the singular case."),
    "gimbal_branch": (
        "your angles are wrong at gimbal lock (pitch = ±90°), where roll and yaw turn about "
        "the same axis and atan2 sees 0/0. Handle that case: set the third angle to 0 and "
        "give the whole rotation to the first."),
    "gimbal_one_sign": (
        "you handle gimbal lock at one sign of the pitch only: +90° and -90° are both gimbal "
        "lock (test |pitch|, not pitch). At +90° only yaw - roll is defined "
        "(R = Rz(yaw - roll) Ry(+90°)), at -90° only yaw + roll (R = Rz(yaw + roll) "
        "Ry(-90°)): with roll = 0, yaw takes that combination, so the formula for yaw "
        "differs between the two signs unless you write it with entries that work for both "
        "(e.g. atan2(-R[0, 1], R[1, 1]))."),
    "gimbal_never": (
        "you never report gimbal lock, not even at pitch = ±90° exactly. Compare |pitch| "
        "with π/2 in radians (not 90), within the documented tolerance rather than with ==: "
        "rounding moves the computed pitch by up to ~3e-8 rad there (asin near ±1), and "
        "without a clip asin returns NaN, which compares False."),
    "gimbal_tolerance": (
        "your gimbal-lock test uses the wrong tolerance: lock is |pitch| within 1e-7 rad of "
        "90°, so poses 3e-7 rad or more away are NOT locked (their yaw and roll are well "
        "defined) and poses 1e-9 rad away are. np.isclose(pitch, π/2) allows 1.6e-5 rad "
        "(its default rtol=1e-5 is relative to π/2); |sin(pitch)| > 1 - ε allows "
        "sqrt(2ε) rad (ε = 1e-5: 4.5e-3 rad); an exact == misses rounded poses."),
    "atan": (
        "an angle is off by exactly π (180°) where its cosine is negative: np.arctan(y / x) "
        "only returns angles in (-π/2, π/2) and loses the quadrant (and fails for x = 0). "
        "Use np.arctan2(y, x), which uses the signs of both."),
    "tolerance": (
        "your test does not use the documented tolerance: it accepts values just outside "
        "it (or rejects values just inside). np.isclose and np.allclose add rtol * |b| "
        "(rtol = 1e-5 by default) to atol: pass rtol=0, or compare "
        "np.max(np.abs(a - b)) <= tol yourself."),
    "range": (
        "your angles are outside the documented ranges (first and third in (-π, π], middle "
        "in [-π/2, π/2] for Tait-Bryan and [0, π] for classic sequences)."),
    "angle_over_pi": (
        "your rotation angle is above π for quaternions with w < 0. q and -q are the same "
        "rotation: pick the one with w >= 0 so the angle lies in [0, π]."),
}


def message(key: str) -> str:
    """The feedback for mistake ``key`` (``KeyError`` for an unknown key)."""
    return MESSAGES[key]
