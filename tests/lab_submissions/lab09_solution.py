"""Reference solution of lab 09 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al


def attitude_error(q_world_body, q_world_desired):
    e = al.quat_multiply(al.quat_conjugate(q_world_desired), q_world_body)
    e = al.quat_canonical(e)
    return 2.0 * e[1:]


def attitude_torque(q_world_body, omega_body, q_world_desired, kp, kd, inertia_body):
    J = np.asarray(inertia_body)
    w = np.asarray(omega_body)
    u = -np.asarray(kp) * attitude_error(q_world_body, q_world_desired) - np.asarray(kd) * w
    return J @ u + np.cross(w, J @ w)
