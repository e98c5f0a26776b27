"""Lab 08 checks: quaternion kinematics - integrate a free body's angular velocity and match
MuJoCo step by step.

MuJoCo's free joint stores the body-frame angular velocity ω_body in qvel[3:6] and, with the
Euler integrator, updates the orientation with the NEW velocity as
``q_{k+1} = q_k ⊗ exp(ω_{k+1} dt / 2)``. The references are MuJoCo's qpos of a tumbling
``free_body`` (random start, Dzhanibekov flip) and ``mju_quatIntegrate``.
"""

from __future__ import annotations

import numpy as np

import attitude_lab as al
from attitude_lab.grading.build import cases, random_quats, rows, scalars
from attitude_lab.grading.checks import Check, Ghost, Mistake
from attitude_lab.sim import samples

TITLE = "Quaternion kinematics: integrating a free body's angular velocity"
FUNCTIONS = ["quat_derivative", "integrate_step", "integrate_trajectory"]


def _pure(w: np.ndarray) -> np.ndarray:
    return np.concatenate([np.zeros((*w.shape[:-1], 1)), w], axis=-1)


def _euler_step(q: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    return al.quat_normalize(q + dt * 0.5 * al.quat_multiply(q, _pure(w)))


def _rollout(q0: np.ndarray, w: np.ndarray, dt: float, step) -> np.ndarray:
    out = np.empty((w.shape[0] + 1, 4))
    out[0] = q0
    for k in range(w.shape[0]):
        out[k + 1] = step(out[k], w[k], dt)
    return out


def _per_row_sign_free(expected: np.ndarray):
    def err(out, i):
        o = np.asarray(out, dtype=np.float64)
        if not np.all(np.isfinite(o)):
            return np.inf
        d = np.minimum(np.abs(o - expected).max(axis=-1), np.abs(o + expected).max(axis=-1))
        return float(d.max())
    return err


def build_checks(rng: np.random.Generator) -> list[Check]:
    checks = []
    q = random_quats(rng, 20)
    w = rng.normal(scale=3.0, size=(20, 3))
    qd = 0.5 * al.quat_multiply(q, _pure(w))
    checks.append(Check(
        name="quat_derivative: q_dot = ½ q ⊗ [0, ω_body]", func="quat_derivative",
        cases=cases(q, w), expected=rows(qd), points=2, tol=1e-12,
        description="Time derivative of q_world_body for a body-frame angular velocity.",
        mistakes=[Mistake("missing_half", rows(2 * qd)),
                  Mistake("world_frame_omega", rows(0.5 * al.quat_multiply(_pure(w), q))),
                  Mistake("xyzw_order", rows(np.roll(0.5 * al.quat_multiply(
                      np.roll(q, 1, axis=1), _pure(w)), -1, axis=1)))]))

    st = samples.free_body_steps(rng, n_steps=2000)
    dt = st["dt"]
    idx = np.sort(rng.choice(st["omega_body"].shape[0], size=20, replace=False))
    qk, wk = st["q_world_body"][idx], st["omega_body"][idx]
    qn = st["q_world_body"][idx + 1]
    # bigger steps, MuJoCo's mju_quatIntegrate as reference, make the mistakes obvious
    qb, wb = random_quats(rng, 10), rng.normal(scale=4.0, size=(10, 3))
    dtb = rng.uniform(0.01, 0.2, 10)
    qbn = np.stack([samples.mju_quat_integrate(qb[i], wb[i], dtb[i])[0] for i in range(10)])
    Q, W = np.concatenate([qk, qb]), np.concatenate([wk, wb])
    DT = np.concatenate([np.full(len(idx), dt), dtb])
    exp = np.concatenate([qn, qbn])
    checks.append(Check(
        name="integrate_step: one MuJoCo step and mju_quatIntegrate", func="integrate_step",
        cases=cases(Q, W, scalars(DT)), expected=rows(exp), points=3, tol=1e-10, kind="quat",
        labels=[f"MuJoCo free_body step {k}" for k in idx] + ["mju_quatIntegrate"] * 10,
        description="q_next from q, ω_body and dt: 20 steps of MuJoCo's free_body (its "
                    "next qpos) and 10 larger steps checked with mju_quatIntegrate.",
        mistakes=[Mistake("world_frame_omega", rows(al.quat_integrate(Q, W, DT,
                                                                      frame="world"))),
                  Mistake("missing_half", rows(al.quat_integrate(Q, 2 * W, DT))),
                  Mistake("euler_forward", rows(np.stack([_euler_step(Q[i], W[i], DT[i])
                                                          for i in range(len(Q))])))]))

    tr = samples.free_body_steps(rng, n_steps=2000)
    q0, W, dt = tr["q_world_body"][0], tr["omega_body"], tr["dt"]
    ref = tr["q_world_body"]

    def body_step(q, w, h):
        return al.quat_integrate(q, w, h)

    wrong = {
        "world_frame_omega": _rollout(q0, W, dt, lambda q, w, h: al.quat_integrate(
            q, w, h, frame="world")),
        "missing_half": _rollout(q0, 2 * W, dt, body_step),
        "euler_forward": _rollout(q0, W, dt, _euler_step),
    }
    checks.append(Check(
        name="integrate_trajectory: 2000 MuJoCo steps of a tumbling free_body",
        func="integrate_trajectory", cases=[(q0, W, float(dt))], expected=[ref], points=4,
        tol=1e-9, error_fn=_per_row_sign_free(ref),
        description="Integrate the angular velocities MuJoCo used in each step (qvel after "
                    "the step) from the initial orientation; every one of the 2001 "
                    "orientations is compared with MuJoCo's qpos (up to sign).",
        mistakes=[Mistake(k, [v]) for k, v in wrong.items()],
        ghost=Ghost(body=tr["body"], time=tr["time"], q_world_body=ref,
                    p_world_body=tr["p_world_body"], half_size=tuple(tr["half_size"]),
                    to_quat=lambda outs: _traj_quats(outs, ref.shape[0]))))
    return checks


def _traj_quats(outs: list, n: int) -> np.ndarray:
    o = outs[0] if outs else None
    try:
        a = np.asarray(o, dtype=np.float64).reshape(n, 4)
        return a / np.linalg.norm(a, axis=1, keepdims=True)
    except (ValueError, TypeError):
        return np.full((n, 4), np.nan)
