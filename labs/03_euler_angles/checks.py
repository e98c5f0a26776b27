"""Lab 03 checks: Euler angles - ZYX (eq. 7), a classic sequence (ZXZ), gimbal lock.

The ``gimbal`` model is a physical ZYX gimbal: its joint angles are the intrinsic ZYX Euler
angles (yaw, pitch, roll) of the inner ring, whose MuJoCo xmat is the reference. Its servos
are driven through pitch = ±90° (gimbal lock), and exact lock poses are added.
"""

from __future__ import annotations

import warnings

import numpy as np

import attitude_lab as al
from attitude_lab.grading.build import cases, quat_of_matrix, quats_from_outputs, rows, scalars
from attitude_lab.grading.checks import Check, Ghost, Mistake
from attitude_lab.sim import samples

TITLE = "Euler angles: ZYX, a classic sequence, gimbal lock"
FUNCTIONS = ["matrix_from_zyx", "zyx_from_matrix", "zxz_from_matrix", "is_gimbal_locked"]

LOCK_TOL = 1e-6  # rad: |pitch| within this of 90° counts as gimbal lock (starter docstring)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _euler(R: np.ndarray, seq: str, intrinsic: bool = True) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", al.GimbalLockWarning)
        return al.euler_from_matrix(R, seq, intrinsic=intrinsic)


def _reconstruction_error(seq: str, R: np.ndarray, middle: tuple[float, float]):
    """error_fn: angle between R and the rotation the returned angles describe, plus a
    penalty when an angle is outside its documented range."""
    def err(out, i):
        a = np.asarray(out, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(a)):
            return np.inf
        e = float(al.rotation_angle_between(al.matrix_from_euler(a, seq, intrinsic=True), R[i]))
        lo, hi = middle
        if a[1] < lo - 1e-9 or a[1] > hi + 1e-9 or np.any(np.abs(a[[0, 2]]) > np.pi + 1e-9):
            e = max(e, 1.0)
        return e
    return err


def build_checks(rng: np.random.Generator) -> list[Check]:
    checks = []
    sw = samples.gimbal_sweep(rng, n_samples=40)
    ang, R = sw["angles"], sw["R_world_inner"]
    labels = [f"MuJoCo gimbal at t = {t:.2f} s" for t in sw["time"]]
    yaw, pitch, roll = ang[:, 0], ang[:, 1], ang[:, 2]
    checks.append(Check(
        name="matrix_from_zyx: gimbal joint angles vs MuJoCo (eq. 7)",
        func="matrix_from_zyx", cases=cases(scalars(yaw), scalars(pitch), scalars(roll)),
        expected=rows(R), points=2, tol=1e-9, labels=labels,
        description="R = Rz(yaw) Ry(pitch) Rx(roll) compared with the gimbal's inner ring "
                    "xmat for its joint angles.",
        mistakes=[Mistake("intrinsic_extrinsic", rows(al.matrix_from_euler(ang, "zyx",
                                                                           intrinsic=False))),
                  Mistake("transposed", rows(np.swapaxes(R, 1, 2)))],
        ghost=Ghost(body="inner", time=sw["time"], q_world_body=sw["q_world_inner"],
                    p_world_body=sw["p_world_center"], half_size=(0.05, 0.025, 0.025),
                    to_quat=lambda outs: quats_from_outputs(outs, quat_of_matrix))))

    # decomposition away from gimbal lock: MuJoCo orientations + random ones
    Rr = al.matrix_from_quat(samples.random_quats(rng, 20))
    Rd = np.concatenate([R, Rr])
    exp = _euler(Rd, "zyx")
    keep = np.abs(np.abs(exp[:, 1]) - np.pi / 2) > 1e-3
    Rd, exp = Rd[keep], exp[keep]
    checks.append(Check(
        name="zyx_from_matrix: away from gimbal lock", func="zyx_from_matrix",
        cases=cases(Rd), expected=[list(e) for e in exp], points=2, tol=1e-9,
        description="(yaw, pitch, roll) of gimbal orientations from MuJoCo and of random "
                    "rotations; yaw and roll in (-π, π], pitch in [-π/2, π/2].",
        error_fn=lambda out, i: float(np.max(np.abs(_wrap(np.asarray(out) - exp[i])))),
        mistakes=[Mistake("angle_order", [list(e[::-1]) for e in exp]),
                  Mistake("intrinsic_extrinsic",
                          [list(e) for e in _euler(Rd, "zyx", intrinsic=False)]),
                  Mistake("transposed", [list(e) for e in _euler(np.swapaxes(Rd, 1, 2),
                                                                  "zyx")])]))

    # exactly at gimbal lock, posed on the MuJoCo gimbal
    n = 12
    lock = np.stack([rng.uniform(-np.pi, np.pi, n),
                     np.where(np.arange(n) % 2 == 0, np.pi / 2, -np.pi / 2),
                     rng.uniform(-np.pi, np.pi, n)], axis=1)
    posed = samples.gimbal_poses(lock)
    RL = posed["R_world_inner"]
    exp_lock = _euler(RL, "zyx")
    checks.append(Check(
        name="zyx_from_matrix: at gimbal lock (pitch = ±90°)", func="zyx_from_matrix",
        cases=cases(RL), expected=[list(e) for e in exp_lock], points=2, tol=1e-7,
        labels=[f"gimbal posed at pitch {np.degrees(p):+.0f}°" for p in lock[:, 1]],
        description="At pitch = ±90° only yaw ∓ roll is defined: any split is accepted if "
                    "the angles reproduce R (within 1e-7 rad) and lie in their ranges.",
        error_fn=_reconstruction_error("zyx", RL, (-np.pi / 2, np.pi / 2)),
        mistakes=[Mistake("gimbal_nan", match=lambda out, i: not np.all(np.isfinite(
                      np.asarray(out, dtype=np.float64)))),
                  Mistake("gimbal_branch", match=lambda out, i: True)]))

    # classic sequence z-x-z (intrinsic)
    Rz = np.concatenate([al.matrix_from_quat(samples.random_quats(rng, 20)),
                         sw["R_world_middle"][:8]])
    exp_z = _euler(Rz, "zxz")
    keep = (exp_z[:, 1] > 1e-3) & (exp_z[:, 1] < np.pi - 1e-3)
    Rz, exp_z = Rz[keep], exp_z[keep]
    checks.append(Check(
        name="zxz_from_matrix: classic Euler angles", func="zxz_from_matrix",
        cases=cases(Rz), expected=[list(e) for e in exp_z], points=2, tol=1e-9,
        description="Intrinsic z-x-z angles (α, β, γ) of random rotations and gimbal "
                    "orientations; α, γ in (-π, π], β in [0, π].",
        error_fn=_reconstruction_error("zxz", Rz, (0.0, np.pi)),
        mistakes=[Mistake("intrinsic_extrinsic", [list(e[::-1]) for e in exp_z]),
                  Mistake("transposed", [list(e) for e in _euler(np.swapaxes(Rz, 1, 2),
                                                                  "zxz")]),
                  Mistake("range", match=lambda out, i: bool(
                      np.asarray(out)[1] < 0 or np.asarray(out)[1] > np.pi))]))

    # detecting gimbal lock
    near = np.stack([rng.uniform(-3, 3, 16),
                     np.concatenate([np.full(4, np.pi / 2), np.full(4, -np.pi / 2),
                                     np.pi / 2 - rng.uniform(1e-3, 0.1, 4),
                                     rng.uniform(-1.4, 1.4, 4)]),
                     rng.uniform(-3, 3, 16)], axis=1)
    Rn = al.matrix_from_euler(near, "zyx", intrinsic=True)
    truth = np.abs(np.abs(near[:, 1]) - np.pi / 2) < LOCK_TOL
    checks.append(Check(
        name="is_gimbal_locked: pitch at ±90°", func="is_gimbal_locked", cases=cases(Rn),
        expected=[np.float64(t) for t in truth], kind="bool", tol=0.5, points=1,
        description="True when the ZYX pitch of R is within 1e-6 rad of ±90°; False for "
                    "pitch 0.001-0.1 rad away and for ordinary orientations.",
        mistakes=[Mistake("range", [np.float64(not t and n > 0) for t, n in
                                    zip(truth, near[:, 1], strict=True)],
                          message="you only detect pitch = +90°; -90° is gimbal lock too.")]))
    return checks
