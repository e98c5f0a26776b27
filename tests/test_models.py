"""Physics tests of the bundled MJCF models (models/<name>/).

Every model and scene loads, every keyframe resets cleanly, and every model survives 2000 steps
of seeded random controls without a MuJoCo warning or a non-finite state. Then each model is
held to the physics it is meant to show:

- free_body: I1 < I2 < I3; the intermediate-axis spin flips with the period predicted by the
  elliptic-integral formula (T = 2 K(m) / lambda); the minor and major spins stay put; world
  angular momentum and kinetic energy are conserved.
- quadrotor: the hover keyframe holds still (m g / 4 per rotor, computed from the compiled
  model); the reaction torques cancel at equal thrusts and alternate in sign around the X;
  the camera chain is placed with non-trivial pos and quat.
- gimbal: the joint angles are the intrinsic ZYX Euler angles of ``inner``; at ``locked`` the
  roll and yaw axes are parallel, at ``level`` they are orthogonal.

Several tests also mutate a model (``MjSpec``) with a known mistake and assert that the same
check catches it. These tests import mujoco and scipy directly: they test the models, not the
project's math.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.special import ellipk

MODELS_DIR = Path(__file__).resolve().parents[1] / "models"
MODEL_NAMES = ("free_body", "quadrotor", "gimbal")
ALL_XML = sorted(MODELS_DIR.glob("*/*.xml"))

RANDOM_STEPS = 2000
# Spin tests: 20 s at the free body's 1 ms step (about four flips).
SPIN_DURATION_S = 20.0
# The flip interval from a finite-step integrator may differ from the exact torque-free
# solution; Euler at 1 ms is measured at 0.02 %, so 1 % still catches any wrong inertia or
# wrong initial spin.
FLIP_INTERVAL_RTOL = 0.01
# RK4 at 1 ms conserves energy to ~5e-13 and |L| to ~1.5e-11 over 20 s (measured).
RK4_CONSERVATION_RTOL = 1e-9
# MuJoCo's default (semi-implicit) Euler treats the gyroscopic term explicitly: it gains
# ~2.5 % of energy per 20 s across the flips at 1 ms (measured, README.md). 5 % catches a model
# with damping, drag or gravity, which lose or gain far more.
EULER_CONSERVATION_RTOL = 0.05


def model_path(name: str, scene: bool = False) -> Path:
    """Path of ``models/<name>/<name>.xml`` (or its ``scene.xml``)."""
    return MODELS_DIR / name / ("scene.xml" if scene else f"{name}.xml")


def load(name: str, scene: bool = False) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(model_path(name, scene)))


def warnings_raised(data: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far, with their counts."""
    return [
        f"{mujoco.mjtWarning(i).name} x{w.number}"
        for i, w in enumerate(data.warning)
        if w.number > 0
    ]


def assert_state_ok(data: mujoco.MjData, where: str) -> None:
    problems = warnings_raised(data)
    assert not problems, f"{where}: MuJoCo warnings {problems}"
    for field in ("qpos", "qvel", "qacc", "act", "sensordata"):
        values = getattr(data, field)
        assert np.all(np.isfinite(values)), f"{where}: non-finite {field}"


def run_random(model: mujoco.MjModel, seed: int, steps: int = RANDOM_STEPS) -> mujoco.MjData:
    """Step ``model`` with seeded random controls (and a random spin for free joints).

    Controls are drawn uniformly inside each actuator's ctrlrange and held for 10 steps.
    Starts from the first keyframe (if any); every free joint gets a random angular velocity
    of up to 10 rad/s per axis, BODY frame (qvel[3:6] of the joint).
    """
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            adr = model.jnt_dofadr[j]
            data.qvel[adr + 3 : adr + 6] = rng.uniform(-10.0, 10.0, 3)
    low, high = model.actuator_ctrlrange.T
    for k in range(steps):
        if model.nu and k % 10 == 0:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    return data


# ----------------------------------------------------------------------------- every model


def test_all_models_present() -> None:
    for name in MODEL_NAMES:
        for file in (f"{name}.xml", "scene.xml", "README.md"):
            assert (MODELS_DIR / name / file).is_file(), f"missing models/{name}/{file}"
    index = (MODELS_DIR / "README.md").read_text()
    for name in MODEL_NAMES:
        assert name in index, f"models/README.md does not list {name}"


@pytest.mark.parametrize("path", ALL_XML, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_loads_and_keyframes_reset(path: Path) -> None:
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert_state_ok(data, f"{path.name} at qpos0")
    assert model.nkey >= 1, f"{path} has no keyframe"
    for k in range(model.nkey):
        mujoco.mj_resetDataKeyframe(model, data, k)
        mujoco.mj_forward(model, data)
        name = model.key(k).name
        np.testing.assert_array_equal(data.qpos, model.key_qpos[k])
        # Every free joint's quaternion in a keyframe is a unit quaternion as written.
        for j in np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE):
            q = model.key_qpos[k, model.jnt_qposadr[j] + 3 : model.jnt_qposadr[j] + 7]
            assert abs(np.linalg.norm(q) - 1.0) < 1e-12, f"{name}: non-unit quaternion {q}"
        for _ in range(10):
            mujoco.mj_step(model, data)
        assert_state_ok(data, f"{path.name} keyframe {name}")


@pytest.mark.parametrize("scene", [False, True], ids=["model", "scene"])
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_random_controls_no_warnings(name: str, scene: bool) -> None:
    model = load(name, scene)
    for seed in (0, 1):
        data = run_random(model, seed)
        assert_state_ok(data, f"{name} ({'scene' if scene else 'model'}) seed {seed}")


def test_random_run_catches_an_unstable_model() -> None:
    """Injected mistake: servo gains far too stiff for the time step must not pass silently."""
    spec = mujoco.MjSpec.from_file(str(model_path("gimbal")))
    for actuator in spec.actuators:
        actuator.gainprm[0] = 1e9
        actuator.biasprm[1] = -1e9
        actuator.biasprm[2] = 0.0
    model = spec.compile()
    data = run_random(model, seed=0, steps=200)
    with pytest.raises(AssertionError):
        assert_state_ok(data, "stiff gimbal")


# ----------------------------------------------------------------------------- free body


def torque_free_flip_interval(inertia: np.ndarray, omega_body: np.ndarray) -> float:
    """Time between successive sign changes of the intermediate-axis rate.

    Parameters
    ----------
    inertia : (3,) array
        Principal moments I1 < I2 < I3, kg m^2, along body x, y, z.
    omega_body : (3,) array
        Initial angular velocity, rad/s, BODY (principal) frame.

    Returns
    -------
    float
        T = 2 K(m) / lambda with lambda = sqrt((I3 - I2)(L^2 - 2 E I1) / (I1 I2 I3)) and
        m = (I2 - I1)(2 E I3 - L^2) / ((I3 - I2)(L^2 - 2 E I1)); for L^2 < 2 E I2 the roles of
        axes 1 and 3 swap (verified-facts.md).
    """
    I1, I2, I3 = inertia
    L2 = float(np.sum((inertia * omega_body) ** 2))
    E2 = float(np.sum(inertia * omega_body**2))  # 2 E
    if L2 < E2 * I2:
        I1, I3 = I3, I1
    lam = np.sqrt((I3 - I2) * (L2 - E2 * I1) / (I1 * I2 * I3))
    m = (I2 - I1) * (E2 * I3 - L2) / ((I3 - I2) * (L2 - E2 * I1))
    return float(2.0 * ellipk(m) / lam)


def simulate_free_body(
    model: mujoco.MjModel, keyframe: str, duration: float = SPIN_DURATION_S
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the free body from ``keyframe``; return time (N,), quat (N, 4) wxyz, omega_body (N, 3).

    Row 0 is the initial state; row k the state after k steps.
    """
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    n = round(duration / model.opt.timestep)
    time = np.empty(n + 1)
    q_world_body = np.empty((n + 1, 4))
    omega_body = np.empty((n + 1, 3))
    time[0], q_world_body[0], omega_body[0] = data.time, data.qpos[3:7], data.qvel[3:6]
    for k in range(1, n + 1):
        mujoco.mj_step(model, data)
        time[k], q_world_body[k], omega_body[k] = data.time, data.qpos[3:7], data.qvel[3:6]
    assert_state_ok(data, f"free_body {keyframe}")
    return time, q_world_body, omega_body


def momentum_and_energy(
    inertia: np.ndarray, q_world_body: np.ndarray, omega_body: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World angular momentum (N, 3) and kinetic energy (N,) of a principal-frame body."""
    R_world_body = Rotation.from_quat(q_world_body, scalar_first=True).as_matrix()
    L_world = np.einsum("nij,nj->ni", R_world_body, inertia * omega_body)
    energy = 0.5 * np.sum(inertia * omega_body**2, axis=1)
    return L_world, energy


def zero_crossings(time: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """Times where ``signal`` changes sign, linearly interpolated between samples."""
    k = np.flatnonzero(np.sign(signal[1:]) != np.sign(signal[:-1]))
    return time[k] - signal[k] * (time[k + 1] - time[k]) / (signal[k + 1] - signal[k])


@pytest.fixture(scope="module")
def free_body() -> mujoco.MjModel:
    return load("free_body")


def test_free_body_inertia(free_body: mujoco.MjModel) -> None:
    box = free_body.body("box").id
    inertia = free_body.body_inertia[box]
    assert inertia[0] < inertia[1] < inertia[2], f"need I1 < I2 < I3, got {inertia}"
    # Principal frame = body frame, so qvel[3:6] is in principal axes.
    np.testing.assert_allclose(free_body.body_iquat[box], [1, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(free_body.body_ipos[box], 0, atol=1e-12)
    # The explicit inertial is that of the uniform box geom (README's numbers).
    a, b, c = 2 * free_body.geom("box").size
    mass = free_body.body_mass[box]
    expected = mass / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(inertia, expected, rtol=1e-12)
    assert np.allclose(free_body.opt.gravity, 0), "free body must be in zero gravity"
    assert free_body.key(0).name == "spin_intermediate", "default demo must come first"
    for name in ("imu", "imu_tilted"):
        assert free_body.site(name).bodyid[0] == box


def test_free_body_intermediate_axis_flips(free_body: mujoco.MjModel) -> None:
    inertia = free_body.body_inertia[free_body.body("box").id]
    omega0 = free_body.key("spin_intermediate").qvel[3:6]
    time, q_world_body, omega_body = simulate_free_body(free_body, "spin_intermediate")

    flips = zero_crossings(time, omega_body[:, 1])
    assert len(flips) >= 3, f"expected several flips in {SPIN_DURATION_S} s, got {flips}"
    measured = np.diff(flips)
    predicted = torque_free_flip_interval(inertia, omega0)
    np.testing.assert_allclose(measured, predicted, rtol=FLIP_INTERVAL_RTOL)
    assert 2.0 < predicted < 8.0, f"flip interval {predicted:.2f} s is not demo-friendly"

    # A real flip: the intermediate axis turns over with respect to the fixed L direction.
    L_world, _ = momentum_and_energy(inertia, q_world_body, omega_body)
    L_hat = L_world[0] / np.linalg.norm(L_world[0])
    y_world = Rotation.from_quat(q_world_body, scalar_first=True).apply([0.0, 1.0, 0.0])
    alignment = y_world @ L_hat
    assert alignment[0] > 0.99
    assert alignment.min() < -0.99, "intermediate axis never pointed against L"


def test_flip_detector_sees_no_flip_for_a_swapped_inertia(free_body: mujoco.MjModel) -> None:
    """Injected mistake: make y the MAJOR axis; the same keyframe must then not flip."""
    spec = mujoco.MjSpec.from_file(str(model_path("free_body")))
    body = spec.body("box")
    I1, I2, I3 = body.inertia
    body.inertia = [I1, I3 * 1.1, I2]
    model = spec.compile()
    time, _, omega_body = simulate_free_body(model, "spin_intermediate", duration=10.0)
    assert len(zero_crossings(time, omega_body[:, 1])) == 0


@pytest.mark.parametrize(("keyframe", "axis"), [("spin_minor", 0), ("spin_major", 2)])
def test_free_body_extreme_axes_are_stable(
    free_body: mujoco.MjModel, keyframe: str, axis: int
) -> None:
    inertia = free_body.body_inertia[free_body.body("box").id]
    time, q_world_body, omega_body = simulate_free_body(free_body, keyframe)
    L_world, _ = momentum_and_energy(inertia, q_world_body, omega_body)
    L_hat = L_world[0] / np.linalg.norm(L_world[0])
    spin_axis_body = np.eye(3)[axis]
    spin_axis_world = Rotation.from_quat(q_world_body, scalar_first=True).apply(spin_axis_body)
    wander = np.degrees(np.arccos(np.clip(spin_axis_world @ L_hat, -1.0, 1.0)))
    assert wander.max() < 2.0, f"{keyframe}: spin axis wandered {wander.max():.2f} deg from L"
    assert len(zero_crossings(time, omega_body[:, axis])) == 0


@pytest.mark.parametrize("keyframe", ["spin_intermediate", "spin_minor", "spin_major"])
def test_free_body_conserves_momentum_and_energy_rk4(
    free_body: mujoco.MjModel, keyframe: str
) -> None:
    model = load("free_body")
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    inertia = model.body_inertia[model.body("box").id]
    _, q_world_body, omega_body = simulate_free_body(model, keyframe)
    L_world, energy = momentum_and_energy(inertia, q_world_body, omega_body)
    L_drift = np.linalg.norm(L_world - L_world[0], axis=1).max() / np.linalg.norm(L_world[0])
    E_drift = np.abs(energy - energy[0]).max() / energy[0]
    assert L_drift < RK4_CONSERVATION_RTOL, f"{keyframe}: |L| drift {L_drift:.2e}"
    assert E_drift < RK4_CONSERVATION_RTOL, f"{keyframe}: energy drift {E_drift:.2e}"


def test_free_body_default_integrator_drift_is_bounded(free_body: mujoco.MjModel) -> None:
    inertia = free_body.body_inertia[free_body.body("box").id]
    _, q_world_body, omega_body = simulate_free_body(free_body, "spin_intermediate")
    L_world, energy = momentum_and_energy(inertia, q_world_body, omega_body)
    L_drift = np.linalg.norm(L_world - L_world[0], axis=1).max() / np.linalg.norm(L_world[0])
    E_drift = np.abs(energy - energy[0]).max() / energy[0]
    assert L_drift < EULER_CONSERVATION_RTOL
    assert E_drift < EULER_CONSERVATION_RTOL


# ----------------------------------------------------------------------------- quadrotor

ROTORS = ("rotor1", "rotor2", "rotor3", "rotor4")
MOTORS = ("motor1", "motor2", "motor3", "motor4")


@pytest.fixture(scope="module")
def quadrotor() -> mujoco.MjModel:
    return load("quadrotor")


def hover_thrust(model: mujoco.MjModel) -> float:
    """m g / 4 for the whole vehicle (gimbal included), N."""
    mass = model.body_subtreemass[model.body("quadrotor").id]
    return float(mass * np.linalg.norm(model.opt.gravity) / 4)


def yaw_signs_alternate(model: mujoco.MjModel) -> bool:
    """True when the reaction-torque signs alternate going around the X (by site azimuth)."""
    azimuth = [np.arctan2(*model.site(r).pos[[1, 0]]) for r in ROTORS]
    yaw = np.array([model.actuator(m).gear[5] for m in MOTORS])
    signs = np.sign(yaw[np.argsort(azimuth)])
    return bool(np.all(signs != 0) and np.all(signs != np.roll(signs, 1)))


def hover_drift(model: mujoco.MjModel, data: mujoco.MjData | None = None) -> tuple[float, float]:
    """Position drift (m) and attitude change (rad) after 2 s from the ``hover`` keyframe."""
    if data is None:
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("hover").id)
    p0 = data.qpos[:3].copy()
    q0 = Rotation.from_quat(data.qpos[3:7], scalar_first=True)
    for _ in range(round(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert_state_ok(data, "hover")
    tilt = Rotation.from_quat(data.qpos[3:7], scalar_first=True) * q0.inv()
    return float(np.linalg.norm(data.qpos[:3] - p0)), float(tilt.magnitude())


def test_hover_check_catches_an_unbalanced_vehicle() -> None:
    """Injected mistake: airframe centre of mass at the body origin (gimbal not balanced)."""
    spec = mujoco.MjSpec.from_file(str(model_path("quadrotor")))
    spec.body("quadrotor").ipos = [0.0, 0.0, 0.0]
    drift, tilt = hover_drift(spec.compile())
    assert drift > 1e-2 and tilt > 1e-2


def test_quadrotor_layout(quadrotor: mujoco.MjModel) -> None:
    body = quadrotor.body("quadrotor").id
    assert quadrotor.jnt_type[quadrotor.joint("root").id] == mujoco.mjtJoint.mjJNT_FREE
    azimuth = []
    for rotor, motor in zip(ROTORS, MOTORS, strict=True):
        site = quadrotor.site(rotor)
        assert site.bodyid[0] == body
        # Thrust along the site z, which is the body z.
        np.testing.assert_allclose(site.quat, [1, 0, 0, 0], atol=1e-12)
        actuator = quadrotor.actuator(motor)
        assert actuator.trntype[0] == mujoco.mjtTrn.mjTRN_SITE
        assert actuator.trnid[0] == site.id
        np.testing.assert_allclose(actuator.gear[:5], [0, 0, 1, 0, 0])
        assert actuator.ctrllimited[0] and actuator.ctrlrange[0] == 0
        assert actuator.ctrlrange[1] > 2 * hover_thrust(quadrotor)
        azimuth.append(np.degrees(np.arctan2(site.pos[1], site.pos[0])))
        np.testing.assert_allclose(np.hypot(*site.pos[:2]), 0.17, rtol=1e-5)
    np.testing.assert_allclose(azimuth, [45, 135, -135, -45], atol=1e-4)
    assert yaw_signs_alternate(quadrotor)
    sensors = {
        "imu_gyro": mujoco.mjtSensor.mjSENS_GYRO,
        "imu_accel": mujoco.mjtSensor.mjSENS_ACCELEROMETER,
        "imu_quat": mujoco.mjtSensor.mjSENS_FRAMEQUAT,
        "body_quat": mujoco.mjtSensor.mjSENS_FRAMEQUAT,
    }
    for name, kind in sensors.items():
        assert quadrotor.sensor(name).type[0] == kind
    assert quadrotor.sensor("imu_quat").objtype[0] == mujoco.mjtObj.mjOBJ_SITE
    assert quadrotor.sensor("body_quat").objtype[0] == mujoco.mjtObj.mjOBJ_XBODY


def test_yaw_alternation_check_catches_a_wrong_spin() -> None:
    """Injected mistake: rotor2 spinning the same way as rotor1 (Menagerie #219)."""
    spec = mujoco.MjSpec.from_file(str(model_path("quadrotor")))
    gear = list(spec.actuator("motor2").gear)
    gear[5] = -gear[5]
    spec.actuator("motor2").gear = gear
    model = spec.compile()
    assert not yaw_signs_alternate(model)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("hover").id)
    mujoco.mj_forward(model, data)
    assert abs(data.qfrc_actuator[5]) > 1e-3, "a wrong spin must leave a yaw torque at hover"


def test_quadrotor_hover_keyframe(quadrotor: mujoco.MjModel) -> None:
    key = quadrotor.key("hover")
    thrust = key.ctrl[:4]
    weight = quadrotor.body_subtreemass[quadrotor.body("quadrotor").id] * np.linalg.norm(
        quadrotor.opt.gravity
    )
    np.testing.assert_allclose(thrust, hover_thrust(quadrotor), rtol=1e-9)
    np.testing.assert_allclose(thrust.sum(), weight, rtol=1e-9)
    yaw_torque = np.array([quadrotor.actuator(m).gear[5] for m in MOTORS]) * thrust
    assert np.all(np.abs(yaw_torque) > 0)
    assert abs(yaw_torque.sum()) < 1e-12
    np.testing.assert_allclose(key.qpos[:3], [0, 0, 1])

    data = mujoco.MjData(quadrotor)
    mujoco.mj_resetDataKeyframe(quadrotor, data, key.id)
    mujoco.mj_forward(quadrotor, data)
    # Thrusts, reaction torques and gravity balance: no net wrench on the free joint.
    np.testing.assert_allclose(data.qfrc_actuator[3:6], 0, atol=1e-12)
    np.testing.assert_allclose(data.qacc[:6], 0, atol=1e-9)
    drift, tilt = hover_drift(quadrotor, data)
    assert drift < 1e-3, f"hover drifted {drift:.2e} m in 2 s"
    assert tilt < 1e-3, f"hover tilted {tilt:.2e} rad in 2 s"
    # At rest in hover the accelerometer reads -g in the body frame (specific force up).
    mujoco.mj_forward(quadrotor, data)
    np.testing.assert_allclose(data.sensor("imu_accel").data, -quadrotor.opt.gravity, atol=1e-6)
    np.testing.assert_allclose(data.sensor("imu_gyro").data, 0, atol=1e-9)


def test_quadrotor_yaw_torque_direction(quadrotor: mujoco.MjModel) -> None:
    """Speeding up the clockwise rotors (positive reaction) yaws the body counter-clockwise."""
    data = mujoco.MjData(quadrotor)
    mujoco.mj_resetDataKeyframe(quadrotor, data, quadrotor.key("hover").id)
    t = hover_thrust(quadrotor)
    gear_yaw = np.array([quadrotor.actuator(m).gear[5] for m in MOTORS])
    delta = 0.2 * np.sign(gear_yaw)  # same total thrust
    data.ctrl[:4] = t + delta
    mujoco.mj_forward(quadrotor, data)
    expected_torque = gear_yaw @ (t + delta)
    assert expected_torque > 0
    np.testing.assert_allclose(data.qfrc_actuator[5], expected_torque, rtol=1e-9)
    assert data.qacc[5] > 0  # body-frame yaw acceleration, counter-clockwise from above


def test_quadrotor_camera_chain(quadrotor: mujoco.MjModel) -> None:
    body = quadrotor.body("quadrotor").id
    yaw = quadrotor.body("gimbal_yaw")
    pitch = quadrotor.body("gimbal_pitch")
    assert yaw.parentid[0] == body and pitch.parentid[0] == yaw.id
    for b in (yaw, pitch):
        angle = Rotation.from_quat(b.quat, scalar_first=True).magnitude()
        assert np.degrees(angle) > 5, f"{b.name}: body_quat is (near) identity"
        assert np.linalg.norm(b.pos) > 0.01, f"{b.name}: body_pos is (near) zero"
    assert quadrotor.jnt_type[quadrotor.joint("gimbal_yaw").id] == mujoco.mjtJoint.mjJNT_HINGE
    np.testing.assert_allclose(quadrotor.joint("gimbal_yaw").axis, [0, 0, 1])
    np.testing.assert_allclose(quadrotor.joint("gimbal_pitch").axis, [0, 1, 0])
    site = quadrotor.site("camera")
    camera = quadrotor.camera("camera")
    assert site.bodyid[0] == pitch.id and camera.bodyid[0] == pitch.id
    assert Rotation.from_quat(site.quat, scalar_first=True).magnitude() > 0.1
    for servo, joint in (
        ("gimbal_yaw_servo", "gimbal_yaw"),
        ("gimbal_pitch_servo", "gimbal_pitch"),
    ):
        actuator = quadrotor.actuator(servo)
        assert actuator.trnid[0] == quadrotor.joint(joint).id
        assert actuator.biastype[0] == mujoco.mjtBias.mjBIAS_AFFINE  # a position servo

    # The camera site and the MuJoCo camera share one frame, and the servos point it.
    data = mujoco.MjData(quadrotor)
    mujoco.mj_resetDataKeyframe(quadrotor, data, quadrotor.key("hover").id)
    data.ctrl[4:6] = [0.5, -0.6]
    for _ in range(500):
        mujoco.mj_step(quadrotor, data)
    mujoco.mj_forward(quadrotor, data)
    np.testing.assert_allclose(data.qpos[7:9], [0.5, -0.6], atol=2e-3)
    np.testing.assert_allclose(data.site_xpos[site.id], data.cam_xpos[camera.id], atol=1e-12)
    np.testing.assert_allclose(data.site_xmat[site.id], data.cam_xmat[camera.id], atol=1e-12)
    # The optical axis (camera -z) in world must follow R_world_body R_body_yaw Rz(yaw) ...
    R = Rotation.from_quat
    R_world_camera = (
        R(data.qpos[3:7], scalar_first=True)
        * R(yaw.quat, scalar_first=True)
        * Rotation.from_rotvec([0, 0, data.qpos[7]])
        * R(pitch.quat, scalar_first=True)
        * Rotation.from_rotvec([0, data.qpos[8], 0])
        * R(site.quat, scalar_first=True)
    )
    np.testing.assert_allclose(
        R_world_camera.as_matrix().ravel(), data.site_xmat[site.id], atol=1e-12
    )


def test_quadrotor_gyro_is_body_rate(quadrotor: mujoco.MjModel) -> None:
    data = run_random(quadrotor, seed=3, steps=300)
    mujoco.mj_forward(quadrotor, data)
    np.testing.assert_allclose(data.sensor("imu_gyro").data, data.qvel[3:6], atol=1e-12)
    np.testing.assert_allclose(data.sensor("body_quat").data, data.qpos[3:7], atol=1e-12)


# ----------------------------------------------------------------------------- gimbal


@pytest.fixture(scope="module")
def gimbal() -> mujoco.MjModel:
    return load("gimbal")


def gimbal_axes_world(model: mujoco.MjModel, keyframe: str) -> dict[str, np.ndarray]:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    mujoco.mj_forward(model, data)
    return {j: data.xaxis[model.joint(j).id].copy() for j in ("yaw", "pitch", "roll")}


def test_gimbal_structure(gimbal: mujoco.MjModel) -> None:
    chain = [
        ("outer", "yaw", [0, 0, 1]),
        ("middle", "pitch", [0, 1, 0]),
        ("inner", "roll", [1, 0, 0]),
    ]
    parent = 0
    for body, joint, axis in chain:
        b = gimbal.body(body)
        assert b.parentid[0] == parent
        j = gimbal.joint(joint)
        assert j.bodyid[0] == b.id and j.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(j.axis, axis)
        parent = b.id
    np.testing.assert_allclose(gimbal.opt.gravity, 0)
    for servo, joint in (("yaw_servo", "yaw"), ("pitch_servo", "pitch"), ("roll_servo", "roll")):
        assert gimbal.actuator(servo).trnid[0] == gimbal.joint(joint).id
    np.testing.assert_allclose(gimbal.key("locked").qpos, [0, np.pi / 2, 0])


def test_gimbal_lock_axes(gimbal: mujoco.MjModel) -> None:
    level = gimbal_axes_world(gimbal, "level")
    locked = gimbal_axes_world(gimbal, "locked")
    assert abs(level["roll"] @ level["yaw"]) < 1e-12
    assert abs(abs(locked["roll"] @ locked["yaw"]) - 1) < 1e-12
    # The three joint axes span 3-D at level and only a plane at lock.
    assert abs(np.linalg.det(np.stack(list(level.values())))) == pytest.approx(1, abs=1e-12)
    assert abs(np.linalg.det(np.stack(list(locked.values())))) < 1e-12
    tilted = gimbal_axes_world(gimbal, "tilted")
    assert abs(np.linalg.det(np.stack(list(tilted.values())))) > 0.5


def test_gimbal_angles_are_zyx_intrinsic_euler(gimbal: mujoco.MjModel) -> None:
    data = mujoco.MjData(gimbal)
    rng = np.random.default_rng(7)
    inner = gimbal.body("inner").id
    for angles in rng.uniform(-np.pi, np.pi, (20, 3)):
        data.qpos[:] = angles
        mujoco.mj_kinematics(gimbal, data)
        # SciPy's UPPERCASE is intrinsic: R = Rz(yaw) Ry(pitch) Rx(roll).
        R_base_inner = Rotation.from_euler("ZYX", angles).as_matrix()
        np.testing.assert_allclose(data.xmat[inner].reshape(3, 3), R_base_inner, atol=1e-12)
        # ... and not the extrinsic reading of the same letters.
        R_wrong = Rotation.from_euler("zyx", angles).as_matrix()
        assert not np.allclose(data.xmat[inner].reshape(3, 3), R_wrong, atol=1e-6)


def test_euler_check_catches_a_wrong_joint_order() -> None:
    """Injected mistake: pitch and roll hinges swapped (a ZXY gimbal)."""
    spec = mujoco.MjSpec.from_file(str(model_path("gimbal")))
    spec.joint("pitch").axis = [1, 0, 0]
    spec.joint("roll").axis = [0, 1, 0]
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = [0.3, 0.5, -0.7]
    mujoco.mj_kinematics(model, data)
    R_zyx = Rotation.from_euler("ZYX", data.qpos).as_matrix()
    assert not np.allclose(data.xmat[model.body("inner").id].reshape(3, 3), R_zyx, atol=1e-3)


@pytest.mark.parametrize("keyframe", ["level", "locked", "tilted"])
def test_gimbal_holds_pose(gimbal: mujoco.MjModel, keyframe: str) -> None:
    data = mujoco.MjData(gimbal)
    mujoco.mj_resetDataKeyframe(gimbal, data, gimbal.key(keyframe).id)
    for _ in range(1000):
        mujoco.mj_step(gimbal, data)
    assert_state_ok(data, f"gimbal {keyframe}")
    np.testing.assert_allclose(data.qpos, gimbal.key(keyframe).qpos, atol=1e-9)


def test_gimbal_servos_track(gimbal: mujoco.MjModel) -> None:
    data = mujoco.MjData(gimbal)
    target = np.array([1.0, -0.7, 2.0])
    data.ctrl[:] = target
    for _ in range(1500):  # 3 s
        mujoco.mj_step(gimbal, data)
    np.testing.assert_allclose(data.qpos, target, atol=1e-3)
