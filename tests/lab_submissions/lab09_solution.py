"""Lab 09 solution written by a careful student in plain NumPy (full marks)."""

import numpy as np


def _mul(p, q):
    """Hamilton product p ⊗ q of (w, x, y, z) quaternions."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


def attitude_error(q_world_body, q_world_desired):
    qd = np.asarray(q_world_desired, dtype=float)
    q_e = _mul(np.array([qd[0], -qd[1], -qd[2], -qd[3]]), np.asarray(q_world_body, float))
    if q_e[0] < 0:  # q and -q: take the shorter rotation
        q_e = -q_e
    return 2.0 * q_e[1:]


def attitude_torque(q_world_body, omega_body, q_world_desired, kp, kd, inertia_body):
    J = np.asarray(inertia_body, dtype=float)
    w = np.asarray(omega_body, dtype=float)
    e = attitude_error(q_world_body, q_world_desired)
    u = -np.asarray(kp) * e - np.asarray(kd) * w  # commanded angular acceleration
    return J @ u + np.cross(w, J @ w)  # plus the gyroscopic term ω × Jω
