"""Lab 06 checks: axis-angle (eq. 22), rotation-vector exp/log, slerp.

References: MuJoCo's ``mju_axisAngle2Quat`` and ``mju_quat2Vel``; for slerp a ``free_body``
spinning about its major axis at constant ω, whose MuJoCo orientations at intermediate steps
lie exactly on the slerp between two of them.
"""

from __future__ import annotations

import numpy as np

import attitude_lab as al
from attitude_lab.grading.build import (
    cases,
    half_turns,
    quat_of_quat,
    quats_from_outputs,
    random_quats,
    random_rotvecs,
    rows,
    scalars,
)
from attitude_lab.grading.checks import Check, Ghost, Mistake
from attitude_lab.sim import samples

TITLE = "Axis-angle, exponential and logarithm, slerp"
FUNCTIONS = ["quat_from_axis_angle", "axis_angle_from_quat", "quat_exp", "quat_log", "slerp"]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def build_checks(rng: np.random.Generator) -> list[Check]:
    checks = []
    axis = _unit(rng.normal(size=(24, 3)))
    angle = np.concatenate([rng.uniform(-2 * np.pi, 2 * np.pi, 20), [0.0, np.pi, -np.pi,
                                                                    2 * np.pi]])
    q = samples.mju_axis_angle_to_quat(axis, angle)
    checks.append(Check(
        name="quat_from_axis_angle: vs mju_axisAngle2Quat (eq. 22)",
        func="quat_from_axis_angle", cases=cases(axis, scalars(angle)), expected=rows(q),
        points=2, tol=1e-12,
        description="Unit axes, angles in [-2π, 2π] incl. 0 and ±π; the sign is fixed by "
                    "eq. (22).",
        mistakes=[Mistake("missing_half", rows(samples.mju_axis_angle_to_quat(axis,
                                                                              2 * angle))),
                  Mistake("degrees", rows(samples.mju_axis_angle_to_quat(
                      axis, np.radians(angle))))]))

    axis2 = rng.normal(size=(10, 3)) * rng.uniform(0.1, 5, size=(10, 1))
    angle2 = rng.uniform(-np.pi, np.pi, 10)
    q2 = samples.mju_axis_angle_to_quat(_unit(axis2), angle2)
    unnorm = np.concatenate([np.cos(angle2 / 2)[:, None], axis2 * np.sin(angle2 / 2)[:, None]],
                            axis=1)
    checks.append(Check(
        name="quat_from_axis_angle: axes of any length", func="quat_from_axis_angle",
        cases=cases(axis2, scalars(angle2)), expected=rows(q2), points=1, tol=1e-12,
        description="The axis need not be unit: the result must still be a unit quaternion.",
        mistakes=[Mistake("not_normalized", rows(unnorm)),
                  Mistake("missing_half", rows(samples.mju_axis_angle_to_quat(
                      _unit(axis2), 2 * angle2)))]))

    qa = np.concatenate([random_quats(rng, 20), half_turns(rng, 3), [[1.0, 0, 0, 0],
                                                                      [-1.0, 0, 0, 0]]])
    qa[:10] *= -1  # w < 0 for some: q and -q are the same rotation
    ax_e, an_e = al.axis_angle_from_quat(qa)

    def err_aa(out, i):
        a = np.asarray(out[0], dtype=np.float64).reshape(3)
        t = float(np.asarray(out[1]).reshape(()))
        if not (np.all(np.isfinite(a)) and np.isfinite(t)):
            return np.inf
        if t < -1e-12 or t > np.pi + 1e-12 or abs(np.linalg.norm(a) - 1) > 1e-9:
            return max(1.0, abs(t))
        return float(al.quat_angle_between(al.quat_from_axis_angle(a, t), qa[i]))

    checks.append(Check(
        name="axis_angle_from_quat: incl. w < 0, 0° and 180°", func="axis_angle_from_quat",
        cases=cases(qa), expected=[[a, np.float64(t)] for a, t in zip(ax_e, an_e, strict=True)],
        points=2, tol=1e-9, error_fn=err_aa,
        description="Unit axis and angle in [0, π] reproducing q (up to sign); any unit axis "
                    "is accepted for the identity.",
        mistakes=[Mistake("gimbal_nan", match=lambda out, i: not np.all(np.isfinite(
                      np.concatenate([np.ravel(out[0]), np.ravel(out[1])]))),
                      message="you returned NaN, for the identity (sin(θ/2) = 0) or because "
                      "rounding put |w| slightly above 1 in arccos. Use atan2(|v|, w) or "
                      "clip, and choose any unit axis when the angle is 0."),
                  Mistake("angle_over_pi", match=lambda out, i: float(
                      np.asarray(out[1]).reshape(())) > np.pi + 1e-9),
                  Mistake("missing_half", match=lambda out, i: abs(float(np.asarray(
                      out[1]).reshape(())) - an_e[i] / 2) < 1e-6)]))

    rv = np.concatenate([random_rotvecs(rng, 20, np.pi), [[0.0, 0.0, 0.0], [1e-9, 0, 0]]])
    qe = al.quat_exp(rv)
    checks.append(Check(
        name="quat_exp: rotation vectors incl. zero", func="quat_exp", cases=cases(rv),
        expected=rows(qe), points=1, tol=1e-12,
        description="exp of rotation vectors θ ê (|θ| ≤ π) incl. the zero vector.",
        mistakes=[Mistake("missing_half", rows(al.quat_exp(2 * rv))),
                  Mistake("gimbal_nan", match=lambda out, i: not np.all(np.isfinite(out)),
                          message="you returned NaN for a (near-)zero rotation vector: "
                          "handle θ → 0 (exp(0) = [1, 0, 0, 0]).")]))

    ql = np.concatenate([random_quats(rng, 20), [[1.0, 0, 0, 0]]])
    ql[:8] *= -1
    logs = samples.mju_quat_to_vel(ql)
    checks.append(Check(
        name="quat_log: shortest rotation vector vs mju_quat2Vel", func="quat_log",
        cases=cases(ql), expected=rows(logs), points=1, tol=1e-9,
        description="log of unit quaternions (some with w < 0): the rotation vector with "
                    "angle ≤ π, as MuJoCo's mju_quat2Vel(q, 1).",
        mistakes=[Mistake("missing_half", rows(logs / 2)),
                  Mistake("angle_over_pi", [2 * np.arctan2(np.linalg.norm(x[1:]), x[0])
                                            * x[1:] / max(np.linalg.norm(x[1:]), 1e-300)
                                            for x in ql])]))

    sp = samples.free_body_spin(rng, n_steps=600)
    qs = sp["q_world_body"]
    k0, m = 0, 500
    js = np.sort(rng.choice(np.arange(1, m), size=30, replace=False))
    p, q_end = qs[k0], qs[k0 + m]
    ts = js / m
    slerp_cases = [(p, q_end, float(t)) for t in ts]
    exp_s = [qs[k0 + j] for j in js]
    nl = [al.quat_normalize((1 - t) * p + t * q_end) for t in ts]
    checks.append(Check(
        name="slerp: constant-ω spin of free_body vs MuJoCo", func="slerp", cases=slerp_cases,
        expected=exp_s, points=2, tol=1e-9, kind="quat",
        labels=[f"t = {t:.3f}: MuJoCo step {j}" for t, j in zip(ts, js, strict=True)],
        description="The box spins about its major axis at constant ω, so its orientation at "
                    "step j is slerp(q_0, q_500, j/500); compared with MuJoCo's qpos.",
        mistakes=[Mistake("nlerp", nl)],
        ghost=Ghost(body=sp["body"], time=sp["time"][k0 + js], q_world_body=np.array(exp_s),
                    p_world_body=np.zeros((len(js), 3)),
                    to_quat=lambda outs: quats_from_outputs(outs, quat_of_quat))))

    pa, qb = random_quats(rng, 16), random_quats(rng, 16)
    qb *= np.where(np.sum(pa * qb, axis=1) > 0, -1.0, 1.0)[:, None]  # all dot < 0
    tt = rng.uniform(0.1, 0.9, 16)
    exp_l = [al.quat_slerp(a, b, t) for a, b, t in zip(pa, qb, tt, strict=True)]
    long = []
    for a, b, t in zip(pa, qb, tt, strict=True):
        om = np.arccos(np.clip(np.dot(a, b), -1, 1))
        long.append((np.sin((1 - t) * om) * a + np.sin(t * om) * b) / np.sin(om))
    checks.append(Check(
        name="slerp: the short way when p · q < 0", func="slerp",
        cases=[(a, b, float(t)) for a, b, t in zip(pa, qb, tt, strict=True)], expected=exp_l,
        points=2, tol=1e-9, kind="quat",
        description="Pairs with a negative dot product: slerp must follow the shorter arc "
                    "(between p and -q).",
        mistakes=[Mistake("long_way", long)]))
    return checks
