"""Lab 01 checks: rotation matrices and change of basis (handout eqs. 1-4).

Inputs come from a MuJoCo simulation of the tumbling ``free_body`` (random start each grading
run): its ``xmat`` (R_world_body), its sites' body-frame positions and MuJoCo's ``site_xpos``.
"""

from __future__ import annotations

import numpy as np

import attitude_lab as al
from attitude_lab.grading.build import cases, quat_of_matrix, quats_from_outputs, rows
from attitude_lab.grading.checks import Check, Ghost, Mistake
from attitude_lab.sim import samples

TITLE = "Rotation matrices and change of basis"
FUNCTIONS = ["rotation_from_axes", "body_to_world", "body_axis_in_world", "world_to_body",
             "relative_rotation", "is_rotation_matrix"]


def build_checks(rng: np.random.Generator) -> list[Check]:
    tr = samples.free_body_trajectory(rng, n_samples=40)
    R = tr["R_world_body"]
    n = R.shape[0]
    labels = [f"MuJoCo free_body at t = {t:.3f} s" for t in tr["time"]]
    checks = []

    # eq. (1): columns are the body axes in world coordinates
    axes = [R[:, :, j] for j in range(3)]
    checks.append(Check(
        name="rotation_from_axes: free_body axes (eq. 1)", func="rotation_from_axes",
        cases=cases(*axes), expected=rows(R), points=2, tol=1e-12, labels=labels,
        description="Build R_world_body from the body's x, y, z axes in world coordinates; "
                    "compared with MuJoCo's xmat.",
        mistakes=[Mistake("transposed", rows(np.swapaxes(R, 1, 2)))],
        ghost=Ghost(body=tr["body"], time=tr["time"], q_world_body=tr["q_world_body"],
                    p_world_body=tr["p_world_body"], half_size=tuple(tr["half_size"]),
                    to_quat=lambda outs: quats_from_outputs(outs, quat_of_matrix))))

    # eq. (2): world coordinates of body-fixed points = MuJoCo's site_xpos - xpos
    s = rng.integers(0, len(tr["site_names"]), size=n)
    s[: len(tr["site_names"])] = np.arange(len(tr["site_names"]))
    p_body = tr["p_body_site"][s] + 0.0
    # sites at the centre have p = 0: use a random body-fixed point there instead
    zero = np.linalg.norm(p_body, axis=1) < 1e-9
    p_body[zero] = rng.uniform(-0.2, 0.2, size=(int(zero.sum()), 3))
    p_world = np.einsum("nij,nj->ni", R, p_body)
    from_mujoco = ~zero
    p_world[from_mujoco] = (tr["p_world_site"][np.arange(n), s] - tr["p_world_body"])[from_mujoco]
    checks.append(Check(
        name="body_to_world: site offsets vs MuJoCo (eq. 2)", func="body_to_world",
        cases=cases(R, p_body), expected=rows(p_world), points=2, tol=1e-9, labels=labels,
        description="v_world = R_world_body @ v_body for the free_body's sites; compared with "
                    "MuJoCo's site_xpos - xpos.",
        mistakes=[Mistake("transposed", rows(np.einsum("nji,nj->ni", R, p_body)))]))

    # eq. (3): the i-th body axis in world coordinates
    idx = [int(i) for i in rng.integers(0, 3, size=n)]
    checks.append(Check(
        name="body_axis_in_world: R @ e_i (eq. 3)", func="body_axis_in_world",
        cases=cases(R, idx), expected=[R[k, :, i].copy() for k, i in enumerate(idx)],
        points=1, tol=1e-12, labels=labels,
        description="The body's x (0), y (1) or z (2) axis in world coordinates.",
        mistakes=[Mistake("transposed", [R[k, i, :].copy() for k, i in enumerate(idx)])]))

    # eq. (4): back to body coordinates
    checks.append(Check(
        name="world_to_body: site offsets back to the body frame (eq. 4)",
        func="world_to_body", cases=cases(R, p_world), expected=rows(p_body), points=2,
        tol=1e-9, labels=labels,
        description="v_body = R_world_body.T @ v_world; the answer must be the site's position "
                    "in the body frame from the model.",
        mistakes=[Mistake("transposed", rows(np.einsum("nij,nj->ni", R, p_world)))]))

    # relative rotation of the tilted IMU site: R_body_site = R_world_body^T R_world_site
    k = tr["site_names"].index("imu_tilted")
    R_site = tr["R_world_site"][:, k]
    R_body_site = np.broadcast_to(al.matrix_from_quat(tr["q_body_site"][k]), (n, 3, 3))
    checks.append(Check(
        name="relative_rotation: R_body_site of the tilted IMU", func="relative_rotation",
        cases=cases(R, R_site), expected=rows(R_body_site), points=1, tol=1e-9, labels=labels,
        description="R_a_b = R_world_a.T @ R_world_b for a = box, b = imu_tilted site; must "
                    "equal the site's fixed orientation in the model.",
        mistakes=[Mistake("transposed", rows(np.swapaxes(R_body_site, 1, 2))),
                  Mistake("product_order", rows(np.einsum("nji,nkj->nik", R, R_site)))]))

    # validity test: rotations, reflections, non-orthogonal matrices
    good = al.matrix_from_quat(samples.random_quats(rng, 8))
    noisy = good[:3] + rng.normal(scale=1e-12, size=(3, 3, 3))
    refl = good[3:6] @ np.diag([1.0, 1.0, -1.0])
    scaled = good[6:8] * 1.01
    shear = good[:3].copy()
    shear[:, 0, 1] += 0.05
    # det = +1 but not orthogonal: scale one axis up, another down
    skewed = good[3:6] @ np.diag([2.0, 0.5, 1.0])
    mats = np.concatenate([good, noisy, refl, scaled, shear, skewed])
    truth = [True] * 11 + [False] * (3 + 2 + 3 + 3)
    order = rng.permutation(len(truth))
    mats, truth = mats[order], [truth[i] for i in order]
    kind = np.array(["good"] * 11 + ["refl"] * 3 + ["scaled"] * 2 + ["shear"] * 3
                    + ["skewed"] * 3)[order]
    refl_ok = [t or (k == "refl") for t, k in zip(truth, kind, strict=True)]
    det_only = [t or (k == "skewed") for t, k in zip(truth, kind, strict=True)]
    checks.append(Check(
        name="is_rotation_matrix: rotations, reflections, non-orthogonal",
        func="is_rotation_matrix", cases=cases(mats), expected=[np.float64(t) for t in truth],
        kind="bool", tol=0.5, points=2,
        description="True for rotation matrices (up to 1e-9 rounding), False for reflections "
                    "(det = -1), scaled, sheared and stretched matrices.",
        mistakes=[Mistake("reflection_accepted", [np.float64(t) for t in refl_ok]),
                  Mistake("no_orthogonality_check", [np.float64(t) for t in det_only])]))
    return checks

