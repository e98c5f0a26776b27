"""Lab 09, wrong: the shortest-path sign taken on the INPUTS (q and q_d each made w >= 0)
instead of on the error quaternion q_e = q_d* ⊗ q. For a level set-point that is the same
thing, so the closed loop flies; for two attitudes with w >= 0 whose dot product is < 0
(headings +179.5° and -179.5°, or random pairs, sometimes) the error is the long way."""

import numpy as np


def _mul(p, q):
    """Hamilton product p ⊗ q of (w, x, y, z) quaternions."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


def _canonical(q):
    q = np.asarray(q, dtype=float)
    return -q if q[0] < 0 else q


def attitude_error(q_world_body, q_world_desired):
    q = _canonical(q_world_body)
    qd = _canonical(q_world_desired)
    q_e = _mul(np.array([qd[0], -qd[1], -qd[2], -qd[3]]), q)
    return 2.0 * q_e[1:]


def attitude_torque(q_world_body, omega_body, q_world_desired, kp, kd, inertia_body):
    J = np.asarray(inertia_body, dtype=float)
    w = np.asarray(omega_body, dtype=float)
    u = -np.asarray(kp) * attitude_error(q_world_body, q_world_desired) - np.asarray(kd) * w
    return J @ u + np.cross(w, J @ w)
