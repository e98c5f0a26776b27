"""Lab 08, wrong: written for scalar-LAST (x, y, z, w) quaternions throughout (as SciPy or
ROS would), consistently and otherwise right - but the lab's quaternions are (w, x, y, z)."""

import numpy as np


def _mul(p, q):
    """Hamilton product p ⊗ q of (x, y, z, w) quaternions."""
    x1, y1, z1, w1 = p
    x2, y2, z2, w2 = q
    return np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                     w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])


def _exp_pure(v):
    """exp([v, 0]) in (x, y, z, w) order."""
    v = np.asarray(v, dtype=float)
    a = np.linalg.norm(v)
    if a < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.r_[np.sin(a) / a * v, np.cos(a)]


def quat_derivative(q, omega_body):
    return 0.5 * _mul(np.asarray(q, dtype=float), np.r_[omega_body, 0.0])


def integrate_step(q, omega_body, dt):
    r = _mul(np.asarray(q, dtype=float), _exp_pure(0.5 * np.asarray(omega_body) * dt))
    return r / np.linalg.norm(r)


def integrate_trajectory(q0, omegas_body, dt):
    qs = [np.asarray(q0, dtype=float)]
    for w in omegas_body:
        qs.append(integrate_step(qs[-1], w, dt))
    return np.array(qs)
