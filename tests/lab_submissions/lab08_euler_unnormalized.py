"""Lab 08, wrong: a first-order (Euler) update q + dt q_dot that is never normalized: the
norm grows by √(1 + (|ω| dt / 2)²) every step."""

import numpy as np


def _mul(p, q):
    """Hamilton product p ⊗ q of (w, x, y, z) quaternions."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


def quat_derivative(q, omega_body):
    return 0.5 * _mul(np.asarray(q, dtype=float), np.r_[0.0, omega_body])


def integrate_step(q, omega_body, dt):
    return np.asarray(q, dtype=float) + dt * quat_derivative(q, omega_body)


def integrate_trajectory(q0, omegas_body, dt):
    qs = [np.asarray(q0, dtype=float)]
    for w in omegas_body:
        qs.append(integrate_step(qs[-1], w, dt))
    return np.array(qs)
