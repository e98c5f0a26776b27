"""Reference solution of lab 06 built from the attitude_lab library (full marks)."""

import numpy as np

import attitude_lab as al


def quat_from_axis_angle(axis, angle):
    return al.quat_from_axis_angle(np.asarray(axis) / np.linalg.norm(axis), angle)


def axis_angle_from_quat(q):
    axis, angle = al.axis_angle_from_quat(q)
    return axis, float(angle)


def quat_exp(rotvec):
    return al.quat_exp(rotvec)


def quat_log(q):
    return al.quat_log(q)


def slerp(p, q, t):
    return al.quat_slerp(p, q, t)
