"""Lab 08 - Quaternion kinematics: integrate a free body's angular velocity and match MuJoCo
step by step.

Implement every function with NumPy only. Grade with ``attitude-lab grade 08 starter.py``.

Conventions (docs/conventions.md): quaternions are (4,) arrays (w, x, y, z), Hamilton
product. ``q`` is ``q_world_body`` (MuJoCo's free-joint qpos[3:7]); ``omega_body`` is the
angular velocity in BODY coordinates, rad/s (MuJoCo's free-joint qvel[3:6]); dt in seconds.
"""

import numpy as np


def quat_derivative(q, omega_body):
    """Time derivative of the orientation quaternion.

    Parameters
    ----------
    q : (4,) array
        q_world_body, unit.
    omega_body : (3,) array
        Body-frame angular velocity, rad/s.

    Returns
    -------
    q_dot : (4,) array
        dq/dt, 1/s.
    """
    raise NotImplementedError


def integrate_step(q, omega_body, dt):
    """Advance the orientation by one step of constant body-frame angular velocity.

    Use the EXACT update for constant ω over the step (the quaternion exponential), not a
    first-order one; this is what MuJoCo does (mju_quatIntegrate).

    Parameters
    ----------
    q : (4,) array
        q_world_body at the start of the step: unit, up to the drift rounding leaves after
        many steps (its norm may be off 1 by up to 1e-6).
    omega_body : (3,) array
        Body-frame angular velocity during the step, rad/s.
    dt : float
        Step length, s.

    Returns
    -------
    q_next : (4,) array
        Unit quaternion: normalize after the step (as mju_quatIntegrate does), so that
        rounding never accumulates.
    """
    raise NotImplementedError


def integrate_trajectory(q0, omegas_body, dt):
    """Integrate a whole run: the orientation after every step.

    Parameters
    ----------
    q0 : (4,) array
        Initial q_world_body.
    omegas_body : (n, 3) array
        ``omegas_body[k]`` is the body-frame angular velocity MuJoCo used to update the
        orientation in step k (MuJoCo integrates positions with the velocity after the
        step, so this is qvel[3:6] read after step k).
    dt : float
        Timestep, s.

    Returns
    -------
    qs : (n + 1, 4) array
        ``qs[0] = q0`` and ``qs[k + 1]`` the orientation after step k.
    """
    raise NotImplementedError
