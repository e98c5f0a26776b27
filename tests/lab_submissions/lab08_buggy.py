"""Lab 08 with typical mistakes: ω treated as world-frame in the step; a first-order
(Euler) update in the trajectory."""

import numpy as np


def _mul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _exp(v):
    th = np.linalg.norm(v)
    if th < 1e-15:
        return np.array([1.0, 0, 0, 0])
    return np.r_[np.cos(th), v / th * np.sin(th)]


def quat_derivative(q, omega_body):
    return 0.5 * _mul(q, np.r_[0.0, omega_body])


def integrate_step(q, omega_body, dt):
    return _mul(_exp(0.5 * np.asarray(omega_body) * dt), q)  # world-frame update


def integrate_trajectory(q0, omegas_body, dt):
    qs = [np.asarray(q0, dtype=float)]
    for w in omegas_body:
        q = qs[-1] + dt * quat_derivative(qs[-1], w)  # first order
        qs.append(q / np.linalg.norm(q))
    return np.array(qs)
