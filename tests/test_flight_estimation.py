"""IMU model and the attitude estimators: single steps against MuJoCo's own functions and
analytic results, error bounds in flight."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_flight_common import FALLBACK_XML, fly, rng

import attitude_lab as al
from attitude_lab.errors import UsageError
from attitude_lab.flight.estimation import ComplementaryFilter, MahonyFilter, make_estimator
from attitude_lab.flight.imu import Imu, ImuSpec, bias_vector, imu_layout

G = 9.81


def _rand_quats(n, seed=0):
    return al.quat_normalize(rng(seed).standard_normal((n, 4)))


# --------------------------------------------------------------------------- one step
def _mj_integrate(q, omega, dt):
    import mujoco

    out = np.array(q, dtype=np.float64)
    mujoco.mju_quatIntegrate(out, np.asarray(omega, dtype=np.float64), dt)
    return out


def _mj_rotate(q, v):
    import mujoco

    out = np.empty(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=np.float64), np.asarray(q, dtype=np.float64))
    return out


def _mj_conj(q):
    import mujoco

    out = np.empty(4)
    mujoco.mju_negQuat(out, np.asarray(q, dtype=np.float64))
    return out


@pytest.mark.parametrize("name", ["complementary", "mahony"])
def test_gyro_prediction_is_mujocos_integrator(name):
    """Without accelerometer (an all-zero reading is skipped), one update is MuJoCo's
    ``mju_quatIntegrate`` (q ⊗ exp(ω dt / 2)) of the gyro rate."""
    qs = _rand_quats(300, 11)
    ws = rng(12).normal(scale=3.0, size=(300, 3))
    for q, w, dt in zip(qs, ws, np.geomspace(1e-4, 0.05, 300), strict=True):
        est = make_estimator(name, q)
        got = est.update(tuple(w), (0.0, 0.0, 0.0), float(dt))
        np.testing.assert_allclose(got, _mj_integrate(q, w, dt), atol=2e-16)
        assert est.accel_used is False


def test_complementary_correction_is_the_shortest_tilt_rotation():
    """With tau = dt the whole correction is applied: afterwards the estimate's "up" is the
    measured one (R(q) a / |a| = e_z), and the correction is about a horizontal axis (the
    heading, which gravity cannot see, is untouched)."""
    r = rng(13)
    for q0 in _rand_quats(100, 14):
        q_true = al.quat_multiply(al.quat_exp(np.append(r.normal(scale=0.2, size=2), 0.0)), q0)
        accel = _mj_rotate(_mj_conj(q_true), [0.0, 0.0, G])   # specific force at rest, body
        f = ComplementaryFilter(q0, tau=0.002)
        q = f.update((0.0, 0.0, 0.0), tuple(accel), 0.002)
        assert f.accel_used
        np.testing.assert_allclose(_mj_rotate(q, accel / G), [0.0, 0.0, 1.0], atol=1e-12)
        correction = al.quat_multiply(q, al.quat_conjugate(q0))   # world frame
        assert abs(correction[3]) < 1e-12


def test_mahony_step_against_mujoco_primitives():
    """One Mahony update written out with MuJoCo's functions: v = R(q)ᵀ e_z, e = a × v,
    b ← b − k_I e dt, q ← mju_quatIntegrate(q, ω − b + k_P e, dt)."""
    r = rng(15)
    for q0, w in zip(_rand_quats(200, 16), r.normal(size=(200, 3)), strict=True):
        q_true = al.quat_multiply(q0, al.quat_exp(r.normal(scale=0.03, size=3)))
        accel = _mj_rotate(_mj_conj(q_true), [0.0, 0.0, G])
        m = MahonyFilter(q0, kp=1.3, ki=0.4, bias_gate=1.0)
        m.bias = tuple(r.normal(scale=0.01, size=3))
        b0 = np.array(m.bias)
        got = m.update(tuple(w), tuple(accel), 0.004)
        v = _mj_rotate(_mj_conj(q0), [0.0, 0.0, 1.0])
        e = np.cross(accel / np.linalg.norm(accel), v)
        np.testing.assert_allclose(m.bias, b0 - 0.4 * e * 0.004, atol=1e-16)
        np.testing.assert_allclose(got, _mj_integrate(q0, w - b0 + 1.3 * e, 0.004), atol=1e-15)


def _synthetic(n, dt, seed, *, gyro_noise=0.0, accel_noise=0.0, bias=(0, 0, 0)):
    """A body rocking about all axes: true q_k, gyro_k and accel (static specific force).

    Rates are small and smooth (no translation), so the accelerometer sees R^T (0, 0, g).
    """
    t = np.arange(n) * dt
    w = np.stack([0.3 * np.sin(1.1 * t), 0.25 * np.cos(0.7 * t), 0.2 * np.sin(0.5 * t)], 1)
    q = np.empty((n, 4))
    q[0] = al.quat_from_euler([0.2, -0.1, 0.15], "zyx", intrinsic=True)
    for k in range(1, n):   # MuJoCo's update: q_k = q_{k-1} ⊗ exp(ω_k dt / 2)
        q[k] = al.quat_integrate(q[k - 1], w[k], dt)
    # the accelerometer sample given with gyro_k belongs to step k-1 (the harness's timing)
    acc = al.quat_rotate_inverse(np.concatenate([q[:1], q[:-1]]), np.array([0.0, 0.0, G]))
    r = rng(seed)
    gyro = w + np.asarray(bias) + gyro_noise * r.standard_normal((n, 3))
    acc = acc + accel_noise * r.standard_normal((n, 3))
    return q, gyro, acc


def _run(est, gyro, acc, dt):
    out = np.empty((len(gyro), 4))
    out[0] = est.q
    for k in range(1, len(gyro)):
        out[k] = est.update(gyro[k], acc[k], dt)
    return out


# --------------------------------------------------------------------------- estimators
@pytest.mark.parametrize("cls", [ComplementaryFilter, MahonyFilter])
def test_noise_free_estimate_follows_the_truth(cls):
    dt = 0.002
    q, gyro, acc = _synthetic(3000, dt, 5)
    est = _run(cls(q[0]), gyro, acc, dt)
    err = np.degrees(al.quat_angle_between(est, q))
    assert err.max() < 1e-9


@pytest.mark.parametrize("cls", [ComplementaryFilter, MahonyFilter])
def test_tilt_converges_from_a_wrong_start(cls):
    dt = 0.002
    q, gyro, acc = _synthetic(5000, dt, 6)
    q0 = al.quat_multiply(al.quat_from_axis_angle([1, 1, 0], math.radians(20)), q[0])
    est = _run(cls(q0), gyro, acc, dt)
    tilt = _tilt_error(est, q)
    assert tilt[0] > 19
    assert tilt[-500:].max() < 1.0      # after 9 s: converged
    # and without the accelerometer the error stays: the correction is what converges
    off = {"tau": 1e12} if cls is ComplementaryFilter else {"kp": 0.0, "ki": 0.0}
    est_gyro_only = _run(cls(q0, **off), gyro, acc, dt)
    tilt_g = _tilt_error(est_gyro_only, q)
    assert tilt_g[-1] > 5


def test_mahony_removes_gyro_bias_the_complementary_filter_does_not():
    dt = 0.002
    bias = np.array([0.03, -0.02, 0.0])
    q, gyro, acc = _synthetic(10000, dt, 7, bias=bias)
    m = MahonyFilter(q[0], kp=1.0, ki=0.3)
    c = ComplementaryFilter(q[0], tau=1.0)
    em = _tilt_error(_run(m, gyro, acc, dt), q)
    ec = _tilt_error(_run(c, gyro, acc, dt), q)
    np.testing.assert_allclose(m.bias[:2], bias[:2], atol=0.005)
    assert em[-1000:].max() < 0.2
    # complementary: a standing tilt error of about |b| tau remains
    assert ec[-1000:].min() > 0.5 * math.degrees(np.linalg.norm(bias) * c.tau)


def _tilt_error(est, q):
    """Angle between the estimated and the true "up" seen in the body, degrees.

    ``R^T e_z`` is blind to a heading error (a rotation about world z), which the
    accelerometer cannot see; comparing body z axes in the world would mix it in.
    """
    a = al.quat_rotate_inverse(est, [0.0, 0.0, 1.0])
    b = al.quat_rotate_inverse(q, [0.0, 0.0, 1.0])
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


# --------------------------------------------------------------------------- IMU
def test_imu_rotates_into_the_body_frame_and_is_seeded():
    from attitude_lab.sim import models
    from attitude_lab.sim.harness import extract_model_info

    model, name = models.load_model_string(FALLBACK_XML, "quadrotor_test")
    info = extract_model_info(model, name)
    lay = imu_layout(info)
    # fallback IMU site is turned 90° about z
    np.testing.assert_allclose(lay.R_body_imu, al.rot_z(math.pi / 2), atol=1e-12)
    sens = np.zeros(model.nsensordata)
    w_body = np.array([0.1, -0.4, 0.7])
    sens[lay.gyro_adr:lay.gyro_adr + 3] = lay.R_body_imu.T @ w_body   # site-frame reading
    sens[lay.accel_adr:lay.accel_adr + 3] = lay.R_body_imu.T @ [0, 0, G]
    imu = Imu(lay, ImuSpec(), 10, seed=0)
    gyro, acc = imu.read(0, sens)
    np.testing.assert_allclose(gyro, w_body, atol=1e-15)
    np.testing.assert_allclose(acc, [0, 0, G], atol=1e-15)
    # noise: seeded, per-sample std as specified, independent of extension
    spec = ImuSpec(gyro_noise=0.01, accel_noise=0.2, gyro_bias=(0.001, 0, 0))
    a = Imu(lay, spec, 10, seed=3)
    b = Imu(lay, spec, 20000, seed=3)
    c = Imu(lay, spec, 10, seed=4)
    ga = np.array([a.read(k, sens)[0] for k in range(20000)])
    gb = np.array([b.read(k, sens)[0] for k in range(20000)])
    gc = np.array([c.read(k, sens)[0] for k in range(100)])
    np.testing.assert_array_equal(ga, gb)
    assert np.abs(gc - ga[:100]).max() > 1e-3
    err = ga - w_body
    assert err.mean(0)[0] == pytest.approx(0.001, abs=3e-4)
    assert err.std(0) == pytest.approx([0.01] * 3, rel=0.05)
    # a zero accelerometer (before the first step) stays zero: the estimators skip it
    s0 = sens.copy()
    s0[lay.accel_adr:lay.accel_adr + 3] = 0
    assert a.read(0, s0)[1] == (0.0, 0.0, 0.0)


def test_bias_option_parsing():
    r = rng(0)
    b = bias_vector([0.02], what="--gyro-bias", rng=r)
    assert np.linalg.norm(b) == pytest.approx(0.02)
    assert bias_vector([1, 2, 3], what="x", rng=r) == (1.0, 2.0, 3.0)
    with pytest.raises(UsageError, match="1 value"):
        bias_vector([1, 2], what="--gyro-bias", rng=r)
    with pytest.raises(UsageError, match=">= 0"):
        bias_vector([-1], what="--gyro-bias", rng=r)


# --------------------------------------------------------------------------- in flight
NOISE_OFF = {"gyro_noise": 0.0, "accel_noise": 0.0, "gyro_bias": [0.0]}


@pytest.mark.parametrize("estimator", ["complementary", "mahony"])
def test_flip_estimator_error_bounds(estimator):
    """Against MuJoCo's xquat, every step: noise off (exact), noise on (bounded)."""
    # noise off, velocity-aided: the estimate is the simulation's attitude to ~1e-6 deg
    _, m = fly("flip", estimator=estimator, estimator_aiding="velocity", **NOISE_OFF)
    assert m["estimator_error_max_deg"] < 1e-5
    # noise off, unaided: only the manoeuvres' accelerations (gated) disturb it
    _, m = fly("flip", estimator=estimator, **NOISE_OFF)
    assert 1e-4 < m["estimator_error_max_deg"] < 2.0
    # noise on (defaults: 0.005 rad/s, 0.05 m/s², 0.005 rad/s bias)
    run, m = fly("flip", estimator=estimator, fly_on_estimate=True)
    assert m["estimator_tilt_error_max_deg"] < 2.0
    assert m["estimator_tilt_error_rms_deg"] < 1.0
    assert m["estimator_error_max_deg"] < 3.0
    assert m["flips_completed"]
    e = run.series["estimate/error_deg"][:, 0]
    assert np.isfinite(e[:run.n_steps]).all()
    # the series is what the metrics report
    assert np.nanmax(e) == pytest.approx(m["estimator_error_max_deg"])


def test_noise_changes_the_flight_only_when_flying_on_the_estimate():
    _, a = fly("hover", duration=2.0)
    _, b = fly("hover", duration=2.0, gyro_noise=0.05)
    _, c = fly("hover", duration=2.0, gyro_noise=0.05, fly_on_estimate=True)
    assert a["hover_position_error_max_m"] == b["hover_position_error_max_m"]
    assert a["estimator_error_max_deg"] < b["estimator_error_max_deg"]
    assert c["hover_attitude_error_max_deg"] > 10 * a["hover_attitude_error_max_deg"] + 1e-3
