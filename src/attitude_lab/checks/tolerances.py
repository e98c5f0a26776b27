"""Tolerances of the per-step checks, with the reason for each value.

All errors are norms of differences (Euclidean for vectors and quaternions, Frobenius for
matrices) in float64. MuJoCo and attitude-lab evaluate the same closed-form expressions in
a different order, so agreement is a few units in the last place (~1e-16 relative) per
operation. Every tolerance below leaves orders of magnitude of headroom over that, while any
convention mistake the checks exist to catch (transposed matrix, (x, y, z, w) order,
world-frame instead of body-frame ω, a missing ½, a wrong Euler sequence) produces errors of
the order of the rotation angles involved (1e-3 or more in any run worth checking).

Override any of them by name: ``run_all(info, chunk, tolerances={"fk_body_pos": 1e-8})``.
"""

from __future__ import annotations

#: (a) ``matrix_from_quat(xquat)`` vs ``xmat``: Frobenius norm of the difference. Both sides are
#: the same degree-2 polynomial of a unit quaternion: measured ~2e-16.
QUAT_TO_MATRIX_TOL = 1e-12

#: (a) ``quat_from_matrix(xmat)`` vs ``±xquat``: Euclidean norm of the difference (up to
#: sign).
#: The branch-wise square-root extraction loses at most a few ulp; measured ~4e-16.
MATRIX_TO_QUAT_TOL = 1e-12

#: (b) Forward kinematics: body and site positions, metres (Euclidean norm). A chain of
#: d rotations and additions at distance r from the origin accumulates ~d·r·1e-16; 1e-9 m
#: allows trees tens of levels deep, kilometres from the origin. A wrong convention moves a
#: body by the size of its offset from its parent (millimetres to metres).
FK_POS_TOL = 1e-9

#: (b) Forward kinematics: orientations (bodies: norm of the quaternion difference up to
#: sign; sites: Frobenius norm of the rotation-matrix difference). Quaternion products
#: accumulate ~1e-16 per level.
FK_ROT_TOL = 1e-10

#: (c) Orientation propagation, ``quat_integrate(q_k, ω_{k+1}, dt)`` vs MuJoCo's ``q_{k+1}``
#: for the Euler, implicit, implicitfast and discrete integrators: the same exponential map,
#: measured ~1e-15 per step. A missing ½ or a world-frame ω is wrong by ~|ω|·dt (≥ 1e-5
#: typically).
PROPAGATION_TOL = 1e-12

#: (c) For RK4 (a Lie-group Runge–Kutta, RKMK4, in MuJoCo 4) the chunk has no stage
#: velocities, so the step is predicted with the exponential of the mean of ω_k and ω_{k+1}:
#: mismatch O(dt³·|ω|·|dω/dt|) is expected. Reported (informational), never failed.
PROPAGATION_RK4_TOL = 1e-6

#: (d) ZYX Euler round trip (quaternion -> angles -> quaternion, up to sign): norm of the
#: difference. atan2-based extraction reproduces the rotation
#: to ~1e-15 away from gimbal lock; near lock the angles are ill-conditioned (not the
#: rotation), those steps are counted, not failed.
EULER_ROUNDTRIP_TOL = 1e-10

#: (d) A body-step is "at or near gimbal lock" when the ZYX pitch is within 1° of ±π/2.
#: There yaw and roll lose ~1/cos(pitch) ≈ 57x of their precision (still ~1e-14 rad, so the
#: round trip is reported, not failed), and a vehicle flipping at ~500°/s with 2 ms steps
#: (the quadrotor's pitch flip, ~1° per step) is sampled inside the band at least once: a
#: flip "through gimbal lock" is counted as such.
GIMBAL_NEAR_RAD = 0.017453292519943295   # 1 degree

#: (e) Torque-free free body, RK4: relative drift of the world-frame angular momentum
#: |L(t) - L(0)| / |L(0)| and of the kinetic energy |E(t) - E(0)| / E(0) over the run.
#: RK4's local error is O(dt⁵): measured 1.5e-11 (L) and 4e-13 (E) over 10 s for the bundled
#: free body at 1 rev/s, dt = 1 ms. A frame mix-up in rotating the inertia or L makes L(t)
#: swing by O(1).
MOMENTUM_DRIFT_TOL = 1e-6
ENERGY_DRIFT_TOL = 1e-6

#: (e) The Euler, implicit, implicitfast (and discrete) integrators treat the gyroscopic term
#: explicitly: their drift is first order in dt and grows with the run (measured 0.6 % of |L|
#: and 1.2 % of E over 10 s at dt = 1 ms, ten times less at dt = 0.1 ms). That is the
#: integrator, not the math: for them the drift is reported (informational) against this
#: reference value, never failed.
DRIFT_FIRST_ORDER_TOL = 1e-2

#: RK4 step check (:mod:`attitude_lab.checks.rk4`): the RKMK4 quaternion step rebuilt from
#: the four stages vs MuJoCo's q_{k+1}, norm of the difference (with sign). Same operations
#: as MuJoCo in a different order: measured ≤ 2e-15 on every bundled and test model. Plain
#: RK4 without the dexp⁻¹ correction (MuJoCo 3's form) is off by ~1e-6, a missing ½ or a
#: world-frame ω by ~|ω| h.
RK4_QUAT_TOL = 1e-12

#: RK4 velocity step ``v_k + h Σ B_i qacc_i`` vs MuJoCo's qvel_{k+1}, largest dof error
#: (rad/s or m/s). The stage accelerations come out of the same ``mj_forward`` as MuJoCo's,
#: but random states drive them to 1e3–1e4 rad/s² (measured ≤ 2e-11): 1e-9 leaves 50x. A
#: stage state built wrongly changes qacc by O(|dqacc/dq| · error) ≥ 1e-6 in any driven model.
RK4_QVEL_TOL = 1e-9

#: Subtree angular momentum, kinetic and potential energy rebuilt with the project's rotated
#: inertias vs MuJoCo (:mod:`attitude_lab.checks.truth`), relative to the sum of the
#: magnitudes of the terms: float64 agreement, measured ≤ 1e-14. A frame mistake is O(1).
TRUTH_REL_TOL = 1e-10

#: Default tolerance of every check, by check name.
DEFAULT_TOLERANCES: dict[str, float] = {
    "matrix_from_quat": QUAT_TO_MATRIX_TOL,
    "quat_from_matrix": MATRIX_TO_QUAT_TOL,
    "fk_body_pos": FK_POS_TOL,
    "fk_body_rot": FK_ROT_TOL,
    "fk_site_pos": FK_POS_TOL,
    "fk_site_rot": FK_ROT_TOL,
    "quat_propagation": PROPAGATION_TOL,
    "euler_zyx_roundtrip": EULER_ROUNDTRIP_TOL,
    "euler_zyx_near_lock": EULER_ROUNDTRIP_TOL,
    "angular_momentum_drift": MOMENTUM_DRIFT_TOL,
    "kinetic_energy_drift": ENERGY_DRIFT_TOL,
    "rk4_quat_step": RK4_QUAT_TOL,
    "rk4_qvel_step": RK4_QVEL_TOL,
    "subtree_angmom": TRUTH_REL_TOL,
    "kinetic_energy": TRUTH_REL_TOL,
    "potential_energy": TRUTH_REL_TOL,
}


def tolerance(name: str, overrides: dict[str, float] | None = None) -> float:
    """The tolerance of check ``name`` (``overrides`` first, then the defaults)."""
    if overrides and name in overrides:
        return float(overrides[name])
    return DEFAULT_TOLERANCES[name]
