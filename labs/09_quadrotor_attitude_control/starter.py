"""Lab 09 - Quadrotor attitude control with quaternions.

Implement both functions with NumPy only. Grade with ``attitude-lab grade 09 starter.py``:
besides comparing your numbers with the project's controller, the grader FLIES the MuJoCo
quadrotor with your ``attitude_torque`` (every 2 ms) from large tilts and upside down.

Conventions (docs/conventions.md): quaternions (w, x, y, z), Hamilton product;
``q_world_body`` maps body to world coordinates (MuJoCo's free-joint qpos[3:7]);
``omega_body`` is the body-frame angular velocity (qvel[3:6]), rad/s; torques are body-frame,
N·m, about the centre of mass.
"""

import numpy as np


def attitude_error(q_world_body, q_world_desired):
    """Body-frame attitude error vector.

    Let ``q_e = q_world_desired* ⊗ q_world_body`` (the body's orientation seen from the
    desired frame). q and -q are the same attitude: if ``q_e`` has w < 0, negate it, so the
    error always describes the SHORTER rotation. Return ``e = 2 (q_e.x, q_e.y, q_e.z)``,
    which is θ n for small angles θ about axis n.

    Parameters
    ----------
    q_world_body, q_world_desired : (4,) arrays
        Unit quaternions (w, x, y, z).

    Returns
    -------
    e : (3,) array
    """
    raise NotImplementedError


def attitude_torque(q_world_body, omega_body, q_world_desired, kp, kd, inertia_body):
    """PD attitude control torque (hold a fixed attitude).

    ``τ = J (-kp ∘ e - kd ∘ ω) + ω × (J ω)`` with ``e = attitude_error(q, q_desired)``,
    ``∘`` the element-wise product and ``J`` the inertia matrix.

    Parameters
    ----------
    q_world_body : (4,) array
    omega_body : (3,) array
    q_world_desired : (4,) array
    kp, kd : (3,) arrays
        Gains per body axis (1/s² and 1/s).
    inertia_body : (3, 3) array
        kg·m², body frame, about the centre of mass.

    Returns
    -------
    tau_body : (3,) array
    """
    raise NotImplementedError
