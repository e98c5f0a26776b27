"""The simulation harness: loading, capture timing, buffers, policies, divergence, bad input."""

from __future__ import annotations

import itertools
import threading
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

from attitude_lab.errors import ModelError, SimulationDiverged, UsageError
from attitude_lab.sim.capture import as_frame_sensor_rows
from attitude_lab.sim.harness import (
    BUFFER_BYTES,
    MIN_CHUNK_ROWS,
    Simulation,
    chunk_plan,
    copy_chunk,
)
from attitude_lab.sim.model_info import INTEGRATORS, extract_model_info
from attitude_lab.sim.models import list_models, load_model, load_model_string
from attitude_lab.sim.policies import ConstantPolicy, KeyframePolicy, RandomPolicy

MODELS = Path(__file__).parent / "models"
TEST_MODELS = sorted(p for p in MODELS.glob("*.xml")
                     if p.stem not in ("malformed", "static_only", "diverges"))


class Feedback:
    """Wrap an open-loop policy as a feedback policy (no ``open_loop``): forces loop mode."""

    def __init__(self, inner):
        self.inner = inner
        self.calls = 0

    def reset(self, info):
        self.inner.reset(info)

    def __call__(self, step, time, qpos, qvel, sensordata):
        self.calls += 1
        return self.inner(step, time, qpos, qvel, sensordata)


def _collect(sim, n):
    return [copy_chunk(c) for c in sim.run(n)]


def _concat(chunks, field):
    return np.concatenate([getattr(c, field) for c in chunks])


def test_bundled_models_listed_with_descriptions():
    names = dict(list_models())
    assert {"free_body", "quadrotor", "gimbal"} <= set(names)
    assert all(names[n] for n in ("free_body", "quadrotor", "gimbal"))


@pytest.mark.parametrize("path", [*TEST_MODELS, "quadrotor"], ids=lambda p: Path(p).stem)
@pytest.mark.parametrize("mode", ["rollout", "loop"])
def test_every_row_is_one_instant(path, mode):
    """Row k's xpos/xquat/xmat/site_* are MuJoCo's kinematics of row k's qpos, bit for bit,
    across chunk boundaries (the post-mj_step trap), and qpos_next is the next row's qpos."""
    model, name = load_model(path)
    pol = RandomPolicy(3)
    sim = Simulation(model, name=name, random_state=True, seed=2,
                     policy=pol if mode == "rollout" else Feedback(pol), chunk_size=37)
    assert sim.mode == mode
    chunks = _collect(sim, 100)
    d = mujoco.MjData(sim.model)
    qpos, qpos_next = _concat(chunks, "qpos"), _concat(chunks, "qpos_next")
    np.testing.assert_array_equal(qpos[1:], qpos_next[:-1])
    np.testing.assert_array_equal(_concat(chunks, "step"), np.arange(100))
    for c in chunks:
        for k in (0, len(c) - 1):
            d.qpos[:] = c.qpos[k]
            mujoco.mj_kinematics(sim.model, d)
            # bit for bit (bytes, so that -0.0 != 0.0); the matrices as the frame sensors
            # read them (only the sign of zero entries may differ from data.xmat)
            xmat, site_xmat = d.xmat.reshape(-1, 3, 3), d.site_xmat.reshape(-1, 3, 3)
            for got, want in ((c.xpos[k], d.xpos), (c.xquat[k], d.xquat),
                              (c.xmat[k], as_frame_sensor_rows(xmat)),
                              (c.site_xpos[k], d.site_xpos),
                              (c.site_xmat[k], as_frame_sensor_rows(site_xmat))):
                assert np.ascontiguousarray(got).tobytes() == \
                    np.ascontiguousarray(want).tobytes()
            np.testing.assert_array_equal(c.xmat[k], xmat)
            np.testing.assert_array_equal(c.site_xmat[k], site_xmat)


@pytest.mark.parametrize("path", [MODELS / "nested_euler_degrees.xml",
                                  MODELS / "extrinsic_radians_ball.xml", "quadrotor"],
                         ids=lambda p: Path(p).stem)
def test_matches_plain_mj_step_loop(path):
    """Same trajectory, controls and user sensordata as a bare mj_step loop on the user's
    model (the capture sensors change nothing; sensor row k belongs to qpos row k)."""
    model, name = load_model(path)
    sim = Simulation(model, name=name, keyframe=0 if model.nkey else None,
                     policy=RandomPolicy(5), chunk_size=50)
    chunks = _collect(sim, 120)
    m = sim.model
    d = mujoco.MjData(m)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(m, d, 0)
    ctrl = _concat(chunks, "ctrl")
    sens = _concat(chunks, "sensordata")
    qpos = _concat(chunks, "qpos")
    assert sens.shape == (120, model.nsensordata)
    for k in range(120):
        np.testing.assert_array_equal(qpos[k], d.qpos)
        d.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, d)
        np.testing.assert_array_equal(sens[k], d.sensordata)   # pre-step values
    np.testing.assert_array_equal(chunks[-1].qpos_next[-1], d.qpos)


@pytest.mark.parametrize("integrator", ["implicitfast", "euler", "discrete", "rk4"])
def test_rollout_and_loop_are_bit_identical(integrator):
    model, name = load_model("quadrotor")
    a = _collect(Simulation(model, name=name, keyframe="hover", policy=RandomPolicy(1),
                            chunk_size=64, integrator=integrator), 300)
    sim_b = Simulation(model, name=name, keyframe="hover", policy=Feedback(RandomPolicy(1)),
                       chunk_size=64, integrator=integrator)
    b = _collect(sim_b, 300)
    assert sim_b.policy.calls == 300
    for f in ("qpos", "qvel", "ctrl", "sensordata", "xquat", "xmat", "site_xmat"):
        np.testing.assert_array_equal(_concat(a, f), _concat(b, f), err_msg=f)


@pytest.mark.parametrize("n", [1, 100, 1023, 2500, 4096, 6000, 100_001])
def test_a_ramped_plan_covers_the_run_in_chunks_that_fit(n):
    plan = list(chunk_plan(7, n, 4096, ramp=True))
    assert plan[0][0] == 7 and sum(k for _, k in plan) == n
    assert all(a + k == b for (a, k), (b, _) in itertools.pairwise(plan))   # contiguous
    assert all(1 <= k <= 4096 for _, k in plan)
    if n >= 1025:      # a small first chunk: the checks start after 512 simulated steps
        assert plan[0][1] == 512
    assert list(chunk_plan(7, n, 4096)) == [(s, min(4096, 7 + n - s))
                                           for s in range(7, 7 + n, 4096)]


def test_ramped_chunks_are_the_same_run():
    """The chunking is not physics: a ramped run is bit-identical to a fixed one."""
    model, name = load_model("quadrotor")
    runs = []
    for ramp in (False, True):
        sim = Simulation(model, name=name, keyframe="hover", policy=RandomPolicy(3),
                         chunk_size=256, integrator="rk4", rk4_check_every=7)
        runs.append([copy_chunk(c) for c in sim.run(3000, ramp=ramp)])
    assert [len(c) for c in runs[1]][:3] == [64, 128, 256] and len(runs[1]) > len(runs[0])
    for f in ("step", "qpos", "qvel", "ctrl", "sensordata", "xquat", "site_xmat"):
        np.testing.assert_array_equal(_concat(runs[0], f), _concat(runs[1], f), err_msg=f)
    for f in ("subtree_angmom", "energy", "rk4_checked", "rk4_qacc"):
        a, b = (np.concatenate([getattr(c.truth, f) for c in r]) for r in runs)
        np.testing.assert_array_equal(a, b, err_msg=f)


CONSTRAINED_XML = """
<mujoco model="constrained">
  <option timestep="0.002"/>
  <worldbody>
    <geom type="plane" size="2 2 0.1"/>
    <body name="box" pos="0 0 0.12" euler="20 30 10">
      <freejoint/>
      <geom type="box" size="0.1 0.07 0.05" mass="1"/>
    </body>
    <body name="arm" pos="0.6 0 0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-20 20" limited="true"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="0.5"/>
      <body name="link" pos="0.3 0 0">
        <joint name="ball" type="ball"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.2"/>
      </body>
    </body>
    <body name="tethered" pos="0.6 0.5 0.5">
      <freejoint/>
      <geom type="sphere" size="0.04" mass="0.3" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <equality>
    <connect body1="tethered" body2="world" anchor="0 0 0.2"/>
  </equality>
  <actuator><motor joint="hinge" ctrlrange="-1 1"/></actuator>
</mujoco>
"""


@pytest.mark.parametrize("integrator", ["euler", "implicitfast", "discrete", "rk4"])
def test_the_solver_warm_start_carries_across_chunks(integrator):
    """With contacts, joint limits and an equality, the chunked run is MuJoCo's own mj_step
    loop, bit for bit: every chunk starts from the constraint solver's warm start where the
    last one left it (rollout would start each chunk from zero, and the trajectory would
    leave MuJoCo's at the first chunk boundary, by ~1e-11 within a few hundred steps)."""
    model, name = load_model_string(CONSTRAINED_XML, "constrained")
    n = 700
    for feedback in (False, True):
        pol = RandomPolicy(5)
        sim = Simulation(model, name=name, policy=Feedback(pol) if feedback else pol,
                         chunk_size=128, integrator=integrator)
        m = sim.model
        d = mujoco.MjData(m)
        mujoco.mj_setState(m, d, sim.initial_state(), mujoco.mjtState.mjSTATE_FULLPHYSICS)
        chunks = [copy_chunk(c) for c in sim.run(n, ramp=True)]
        assert len(chunks) > 5
        qpos, ctrl = _concat(chunks, "qpos_next"), _concat(chunks, "ctrl")
        ncon = 0
        for k in range(n):
            d.ctrl[:] = ctrl[k]
            mujoco.mj_step(m, d)
            ncon = max(ncon, d.nefc)
            np.testing.assert_array_equal(qpos[k], d.qpos, err_msg=f"step {k}")
        assert ncon > 0          # the constraints were active: the warm start mattered


@pytest.mark.parametrize("integrator", ["implicitfast", "rk4"])
def test_a_sleeping_model_is_chunked_like_one_mj_step_loop(integrator):
    """MuJoCo 4's island sleeping keeps its state in mjData, outside mjSTATE_FULLPHYSICS:
    the chunked run (the same capture data from chunk to chunk) still equals a plain
    mj_step loop bit for bit, through the bodies falling asleep."""
    xml = CONSTRAINED_XML.replace('<option timestep="0.002"/>',
                                  '<option timestep="0.002"><flag sleep="enable"/></option>')
    model, name = load_model_string(xml, "sleeping")
    sim = Simulation(model, name=name, chunk_size=300, integrator=integrator)
    m = sim.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, sim.initial_state(), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    qpos = _concat([copy_chunk(c) for c in sim.run(2500, ramp=True)], "qpos_next")
    slept = False
    for k in range(2500):
        mujoco.mj_step(m, d)
        slept |= bool(np.any(d.tree_asleep >= 0))
        np.testing.assert_array_equal(qpos[k], d.qpos, err_msg=f"step {k}")
    assert slept


def test_a_model_with_large_rows_gets_chunks_that_fit_the_buffer_budget():
    """A buffer of the ring holds at most BUFFER_BYTES: MuJoCo's 100_humanoids under RK4
    took 0.9 MB a row, 3.6 GB a 4096-row buffer, 4.4 GB of memory for a 3 s run."""
    bodies = "".join(
        f'<body pos="{i % 20} {i // 20} 1"><freejoint/><geom size="0.1" contype="0" '
        f'conaffinity="0"/><site name="s{i}a"/><site name="s{i}b" pos="0.1 0 0"/>'
        f'<site name="s{i}c" pos="0 0.1 0" euler="0 0 30"/></body>' for i in range(200))
    model, name = load_model_string(f'<mujoco model="crowd"><option gravity="0 0 0"/>'
                                    f'<worldbody>{bodies}</worldbody></mujoco>', "crowd")
    sim = Simulation(model, name=name, integrator="rk4", random_state=True)
    assert MIN_CHUNK_ROWS <= sim.chunk_size < 4096
    per_row = Simulation(model, name=name, integrator="rk4", chunk_size=1).buffer_bytes
    assert sim.chunk_size == BUFFER_BYTES // per_row
    assert sim.buffer_bytes <= BUFFER_BYTES
    # the smaller chunks are the same run: a plain mj_step loop, bit for bit
    n = 2 * sim.chunk_size + 5
    chunks = [copy_chunk(c) for c in sim.run(n)]
    assert max(len(c) for c in chunks) <= sim.chunk_size
    m, d = sim.model, mujoco.MjData(sim.model)
    mujoco.mj_setState(m, d, np.concatenate([[chunks[0].time[0]], chunks[0].qpos[0],
                                             chunks[0].qvel[0]]),
                       mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS
                       | mujoco.mjtState.mjSTATE_QVEL)
    for _ in range(n):
        mujoco.mj_step(m, d)
    np.testing.assert_array_equal(chunks[-1].qpos_next[-1], d.qpos)
    free_body, fb = load_model("free_body")
    assert Simulation(free_body, name=fb, integrator="rk4").chunk_size == 4096


def test_buffers_are_reused_and_memory_bounded():
    model, name = load_model("free_body")
    sim = Simulation(model, name=name, keyframe="spin_major", chunk_size=100, n_buffers=3)
    seen = []
    for c in sim.run(1000):
        seen.append(c.qpos)
    assert len(seen) == 10
    assert np.shares_memory(seen[0], seen[3])     # ring of 3 buffers
    assert not np.shares_memory(seen[0], seen[1])
    assert sim.step == 1000
    assert sim.data.time == pytest.approx(1000 * sim.model.opt.timestep)


class _Recording(ConstantPolicy):
    """Open-loop constant controls that note the first step of each chunk asked for."""

    def __init__(self, ctrl):
        super().__init__(ctrl)
        self.starts = []

    def open_loop(self, start, n, dt):
        self.starts.append(start)
        return super().open_loop(start, n, dt)


def test_the_worker_runs_ahead_but_never_overwrites_a_chunk_in_use():
    # the simulation thread works up to n_buffers - 2 chunks ahead of the chunk being
    # checked; a yielded chunk stays valid until two more have been requested
    model, name = load_model("quadrotor")
    size = 50
    sim = Simulation(model, name=name, keyframe="hover", chunk_size=size, n_buffers=4)
    policy = _Recording(sim.data.ctrl.copy())
    sim.set_policy(policy)
    held = []
    ahead = []
    for k, c in enumerate(sim.run(20 * size)):
        deadline = time.monotonic() + 5.0
        while len(policy.starts) < min(k + 3, 20) and time.monotonic() < deadline:
            time.sleep(0.001)
        time.sleep(0.01)                       # time to go further, if it would
        ahead.append(len(policy.starts) - 1 - k)
        held.append((c, copy_chunk(c)))
        if k >= 1:                             # the chunk before is still intact
            before, its_copy = held[k - 1]
            np.testing.assert_array_equal(before.qpos, its_copy.qpos)
            np.testing.assert_array_equal(before.xquat, its_copy.xquat)
            np.testing.assert_array_equal(before.sensordata, its_copy.sensordata)
    assert max(ahead) == 2 and min(ahead[:-2]) == 2, ahead
    assert np.shares_memory(held[0][0].qpos, held[4][0].qpos)    # a ring of 4


def test_a_run_closed_early_stops_its_worker_and_keeps_the_state():
    model, name = load_model("free_body")
    sim = Simulation(model, name=name, keyframe="spin_intermediate", chunk_size=100)
    before = threading.active_count()
    run = sim.run(100_000)
    first = [copy_chunk(next(run)) for _ in range(2)]
    run.close()
    assert threading.active_count() == before
    assert sim.step == 200
    assert sim.data.time == first[1].time[-1] + sim.model.opt.timestep
    np.testing.assert_array_equal(sim.data.qpos, first[1].qpos_next[-1])
    # a later run goes on from there: the same trajectory as one uninterrupted run
    rest = _collect(sim, 100)
    whole = _collect(Simulation(model, name=name, keyframe="spin_intermediate",
                                chunk_size=100), 300)
    np.testing.assert_array_equal(_concat(first + rest, "qpos"), _concat(whole, "qpos"))
    np.testing.assert_array_equal(_concat(rest, "step"), np.arange(200, 300))


def test_an_error_in_the_worker_reaches_the_caller_after_the_chunks_before_it():
    model, name = load_model("quadrotor")
    sim = Simulation(model, name=name, keyframe="hover", chunk_size=100)

    class BreaksLater(ConstantPolicy):
        def open_loop(self, start, n, dt):
            if start >= 300:
                return np.zeros((n, 1))        # wrong shape: (n, nu) expected
            return super().open_loop(start, n, dt)

    sim.set_policy(BreaksLater(sim.data.ctrl.copy()))
    before = threading.active_count()
    got = []
    with pytest.raises(ValueError, match=r"policy\.open_loop returned shape"):
        for c in sim.run(1000):
            got.append(int(c.step[0]))
    assert got == [0, 100, 200]
    assert threading.active_count() == before
    assert sim.step == 300


def test_runs_continue_from_the_current_state():
    model, name = load_model("free_body")
    one = Simulation(model, name=name, keyframe="spin_intermediate", chunk_size=64)
    whole = _collect(one, 200)
    two = Simulation(model, name=name, keyframe="spin_intermediate", chunk_size=64)
    first, second = _collect(two, 120), _collect(two, 80)
    np.testing.assert_array_equal(_concat(whole, "qpos"), _concat(first + second, "qpos"))
    np.testing.assert_array_equal(_concat(second, "step"), np.arange(120, 200))


def test_random_state_is_valid_and_seeded():
    model, name = load_model(MODELS / "extrinsic_radians_ball.xml")
    s1 = Simulation(model, name=name, random_state=True, seed=7)
    s2 = Simulation(model, name=name, random_state=True, seed=7)
    s3 = Simulation(model, name=name, random_state=True, seed=8)
    np.testing.assert_array_equal(s1.data.qpos, s2.data.qpos)
    assert not np.array_equal(s1.data.qpos, s3.data.qpos)
    q = s1.data.qpos
    for j in range(model.njnt):
        a = model.jnt_qposadr[j]
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            assert np.linalg.norm(q[a + 3:a + 7]) == pytest.approx(1, abs=1e-12)
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            assert np.linalg.norm(q[a:a + 4]) == pytest.approx(1, abs=1e-12)
            if model.jnt_limited[j]:
                angle = 2 * np.arccos(min(1.0, abs(q[a])))
                assert angle <= model.jnt_range[j, 1]
    assert np.any(s1.data.qvel != 0)


def test_random_policy_within_range_smooth_and_chunk_independent():
    model, name = load_model("quadrotor")
    info = extract_model_info(model, name)
    p = RandomPolicy(4)
    p.reset(info)
    c = p.open_loop(0, 2000, info.timestep)
    lo, hi = info.ctrl_range[:, 0], info.ctrl_range[:, 1]
    finite = np.isfinite(lo)
    assert np.all(c[:, finite] >= lo[finite]) and np.all(c[:, finite] <= hi[finite])
    assert np.abs(np.diff(c, axis=0)).max() < 0.1 * (hi - lo)[finite].max()
    q = RandomPolicy(4)
    q.reset(info)
    np.testing.assert_array_equal(np.concatenate([q.open_loop(0, 700, info.timestep),
                                                  q.open_loop(700, 1300, info.timestep)]), c)
    np.testing.assert_array_equal(p(123, 0.0, None, None, None), c[123])


def test_default_policy_holds_keyframe_controls():
    model, name = load_model("quadrotor")
    sim = Simulation(model, name=name, keyframe="hover")
    c = next(iter(sim.run(10)))
    np.testing.assert_array_equal(c.ctrl, np.tile(model.key_ctrl[0], (10, 1)))
    kp = KeyframePolicy(model, "hover")
    np.testing.assert_array_equal(kp.ctrl, model.key_ctrl[0])
    with pytest.raises(ValueError, match="nu"):
        Simulation(model, name=name, policy=ConstantPolicy([1.0]))


def test_model_info_fields():
    model, name = load_model("quadrotor")
    info = extract_model_info(model, name)
    assert info.body_names[0] == "world" and info.nbody == model.nbody
    assert info.nsite == model.nsite and info.nu == model.nu
    assert "hover" in info.keyframes
    assert len(info.xml_hash) == 64 and "<mujoco" in info.xml
    assert {"gyro", "accelerometer", "framequat"} <= set(info.sensor_types)
    assert len(info.geoms) == model.ngeom and {"type", "size", "pos", "quat",
                                               "rgba"} <= set(info.geoms[0])
    assert info.integrator in INTEGRATORS
    assert np.shape(info.qpos0) == (model.nq,)
    fb = extract_model_info(*load_model("free_body"))
    assert fb.torque_free is True
    assert info.torque_free is False and info.torque_free_reason


def test_divergence_keeps_rows_and_names_step():
    model, name = load_model(MODELS / "diverges.xml")
    sim = Simulation(model, name=name, keyframe="stretched", chunk_size=8)
    kept = []
    with pytest.raises(SimulationDiverged) as ei:
        for c in sim.run(100):
            kept.append(copy_chunk(c))
    e = ei.value
    assert sum(len(c) for c in kept) == e.step > 0
    assert e.time == pytest.approx(e.step * model.opt.timestep)
    assert f"step {e.step}" in str(e) and "t = " in str(e)
    assert all(np.isfinite(c.qpos_next).all() for c in kept)


@pytest.mark.parametrize("text,says", [
    ('<mujoco><worldbody><body><geom size="1"/></body></worldbody>',
     r"unclosed\.xml:1: malformed XML: not well-formed .*must end with </mujoco>"),
    ("<mujoco>\n<worldbody>\n</body>\n</mujoco>",
     r"unclosed\.xml:\d: malformed XML: a closing tag does not match the open element "
     r"<worldbody>"),
    ("<mujoco><worldbody><geom size=1/></worldbody></mujoco>",
     r"malformed attribute in <geom> \(values need quotes"),
    ("<mujoco><!-- left open </mujoco>", r"comment that is never closed"),
    ("hello", r"text outside any element"),
    ("", r"unclosed\.xml: the file is empty; expected an MJCF model"),
])
def test_malformed_xml_is_said_in_words(tmp_path, text, says):
    """tinyxml2's error codes (XML_ERROR_PARSING ...) become what is wrong and the usual
    cause, with the file and line."""
    bad = tmp_path / "unclosed.xml"
    bad.write_text(text)
    with pytest.raises(ModelError, match=says) as e:
        load_model(bad)
    assert "XML_ERROR" not in str(e.value) and "\n" not in str(e.value)


def test_load_errors_are_model_errors(tmp_path):
    with pytest.raises(ModelError, match="not found"):
        load_model(tmp_path / "missing.xml")
    with pytest.raises(ModelError, match=r"malformed\.xml:4:.*bogus"):
        load_model(MODELS / "malformed.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco>\n<worldbody>\n<body>\n</bodyx>\n</worldbody>\n</mujoco>\n")
    with pytest.raises(ModelError, match=r"broken\.xml:3: malformed XML"):
        load_model(broken)
    with pytest.raises(ModelError, match=r"known: .*free_body"):
        load_model("no_such_model")
    with pytest.raises(ModelError, match="no moving body"):
        load_model(MODELS / "static_only.xml")


def test_bad_settings_are_usage_errors():
    model, name = load_model("free_body")
    with pytest.raises(UsageError, match=r"keyframes: .*spin_major"):
        Simulation(model, name=name, keyframe="nope")
    with pytest.raises(UsageError, match=r"expected one of .*rk4"):
        Simulation(model, name=name, integrator="leapfrog")
    for bad in (0.0, -1e-3, float("nan")):
        with pytest.raises(UsageError, match="timestep"):
            Simulation(model, name=name, timestep=bad)
    sim = Simulation(model, name=name)
    with pytest.raises(UsageError, match="positive"):
        next(iter(sim.run(0)))


def test_integrator_and_timestep_override_do_not_touch_the_model():
    model, name = load_model("free_body")
    sim = Simulation(model, name=name, integrator="rk4", timestep=5e-4)
    assert sim.info.integrator == "rk4" and sim.info.timestep == 5e-4
    assert model.opt.timestep == 1e-3 and model.opt.integrator != INTEGRATORS["rk4"]


def test_model_from_string():
    xml = ("<mujoco><worldbody><body><joint type='hinge'/><geom size='0.1'/></body>"
           "</worldbody></mujoco>")
    model, name = load_model_string(xml, "tiny")
    sim = Simulation(model, name=name)
    c = next(iter(sim.run(5)))
    assert c.xpos.shape == (5, 2, 3)
    assert sim.info.body_names == ["world", "body1"]


# ----------------------------------------------------------------------- pipeline
class _Sink:
    def __init__(self, result=None, fail_at=None):
        self.rows, self.finished, self.aborted, self.partial = 0, None, None, None
        self.result, self.fail_at = result, fail_at

    def add(self, chunk, checks):
        assert {c.name for c in checks} >= {"matrix_from_quat", "fk_body_pos"}
        self.rows += len(chunk)
        if self.fail_at is not None and self.rows >= self.fail_at:
            raise KeyboardInterrupt

    def finish(self, report):
        self.finished = report
        return self.result

    def abort(self, reason, partial_report=None):
        self.aborted, self.partial = reason, partial_report
        return "partial data kept"


def test_execute_feeds_sinks_and_builds_the_report():
    from attitude_lab.pipeline import execute

    model, name = load_model("free_body")
    sim = Simulation(model, name=name, keyframe="spin_intermediate", chunk_size=300)
    # a sink's finish() gives the user a message; metrics come from a flight (Flight.metrics,
    # tests/test_flight_scenarios.py), never from a sink, so that sink order changes nothing
    other, recorder = _Sink(), _Sink(result="saved x.rrd")
    seen = []
    report = execute(sim, 1000, sinks=[other, recorder],
                     progress=lambda done, total: seen.append((done, total)))
    assert report.passed and report.steps == 1000
    assert other.rows == recorder.rows == 1000
    # one progress call per chunk, in the ramped plan execute uses
    assert seen[-1] == (1000, 1000) and len(seen) == len(list(chunk_plan(0, 1000, 300, True)))
    assert "metrics" not in report.info
    assert report.info["messages"] == ["saved x.rrd"]
    assert recorder.finished is report and other.finished is report and other.aborted is None
    for k in ("integrator", "timestep", "seed", "keyframe", "versions", "wall_time_s",
              "steps_per_s", "gimbal_lock_steps", "angular_momentum_drift",
              "kinetic_energy_drift"):
        assert k in report.info, k
    assert report.info["keyframe"] == "spin_intermediate"


def test_execute_interrupt_aborts_sinks_and_reraises():
    from attitude_lab.pipeline import execute

    model, name = load_model("free_body")
    sim = Simulation(model, name=name, keyframe="spin_major", chunk_size=100)
    stopper, other = _Sink(fail_at=300), _Sink()
    with pytest.raises(KeyboardInterrupt) as ei:
        execute(sim, 10_000, sinks=[other, stopper])
    assert stopper.aborted and other.aborted and "interrupted" in other.aborted
    ends = np.cumsum([k for _, k in chunk_plan(0, 10_000, 100, ramp=True)])
    j = int(np.argmax(ends >= 300))         # the chunk in whose add() the stopper raised
    assert other.rows == ends[j] and other.finished is None
    assert ei.value.messages == ["partial data kept", "partial data kept"]
    # the partial report covers the chunks every sink received: those before chunk j,
    # with the run's settings kept
    assert other.partial is stopper.partial and other.partial.steps == ends[j - 1] > 0
    assert other.partial.info["partial"] is True and "interrupted" in other.partial.info["reason"]
    assert other.partial.info["keyframe"] == "spin_major" and "versions" in other.partial.info


def test_execute_reports_divergence():
    from attitude_lab.pipeline import execute

    model, name = load_model(MODELS / "diverges.xml")
    sink = _Sink()
    report = execute(Simulation(model, name=name, keyframe="stretched"), 100, sinks=[sink])
    assert not report.passed and report.steps == sink.rows == 18
    assert report.info["diverged"]["step"] == 18
    assert report.check("divergence").step == 18 and sink.finished is report


@pytest.mark.parametrize("mode", ["rollout", "loop"])
def test_keyframe_mocap_pose_is_simulated_and_captured(mode):
    """mocap_pos/quat are not in mjSTATE_FULLPHYSICS: the harness must carry them itself."""
    model, name = load_model(MODELS / "mocap_target.xml")
    pol = RandomPolicy(0) if mode == "rollout" else Feedback(RandomPolicy(0))
    sim = Simulation(model, name=name, keyframe="moved", policy=pol, chunk_size=16)
    chunks = _collect(sim, 40)
    target = model.body("target").id
    xpos = _concat(chunks, "xpos")[:, target]
    np.testing.assert_array_equal(xpos, np.tile(model.key_mpos[0], (40, 1)))
    d = mujoco.MjData(sim.model)
    d.mocap_pos[:] = model.key_mpos
    d.mocap_quat[:] = model.key_mquat
    d.qpos[:] = chunks[-1].qpos[-1]
    mujoco.mj_kinematics(sim.model, d)
    np.testing.assert_array_equal(chunks[-1].xquat[-1], d.xquat)
    np.testing.assert_array_equal(chunks[-1].site_xmat[-1], d.site_xmat.reshape(-1, 3, 3))
