"""Reference solution of lab 05 built from the attitude_lab library (full marks)."""

import attitude_lab as al


def rotate_vector(q, v):
    return al.quat_rotate(q, v)


def body_to_world(q_world_body, r_body):
    return al.quat_rotate(q_world_body, r_body)


def world_to_body(q_world_body, v_world):
    return al.quat_rotate_inverse(q_world_body, v_world)


def compose_body_axes(qs):
    out = al.quat_identity()
    for q in qs:
        out = al.quat_multiply(out, q)
    return out


def compose_fixed_axes(qs):
    out = al.quat_identity()
    for q in qs:
        out = al.quat_multiply(q, out)
    return out


def relative_quat(q_world_a, q_world_b):
    return al.quat_multiply(al.quat_conjugate(q_world_a), q_world_b)
