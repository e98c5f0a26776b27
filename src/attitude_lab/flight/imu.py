"""IMU model: the model's gyro and accelerometer with seeded white noise and constant bias.

MuJoCo's ``gyro`` and ``accelerometer`` sensors measure in the frame of their SITE. The IMU
rotates both into the vehicle's body frame with ``R_body_imu`` (from the site's pose, composed
with the project's transforms), then adds bias and noise::

    gyro_body  = R_body_imu @ gyro_imu  + b_g + σ_g n_k
    accel_body = R_body_imu @ accel_imu + b_a + σ_a m_k       (n_k, m_k ~ N(0, I) per step)

``accelerometer`` is the specific force ``Rᵀ (a − g)``: at rest it reads +|g| along the body's
"up". Noise is per-sample standard deviation (rad/s and m/s² at the simulation step, not a
density); the whole noise sequence is drawn once from ``numpy.random.default_rng(seed)``, so a
run is reproducible and the same seed gives the same noise whatever the controller does.

Timing: the harness calls the policy after ``mj_step1``: position- and velocity-stage sensors
(``gyro``) are current, the acceleration-stage ``accelerometer`` still holds the value computed
at the end of the previous step (from the previous state and control; all zeros before the
first step). The IMU passes that one-step-old reading on unchanged; the estimators treat it as
an ordinary measurement delay (2 ms at the default timestep) and ignore an all-zero reading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import attitude_lab as al
from attitude_lab.errors import ModelError, UsageError
from attitude_lab.flight.mixer import free_root_body, transforms_root_body
from attitude_lab.sim.capture import ModelInfo


@dataclass(frozen=True)
class ImuSpec:
    """Noise and bias of the IMU.

    Attributes
    ----------
    gyro_noise : float
        Standard deviation of the gyro's white noise per sample, rad/s.
    accel_noise : float
        Standard deviation of the accelerometer's white noise per sample, m/s².
    gyro_bias : (3,) array
        Constant gyro bias in the body frame, rad/s.
    accel_bias : (3,) array
        Constant accelerometer bias in the body frame, m/s².
    """

    gyro_noise: float = 0.0
    accel_noise: float = 0.0
    gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def noiseless(self) -> bool:
        return (self.gyro_noise == 0 and self.accel_noise == 0
                and not any(self.gyro_bias) and not any(self.accel_bias))


def bias_vector(value: float | list[float] | tuple[float, ...] | None, *, what: str,
                rng: np.random.Generator) -> tuple[float, float, float]:
    """A bias given as one magnitude (random direction from ``rng``) or three components.

    Raises
    ------
    UsageError
        For a negative magnitude, a wrong number of components or a non-finite value.
    """
    if value is None:
        return (0.0, 0.0, 0.0)
    vals = [float(v) for v in (value if isinstance(value, list | tuple) else [value])]
    if not all(np.isfinite(vals)):
        raise UsageError(f"{what} must be finite, got {vals}")
    if len(vals) == 3:
        return (vals[0], vals[1], vals[2])
    if len(vals) != 1:
        raise UsageError(f"{what} takes 1 value (a magnitude, random direction) or 3 (x y z "
                         f"in the body frame), got {len(vals)}")
    if vals[0] < 0:
        raise UsageError(f"{what} magnitude must be >= 0, got {vals[0]}")
    if vals[0] == 0:
        return (0.0, 0.0, 0.0)
    d = rng.standard_normal(3)
    d /= np.linalg.norm(d)
    b = vals[0] * d
    return (float(b[0]), float(b[1]), float(b[2]))


@dataclass(frozen=True)
class ImuLayout:
    """Where the IMU's sensors are in ``sensordata`` and how the site sits in the body.

    Attributes
    ----------
    gyro_adr, accel_adr : int
        Start of the 3 gyro / accelerometer values in ``sensordata``.
    site : int
        The IMU site's id.
    R_body_imu : (3, 3) array
        Orientation of the IMU site in the root body frame (columns: site axes in body
        coordinates).
    p_body_imu : (3,) array
        Position of the IMU site in the root body frame, metres.
    """

    gyro_adr: int
    accel_adr: int
    site: int
    R_body_imu: np.ndarray
    p_body_imu: np.ndarray


def imu_layout(info: ModelInfo, *, gyro: str = "imu_gyro", accel: str = "imu_accel",
               site: str = "imu") -> ImuLayout:
    """Find the gyro/accelerometer sensors and the IMU site's pose in the body frame.

    Raises
    ------
    ModelError
        If a sensor or the site is missing or of the wrong type.
    """
    def sensor(name: str, kind: str) -> int:
        if name not in info.sensor_names:
            have = [n for n, t in zip(info.sensor_names, info.sensor_types, strict=True)
                    if t == kind]
            raise ModelError(f"model {info.name!r} has no sensor {name!r} (a {kind}); "
                             f"{kind} sensors: {', '.join(have) or 'none'}")
        i = info.sensor_names.index(name)
        if info.sensor_types[i] != kind or int(info.sensor_dim[i]) != 3:
            raise ModelError(f"sensor {name!r} of {info.name!r} is a {info.sensor_types[i]} "
                             f"of dimension {int(info.sensor_dim[i])}, expected a 3-D {kind}")
        return int(info.sensor_adr[i])

    g = sensor(gyro, "gyro")
    a = sensor(accel, "accelerometer")
    if site not in info.site_names:
        raise ModelError(f"model {info.name!r} has no site {site!r} for the IMU")
    s = info.site_names.index(site)
    root = free_root_body(info)
    T_root = transforms_root_body(info, root)
    b = int(info.site_bodyid[s])
    if b not in T_root:
        raise ModelError(f"IMU site {site!r} is not on the vehicle body {info.body_names[root]!r}"
                         " or its children")
    T_body_imu = T_root[b] @ al.transform_from_quat(info.site_quat[s], info.site_pos[s])
    return ImuLayout(gyro_adr=g, accel_adr=a, site=s, R_body_imu=T_body_imu[:3, :3].copy(),
                     p_body_imu=T_body_imu[:3, 3].copy())


class Imu:
    """Reads the IMU from ``sensordata`` and corrupts it (see module docstring).

    Parameters
    ----------
    layout : ImuLayout
    spec : ImuSpec
    n_steps : int
        Number of steps to pre-draw noise for (extended on demand, same stream).
    seed : int
        Seed of the noise generator.
    """

    def __init__(self, layout: ImuLayout, spec: ImuSpec, n_steps: int, seed: int) -> None:
        if spec.gyro_noise < 0 or spec.accel_noise < 0:
            raise UsageError("IMU noise standard deviations must be >= 0, got "
                             f"gyro {spec.gyro_noise}, accel {spec.accel_noise}")
        self.layout = layout
        self.spec = spec
        self.seed = int(seed)
        self._identity = bool(np.array_equal(layout.R_body_imu, np.eye(3)))
        self._q_body_imu = al.quat_from_matrix(layout.R_body_imu)   # rotates imu -> body
        self._rotate = al.quat_rotate
        self._ga = layout.gyro_adr
        self._aa = layout.accel_adr
        self._bg = tuple(float(x) for x in spec.gyro_bias)
        self._ba = tuple(float(x) for x in spec.accel_bias)
        self._rng = np.random.default_rng(self.seed)
        self._noise: list[list[float]] = []
        self._draw(max(int(n_steps), 1))

    def _draw(self, n: int) -> None:
        # one (n, 6) block per call: columns 0:3 gyro, 3:6 accel; appended in order so the
        # stream does not depend on how often it is extended
        z = self._rng.standard_normal((n, 6))
        z[:, :3] *= self.spec.gyro_noise
        z[:, 3:] *= self.spec.accel_noise
        self._noise.extend(z.tolist())

    def read(self, step: int, sensordata: np.ndarray
             ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``(gyro_body, accel_body)`` for simulation step ``step`` (rad/s, m/s², body frame)."""
        g = sensordata[self._ga:self._ga + 3].tolist()
        a = sensordata[self._aa:self._aa + 3].tolist()
        if not self._identity:
            g = self._rotate(self._q_body_imu, g).tolist()
            a = self._rotate(self._q_body_imu, a).tolist()
        while step >= len(self._noise):
            self._draw(len(self._noise))
        n = self._noise[step]
        bg, ba = self._bg, self._ba
        stale = a[0] == 0.0 and a[1] == 0.0 and a[2] == 0.0  # before the first mj_step2
        gyro = (g[0] + bg[0] + n[0], g[1] + bg[1] + n[1], g[2] + bg[2] + n[2])
        if stale:
            return gyro, (0.0, 0.0, 0.0)
        return gyro, (a[0] + ba[0] + n[3], a[1] + ba[1] + n[4], a[2] + ba[2] + n[5])
