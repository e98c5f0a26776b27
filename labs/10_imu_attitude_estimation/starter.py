"""Lab 10 - IMU attitude estimation: accelerometer tilt and a complementary filter.

Implement every function with NumPy only. Grade with ``attitude-lab grade 10 starter.py``.

Conventions (docs/conventions.md): quaternions (w, x, y, z), Hamilton product;
``q_world_body`` maps body to world coordinates; world z is UP; gravity is (0, 0, -g).
The gyro measures the BODY-frame angular velocity (rad/s); the accelerometer measures the
specific force ``Rᵀ (a - g_vec)`` in body coordinates (m/s²) - at rest that is the body-frame
coordinates of (0, 0, +g): the accelerometer "feels" the support pushing up.
"""

import numpy as np


def expected_accel(q_world_body, g):
    """Accelerometer reading of a vehicle at rest.

    Parameters
    ----------
    q_world_body : (4,) array
    g : float
        Gravity magnitude, m/s² (9.81 on Earth; the grader also asks about other planets).

    Returns
    -------
    (3,) array
        Body-frame specific force, m/s².
    """
    raise NotImplementedError


def tilt_from_accel(accel_body):
    """Roll and pitch of a vehicle at rest from its accelerometer.

    Parameters
    ----------
    accel_body : (3,) array
        Accelerometer reading (any non-zero scale).

    Returns
    -------
    (roll, pitch) : tuple of floats
        The ZYX roll φ in (-π, π] and pitch θ in [-π/2, π/2] (lab 03), radians. Yaw cannot
        be seen by an accelerometer.
    """
    raise NotImplementedError


def complementary_update(q, gyro_body, accel_body, dt, tau):
    """One step of a complementary filter.

    Notation - one exponential only. For a 3-vector ``v`` (a rotation vector, lab 06),
    ``Exp(v) = [cos(|v|/2), (v/|v|) sin(|v|/2)]`` is the unit quaternion of the rotation by
    the angle ``|v|`` about ``v`` (``Exp(0) = [1, 0, 0, 0]``). It is lab 06's
    ``quat_exp(v)``, and it equals the quaternion exponential of the PURE quaternion
    ``[0, v/2]`` used in lab 08: ``Exp(v) = exp([0, v/2])`` - the ½ is inside ``Exp``. It is
    not ``np.exp`` (which acts on each number separately).

    1. Predict with the gyro (exact, as in lab 08): ``q⁻ = q ⊗ Exp(ω dt)`` (in lab 08's
       notation ``q ⊗ exp([0, ω dt / 2])``): a rotation by ``|ω| dt`` in the body frame.
    2. Measured "up" in world coordinates: ``u = R(q⁻) â`` with ``â = a / |a|``; if the
       estimate were right it would be ``e_z = (0, 0, 1)``.
    3. The shortest rotation taking ``u`` to ``e_z`` has axis ``n = (u × e_z) / |u × e_z|``
       and angle ``θ = atan2(|u × e_z|, u · e_z)``, a WORLD-frame rotation. Apply the
       fraction ``dt / tau`` of it: ``q = Exp(n θ dt / tau) ⊗ q⁻`` (a rotation by the
       angle ``θ dt / tau`` about ``n``), then normalize. If ``u × e_z`` is zero, return
       ``q⁻``.

    Parameters
    ----------
    q : (4,) array
        Estimate of q_world_body before the step.
    gyro_body : (3,) array
        rad/s.
    accel_body : (3,) array
        m/s².
    dt : float
        s.
    tau : float
        Time constant of the correction, s.

    Returns
    -------
    (4,) array
        Unit quaternion.
    """
    raise NotImplementedError


def estimate_attitude(q0, gyros_body, accels_body, dt, tau):
    """Run the filter over a log: ``qs[k + 1] = complementary_update(qs[k], gyros[k], ...)``.

    Parameters
    ----------
    q0 : (4,) array
        Initial estimate.
    gyros_body, accels_body : (n, 3) arrays
    dt, tau : float

    Returns
    -------
    qs : (n + 1, 4) array
    """
    raise NotImplementedError
