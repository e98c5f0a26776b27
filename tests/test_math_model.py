"""attitude-lab's math against real MuJoCo models (issue 2, "Tests 2").

Each test writes an MJCF model whose bodies and sites are placed with every orientation
attribute MuJoCo has (``quat``, ``euler`` under each ``compiler eulerseq`` and both
``angle="degree"``/``"radian"``, ``axisangle``, ``xyaxes``, ``zaxis``), compiles it, and
checks that attitude-lab's own functions, fed the numbers written in the XML,

- reproduce MuJoCo's compiled ``body_quat`` / ``site_quat`` (``q_parent_body``), and
- after ``mj_kinematics`` at random joint positions (free, ball, hinge with an off-origin
  anchor, slide), reproduce ``xquat``/``xmat``/``xpos`` (``q_world_body``, ``R_world_body``,
  ``p_world_body``) and ``site_xpos``/``site_xmat`` by composing the chain with
  ``quat_multiply``/``quat_rotate`` and, independently, with 4x4 transforms
  (``transform_from_quat`` and ``@``).

Conventions: docs/conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import pytest

import attitude_lab as al

TOL = 1e-12
N_CONFIGS = 64  # random joint configurations per model

SEQUENCES = al.EULER_SEQUENCES
EULERSEQS = tuple(SEQUENCES) + tuple(s.upper() for s in SEQUENCES)
KINDS = ("quat", "euler", "axisangle", "xyaxes", "zaxis", "none")


def fmt(values) -> str:
    """Numbers as MJCF text, exactly (17 significant digits round-trip a float64)."""
    return " ".join(f"{float(v):.17g}" for v in np.ravel(values))


def max_err_up_to_sign(q1: np.ndarray, q2: np.ndarray) -> float:
    plus = np.max(np.abs(q1 - q2), axis=-1)
    minus = np.max(np.abs(q1 + q2), axis=-1)
    return float(np.max(np.minimum(plus, minus)))


# ----------------------------------------------------------------------------- orientations
@dataclass
class Orientation:
    """One MJCF orientation attribute: its name, the numbers written, and the convention."""

    kind: str
    values: np.ndarray
    degree: bool
    eulerseq: str

    def attribute(self) -> str:
        return "" if self.kind == "none" else f' {self.kind}="{fmt(self.values)}"'

    def expected_quat(self) -> np.ndarray:
        """``q_parent_body`` computed with attitude-lab's functions from the XML numbers."""
        to_rad = np.deg2rad if self.degree else (lambda a: np.asarray(a, dtype=float))
        v = self.values
        if self.kind == "none":
            return al.quat_identity()
        if self.kind == "quat":
            return al.quat_normalize(v)  # MuJoCo normalizes, keeps the sign
        if self.kind == "euler":
            seq, intrinsic = al.euler_seq_from_mujoco(self.eulerseq)
            return al.quat_from_euler(to_rad(v), seq, intrinsic=intrinsic)
        if self.kind == "axisangle":
            return al.quat_from_axis_angle(v[:3], to_rad(v[3]))
        if self.kind == "xyaxes":
            # x normalized, y made orthogonal to x, z = x × y: the columns of R_parent_body
            x = v[:3] / np.linalg.norm(v[:3])
            y = v[3:] - np.dot(x, v[3:]) * x
            y = y / np.linalg.norm(y)
            return al.quat_from_matrix(np.column_stack([x, y, np.cross(x, y)]))
        if self.kind == "zaxis":
            # the smallest rotation taking the parent's z axis onto the given direction
            z = v / np.linalg.norm(v)
            axis = np.cross([0.0, 0.0, 1.0], z)
            s = np.linalg.norm(axis)
            # (anti)parallel: MuJoCo's compiler snaps to ±z and turns about x; measured on
            # MuJoCo 4.0.1: |z × v̂| = 1e-7 snaps, 1e-6 does not
            if s < 3e-7:
                return al.quat_from_axis_angle([1.0, 0.0, 0.0], 0.0 if z[2] > 0 else np.pi)
            return al.quat_from_axis_angle(axis, np.arctan2(s, z[2]))
        raise AssertionError(self.kind)

    @property
    def sign_is_definite(self) -> bool:
        """quat/euler/axisangle fix the sign; a matrix or direction only fixes the rotation."""
        return self.kind in ("quat", "euler", "axisangle", "none")


def random_orientation(rng: np.random.Generator, kind: str, degree: bool,
                       eulerseq: str) -> Orientation:
    unit = 180.0 / np.pi if degree else 1.0
    if kind == "quat":
        values = rng.normal(size=4) * rng.uniform(0.2, 5.0)  # not unit: MuJoCo normalizes
    elif kind == "euler":
        values = rng.uniform(-np.pi, np.pi, size=3) * unit
    elif kind == "axisangle":
        values = np.concatenate([rng.normal(size=3) * 3.0,  # not unit: MuJoCo normalizes
                                 [rng.uniform(-2 * np.pi, 2 * np.pi) * unit]])
    elif kind == "xyaxes":
        values = rng.normal(size=6) * 2.0  # neither unit nor orthogonal
    elif kind == "zaxis":
        values = rng.normal(size=3) * 2.0
    else:
        values = np.zeros(0)
    return Orientation(kind, values, degree, eulerseq)


# ----------------------------------------------------------------------------- model builder
@dataclass
class Joint:
    type: str  # free, ball, hinge, slide
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    pos: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class Body:
    name: str
    parent: int  # index into the body list, -1 = world
    pos: np.ndarray
    orientation: Orientation
    joints: list[Joint]
    site_pos: np.ndarray
    site_orientation: Orientation


def random_tree(rng: np.random.Generator, eulerseq: str, degree: bool, n_bodies: int = 8,
                free_root: bool = True) -> list[Body]:
    """A random kinematic tree using every orientation kind and every joint type."""
    bodies: list[Body] = []
    for i in range(n_bodies):
        parent = -1 if i == 0 else int(rng.integers(-1 if not free_root else 0, i))
        kind = KINDS[i % len(KINDS)] if i else "euler"
        joints: list[Joint] = []
        if i == 0 and free_root:
            joints.append(Joint("free"))
        elif parent >= 0 or not free_root:
            jtype = ("hinge", "ball", "slide", "hinge")[i % 4]
            joints.append(Joint(jtype, rng.normal(size=3), rng.normal(size=3) * 0.3))
            if i % 3 == 0:  # two joints in one body: order of composition matters
                joints.append(Joint("hinge", rng.normal(size=3), rng.normal(size=3) * 0.3))
        bodies.append(Body(
            name=f"b{i}", parent=parent, pos=rng.normal(size=3),
            orientation=random_orientation(rng, kind, degree, eulerseq),
            joints=joints, site_pos=rng.normal(size=3) * 0.5,
            site_orientation=random_orientation(rng, KINDS[(i + 2) % len(KINDS)], degree,
                                                eulerseq)))
    return bodies


def mjcf(bodies: list[Body], eulerseq: str, degree: bool) -> str:
    def body_xml(i: int, indent: str) -> str:
        b = bodies[i]
        lines = [f'{indent}<body name="{b.name}" pos="{fmt(b.pos)}"{b.orientation.attribute()}>']
        for k, j in enumerate(b.joints):
            if j.type == "free":
                lines.append(f'{indent}  <freejoint name="{b.name}_j{k}"/>')
            else:
                lines.append(f'{indent}  <joint name="{b.name}_j{k}" type="{j.type}" '
                             f'axis="{fmt(j.axis)}" pos="{fmt(j.pos)}"/>')
        lines.append(f'{indent}  <geom type="sphere" size="0.05" mass="1"/>')
        lines.append(f'{indent}  <site name="{b.name}_s" pos="{fmt(b.site_pos)}"'
                     f'{b.site_orientation.attribute()}/>')
        for c in range(len(bodies)):
            if bodies[c].parent == i:
                lines.append(body_xml(c, indent + "  "))
        lines.append(f"{indent}</body>")
        return "\n".join(lines)

    roots = "\n".join(body_xml(i, "    ") for i in range(len(bodies)) if bodies[i].parent == -1)
    angle = "degree" if degree else "radian"
    return (f'<mujoco model="orientation_attributes">\n'
            f'  <compiler angle="{angle}" eulerseq="{eulerseq}"/>\n'
            f'  <option gravity="0 0 0"/>\n'
            f"  <worldbody>\n{roots}\n  </worldbody>\n</mujoco>\n")


def random_qpos(rng: np.random.Generator, model: mujoco.MjModel, n: int) -> np.ndarray:
    qpos = np.empty((n, model.nq))
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        jtype = model.jnt_type[j]
        if jtype == mujoco.mjtJoint.mjJNT_FREE:
            qpos[:, adr:adr + 3] = rng.normal(size=(n, 3))
            qpos[:, adr + 3:adr + 7] = rng.normal(size=(n, 4))  # not unit: MuJoCo normalizes
        elif jtype == mujoco.mjtJoint.mjJNT_BALL:
            qpos[:, adr:adr + 4] = rng.normal(size=(n, 4))
        elif jtype == mujoco.mjtJoint.mjJNT_HINGE:
            qpos[:, adr] = rng.uniform(-2 * np.pi, 2 * np.pi, size=n)
        else:
            qpos[:, adr] = rng.normal(size=n)
    return qpos


def mujoco_kinematics(model: mujoco.MjModel, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """MuJoCo's own poses for every configuration (loop of mj_kinematics)."""
    data = mujoco.MjData(model)
    out = {k: [] for k in ("xquat", "xmat", "xpos", "site_xpos", "site_xmat")}
    for row in qpos:
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        for k in out:
            out[k].append(getattr(data, k).copy())
    return {k: np.array(v) for k, v in out.items()}


# ----------------------------------------------------------------------------- attitude-lab chain
def our_kinematics(bodies: list[Body], model: mujoco.MjModel, qpos: np.ndarray
                   ) -> dict[str, np.ndarray]:
    """Forward kinematics with attitude-lab only, vectorized over configurations.

    For each body (parents first): ``q_world_body = q_world_parent ⊗ q_parent_body``,
    ``p_world_body = p_world_parent + quat_rotate(q_world_parent, p_parent_body)``; then each
    joint in order: a hinge/ball turns the body about its anchor ``a`` (body coordinates):
    the anchor stays put, ``q ← q ⊗ q_joint``, ``p ← p + R_old a − R_new a``; a slide moves
    ``p ← p + quat_rotate(q, axis) · s``; a free joint sets ``p`` and ``q`` from qpos.
    """
    n = len(qpos)
    q_world = np.zeros((len(bodies), n, 4))
    p_world = np.zeros((len(bodies), n, 3))
    for i, b in enumerate(bodies):
        q_parent_body = b.orientation.expected_quat()
        if b.parent < 0:
            q = np.broadcast_to(q_parent_body, (n, 4))
            p = np.broadcast_to(b.pos, (n, 3))
        else:
            q = al.quat_multiply(q_world[b.parent], q_parent_body)
            p = p_world[b.parent] + al.quat_rotate(q_world[b.parent], b.pos)
        for k, j in enumerate(b.joints):
            adr = model.joint(f"{b.name}_j{k}").qposadr[0]  # MuJoCo numbers depth-first
            if j.type == "free":
                p = qpos[:, adr:adr + 3]
                q = al.quat_normalize(qpos[:, adr + 3:adr + 7])
                continue
            if j.type == "slide":
                p = p + al.quat_rotate(q, j.axis / np.linalg.norm(j.axis)) * qpos[:, adr, None]
                continue
            if j.type == "hinge":
                q_joint = al.quat_from_axis_angle(j.axis, qpos[:, adr])
            else:
                q_joint = al.quat_normalize(qpos[:, adr:adr + 4])
            anchor_world = p + al.quat_rotate(q, j.pos)
            q = al.quat_multiply(q, q_joint)
            p = anchor_world - al.quat_rotate(q, j.pos)
        q_world[i] = q
        p_world[i] = p
    return {"xquat": q_world.swapaxes(0, 1), "xpos": p_world.swapaxes(0, 1)}


def transform_chain(bodies: list[Body], model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """The same poses as 4x4 transforms: ``T_world_body = T_world_parent @ T_parent_body @
    T_joint`` with ``T_joint = T(a) @ Rot(q_joint) @ T(−a)`` for a hinge/ball at anchor a.
    Returns (n, nbody, 4, 4).
    """
    n = len(qpos)
    T_world = np.zeros((len(bodies), n, 4, 4))
    eye = al.quat_identity()
    for i, b in enumerate(bodies):
        T_parent_body = al.transform_from_quat(b.orientation.expected_quat(), b.pos)
        T = T_parent_body if b.parent < 0 else T_world[b.parent] @ T_parent_body
        T = np.broadcast_to(T, (n, 4, 4))
        for k, j in enumerate(b.joints):
            adr = model.joint(f"{b.name}_j{k}").qposadr[0]  # MuJoCo numbers depth-first
            if j.type == "free":
                T = al.transform_from_quat(al.quat_normalize(qpos[:, adr + 3:adr + 7]),
                                           qpos[:, adr:adr + 3])
            elif j.type == "slide":
                shift = j.axis / np.linalg.norm(j.axis) * qpos[:, adr, None]
                T = T @ al.transform_from_quat(eye, shift)
            else:
                q_joint = (al.quat_from_axis_angle(j.axis, qpos[:, adr]) if j.type == "hinge"
                           else al.quat_normalize(qpos[:, adr:adr + 4]))
                T_anchor = al.transform_from_quat(eye, j.pos)
                T = T @ T_anchor @ al.transform_from_quat(q_joint, np.zeros(3)) \
                    @ al.transform_inverse(T_anchor)
        T_world[i] = T
    return T_world.swapaxes(0, 1)


# ----------------------------------------------------------------------------- tests
def build(seed: int, eulerseq: str, degree: bool, **kw) -> tuple[list[Body], mujoco.MjModel]:
    rng = np.random.default_rng(seed)
    bodies = random_tree(rng, eulerseq, degree, **kw)
    model = mujoco.MjModel.from_xml_string(mjcf(bodies, eulerseq, degree))
    names = [model.body(i + 1).name for i in range(len(bodies))]
    # MuJoCo numbers bodies depth-first; the tests index by name
    assert sorted(names) == sorted(b.name for b in bodies)
    return bodies, model


def body_ids(model: mujoco.MjModel, bodies: list[Body]) -> list[int]:
    return [model.body(b.name).id for b in bodies]


def site_ids(model: mujoco.MjModel, bodies: list[Body]) -> list[int]:
    return [model.site(f"{b.name}_s").id for b in bodies]


@pytest.mark.parametrize("degree", [True, False], ids=["degree", "radian"])
@pytest.mark.parametrize("eulerseq", EULERSEQS)
def test_compiled_body_and_site_quat(eulerseq: str, degree: bool) -> None:
    """``model.body_quat``/``site_quat`` from every orientation attribute."""
    worst = 0.0
    for seed in range(3):
        bodies, model = build(1000 * seed + EULERSEQS.index(eulerseq), eulerseq, degree)
        for b, bid, sid in zip(bodies, body_ids(model, bodies), site_ids(model, bodies),
                               strict=True):
            for orientation, got in ((b.orientation, model.body_quat[bid]),
                                     (b.site_orientation, model.site_quat[sid])):
                expected = orientation.expected_quat()
                if orientation.sign_is_definite:
                    err = float(np.max(np.abs(expected - got)))
                else:
                    err = max_err_up_to_sign(expected, got)
                assert err < TOL, (orientation.kind, orientation.values, expected, got)
                worst = max(worst, err)
    print(f"\n[max error vs MuJoCo] body_quat/site_quat eulerseq={eulerseq} "
          f"{'degree' if degree else 'radian'}: {worst:.3e}")


@pytest.mark.parametrize("degree", [True, False], ids=["degree", "radian"])
@pytest.mark.parametrize("eulerseq", ["xyz", "XYZ", "zyx", "ZYX", "zxz", "YXY"])
def test_kinematics_quaternion_chain(eulerseq: str, degree: bool) -> None:
    """``xquat``/``xmat``/``xpos`` after mj_kinematics at random joint positions.

    With ``degree`` the tree hangs from a free-floating root; in radian mode several roots
    are attached to the world by hinge/ball/slide joints.
    """
    bodies, model = build(7 + EULERSEQS.index(eulerseq), eulerseq, degree, free_root=degree)
    qpos = random_qpos(np.random.default_rng(99), model, N_CONFIGS)
    mj = mujoco_kinematics(model, qpos)
    ours = our_kinematics(bodies, model, qpos)
    ids = body_ids(model, bodies)
    xquat, xpos = mj["xquat"][:, ids], mj["xpos"][:, ids]
    xmat = mj["xmat"][:, ids].reshape(N_CONFIGS, len(ids), 3, 3)
    err_q = max_err_up_to_sign(ours["xquat"], xquat)
    err_R = float(np.max(np.abs(al.matrix_from_quat(ours["xquat"]) - xmat)))
    err_p = float(np.max(np.abs(ours["xpos"] - xpos)))
    print(f"\n[max error vs MuJoCo] kinematics {eulerseq} {degree=}: xquat {err_q:.3e}, "
          f"xmat {err_R:.3e}, xpos {err_p:.3e}")
    assert err_q < TOL and err_R < TOL and err_p < TOL
    # MuJoCo's xmat is matrix_from_quat(xquat) and xquat is quat_from_matrix(xmat)
    assert np.max(np.abs(al.matrix_from_quat(xquat) - xmat)) < TOL
    assert max_err_up_to_sign(al.quat_from_matrix(xmat), xquat) < TOL


@pytest.mark.parametrize("eulerseq", ["xyz", "ZYX", "zyz"])
def test_kinematics_transform_chain_and_sites(eulerseq: str) -> None:
    """The same chain as 4x4 transforms (eqs. 23–24); sites via transform_points."""
    bodies, model = build(31 + EULERSEQS.index(eulerseq), eulerseq, True)
    qpos = random_qpos(np.random.default_rng(5), model, N_CONFIGS)
    mj = mujoco_kinematics(model, qpos)
    ids, sids = body_ids(model, bodies), site_ids(model, bodies)
    T = transform_chain(bodies, model, qpos)
    xmat = mj["xmat"][:, ids].reshape(N_CONFIGS, len(ids), 3, 3)
    err_R = float(np.max(np.abs(T[..., :3, :3] - xmat)))
    err_p = float(np.max(np.abs(T[..., :3, 3] - mj["xpos"][:, ids])))
    assert err_R < TOL and err_p < TOL
    assert np.array_equal(T[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], T[..., 3, :].shape))
    # sites: p_world_site = T_world_body @ [p_body_site, 1] (eq. 24)
    site_pos = np.array([b.site_pos for b in bodies])
    site_xpos = al.transform_points(T, site_pos)
    err_s = float(np.max(np.abs(site_xpos - mj["site_xpos"][:, sids])))
    # site orientation: R_world_site = R_world_body @ R_body_site
    R_body_site = al.matrix_from_quat(np.array([b.site_orientation.expected_quat()
                                                for b in bodies]))
    site_xmat = mj["site_xmat"][:, sids].reshape(N_CONFIGS, len(ids), 3, 3)
    err_sR = float(np.max(np.abs(T[..., :3, :3] @ R_body_site - site_xmat)))
    print(f"\n[max error vs MuJoCo] transform chain {eulerseq}: xmat {err_R:.3e}, "
          f"xpos {err_p:.3e}, site_xpos {err_s:.3e}, site_xmat {err_sR:.3e}")
    assert err_s < TOL and err_sR < TOL
    # and back: the inverse transform takes world site positions to body coordinates
    back = al.transform_points(al.transform_inverse(T), mj["site_xpos"][:, sids])
    assert np.max(np.abs(back - site_pos)) < TOL


EDGE_ORIENTATIONS = [
    ("zaxis", [0.0, 0.0, -1.0]),  # antiparallel: MuJoCo turns 180° about x
    ("zaxis", [0.0, 0.0, 3.0]),
    ("zaxis", [1e-9, 0.0, -1.0]),  # almost antiparallel: snapped to −z by MuJoCo
    ("zaxis", [1e-5, 0.0, -1.0]),  # close to antiparallel, not snapped: 180° − 1e-5 about y
    ("zaxis", [1.0, 0.0, 0.0]),
    ("xyaxes", [-1.0, 0.0, 0.0, 0.0, -1.0, 0.0]),  # 180° about z: trace −1
    ("xyaxes", [1.0, 0.0, 0.0, 0.0, -1.0, 0.0]),  # 180° about x
    ("xyaxes", [0.0, -1.0, 0.0, -1.0, 0.0, 0.0]),  # 180° about (1, −1, 0)/√2
    ("xyaxes", [1.0, 1e-12, 0.0, 0.0, 1.0, 0.0]),  # almost the identity
    ("quat", [0.0, 0.0, 0.0, 1.0]),
    ("quat", [-2.0, 0.0, 0.0, 0.0]),  # MuJoCo keeps the sign: (−1, 0, 0, 0)
    ("axisangle", [1.0, 0.0, 0.0, 180.0]),
    ("axisangle", [0.0, 0.0, 2.0, 400.0]),  # more than a turn: w < 0, kept
    ("axisangle", [0.0, 1.0, 0.0, 0.0]),
    ("euler", [0.0, 180.0, 0.0]),
    ("euler", [90.0, 90.0, 0.0]),  # gimbal lock of xyz
    ("euler", [-180.0, -90.0, 180.0]),
]


@pytest.mark.parametrize(("kind", "values"), EDGE_ORIENTATIONS,
                         ids=[f"{k}={v}" for k, v in EDGE_ORIENTATIONS])
def test_edge_case_orientations(kind: str, values: list[float]) -> None:
    """180° rotations, antiparallel zaxis, more than a turn, gimbal lock — in degrees."""
    orientation = Orientation(kind, np.array(values), degree=True, eulerseq="xyz")
    xml = (f'<mujoco><compiler angle="degree"/><worldbody><body name="b"'
           f'{orientation.attribute()}><geom size="0.1"/></body></worldbody></mujoco>')
    got = mujoco.MjModel.from_xml_string(xml).body("b").quat
    expected = orientation.expected_quat()
    if orientation.sign_is_definite:
        assert np.max(np.abs(expected - got)) < TOL, (expected, got)
    else:
        assert max_err_up_to_sign(expected, got) < TOL, (expected, got)


def test_site_offset_is_q_r_qconj_not_eq19_as_printed() -> None:
    """Eq. (19) erratum, on MuJoCo's data: ``site_xpos − xpos = q ⊗ r ⊗ q*`` (quat_rotate),
    and the printed ``q* ⊗ r ⊗ q`` (quat_rotate_inverse) is off by up to 2|r|.
    """
    bodies, model = build(3, "xyz", True)
    qpos = random_qpos(np.random.default_rng(8), model, N_CONFIGS)
    mj = mujoco_kinematics(model, qpos)
    ids, sids = body_ids(model, bodies), site_ids(model, bodies)
    r_body = np.array([b.site_pos for b in bodies])
    offset_world = mj["site_xpos"][:, sids] - mj["xpos"][:, ids]
    q = mj["xquat"][:, ids]
    assert np.max(np.abs(al.quat_rotate(q, r_body) - offset_world)) < TOL
    assert np.max(np.abs(al.quat_rotate_inverse(q, r_body) - offset_world)) > 0.1
    # read the other way round, eq. (19) gives body coordinates of a world vector
    assert np.max(np.abs(al.quat_rotate_inverse(q, offset_world) - r_body)) < TOL


def test_chain_comparison_catches_reversed_composition() -> None:
    """Composing ``q_parent_body ⊗ q_world_parent`` (eq. 20's order misapplied) is detected."""
    bodies, model = build(11, "xyz", False)
    qpos = random_qpos(np.random.default_rng(1), model, 8)
    mj = mujoco_kinematics(model, qpos)
    ids = body_ids(model, bodies)
    # only the static chain matters here: compare compiled body_quat composed the wrong way
    worst = 0.0
    for i, b in enumerate(bodies):
        if b.parent < 0:
            continue
        parent_q = mj["xquat"][:, ids[b.parent]]
        right = al.quat_multiply(parent_q, model.body_quat[ids[i]])
        wrong = al.quat_multiply(model.body_quat[ids[i]], parent_q)
        worst = max(worst, max_err_up_to_sign(wrong, right))
    assert worst > 0.1


def test_eulerseq_default_is_intrinsic_xyz() -> None:
    """No ``compiler eulerseq``: MuJoCo's default is 'xyz' (intrinsic), angles in degrees."""
    xml = ('<mujoco><worldbody><body name="b" euler="10 20 30">'
           '<geom size="0.1"/></body></worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_string(xml)
    expected = al.quat_from_euler(np.deg2rad([10.0, 20.0, 30.0]), "xyz", intrinsic=True)
    assert np.max(np.abs(model.body("b").quat - expected)) < TOL
    wrong = al.quat_from_euler(np.deg2rad([10.0, 20.0, 30.0]), "xyz", intrinsic=False)
    assert np.max(np.abs(model.body("b").quat - wrong)) > 0.01


def test_mixed_case_eulerseq_is_refused_by_the_translation() -> None:
    """MuJoCo accepts a mixed-case eulerseq such as 'zYx' (each letter intrinsic or
    extrinsic); it is neither, so euler_seq_from_mujoco refuses it with a message.
    """
    xml = ('<mujoco><compiler eulerseq="zYx"/><worldbody><body name="b" euler="10 20 30">'
           '<geom size="0.1"/></body></worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_string(xml)
    # MuJoCo's meaning, composed by hand: z intrinsic, Y extrinsic (left), x intrinsic
    a = np.deg2rad([10.0, 20.0, 30.0])
    qz = al.quat_from_axis_angle([0.0, 0.0, 1.0], a[0])
    qy = al.quat_from_axis_angle([0.0, 1.0, 0.0], a[1])
    qx = al.quat_from_axis_angle([1.0, 0.0, 0.0], a[2])
    by_hand = al.quat_multiply(al.quat_multiply(qy, qz), qx)
    assert np.max(np.abs(model.body("b").quat - by_hand)) < TOL
    with pytest.raises(ValueError, match="mixes lowercase"):
        al.euler_seq_from_mujoco("zYx")
