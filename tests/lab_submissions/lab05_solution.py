"""Lab 05 as a careful student writes it: NumPy only, from eqs. (18)-(21) and MuJoCo.
Quaternions are (w, x, y, z), Hamilton product."""

import numpy as np


def _mul(p, q):
    # Hamilton product (eq. 12): (p0 q0 - p·q, p0 q + q0 p + p × q)
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    return np.concatenate([[p[0] * q[0] - np.dot(p[1:], q[1:])],
                           p[0] * q[1:] + q[0] * p[1:] + np.cross(p[1:], q[1:])])


def _conj(q):
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[:1], -q[1:]])


def rotate_vector(q, v):
    # eq. (18): [0, v'] = q ⊗ [0, v] ⊗ q⁻¹, and q⁻¹ = q* for a unit quaternion
    return _mul(_mul(q, np.concatenate([[0.0], v])), _conj(q))[1:]


def body_to_world(q_world_body, r_body):
    # Erratum: eq. (19) as printed, q⁻¹ ⊗ [0, r] ⊗ q, is the opposite map when q is the
    # body's orientation as in eq. (18) (MuJoCo's xquat): it takes WORLD coordinates to
    # BODY coordinates. MuJoCo's site_xpos - xpos is q ⊗ [0, r_body] ⊗ q⁻¹ (eq. 18).
    return rotate_vector(q_world_body, r_body)


def world_to_body(q_world_body, v_world):
    # the inverse rotation: q* ⊗ [0, v] ⊗ q (what eq. (19) as printed computes)
    return rotate_vector(_conj(q_world_body), v_world)


def compose_body_axes(qs):
    # about rotating axes: q = q1 ⊗ q2 ⊗ ... ⊗ qn (like R = R1 R2 ... Rn, eq. 6)
    out = np.array([1.0, 0.0, 0.0, 0.0])
    for q in qs:
        out = _mul(out, q)
    return out


def compose_fixed_axes(qs):
    # about fixed axes: q = qn ⊗ ... ⊗ q2 ⊗ q1 (eq. 20)
    out = np.array([1.0, 0.0, 0.0, 0.0])
    for q in qs:
        out = _mul(q, out)
    return out


def relative_quat(q_world_a, q_world_b):
    # q_a_b = q_a_world ⊗ q_world_b = q_world_a* ⊗ q_world_b (eq. 21 for the conjugate)
    return _mul(_conj(q_world_a), q_world_b)
