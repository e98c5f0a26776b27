"""Lab 09 with typical mistakes: no shortest-path sign; no gyroscopic term."""

import numpy as np


def _mul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def attitude_error(q_world_body, q_world_desired):
    qd = np.asarray(q_world_desired)
    e = _mul(np.r_[qd[0], -qd[1:]], q_world_body)
    return 2.0 * e[1:]  # no sign flip


def attitude_torque(q_world_body, omega_body, q_world_desired, kp, kd, inertia_body):
    qd = np.asarray(q_world_desired)
    e = _mul(np.r_[qd[0], -qd[1:]], q_world_body)
    if e[0] < 0:
        e = -e
    return np.asarray(inertia_body) @ (-np.asarray(kp) * 2 * e[1:]
                                       - np.asarray(kd) * np.asarray(omega_body))
