"""Lab 08 with the missing ½: q_dot = q ⊗ ω and the step rotates by |ω| dt twice over."""

import numpy as np


def _mul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _exp(rotvec):
    th = np.linalg.norm(rotvec)
    if th < 1e-15:
        return np.array([1.0, 0, 0, 0])
    return np.r_[np.cos(th / 2), rotvec / th * np.sin(th / 2)]


def quat_derivative(q, omega_body):
    return _mul(q, np.r_[0.0, omega_body])  # missing 1/2


def integrate_step(q, omega_body, dt):
    return _mul(q, _exp(2 * np.asarray(omega_body) * dt))  # exp(w dt) instead of exp(w dt/2)


def integrate_trajectory(q0, omegas_body, dt):
    qs = [np.asarray(q0, dtype=float)]
    for w in omegas_body:
        qs.append(_mul(qs[-1], _exp(np.asarray(w) * dt)))
    return np.array(qs)
