"""The per-step checks pass on every model and fail, at the right step, on injected mistakes.

Injected mistakes replace one function of the ``attitude_lab`` math API (the checks call it
through the module object) with a wrong convention; the expected step is computed
independently (NumPy or MuJoCo's own mju_* functions) from the captured data.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import attitude_lab as al
from attitude_lab.checks import run_all
from attitude_lab.checks.report import ReportBuilder
from attitude_lab.pipeline import execute
from attitude_lab.sim.harness import Simulation, copy_chunk
from attitude_lab.sim.models import load_model
from attitude_lab.sim.policies import RandomPolicy

MODELS = Path(__file__).parent / "models"
TEST_MODELS = sorted(str(p) for p in MODELS.glob("*.xml")
                     if p.stem not in ("malformed", "static_only", "diverges"))
BUNDLED = ["free_body", "quadrotor", "gimbal"]
ALWAYS_APPLICABLE = ("matrix_from_quat", "quat_from_matrix", "fk_body_pos", "fk_body_rot",
                     "euler_zyx_roundtrip")


def _checked(model_name, n, **kw):
    """Run ``n`` steps; return (report, copies of the chunks)."""
    model, name = load_model(model_name)
    sim = Simulation(model, name=name, chunk_size=kw.pop("chunk_size", 512), **kw)
    builder = ReportBuilder(name)
    chunks, ctx = [], {}
    for c in sim.run(n):
        builder.add(c.step, c.time, run_all(sim.info, c, context=ctx))
        chunks.append(copy_chunk(c))
    return builder.finish(), chunks, sim


def _cat(chunks, f):
    return np.concatenate([getattr(c, f) for c in chunks])


@pytest.mark.parametrize("model", BUNDLED + TEST_MODELS, ids=lambda p: Path(p).stem)
def test_every_model_passes_every_check_from_random_states(model):
    m, name = load_model(model)
    sim = Simulation(m, name=name, random_state=True, seed=11, policy=RandomPolicy(11),
                     chunk_size=400)
    report = execute(sim, 1500)
    assert report.passed, [(c.name, c.max_error, c.step) for c in report.checks
                           if not c.passed]
    for name in ALWAYS_APPLICABLE:
        c = report.check(name)
        assert c.samples > 0 and c.max_error < c.tolerance, name
    if m.nsite:
        assert report.check("fk_site_pos").samples > 0
    has_rot = any(t in (0, 1) for t in m.jnt_type)
    assert (report.check("quat_propagation").samples > 0) == has_rot


@pytest.mark.parametrize("model,key", [("free_body", "spin_intermediate"),
                                       ("quadrotor", "hover"), ("gimbal", "tilted")])
@pytest.mark.parametrize("integrator", ["euler", "implicit", "implicitfast", "discrete", "rk4"])
def test_bundled_keyframes_pass_with_every_integrator(model, key, integrator):
    report, _, _ = _checked(model, 1000, keyframe=key, integrator=integrator)
    assert report.passed, [(c.name, c.max_error) for c in report.checks if not c.passed]
    prop = report.check("quat_propagation")
    if model != "gimbal":
        assert prop.informational == (integrator == "rk4")
        if integrator != "rk4":
            assert prop.max_error < 1e-13


@pytest.mark.parametrize("model", BUNDLED + TEST_MODELS, ids=lambda p: Path(p).stem)
def test_mujocos_discrete_integrator_moves_positions_with_the_new_velocity(model):
    """The premise of a PASS/FAIL quat_propagation under MuJoCo 4's ``discrete`` integrator
    (its source is not public here): on MuJoCo's own steps, from random states with random
    controls, contacts included, ``qpos_{k+1} == mj_integratePos(qpos_k, qvel_{k+1}, h)``
    bit for bit, as for Euler and implicit. Should MuJoCo change that, this fails first."""
    m, _ = load_model(model)
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    d.qvel[:] = rng.normal(scale=2.0, size=m.nv)
    lo, hi = m.actuator_ctrlrange.T if m.nu else (np.zeros(0), np.zeros(0))
    for _ in range(300):
        if m.nu:
            d.ctrl[:] = rng.uniform(np.where(m.actuator_ctrllimited, lo, -1),
                                    np.where(m.actuator_ctrllimited, hi, 1))
        q = d.qpos.copy()
        mujoco.mj_step(m, d)
        if not np.isfinite(d.qvel).all():
            break
        mujoco.mj_integratePos(m, q, d.qvel, m.opt.timestep)
        assert q.tobytes() == d.qpos.tobytes()


def test_discrete_integrator_propagation_is_checked_and_catches_a_missing_half(monkeypatch):
    report, _, _ = _checked("free_body", 1000, keyframe="spin_intermediate",
                            integrator="discrete")
    prop = report.check("quat_propagation")
    assert not prop.informational and prop.passed and prop.samples == 1000
    assert prop.max_error < 1e-13
    orig = al.quat_integrate
    monkeypatch.setattr(al, "quat_integrate",
                        lambda q, w, dt, *, frame="body": orig(q, 2.0 * np.asarray(w), dt,
                                                               frame=frame))
    report, _, _ = _checked("free_body", 1000, keyframe="spin_intermediate",
                            integrator="discrete")
    _failing(report, "quat_propagation")


def test_torque_free_body_conserves_momentum_with_rk4():
    report, _, _ = _checked("free_body", 3000, keyframe="spin_intermediate",
                            integrator="rk4")
    for name in ("angular_momentum_drift", "kinetic_energy_drift"):
        c = report.check(name)
        assert not c.informational and c.passed and c.samples == 3000
        assert c.max_error < 1e-9


def test_gimbal_lock_counted_not_failed():
    report, _, _ = _checked("gimbal", 200, keyframe="locked")
    rt = report.check("euler_zyx_roundtrip")
    assert report.passed
    assert rt.counted["gimbal_lock_steps"] > 0
    assert report.check("euler_zyx_near_lock").samples > 0


def test_step_flags_mark_lock_steps():
    model, name = load_model("gimbal")
    sim = Simulation(model, name=name, keyframe="locked")
    c = next(iter(sim.run(50)))
    rt = next(x for x in run_all(sim.info, c) if x.name == "euler_zyx_roundtrip")
    assert rt.step_flags["gimbal_lock"].shape == (50,)
    assert rt.step_flags["gimbal_lock"].sum() == rt.counted["gimbal_lock_steps"] > 0


# ----------------------------------------------------------------------- injected mistakes
def _failing(report, name):
    c = report.check(name)
    assert not c.passed, f"{name} should fail: max {c.max_error}"
    assert c.max_error > 100 * c.tolerance
    return c


def test_transposed_matrix_is_caught_at_the_right_step(monkeypatch):
    orig = al.matrix_from_quat
    monkeypatch.setattr(al, "matrix_from_quat", lambda q: np.swapaxes(orig(q), -1, -2))
    report, chunks, _ = _checked("free_body", 2000, keyframe="spin_intermediate")
    c = _failing(report, "matrix_from_quat")
    R = _cat(chunks, "xmat")[:, 1]
    expected = int(np.argmax(np.linalg.norm(R - np.swapaxes(R, -1, -2), axis=(-2, -1))))
    assert c.step == expected and c.body == "box"
    assert c.time == pytest.approx(_cat(chunks, "time")[expected])


def test_xyzw_order_is_caught_at_the_right_step(monkeypatch):
    orig = al.quat_from_matrix
    monkeypatch.setattr(al, "quat_from_matrix", lambda R: np.roll(orig(R), -1, axis=-1))
    report, chunks, _ = _checked("free_body", 2000, keyframe="spin_minor")
    c = _failing(report, "quat_from_matrix")
    q = _cat(chunks, "xquat")[:, 1]
    xyzw = q[:, [1, 2, 3, 0]]
    err = np.minimum(np.linalg.norm(xyzw - q, axis=1), np.linalg.norm(xyzw + q, axis=1))
    assert c.step == int(np.argmax(err))


def _qdist(a, b):
    """Quaternion distance up to sign (the checks' measure)."""
    return min(np.linalg.norm(a - b), np.linalg.norm(a + b))


def _mju_integrate(q, omega, h):
    out = np.array(q, dtype=np.float64)
    mujoco.mju_quatIntegrate(out, np.array(omega, dtype=np.float64), h)
    return out


def test_world_frame_omega_is_caught_at_the_right_step(monkeypatch):
    orig = al.quat_integrate
    monkeypatch.setattr(al, "quat_integrate",
                        lambda q, w, dt, *, frame="body": orig(q, w, dt, frame="world"))
    report, chunks, sim = _checked("free_body", 1500, keyframe="spin_intermediate")
    c = _failing(report, "quat_propagation")
    # independent expectation with MuJoCo's own functions: the body-frame ω applied as if
    # it were world-frame, exp(ω dt / 2) ⊗ q, against the true q ⊗ exp(ω dt / 2)
    h = sim.model.opt.timestep
    qs, ws = _cat(chunks, "qpos")[:, 3:7], _cat(chunks, "qvel_next")[:, 3:6]
    err = np.empty(len(qs))
    for k in range(len(qs)):
        right = _mju_integrate(qs[k], ws[k], h)
        dq = _mju_integrate(np.array([1.0, 0, 0, 0]), ws[k], h)
        wrong = np.empty(4)
        mujoco.mju_mulQuat(wrong, dq, qs[k])
        err[k] = _qdist(wrong, right)
    assert err[0] < 1e-15            # identical at the start (body = world frame)
    assert c.step == int(np.argmax(err))


def test_missing_half_is_caught_at_the_right_step(monkeypatch):
    orig = al.quat_integrate
    monkeypatch.setattr(al, "quat_integrate",
                        lambda q, w, dt, *, frame="body": orig(q, 2.0 * np.asarray(w), dt,
                                                               frame=frame))
    report, chunks, sim = _checked("free_body", 1500, keyframe="spin_intermediate")
    c = _failing(report, "quat_propagation")
    # expectation with MuJoCo's own integrator: q ⊗ exp(ω dt) against the true next q
    h = sim.model.opt.timestep
    qs, ws = _cat(chunks, "qpos")[:, 3:7], _cat(chunks, "qvel_next")[:, 3:6]
    q_next = _cat(chunks, "qpos_next")[:, 3:7]
    err = [_qdist(w, q) for w, q in ((_mju_integrate(qs[k], 2 * ws[k], h), q_next[k])
                        for k in range(len(qs)))]
    assert c.step == int(np.argmax(err))
    assert report.check("matrix_from_quat").passed   # only the propagation is wrong


def test_conjugated_rotation_breaks_forward_kinematics(monkeypatch):
    monkeypatch.setattr(al, "quat_rotate", al.quat_rotate_inverse)
    report, _, _ = _checked(str(MODELS / "nested_euler_degrees.xml"), 300, keyframe="bent")
    _failing(report, "fk_body_pos")
    _failing(report, "fk_site_pos")
    assert report.check("matrix_from_quat").passed


def test_reversed_quaternion_product_breaks_forward_kinematics(monkeypatch):
    orig = al.quat_multiply
    monkeypatch.setattr(al, "quat_multiply", lambda p, q: orig(q, p))
    report, _, _ = _checked(str(MODELS / "nested_euler_degrees.xml"), 300, keyframe="bent")
    c = _failing(report, "fk_body_rot")
    assert c.body in ("arm", "hand")


def test_wrong_euler_convention_breaks_the_round_trip(monkeypatch):
    # intrinsic zyx angles recomposed as extrinsic (the SciPy/MuJoCo letter-case trap)
    orig = al.quat_from_euler
    monkeypatch.setattr(al, "quat_from_euler",
                        lambda a, seq, *, intrinsic: orig(a, seq, intrinsic=not intrinsic))
    report, _, _ = _checked("gimbal", 300, keyframe="tilted")
    _failing(report, "euler_zyx_roundtrip")


def test_inertia_rotated_the_wrong_way_breaks_momentum(monkeypatch):
    # L_world computed with R^T instead of R: not conserved
    orig = al.matrix_from_quat
    monkeypatch.setattr(al, "matrix_from_quat", lambda q: np.swapaxes(orig(q), -1, -2))
    report, _, _ = _checked("free_body", 1500, keyframe="spin_intermediate",
                            integrator="rk4")
    _failing(report, "angular_momentum_drift")


def test_a_raising_math_function_fails_its_check(monkeypatch):
    def broken(q):
        raise ValueError("broken on purpose")

    monkeypatch.setattr(al, "matrix_from_quat", broken)
    model, name = load_model("free_body")
    sim = Simulation(model, name=name, keyframe="spin_major")
    c = next(iter(sim.run(10)))
    res = {x.name: x for x in run_all(sim.info, c)}
    assert np.all(np.isinf(res["matrix_from_quat"].errors))
    assert "broken on purpose" in res["matrix_from_quat"].description
    assert np.all(res["quat_propagation"].errors < 1e-12)   # unaffected checks still run


def test_tolerance_override_and_names_are_stable():
    model, name = load_model("free_body")
    sim = Simulation(model, name=name, keyframe="spin_intermediate")
    c = next(iter(sim.run(100)))
    names = [x.name for x in run_all(sim.info, c)]
    assert names == ["matrix_from_quat", "quat_from_matrix", "fk_body_pos", "fk_body_rot",
                     "fk_site_pos", "fk_site_rot", "quat_propagation", "euler_zyx_roundtrip",
                     "euler_zyx_near_lock", "angular_momentum_drift", "kinetic_energy_drift",
                     "rk4_quat_step", "rk4_qvel_step", "subtree_angmom", "kinetic_energy",
                     "potential_energy"]
    tight = {x.name: x for x in run_all(sim.info, c, tolerances={"matrix_from_quat": 0.0})}
    assert tight["matrix_from_quat"].tolerance == 0.0


def test_mocap_bodies_moved_by_a_keyframe_pass_fk():
    report, _, _ = _checked(str(MODELS / "mocap_target.xml"), 200, keyframe="moved")
    assert report.passed
    assert report.check("fk_body_pos").samples == 200


def test_site_poses_transforms_and_errors_agree():
    from attitude_lab.checks.kinematics import (
        forward_kinematics,
        site_errors,
        site_poses,
        site_transforms,
    )

    model, name = load_model("quadrotor")
    sim = Simulation(model, name=name, random_state=True, seed=4)
    c = next(iter(sim.run(50)))
    p, q = forward_kinematics(sim.info, c.qpos)
    ps, Rs = site_poses(sim.info, p, q)
    np.testing.assert_allclose(ps, c.site_xpos, atol=1e-12)
    np.testing.assert_allclose(Rs, c.site_xmat, atol=1e-12)
    T = site_transforms(sim.info, p, q)
    np.testing.assert_allclose(T[..., :3, :3], Rs, atol=1e-12)
    np.testing.assert_allclose(T[..., :3, 3], ps, atol=1e-12)
    pe, re = site_errors(sim.info, p, q, c.site_xpos, c.site_xmat)
    np.testing.assert_allclose(pe, np.linalg.norm(ps - c.site_xpos, axis=-1), atol=1e-15)
    np.testing.assert_allclose(re, np.linalg.norm(Rs - c.site_xmat, axis=(-2, -1)),
                               atol=1e-15)
