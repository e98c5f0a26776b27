"""Lab 10 checks: attitude estimation from the quadrotor's IMU (gyro + accelerometer).

The accelerometer model is checked against MuJoCo's own ``accelerometer`` sensor (the
quadrotor held still, ``mj_inverse`` with zero acceleration); the filter step against the
documented complementary-filter update; the whole estimator against MuJoCo's true attitude on
a hover flight whose IMU (attitude_lab.flight.imu) has a gyro bias and noise.
"""

from __future__ import annotations

import warnings

import numpy as np

import attitude_lab as al
from attitude_lab.grading.build import cases, random_quats, rows, scalars
from attitude_lab.grading.checks import Check, Ghost, Mistake
from attitude_lab.sim import samples

TITLE = "IMU attitude estimation: accelerometer tilt and a complementary filter"
FUNCTIONS = ["expected_accel", "tilt_from_accel", "complementary_update",
             "estimate_attitude"]

G = 9.81
TILT_TOL_DEG = 2.0  # estimator: worst tilt error after the first SETTLE_S seconds
SETTLE_S = 3.0
GYRO_BIAS = 0.02  # rad/s on every axis
E_Z = np.array([0.0, 0.0, 1.0])


def _euler(R):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", al.GimbalLockWarning)
        return al.euler_from_matrix(R, "zyx", intrinsic=True)


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _update(q, gyro, accel, dt, tau, *, world=True, gyro_world=False):
    """The documented complementary step (grader's reference, built from the library)."""
    q_pred = al.quat_integrate(q, gyro, dt, frame="world" if gyro_world else "body")
    a = np.asarray(accel, dtype=np.float64)
    u = al.quat_rotate(q_pred, a / np.linalg.norm(a))
    axis = np.cross(u, E_Z)
    s = np.linalg.norm(axis)
    if s < 1e-12:
        return q_pred
    angle = np.arctan2(s, float(np.dot(u, E_Z)))
    corr = al.quat_exp(axis / s * angle * (dt / tau))
    out = al.quat_multiply(corr, q_pred) if world else al.quat_multiply(q_pred, corr)
    return al.quat_normalize(out)


def _tilt_deg(q_est, q_true):
    up_est = al.quat_rotate_inverse(q_est, E_Z)
    up_true = al.quat_rotate_inverse(q_true, E_Z)
    c = np.clip(np.sum(up_est * up_true, axis=-1), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def build_checks(rng: np.random.Generator) -> list[Check]:
    checks = []
    # --- accelerometer model vs MuJoCo's sensor
    q = random_quats(rng, 24)
    acc = samples.static_accelerometer(q)
    checks.append(Check(
        name="expected_accel: quadrotor held still vs MuJoCo's accelerometer",
        func="expected_accel", cases=cases(q, [G] * len(q)), expected=rows(acc), points=2,
        tol=1e-9,
        description="The accelerometer of a vehicle at rest at q_world_body; compared with "
                    "MuJoCo's imu_accel sensor (mj_inverse, zero acceleration).",
        mistakes=[Mistake("conjugate", rows(al.quat_rotate(q, np.tile([0, 0, G], (24, 1))))),
                  Mistake("gravity_sign", rows(-acc), message="an accelerometer measures "
                          "the specific force a - g: at rest that is +g UP (0, 0, +9.81 in "
                          "world coordinates), not gravity itself.")]))

    # --- tilt from the accelerometer
    ang = np.stack([rng.uniform(-np.pi, np.pi, 20), rng.uniform(-1.45, 1.45, 20),
                    rng.uniform(-np.pi, np.pi, 20)], axis=1)
    qt = al.quat_from_euler(ang, "zyx", intrinsic=True)
    at = samples.static_accelerometer(qt) * rng.uniform(0.5, 2.0, size=(20, 1))
    e = _euler(al.matrix_from_quat(qt))
    roll, pitch = e[:, 2], e[:, 1]
    checks.append(Check(
        name="tilt_from_accel: roll and pitch from MuJoCo's accelerometer",
        func="tilt_from_accel", cases=cases(at), expected=[[np.float64(r), np.float64(p)]
                                                          for r, p in zip(roll, pitch,
                                                                          strict=True)],
        points=2, tol=1e-9,
        error_fn=lambda out, i: float(np.max(np.abs(_wrap(np.array([out[0], out[1]])
                                                          - [roll[i], pitch[i]])))),
        description="ZYX roll and pitch of a vehicle at rest from its accelerometer (any "
                    "scale); the yaw is unobservable.",
        mistakes=[Mistake("angle_order", [[np.float64(p), np.float64(r)]
                                          for r, p in zip(roll, pitch, strict=True)],
                          message="you returned (pitch, roll); the order is (roll, pitch)."),
                  Mistake("gravity_sign", [[np.float64(_wrap(r + np.pi)), np.float64(-p)]
                                           for r, p in zip(roll, pitch, strict=True)],
                          message="your tilt is that of the vehicle upside down: the "
                          "accelerometer at rest reads +g along body 'up'.")]))

    # --- one filter step
    fl = samples.quadrotor_flight(rng, scenario="attitude-step", duration=3.0,
                                  gyro_bias=GYRO_BIAS, gyro_noise=0.005, accel_noise=0.05)
    idx = np.sort(rng.choice(np.arange(10, len(fl["time"]) - 1), size=20, replace=False))
    qs = al.quat_multiply(fl["q_world_body"][idx], al.quat_exp(rng.normal(scale=0.1,
                                                                         size=(20, 3))))
    gy, ac = fl["gyro_body"][idx + 1], fl["accel_body"][idx + 1]
    dts = [fl["dt"]] * 10 + list(rng.uniform(0.005, 0.05, 10))
    taus = list(rng.uniform(0.05, 2.0, 20))
    exp = [_update(qs[i], gy[i], ac[i], dts[i], taus[i]) for i in range(20)]
    checks.append(Check(
        name="complementary_update: one step on the flight's IMU samples",
        func="complementary_update", cases=cases(qs, gy, ac, scalars(dts), scalars(taus)),
        expected=exp, points=3, tol=1e-9, kind="quat",
        description="Gyro prediction q ⊗ exp(ω dt/2), then a WORLD-frame tilt correction "
                    "by the fraction dt/tau of the angle between the measured and the true "
                    "'up' (see the starter's docstring).",
        mistakes=[Mistake("body_correction", [_update(qs[i], gy[i], ac[i], dts[i], taus[i],
                                                      world=False) for i in range(20)],
                          message="you applied the correction in the BODY frame "
                          "(q⁻ ⊗ exp(...)); the correction axis u × e_z is a WORLD-frame "
                          "axis, so it multiplies from the left: exp(...) ⊗ q⁻."),
                  Mistake("world_frame_omega", [_update(qs[i], gy[i], ac[i], dts[i],
                                                        taus[i], gyro_world=True)
                                                for i in range(20)])]))

    # --- the whole estimator on a hover flight with a biased gyro, vs MuJoCo's truth
    hv = samples.quadrotor_flight(rng, scenario="hover", duration=8.0, gyro_bias=GYRO_BIAS,
                                  gyro_noise=0.005, accel_noise=0.05)
    q_true = hv["q_world_body"]
    q0 = al.quat_multiply(q_true[0], al.quat_from_axis_angle(
        [np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a), 0.0], np.radians(15.0)))
    gyros, accels = hv["gyro_body"][1:], hv["accel_body"][1:]
    dt, tau = hv["dt"], 0.5
    t = hv["time"]
    late = t >= SETTLE_S

    def err_traj(out, i):
        o = np.asarray(out, dtype=np.float64)
        if o.shape != q_true.shape or not np.all(np.isfinite(o)):
            return np.inf
        o = o / np.linalg.norm(o, axis=1, keepdims=True)
        return float(_tilt_deg(o[late], q_true[late]).max())

    gyro_only = np.empty_like(q_true)
    gyro_only[0] = q0
    for k in range(len(gyros)):
        gyro_only[k + 1] = al.quat_integrate(gyro_only[k], gyros[k], dt)
    drift = float(_tilt_deg(gyro_only[late], q_true[late]).max())
    checks.append(Check(
        name=f"estimate_attitude: hover flight, gyro bias {GYRO_BIAS} rad/s, 15° start error",
        func="estimate_attitude", cases=[(q0, gyros, accels, float(dt), float(tau))],
        expected=[q_true], points=3, tol=TILT_TOL_DEG, error_fn=err_traj,
        description=f"Run your filter over 8 s of the quadrotor's IMU (tau = {tau} s) from a "
                    f"15° wrong start; the tilt error against MuJoCo's attitude must stay "
                    f"below {TILT_TOL_DEG}° after {SETTLE_S:g} s (integrating the gyro alone "
                    f"drifts to {drift:.1f}° here).",
        mistakes=[Mistake("gyro_only", [gyro_only], message="your estimate is the gyro "
                          "integrated alone: the accelerometer correction has no effect, so "
                          "the gyro bias and the wrong start are never corrected.")],
        mistake_tol=1e-6,
        ghost=Ghost(body="quadrotor", time=t, q_world_body=q_true,
                    p_world_body=hv["p_world_body"], half_size=(0.17, 0.17, 0.03),
                    to_quat=lambda outs: np.asarray(outs[0], dtype=np.float64).reshape(-1, 4)
                    if outs and outs[0] is not None else np.full((len(t), 4), np.nan))))
    return checks

