"""Lab 08, wrong: steps with |ω| dt below 1e-6 are skipped (q returned unchanged), a sloppy
guard against dividing by |ω| = 0. Random and MuJoCo steps are never that small."""

import numpy as np


def _mul(p, q):
    """Hamilton product p ⊗ q of (w, x, y, z) quaternions."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


def _exp_pure(v):
    """exp([0, v]) = [cos|v|, v/|v| sin|v|] (a rotation by 2|v| about v)."""
    v = np.asarray(v, dtype=float)
    a = np.linalg.norm(v)
    if a < 1e-8:
        return np.concatenate([[np.cos(a)], (1.0 - a * a / 6.0) * v])  # sin(a)/a ~ 1 - a²/6
    return np.concatenate([[np.cos(a)], np.sin(a) / a * v])


def quat_derivative(q, omega_body):
    return 0.5 * _mul(np.asarray(q, dtype=float),
                      np.concatenate([[0.0], np.asarray(omega_body, dtype=float)]))


def integrate_step(q, omega_body, dt):
    if np.linalg.norm(omega_body) * dt < 1e-6:
        return np.asarray(q, dtype=float) / np.linalg.norm(q)
    q_next = _mul(np.asarray(q, dtype=float), _exp_pure(0.5 * np.asarray(omega_body) * dt))
    return q_next / np.linalg.norm(q_next)


def integrate_trajectory(q0, omegas_body, dt):
    omegas_body = np.asarray(omegas_body, dtype=float)
    qs = np.empty((len(omegas_body) + 1, 4))
    qs[0] = q0
    for k, w in enumerate(omegas_body):
        qs[k + 1] = integrate_step(qs[k], w, dt)
    return qs
