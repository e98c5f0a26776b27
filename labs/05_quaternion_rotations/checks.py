"""Lab 05 checks: rotating vectors and changing basis with quaternions, successive rotations
(eqs. 18-21) - including the eq. (19) erratum, found by comparing with MuJoCo.

World coordinates of body-fixed points are MuJoCo's ``site_xpos - xpos`` on the tumbling
``free_body``; the gimbal rings give successive rotations about rotating axes; MuJoCo's
``mju_rotVecQuat`` and ``mju_euler2Quat`` (uppercase = fixed axes) give the rest.
"""

from __future__ import annotations

import numpy as np

import attitude_lab as al
from attitude_lab.grading.build import cases, quat_of_quat, quats_from_outputs, random_quats, rows
from attitude_lab.grading.checks import Check, Ghost, Mistake
from attitude_lab.sim import samples

TITLE = "Rotating vectors and changing basis with quaternions; successive rotations"
FUNCTIONS = ["rotate_vector", "body_to_world", "world_to_body", "compose_body_axes",
             "compose_fixed_axes", "relative_quat"]

_AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


def _chain(qs: list[np.ndarray]) -> np.ndarray:
    out = al.quat_identity()
    for q in qs:
        out = al.quat_multiply(out, q)
    return out


def build_checks(rng: np.random.Generator) -> list[Check]:
    checks = []
    q = random_quats(rng, 20)
    q[:3] = samples.random_quats(rng, 3) * [0, 1, 1, 1]  # 180° rotations (w = 0)
    q[:3] /= np.linalg.norm(q[:3], axis=1, keepdims=True)
    v = rng.normal(size=(20, 3))
    checks.append(Check(
        name="rotate_vector: q ⊗ v ⊗ q⁻¹ vs mju_rotVecQuat (eq. 18)", func="rotate_vector",
        cases=cases(q, v), expected=rows(samples.mju_rot_vec_quat(v, q)), points=1,
        tol=1e-12, description="Rotate v by q (incl. 180° rotations); MuJoCo's "
                               "mju_rotVecQuat is the reference.",
        mistakes=[Mistake("conjugate", rows(al.quat_rotate_inverse(q, v))),
                  Mistake("xyzw_order", rows(al.quat_rotate(np.roll(q, -1, axis=1), v)))]))

    tr = samples.free_body_trajectory(rng, n_samples=40)
    qb = tr["q_world_body"].copy()
    n = qb.shape[0]
    flip = rng.random(n) < 0.5
    qb[flip] *= -1  # q and -q are the same orientation
    names = tr["site_names"]
    s = np.array([i for i in range(n)]) % len(names)
    r_body = tr["p_body_site"][s].copy()
    off = np.linalg.norm(r_body, axis=1) > 1e-9
    r_world = (tr["p_world_site"][np.arange(n), s] - tr["p_world_body"])
    qb, r_body, r_world = qb[off], r_body[off], r_world[off]
    labels = [f"MuJoCo free_body t = {t:.3f} s, site {names[k]}" + (" (q negated)" if f
              else "") for t, k, f in zip(tr["time"][off], s[off], flip[off], strict=True)]
    checks.append(Check(
        name="body_to_world: free_body sites vs MuJoCo site_xpos (eq. 19 erratum)",
        func="body_to_world", cases=cases(qb, r_body), expected=rows(r_world), points=3,
        tol=1e-9, labels=labels,
        description="World coordinates of body-fixed points from MuJoCo's xquat (sometimes "
                    "negated: q and -q are one orientation), compared with MuJoCo's "
                    "site_xpos - xpos.",
        mistakes=[Mistake("eq19_literal", rows(al.quat_rotate_inverse(qb, r_body)))]))

    checks.append(Check(
        name="world_to_body: world vectors in the body frame", func="world_to_body",
        cases=cases(qb, r_world), expected=rows(r_body), points=2, tol=1e-9, labels=labels,
        description="Body coordinates of the sites' world offsets (must give the model's "
                    "site positions back).",
        mistakes=[Mistake("conjugate", rows(al.quat_rotate(qb, r_world)))]))

    sw = samples.gimbal_sweep(rng, n_samples=40)
    ang = sw["angles"]
    steps = [[samples.mju_axis_angle_to_quat(_AXES[a], ang[i, j])[0]
              for j, a in enumerate("zyx")] for i in range(len(ang))]
    qs = [np.stack(s) for s in steps]
    checks.append(Check(
        name="compose_body_axes: gimbal rings vs MuJoCo xquat (eq. 6 in quaternions)",
        func="compose_body_axes", cases=cases(qs), expected=rows(sw["q_world_inner"]),
        points=2, tol=1e-9, kind="quat",
        labels=[f"MuJoCo gimbal at t = {t:.2f} s" for t in sw["time"]],
        description="Yaw about z, then pitch about the new y, then roll about the newest x, "
                    "as quaternions q1, q2, q3; compared with the inner ring's xquat.",
        mistakes=[Mistake("product_order", [_chain(list(x[::-1])) for x in qs])],
        ghost=Ghost(body="inner", time=sw["time"], q_world_body=sw["q_world_inner"],
                    p_world_body=sw["p_world_center"], half_size=(0.05, 0.025, 0.025),
                    to_quat=lambda outs: quats_from_outputs(outs, quat_of_quat))))

    seqs = ["xyz", "zyx", "zxz", "yzx"] * 4
    angs = [rng.uniform(-np.pi, np.pi, 3) for _ in seqs]
    fixed = [np.stack([samples.mju_axis_angle_to_quat(_AXES[a], t)[0]
                       for a, t in zip(s, an, strict=True)]) for s, an in zip(seqs, angs,
                                                                             strict=True)]
    expected = [samples.mju_euler_to_quat(an, s.upper())[0] for s, an in zip(seqs, angs,
                                                                           strict=True)]
    checks.append(Check(
        name="compose_fixed_axes: rotations about fixed axes vs mju_euler2Quat (eq. 20)",
        func="compose_fixed_axes", cases=cases(fixed), expected=expected, points=2, tol=1e-9,
        kind="quat",
        description="q = qn ⊗ ... ⊗ q1 for successive rotations about FIXED axes; MuJoCo's "
                    "mju_euler2Quat with an uppercase (extrinsic) sequence is the reference.",
        mistakes=[Mistake("product_order", [_chain(list(x)) for x in fixed])]))

    qo, qi = sw["q_world_outer"], sw["q_world_inner"]
    q_oi = al.quat_multiply(al.quat_conjugate(qo), qi)
    checks.append(Check(
        name="relative_quat: inner ring relative to outer ring (eq. 21)", func="relative_quat",
        cases=cases(qo, qi), expected=rows(q_oi), points=2, tol=1e-9, kind="quat",
        description="q_a_b from q_world_a and q_world_b; for the gimbal it must be "
                    "pitch-then-roll of the joint angles.",
        mistakes=[Mistake("product_order", rows(al.quat_multiply(qi, al.quat_conjugate(qo)))),
                  Mistake("conjugate", rows(al.quat_conjugate(q_oi)))]))
    return checks
