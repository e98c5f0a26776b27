"""Lab 10 with typical mistakes: gravity instead of specific force; correction applied in
the body frame."""

import numpy as np

import attitude_lab as al

E_Z = np.array([0.0, 0.0, 1.0])


def expected_accel(q_world_body, g):
    return al.quat_rotate_inverse(q_world_body, [0.0, 0.0, -g])  # gravity, not specific force


def tilt_from_accel(accel_body):
    a = np.asarray(accel_body, dtype=float)
    return float(np.arctan2(a[1], a[2])), float(np.arctan2(-a[0], np.hypot(a[1], a[2])))


def complementary_update(q, gyro_body, accel_body, dt, tau):
    q_pred = al.quat_integrate(q, gyro_body, dt)
    a = np.asarray(accel_body, dtype=float)
    u = al.quat_rotate(q_pred, a / np.linalg.norm(a))
    axis = np.cross(u, E_Z)
    s = np.linalg.norm(axis)
    if s < 1e-12:
        return q_pred
    angle = np.arctan2(s, u @ E_Z)
    return al.quat_multiply(q_pred, al.quat_exp(axis / s * angle * dt / tau))  # body frame


def estimate_attitude(q0, gyros_body, accels_body, dt, tau):
    qs = [np.asarray(q0, dtype=float)]
    for w, a in zip(gyros_body, accels_body, strict=True):
        qs.append(complementary_update(qs[-1], w, a, dt, tau))
    return np.array(qs)
