"""Reference solution of lab 08 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al


def quat_derivative(q, omega_body):
    return 0.5 * al.quat_multiply(q, np.r_[0.0, omega_body])


def integrate_step(q, omega_body, dt):
    return al.quat_integrate(q, omega_body, dt)


def integrate_trajectory(q0, omegas_body, dt):
    qs = np.empty((len(omegas_body) + 1, 4))
    qs[0] = q0
    for k, w in enumerate(omegas_body):
        qs[k + 1] = al.quat_integrate(qs[k], w, dt)
    return qs
