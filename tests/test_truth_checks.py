"""The RK4 step check and the momentum/energy checks against MuJoCo: they pass on every model
under every integrator, and they fail on the classic mistakes injected into the project's
math (through the ``attitude_lab`` module object, as the checks call it).

The RK4 step check needs the stages MuJoCo evaluates inside ``mj_step``; the harness
recomputes them (``sim.rk4_stages``) at stage states built by the project's quaternion math,
so a mistake in ``quat_integrate`` spoils both the stage states and the combination, and a
mistake in the combination (``sim.rkmk4.dexp_inv``, patched alone) spoils only the latter.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import attitude_lab as al
from attitude_lab.checks import run_all
from attitude_lab.errors import UsageError
from attitude_lab.pipeline import execute
from attitude_lab.settings import DEFAULT_RK4_CHECK_EVERY, RunSettings
from attitude_lab.sim import rkmk4
from attitude_lab.sim.harness import Simulation, copy_chunk
from attitude_lab.sim.models import load_model, load_model_string
from attitude_lab.sim.policies import RandomPolicy

MODELS = Path(__file__).parent / "models"
TEST_MODELS = sorted(str(p) for p in MODELS.glob("*.xml")
                     if p.stem not in ("malformed", "static_only"))
BUNDLED = ["free_body", "quadrotor", "gimbal"]
INTEGRATORS = ("euler", "implicit", "implicitfast", "discrete", "rk4")
TRUTH = ("subtree_angmom", "kinetic_energy", "potential_energy")

# A tumbling 3-link ball chain under gravity with offset, rotated inertias, plus a free box
# with a spring-loaded, damped, actuated hinge: what the 9e-4 RK4 mismatch was
# measured on. No contacts (for rows with active constraints see GROUNDED below).
CHAIN = """<mujoco model="ball_chain"><option timestep="0.002" integrator="RK4"/>
<default><geom contype="0" conaffinity="0"/></default>
<worldbody>
  <body name="l1" pos="0 0 1"><joint name="b1" type="ball"/>
    <geom type="capsule" fromto="0 0 0 0.3 0.1 0" size="0.03"/>
    <body name="l2" pos="0.3 0.1 0"><joint name="b2" type="ball" stiffness="3"/>
      <geom type="box" size="0.1 0.04 0.02" pos="0.1 0 0" euler="10 20 30"/>
      <body name="l3" pos="0.2 0 0"><joint name="b3" type="ball"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0.1" size="0.02"/></body></body></body>
  <body name="box" pos="1 0 0"><freejoint name="free"/>
    <geom type="box" size="0.1 0.2 0.3" pos="0.05 0 0" euler="0 30 0"/>
    <body name="lid" pos="0 0 0.3"><joint name="hinge" axis="1 0 0" stiffness="2"
      springref="20" damping="0.1"/><geom type="box" size="0.1 0.2 0.01" pos="0 0.2 0"/>
    </body></body>
</worldbody>
<actuator><motor joint="hinge" gear="1"/></actuator></mujoco>"""


def _sim(model="chain", integrator="rk4", every=1, seed=3, **kw):
    if model == "chain":
        m, name = load_model_string(CHAIN, "ball_chain")
    else:
        m, name = load_model(model)
    return Simulation(m, name=name, integrator=integrator, random_state=True, seed=seed,
                      policy=RandomPolicy(seed), chunk_size=kw.pop("chunk_size", 256),
                      rk4_check_every=every, **kw)


def _report(sim, n=600):
    return execute(sim, n)


# ------------------------------------------------------------------------ RK4 step check
def test_rk4_step_reproduces_mujoco_on_a_tumbling_ball_chain():
    report = _report(_sim())
    q, v = report.check("rk4_quat_step"), report.check("rk4_qvel_step")
    assert q.passed and not q.informational and q.samples == 600
    assert set(report.check("rk4_quat_step").body.split()) <= {"b1", "b2", "b3", "free"}
    assert q.max_error < 1e-14, q.max_error
    assert v.passed and v.max_error < 1e-11
    assert report.info["rk4_steps_checked"] == 600
    assert report.info["rk4_check_every"] == 1
    # the old single-exponential comparison is still informational and far off
    assert report.check("quat_propagation").max_error > 1e-7


def test_every_nth_step_checks_exactly_those_steps():
    sim = _sim(every=7, chunk_size=100)
    checked, steps = [], []
    for c in sim.run(350):
        (q, _) = [x for x in run_all(sim.info, c) if x.name.startswith("rk4_")]
        steps.append(c.step[~np.isnan(q.errors)])
        checked.append(q.counted["rk4_steps_checked"])
    got = np.concatenate(steps)
    assert np.array_equal(got, np.arange(0, 350, 7)) and sum(checked) == 50


def test_the_default_interval_is_reported_by_a_run():
    from attitude_lab.pipeline import run
    report = run(RunSettings(model="free_body", integrator="rk4", duration=1.0,
                             record=RunSettings().record.__class__(enabled=False)))
    assert report.info["rk4_check_every"] == DEFAULT_RK4_CHECK_EVERY
    assert report.info["rk4_steps_checked"] == -(-1000 // DEFAULT_RK4_CHECK_EVERY)
    assert report.check("rk4_quat_step").passed


def _missing_half(q, omega, dt, *, frame="body"):
    return _REAL_INTEGRATE(q, 2.0 * np.asarray(omega), dt, frame=frame)


def _world_frame(q, omega, dt, *, frame="body"):
    return _REAL_INTEGRATE(q, omega, dt, frame="world" if frame == "body" else "body")


_REAL_INTEGRATE = al.quat_integrate


@pytest.mark.parametrize("mistake", [_missing_half, _world_frame],
                         ids=["missing_half", "world_frame_omega"])
def test_rk4_step_catches_quaternion_integration_mistakes(monkeypatch, mistake):
    monkeypatch.setattr(al, "quat_integrate", mistake)
    report = _report(_sim(), 50)
    c = report.check("rk4_quat_step")
    assert not c.passed and c.max_error > 1e-6, c.max_error
    assert c.step == 0 or c.max_error > 1e3 * c.tolerance


def _no_correction(theta, omega):
    """MuJoCo 3's RK4: the stage ω added as if it lived in q0's frame."""
    return np.asarray(omega, dtype=np.float64)


def _wrong_way(theta, omega):
    """The stage ω carried with the inverse rotation (dexp⁻¹(−θ): the wrong frame)."""
    return _REAL_DEXP_INV(-np.asarray(theta), omega)


def _truncated(theta, omega):
    """dexp⁻¹ cut after the 1/12 term (not MuJoCo 4's closed form)."""
    tw = np.cross(theta, omega)
    return omega + 0.5 * tw + np.cross(theta, tw) / 12.0


_REAL_DEXP_INV = rkmk4.dexp_inv


@pytest.mark.parametrize("mistake,at_least", [(_no_correction, 1e-8), (_wrong_way, 1e-8)],
                         ids=["stage_not_carried_to_q0", "stage_carried_the_wrong_way"])
def test_rk4_step_catches_a_stage_combined_in_the_wrong_frame(monkeypatch, mistake, at_least):
    monkeypatch.setattr(rkmk4, "dexp_inv", mistake)   # the combination only
    report = _report(_sim(), 100)
    c = report.check("rk4_quat_step")
    assert not c.passed and c.max_error > at_least, c.max_error


def test_the_closed_form_dexp_inv_is_the_one_mujoco_uses(monkeypatch):
    """The series cut after 1/12 is close but not MuJoCo 4's: its error is measurable."""
    exact = _report(_sim(seed=5), 300).check("rk4_quat_step").max_error
    monkeypatch.setattr(rkmk4, "dexp_inv", _truncated)
    cut = _report(_sim(seed=5), 300).check("rk4_quat_step").max_error
    assert exact < 2e-15 and cut > 10 * exact, (exact, cut)


def test_dexp_inv_series_and_closed_form_agree():
    rng = np.random.default_rng(0)
    w = rng.normal(size=(2000, 3))
    axis = rng.normal(size=(2000, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    for t in (1e-12, 1e-6, 9.99e-4, 1.001e-3, 0.1, 1.0, 3.0):
        th = axis * t
        got = rkmk4.dexp_inv(th, w)
        # reference: (d/ds) of the rotation vector of exp(θ) exp(s ω) at s = 0, numerically
        # through the library's exp/log with a central difference
        h = 1e-6
        q0 = al.quat_exp(th)
        plus = al.quat_log(al.quat_multiply(q0, al.quat_exp(h * w)))
        minus = al.quat_log(al.quat_multiply(q0, al.quat_exp(-h * w)))
        ref = (plus - minus) / (2 * h)
        assert np.abs(got - ref).max() < 1e-6 * max(1.0, t), t


# --------------------------------------------------------------------- momentum and energy
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("model", ["chain", *BUNDLED, *TEST_MODELS],
                         ids=lambda p: Path(p).stem)
def test_momentum_and_energy_match_mujoco_under_every_integrator(model, integrator):
    report = _report(_sim(model, integrator, every=25, seed=11), 400)
    # (a random tumble of the chain can blow up Euler: what was simulated is checked)
    assert all(c.passed for c in report.checks if c.name != "divergence"), [
        (c.name, c.max_error, c.step) for c in report.checks if not c.passed]
    for name in TRUTH[:2]:
        c = report.check(name)
        assert c.samples > 0 and not c.informational and c.max_error < 1e-12, (name,
                                                                              c.max_error)
    if integrator == "rk4" and report.check("rk4_quat_step").samples:
        assert report.check("rk4_quat_step").max_error < 1e-13


def _passive_matrix(q):
    return np.swapaxes(_REAL_MATRIX(q), -1, -2)


_REAL_MATRIX = al.matrix_from_quat


@pytest.mark.parametrize("mistake,target,fails", [
    (_passive_matrix, "matrix_from_quat", ("subtree_angmom", "kinetic_energy")),
    (al.quat_rotate_inverse, "quat_rotate",
     ("subtree_angmom", "kinetic_energy", "potential_energy")),
], ids=["transposed_inertia_rotation", "com_offset_rotated_backwards"])
def test_momentum_and_energy_catch_frame_mistakes(monkeypatch, mistake, target, fails):
    monkeypatch.setattr(al, target, mistake)
    sim = _sim("chain", "implicitfast")
    chunk = copy_chunk(next(iter(sim.run(50))))
    checks = {c.name: c for c in run_all(sim.info, chunk)}
    for name in fails:
        assert np.nanmax(checks[name].errors) > 1e-3, (name, np.nanmax(checks[name].errors))


# A spacecraft 3.9e7 m from the origin with a panning antenna: MuJoCo's velocities and mass
# matrix carry the rounding of positions that large (differences of ~3e7 m numbers).
FAR = """<mujoco model="far"><option timestep="0.002" gravity="0 0 0"/>
<worldbody>
  <body name="ship" pos="3.3e7 -1.7e7 2.1e6"><freejoint/>
    <geom type="box" size="1 0.5 0.2" mass="100"/>
    <body name="antenna" pos="0.7 0.2 0.3"><joint name="pan" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.02" mass="1"/></body>
  </body>
</worldbody></mujoco>"""


def test_a_body_far_from_the_origin_is_not_an_energy_failure():
    """kinetic_energy failed at 5e-10 there, against a scale of the energy terms alone; the
    scale now holds the rounding MuJoCo's own velocities carry (m |v| |ω| |c| per body),
    and a mistake is still caught."""
    m, name = load_model_string(FAR, "far")
    sim = Simulation(m, name=name, random_state=True, seed=0, policy=RandomPolicy(0))
    report = _report(sim, 500)
    assert report.passed, [(c.name, c.max_error) for c in report.checks if not c.passed]


def test_a_mistake_is_caught_far_from_the_origin(monkeypatch):
    monkeypatch.setattr(al, "matrix_from_quat", _passive_matrix)
    m, name = load_model_string(FAR, "far")
    sim = Simulation(m, name=name, random_state=True, seed=0, policy=RandomPolicy(0))
    chunk = copy_chunk(next(iter(sim.run(50))))
    checks = {c.name: c for c in run_all(sim.info, chunk)}
    # ~1e-8: far from the origin both scales are mostly the rounding of the positions,
    # and the mistake still reads 100x the tolerance (1e-10); near the origin it is O(1)
    for name in ("kinetic_energy", "subtree_angmom"):
        assert np.nanmax(checks[name].errors) > 1e-9, name


def test_world_frame_omega_for_the_inertia_term_is_caught():
    """A body-frame ω where the world-frame one belongs: L = I_world ω_body is wrong."""
    sim = _sim("chain", "euler")
    chunk = copy_chunk(next(iter(sim.run(50))))
    R = al.matrix_from_quat(chunk.xquat)
    chunk.truth.body_angvel[:] = np.einsum("nbji,nbj->nbi", R, chunk.truth.body_angvel)
    checks = {c.name: c for c in run_all(sim.info, chunk)}
    assert np.nanmax(checks["subtree_angmom"].errors) > 1e-3


def test_a_recorded_chunk_has_no_truth_and_the_checks_say_so():
    sim = _sim("chain", "rk4")
    chunk = copy_chunk(next(iter(sim.run(20))))
    chunk.truth = None
    checks = {c.name: c for c in run_all(sim.info, chunk)}
    for name in (*TRUTH, "rk4_quat_step", "rk4_qvel_step"):
        assert np.isnan(checks[name].errors).all() and "n/a" in checks[name].description


# ------------------------------------------------------------------------ MuJoCo facts
FREE = """<mujoco><option timestep="0.002" integrator="{}"/><worldbody><body><freejoint/>
<geom type="box" size="0.1 0.2 0.3"/></body></worldbody>
<sensor><e_kinetic/></sensor></mujoco>"""


@pytest.mark.parametrize("integrator", ["Euler", "RK4"])
def test_mujoco_e_kinetic_sensor_lags_a_step_with_the_energy_flag(integrator):
    """Why the capture copy computes energy with mjENBL_ENERGY off (see capture_copy)."""
    lag = {}
    for flag in (0, 1):
        m = mujoco.MjModel.from_xml_string(FREE.format(integrator))
        if flag:
            m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        d = mujoco.MjData(m)
        d.qvel[:] = [1, 2, 3, 4, 5, 6]
        mujoco.mj_forward(m, d)
        worst = 0.0
        for _ in range(4):
            ref = mujoco.MjData(m)
            ref.qpos[:], ref.qvel[:] = d.qpos, d.qvel
            m2 = mujoco.MjModel.from_xml_string(FREE.format(integrator))
            m2.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
            ref2 = mujoco.MjData(m2)
            ref2.qpos[:], ref2.qvel[:] = d.qpos, d.qvel
            mujoco.mj_forward(m2, ref2)          # MuJoCo's energy[1] at this state
            mujoco.mj_step(m, d)
            worst = max(worst, abs(d.sensordata[0] - ref2.energy[1]))
            d.qvel[3:] += [0.3, -0.2, 0.1]
        lag[flag] = worst
    assert lag[0] == 0.0 and lag[1] > 0.1


def test_the_capture_copy_does_not_change_the_physics():
    """The copy (with its momentum/energy sensors) steps bit for bit like the model."""
    sim = _sim("chain", "rk4", every=1000)
    states = np.concatenate([c.qpos_next for c in map(copy_chunk, sim.run(300))])
    s2 = _sim("chain", "rk4", every=1000)
    d = mujoco.MjData(s2.model)
    mujoco.mj_setState(s2.model, d, s2.initial_state(), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    ctrl = [np.asarray(s2.policy.open_loop(0, 300, s2.model.opt.timestep))]
    out = np.empty_like(states)
    for k in range(300):
        d.ctrl[:] = ctrl[0][k]
        mujoco.mj_step(s2.model, d)
        out[k] = d.qpos
    assert np.array_equal(out, states)


# ------------------------------------------------------------------------ settings
@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "7"])
def test_bad_rk4_interval_is_one_clear_error(bad):
    with pytest.raises(UsageError, match="RK4 step check"):
        RunSettings(rk4_check_every=bad)


def test_every_step_on_the_command_line(tmp_path):
    from attitude_lab.cli import main
    out = tmp_path / "r.json"
    code = main(["run", "free_body", "--integrator", "rk4", "--duration", "0.05",
                 "--every-step", "--no-record", "--json", str(out)])
    import json
    info = json.loads(out.read_text())["info"]
    assert code == 0 and info["rk4_check_every"] == 1 and info["rk4_steps_checked"] == 50


def test_rows_with_active_constraints_are_compared():
    """A limited ball joint at its limit: the stage accelerations depend on the solver's warm
    start; the stages start from the one the step started from, so those rows are compared
    like the others (and pass), and the report says how many had active constraints."""
    report = _report(_sim(str(MODELS / "extrinsic_radians_ball.xml"), "rk4", seed=11), 1500)
    for name in ("rk4_quat_step", "rk4_qvel_step"):
        c = report.check(name)
        assert c.passed and c.samples == 1500, (name, c.max_error)
    counted = report.check("rk4_quat_step").counted
    n_con = counted["rk4_steps_constrained"]
    assert 0 < n_con < 1500 and counted["rk4_steps_checked"] == 1500
    from rich.console import Console

    from attitude_lab.cli.summary import print_report
    con = Console(record=True, width=400)
    print_report(report, con)
    text = con.export_text()
    assert (f"RK4 step check on 1500 steps (every step; {n_con} of them with active "
            f"contacts, limits or equalities)") in text


# A box resting on the ground (contacts from the first steps to the end), a limited hinge
# driven into its stops, and a ball pendulum held by a connect equality: every stage of
# every step has active constraints.
GROUNDED = """<mujoco model="grounded"><option timestep="0.002" integrator="RK4"/>
<worldbody>
  <geom type="plane" size="3 3 0.1"/>
  <body name="box" pos="0 0 0.051" euler="0 0 30"><freejoint/>
    <geom type="box" size="0.2 0.1 0.05"/></body>
  <body name="arm" pos="1 0 0.5"><joint name="hinge" axis="0 1 0" range="-15 15"/>
    <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" contype="0" conaffinity="0"/>
    <body name="bob" pos="0.3 0 0"><joint name="ball" type="ball"/>
      <geom type="sphere" size="0.03" pos="0 0 -0.2" contype="0" conaffinity="0"/></body>
  </body>
  <body name="held" pos="-1 0 0.5"><freejoint/>
    <geom type="box" size="0.05 0.08 0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><connect body1="held" body2="world" anchor="0 0 0.1"/></equality>
<actuator><motor joint="hinge" gear="2"/></actuator></mujoco>"""


def _grounded(every=1, chunk_size=256):
    m, name = load_model_string(GROUNDED, "grounded")
    return Simulation(m, name=name, policy=RandomPolicy(4), chunk_size=chunk_size,
                      rk4_check_every=every)


@pytest.mark.parametrize("every", [1, 7, 100])
def test_the_rk4_step_is_checked_on_a_model_that_touches_the_ground(every):
    """Until December 2026 rows with active constraints were counted and not compared: on a
    model that rests on the ground (MuJoCo's humanoid, car, cards, balloons) the RK4 check
    compared no step at all. With the step's own warm start it compares every checked step
    (segmented rollouts in rollout mode; every 7th step crosses the chunk boundaries)."""
    report = _report(_grounded(every), 1200)
    n = -(-1200 // every)
    for name in ("rk4_quat_step", "rk4_qvel_step"):
        c = report.check(name)
        assert c.passed and c.samples == n, (name, c.max_error, c.samples)
        assert c.max_error < 1e-13, (name, c.max_error)
    assert report.check("rk4_quat_step").counted["rk4_steps_constrained"] == n


def test_without_the_step_s_warm_start_the_grounded_rk4_step_is_off(monkeypatch):
    """The warm start is what makes constrained rows comparable: the same stages evaluated
    from the evaluator's own (stale) warm start miss MuJoCo's step by the solver's
    tolerance, orders of magnitude over the rounding of the warm-started ones."""
    from attitude_lab.sim import rk4_stages

    real = rk4_stages.RK4Stages.evaluate

    def stale(self, *a, warmstart=None, **kw):
        return real(self, *a, **kw)
    monkeypatch.setattr(rk4_stages.RK4Stages, "evaluate", stale)
    report = _report(_grounded(), 600)
    assert report.check("rk4_qvel_step").max_error > 1e-11


def test_a_quaternion_mistake_is_caught_on_a_grounded_model(monkeypatch):
    monkeypatch.setattr(al, "quat_integrate", _missing_half)
    report = _report(_grounded(), 100)
    c = report.check("rk4_quat_step")
    assert not c.passed and c.max_error > 1e-6, c.max_error


# MuJoCo 4's island sleeping: a box and a ball come to rest on a plane and are put to sleep
SLEEPING = """<mujoco model="sleeping"><option timestep="0.002"><flag sleep="enable"/></option>
<worldbody>
  <geom type="plane" size="3 3 0.1"/>
  <body name="box" pos="0 0 0.2" euler="10 20 30"><freejoint/>
    <geom type="box" size="0.1 0.08 0.05"/></body>
  <body name="ball" pos="0.5 0 0.3"><freejoint/><geom type="sphere" size="0.05"/></body>
</worldbody></mujoco>"""


@pytest.mark.parametrize("integrator", ["implicitfast", "rk4"])
def test_sleeping_trees_are_not_momentum_or_rk4_failures(integrator):
    """A sleeping tree's velocities are skipped by MuJoCo (cvel and the velocity sensors
    read zero while its qvel may not), and a sleeping tree is not integrated: those rows are
    counted, not compared. Before, kinetic_energy failed at 2.7e281 (relative to a zero
    rebuilt energy) and the RK4 step check at 2.6e-6 on every sleeping row."""
    m, name = load_model_string(SLEEPING, "sleeping")
    sim = Simulation(m, name=name, integrator=integrator, rk4_check_every=1)
    assert sim.info.sleep_enabled
    report = _report(sim, 4000)
    assert report.passed, [c.name for c in report.checks if not c.passed]
    ke = report.check("kinetic_energy")
    skipped = ke.counted["steps_sleep_mismatch"]
    assert 1 <= skipped < 4000 and ke.samples == 4000 - skipped
    assert report.check("subtree_angmom").counted["steps_sleep_mismatch"] == skipped
    if integrator == "rk4":
        counted = report.check("rk4_quat_step").counted
        assert counted["rk4_steps_asleep"] > 0
        assert counted["rk4_steps_checked"] + counted["rk4_steps_asleep"] == 4000
        assert report.check("rk4_quat_step").max_error < 1e-13


def test_sleeping_models_still_catch_a_mistake(monkeypatch):
    """The awake rows are compared: a body-frame ω integrated as world-frame fails."""
    monkeypatch.setattr(al, "quat_integrate", _world_frame)
    m, name = load_model_string(SLEEPING, "sleeping")
    report = _report(Simulation(m, name=name, integrator="rk4", rk4_check_every=1), 300)
    assert not report.check("rk4_quat_step").passed


# Four joints in one body (two offset hinges, a slide, a ball), a massless body and a light
# tip: from a random state it tumbles into a singular mass matrix within ~70 RK4 steps.
UNSTABLE = """<mujoco model="unstable"><option timestep="0.002" gravity="0.3 -0.2 -9.81"/>
<worldbody>
  <body name="gimbal" pos="0.1 0.2 1" quat="0.8 0.2 0.3 0.1">
    <joint name="j1" type="hinge" axis="1 0 0" pos="0.05 0 0" ref="0.3"/>
    <joint name="j2" type="hinge" axis="0 1 1" pos="0 0.02 0.01"/>
    <joint name="s1" type="slide" axis="0 0 1" ref="-0.1"/>
    <joint name="j3" type="ball" pos="0.01 0.01 0.01"/>
    <geom type="box" size="0.1 0.05 0.02" pos="0.1 0 0" euler="5 10 15"/>
    <site name="g" pos="0.2 0 0" euler="30 0 60"/>
    <body name="massless" pos="0.2 0 0"><site name="m" pos="0.01 0 0"/>
      <body name="tip" pos="0.1 0 0"><joint name="j4" type="hinge" axis="0 0 1"/>
        <geom type="sphere" size="0.02" pos="0.05 0 0"/></body></body>
  </body>
</worldbody></mujoco>"""


def test_the_step_that_blows_up_is_the_divergence_not_an_rk4_failure():
    """The step that ends in a qvel of 6e22 (from 1.8e3) is where the run diverged: MuJoCo's
    own bound (mjMAXVAL, 1e10) says so at the next step's start. Before, that step was
    kept and the RK4 check failed there at 0.93 (quaternion) and 4e20 (qvel), and the step
    before it at 8.9e-8 rad/s (4e-10 of its 4.6e6 rad/s² stage accelerations, through a
    nearly singular mass matrix): the qvel error is now relative above 1."""
    m, name = load_model_string(UNSTABLE, "unstable")
    sim = Simulation(m, name=name, integrator="rk4", random_state=True, seed=0,
                     policy=RandomPolicy(0), rk4_check_every=1)
    report = _report(sim, 200)
    div = report.info["diverged"]
    assert div["step"] == 69 and "mjMAXVAL" in div["message"], div
    assert [c.name for c in report.checks if not c.passed] == ["divergence"]
    assert report.check("rk4_quat_step").samples == 69


def test_a_step_that_moves_with_the_last_bit_of_its_stages_is_counted_not_failed():
    """Contacts can make a step switch with the last bit of a stage state (MuJoCo's cube
    model: the project's dexp⁻¹ one bit off in one coordinate, 1.3e-8 rad/s in qvel). A row
    that misses MuJoCo's step AND whose prediction moves by more than a quarter of the
    tolerance from stage states one float64 step away is counted (rk4_steps_sensitive),
    not failed; a row that misses while the nudged pass agrees still fails."""
    from attitude_lab.checks.rk4 import check_rk4_step

    m, name = load_model_string(GROUNDED, "grounded")
    sim = Simulation(m, name=name, policy=RandomPolicy(4), rk4_check_every=1)
    chunk = copy_chunk(next(iter(sim.run(64))))
    t = chunk.truth
    assert np.isfinite(t.rk4_qacc_nudged).all()         # every row had contacts
    clean = check_rk4_step(sim.info, chunk)
    assert np.nanmax(clean[0].errors) < 1e-13 and np.nanmax(clean[1].errors) < 1e-13
    a, b = 10, 20
    t.rk4_qacc[a, 2] += 1e-3                             # row a misses ...
    t.rk4_qacc_nudged[a] = t.rk4_qacc[a]
    t.rk4_qacc_nudged[a, 2] -= 2e-3                      # ... and swings with the last bit
    t.rk4_qacc[b, 2] += 1e-3                             # row b misses, the nudge agrees
    t.rk4_qacc_nudged[b] = t.rk4_qacc[b]
    q, v = check_rk4_step(sim.info, chunk)
    assert np.isnan(v.errors[a]) and np.isnan(q.errors[a])
    assert v.errors[b] > 1e-9                            # a failure, as it must be
    assert q.counted["rk4_steps_sensitive"] == 1 and q.counted["rk4_steps_checked"] == 63


# A static, heavy base at the origin beside a tumbling free body: the base's terms relative to
# the model's centre of mass are large and cancel to rounding, while its absolute position
# and velocity are zero (MuJoCo's nut-and-bolt model failed subtree_angmom at 1e277).
STATIC_AT_ORIGIN = """<mujoco model="bolt"><option timestep="0.002" gravity="0 0 0"/>
<worldbody>
  <body name="base" pos="0 0 0"><geom type="cylinder" size="0.3 0.1" mass="500"/></body>
  <body name="nut" pos="1 0.5 0.2"><freejoint/><geom type="box" size="0.2 0.1 0.1" mass="400"/>
  </body>
</worldbody></mujoco>"""


def test_a_static_body_at_the_origin_is_not_a_momentum_failure():
    m, name = load_model_string(STATIC_AT_ORIGIN, "bolt")
    sim = Simulation(m, name=name, random_state=True, seed=0, policy=RandomPolicy(0))
    report = _report(sim, 300)
    c = report.check("subtree_angmom")
    assert c.passed and c.max_error < 1e-14, c.max_error


def test_a_translating_vehicle_is_not_a_momentum_failure():
    """The quadrotor's flip boost: it climbs at ~3 m/s without turning, so its angular
    momentum is ~1e-17 and every relative velocity is rounding of the absolute ones. The
    error is measured against the size of that rounding (the absolute velocities), so the
    check passes there; taken relative to the near-zero relative terms it failed at 0.15."""
    from attitude_lab.checks import truth as truth_checks
    from attitude_lab.flight.flight import start_flight
    from attitude_lab.flight.registry import get_scenario
    from attitude_lab.settings import FlightSettings
    from attitude_lab.sim.harness import Simulation
    from attitude_lab.sim.models import load_model

    model, name = load_model("quadrotor")
    sim = Simulation(model, name=name, keyframe="hover", chunk_size=1000)
    flight = start_flight(sim.info, FlightSettings("flip"), seed=0,
                          spec=get_scenario("flip"))
    sim.set_policy(flight.policy)
    chunk = next(iter(sim.run(1000)))
    assert chunk.qvel[930, 2] > 3.0 and abs(chunk.truth.subtree_angmom[930, 1]).max() < 1e-15
    (angmom, *_rest) = truth_checks.check_momentum_energy_truth(sim.info, chunk)
    assert angmom.name == "subtree_angmom" and np.nanmax(angmom.errors) < 1e-12
