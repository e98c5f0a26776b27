"""Lab 09, right, in unusual but valid styles (full marks): the product as the matrix Q(p)
of eqs. (12-14), the sign by np.copysign, plain lists in and out."""

import numpy as np


def _Q(p):
    w, x, y, z = p
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def attitude_error(q_world_body, q_world_desired):
    qd = list(q_world_desired)
    q_e = _Q([qd[0], -qd[1], -qd[2], -qd[3]]) @ np.asarray(q_world_body, dtype=float)
    return list(np.copysign(2.0, q_e[0]) * q_e[1:]) if q_e[0] != 0 else list(2.0 * q_e[1:])


def attitude_torque(q_world_body, omega_body, q_world_desired, kp, kd, inertia_body):
    J = np.asarray(inertia_body, dtype=float)
    w = np.asarray(omega_body, dtype=float)
    e = np.asarray(attitude_error(q_world_body, q_world_desired))
    tau = J @ (-np.asarray(kp) * e - np.asarray(kd) * w) + np.cross(w, J @ w)
    return [float(x) for x in tau]
