"""Mixer: the allocation computed from the model reproduces MuJoCo's wrench; limits hold."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from test_flight_common import FALLBACK_XML, rng

from attitude_lab.errors import ModelError
from attitude_lab.flight.mixer import Mixer, rotor_geometry
from attitude_lab.sim import models
from attitude_lab.sim.actuators import TRN_SITE, actuator_table
from attitude_lab.sim.harness import extract_model_info


def _load(xml: str | None):
    if xml is None:
        model, name = models.load_model("quadrotor")
    else:
        model, name = models.load_model_string(xml, "quadrotor_test")
    return model, extract_model_info(model, name)


def _mixer(model, info) -> Mixer:
    t = actuator_table(model)
    return Mixer(rotor_geometry(info, t.gear, t.trntype, t.trnid))


def _mujoco_wrench(model, ctrl: np.ndarray, c_body: np.ndarray) -> np.ndarray:
    """(F_z, tau_x, tau_y, tau_z) in the body frame about c_body, from MuJoCo's qfrc_actuator.

    The vehicle is placed level at the origin; the free joint's generalized force is the
    world force (0:3) and the torque about the body origin in body coordinates (3:6).
    """
    d = mujoco.MjData(model)
    d.qpos[:] = model.qpos0
    d.ctrl[:] = 0
    d.ctrl[:len(ctrl)] = ctrl
    mujoco.mj_forward(model, d)
    F = d.qfrc_actuator[0:3].copy()
    tau_origin = d.qfrc_actuator[3:6].copy()
    tau_c = tau_origin - np.cross(c_body, F)   # moment about c = moment about o + (o - c) × F
    return np.array([F[2], *tau_c])


@pytest.mark.parametrize("xml", [None, FALLBACK_XML], ids=["bundled", "asymmetric"])
def test_allocation_matches_mujoco_per_rotor(xml):
    model, info = _load(xml)
    mix = _mixer(model, info)
    assert mix.geometry.names == ["motor1", "motor2", "motor3", "motor4"]
    for i in range(4):
        u = np.zeros(4)
        u[i] = 1.0
        want = _mujoco_wrench(model, u, mix.geometry.c_body)
        np.testing.assert_allclose(mix.B[:, i], want, atol=1e-12)
    # the subtree mass and centre of mass agree with MuJoCo's
    root = mix.geometry.root_body
    assert mix.geometry.mass == pytest.approx(model.body_subtreemass[root], rel=1e-12)
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    R = d.xmat[root].reshape(3, 3)
    np.testing.assert_allclose(R @ mix.geometry.c_body + d.xpos[root],
                               d.subtree_com[root], atol=1e-12)


@pytest.mark.parametrize("xml", [None, FALLBACK_XML], ids=["bundled", "asymmetric"])
def test_mix_reproduces_commanded_wrench(xml):
    model, info = _load(xml)
    mix = _mixer(model, info)
    m, g = mix.geometry.mass, 9.81
    r = rng(1)
    for _ in range(200):
        T = m * g * r.uniform(0.7, 1.4)
        tau = r.uniform(-1, 1, 3) * np.array([0.15, 0.15, 0.02])
        f = np.array(mix.mix(T, *tau))
        assert not mix.last.saturated
        want = np.array([T, *tau])
        np.testing.assert_allclose(mix.wrench(f), want, atol=1e-12)
        np.testing.assert_allclose(_mujoco_wrench(model, f, mix.geometry.c_body), want,
                                   atol=1e-12)


def test_symmetric_mixer_is_wrong_for_the_asymmetric_model():
    """A mixer built for one geometry (the bundled X) does not fit another: the check fails."""
    m_b, i_b = _load(None)
    m_a, i_a = _load(FALLBACK_XML)
    mix_b, mix_a = _mixer(m_b, i_b), _mixer(m_a, i_a)
    T, tau = 10.0, np.array([0.05, -0.03, 0.01])
    f_wrong = np.array(mix_b.mix(T, *tau))
    got = _mujoco_wrench(m_a, f_wrong, mix_a.geometry.c_body)
    assert np.abs(got - [T, *tau]).max() > 1e-3


def test_yaw_sign_follows_the_gear():
    model, info = _load(None)
    mix = _mixer(model, info)
    # rotors 1 and 3 have +k_yaw: more thrust on them gives +z torque
    assert mix.B[3, 0] > 0 and mix.B[3, 2] > 0 and mix.B[3, 1] < 0 and mix.B[3, 3] < 0
    gear = np.array(model.actuator_gear)
    gear[0, 5] *= -1   # a wrong spin direction in the model changes the allocation
    t = actuator_table(model)
    mix2 = Mixer(rotor_geometry(info, gear, t.trntype, t.trnid))
    assert mix2.B[3, 0] == pytest.approx(-mix.B[3, 0])


def test_limits_and_priorities():
    model, info = _load(None)
    mix = _mixer(model, info)
    lo, hi = mix.geometry.ctrl_range[:, 0], mix.geometry.ctrl_range[:, 1]
    r = rng(2)
    for _ in range(500):
        T = r.uniform(0, 40)
        tau = r.uniform(-1, 1, 3) * np.array([3.0, 3.0, 0.5])
        f = np.array(mix.mix(T, *tau))
        assert np.all(f >= lo - 1e-12) and np.all(f <= hi + 1e-12)
    # yaw is given up before roll/pitch: a large yaw demand on top of a feasible roll
    T = mix.geometry.mass * 9.81
    f = np.array(mix.mix(T, 0.3, 0.0, 5.0))
    w = mix.wrench(f)
    assert mix.last.saturated and mix.last.rp_scale == 1.0 and 0.0 <= mix.last.yaw_scale < 1
    assert w[1] == pytest.approx(0.3, abs=1e-12)
    assert w[2] == pytest.approx(0.0, abs=1e-12)
    assert w[3] > 0   # still the requested direction
    # collective is moved (not the attitude torques) when thrust is out of range
    f = np.array(mix.mix(1000.0, 0.1, -0.1, 0.0))
    w = mix.wrench(f)
    assert w[1:3] == pytest.approx([0.1, -0.1], abs=1e-12)
    assert w[0] < 1000.0 and np.max(f) == pytest.approx(hi.max())


def test_singular_allocation_is_refused():
    model, info = _load(None)
    t = actuator_table(model)
    gear = t.gear.copy()
    gear[:4, 5] = 0.0   # no reaction torque: no yaw authority
    with pytest.raises(ModelError, match="singular"):
        rotor_geometry(info, gear, t.trntype, t.trnid)
    trn = t.trntype.copy()
    trn[:] = 0   # no site actuators
    with pytest.raises(ModelError, match="thrust actuators"):
        rotor_geometry(info, t.gear, trn, t.trnid)
    assert int(t.trntype[0]) == TRN_SITE


def test_model_info_carries_mujocos_actuator_transmissions():
    """The flight code reads gear/trntype/trnid from ModelInfo: they must be MuJoCo's."""
    model, info = _load(None)
    t = actuator_table(model)
    np.testing.assert_array_equal(info.actuator_gear, t.gear)
    np.testing.assert_array_equal(info.actuator_trntype, t.trntype)
    np.testing.assert_array_equal(info.actuator_trnid[:, 0], t.trnid)
    np.testing.assert_array_equal(info.actuator_trnid[:, 1], t.refsite)
    assert t.trntype_names[:4] == ["site"] * 4 and t.trntype_names[4:] == ["joint"] * 2
    assert t.names == info.actuator_names
