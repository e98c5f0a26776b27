"""Quaternion operations for the per-step flight loop, in two interchangeable backends.

The estimators (:mod:`attitude_lab.flight.estimation`) and the attitude controllers
(:mod:`attitude_lab.flight.control`) are written once, against the small set of operations
below, and run with either backend:

- :data:`PROJECT` calls the project's vectorized math (``attitude_lab.quat_multiply``,
  ``quat_rotate``, ``quat_integrate``, ...): the reference implementation.
- :data:`FLOAT` does the same arithmetic on Python floats (tuples). A feedback loop has to
  run once per simulation step on ONE quaternion, where a NumPy call costs 3–60 µs of
  overhead (validation, array creation) against ~0.3 µs of float arithmetic. This backend
  is the default in the loop; ``tests/test_flight_estimation.py`` runs whole flights with
  both backends and requires the same estimates and controls (to rounding).

Conventions (docs/conventions.md): quaternions (w, x, y, z), Hamilton product,
``rotate(q_a_b, v_b) -> v_a``, ``integrate(q_world_body, omega_body, dt)`` is the exact
``q ⊗ exp(ω dt / 2)`` that MuJoCo's integrator applies.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import attitude_lab as al

Quat = Any  # tuple of 4 floats (FLOAT) or (4,) array (PROJECT)
Vec = Any   # tuple of 3 floats or (3,) array


class FloatOps:
    """Plain-float implementations (tuples in, tuples out); see the module docstring."""

    name = "float"

    @staticmethod
    def multiply(p: Quat, q: Quat) -> tuple[float, float, float, float]:
        """Hamilton product ``p ⊗ q``."""
        pw, px, py, pz = p
        qw, qx, qy, qz = q
        return (pw * qw - px * qx - py * qy - pz * qz,
                pw * qx + px * qw + py * qz - pz * qy,
                pw * qy - px * qz + py * qw + pz * qx,
                pw * qz + px * qy - py * qx + pz * qw)

    @staticmethod
    def conjugate(q: Quat) -> tuple[float, float, float, float]:
        return (q[0], -q[1], -q[2], -q[3])

    @staticmethod
    def normalize(q: Quat) -> tuple[float, float, float, float]:
        w, x, y, z = q
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if n == 0.0:
            raise ValueError("q has zero norm; a zero quaternion is not a rotation")
        return (w / n, x / n, y / n, z / n)

    @staticmethod
    def rotate(q: Quat, v: Vec) -> tuple[float, float, float]:
        """``q ⊗ [0, v] ⊗ q*`` (v in b-coordinates -> a-coordinates for ``q = q_a_b``)."""
        w, ux, uy, uz = q
        vx, vy, vz = v
        tx = 2.0 * (uy * vz - uz * vy)
        ty = 2.0 * (uz * vx - ux * vz)
        tz = 2.0 * (ux * vy - uy * vx)
        return (vx + w * tx + (uy * tz - uz * ty),
                vy + w * ty + (uz * tx - ux * tz),
                vz + w * tz + (ux * ty - uy * tx))

    @staticmethod
    def rotate_inverse(q: Quat, v: Vec) -> tuple[float, float, float]:
        """``q* ⊗ [0, v] ⊗ q`` (a-coordinates -> b-coordinates for ``q = q_a_b``)."""
        return FloatOps.rotate((q[0], -q[1], -q[2], -q[3]), v)

    @staticmethod
    def exp(r: Vec) -> tuple[float, float, float, float]:
        """Unit quaternion of a rotation vector (axis times angle, radians)."""
        rx, ry, rz = r
        theta = math.sqrt(rx * rx + ry * ry + rz * rz)
        half = 0.5 * theta
        k = math.sin(half) / theta if theta > 1e-8 else 0.5 - theta * theta / 48.0
        return (math.cos(half), rx * k, ry * k, rz * k)

    @staticmethod
    def integrate(q: Quat, omega_body: Vec, dt: float) -> tuple[float, float, float, float]:
        """``normalize(q ⊗ exp(omega_body · dt / 2))`` (body-frame angular velocity)."""
        d = FloatOps.exp((omega_body[0] * dt, omega_body[1] * dt, omega_body[2] * dt))
        return FloatOps.normalize(FloatOps.multiply(q, d))

    @staticmethod
    def euler_zyx(q: Quat) -> tuple[float, float, float]:
        """Intrinsic ZYX angles (yaw ψ, pitch θ, roll φ) of a unit quaternion.

        Ranges as ``attitude_lab.euler_from_quat(q, "zyx", intrinsic=True)``: ψ, φ in
        (−π, π], θ in [−π/2, π/2]; at gimbal lock (|θ| = π/2 within 1e-7) φ := 0 and ψ takes
        the rest. The asin argument is clipped and the lock handled: the textbook formula is
        wrong by up to π there (../shared/notes/verified-facts.md).
        """
        w, x, y, z = q
        s = 2.0 * (w * y - x * z)
        s = 1.0 if s > 1.0 else (-1.0 if s < -1.0 else s)
        # accurate near ±π/2: theta from atan2 of the two halves
        c = math.sqrt(max(0.0, (w * w + z * z - x * x - y * y) ** 2
                          + 4.0 * (w * x + y * z) ** 2))
        theta = math.atan2(s, c)
        if abs(abs(theta) - 0.5 * math.pi) <= 1e-7:
            # gimbal lock: only psi ∓ phi is defined; phi := 0
            if theta > 0:
                psi = -2.0 * math.atan2(x, w)
            else:
                psi = 2.0 * math.atan2(x, w)
            psi = math.atan2(math.sin(psi), math.cos(psi))
            return (psi, theta, 0.0)
        psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        return (psi, theta, phi)


class ProjectOps:
    """The same operations through the project's vectorized math (arrays in, arrays out)."""

    name = "project"

    @staticmethod
    def multiply(p: Quat, q: Quat) -> np.ndarray:
        return al.quat_multiply(p, q)

    @staticmethod
    def conjugate(q: Quat) -> np.ndarray:
        return al.quat_conjugate(q)

    @staticmethod
    def normalize(q: Quat) -> np.ndarray:
        return al.quat_normalize(q)

    @staticmethod
    def rotate(q: Quat, v: Vec) -> np.ndarray:
        return al.quat_rotate(q, v)

    @staticmethod
    def rotate_inverse(q: Quat, v: Vec) -> np.ndarray:
        return al.quat_rotate_inverse(q, v)

    @staticmethod
    def exp(r: Vec) -> np.ndarray:
        return al.quat_exp(r)

    @staticmethod
    def integrate(q: Quat, omega_body: Vec, dt: float) -> np.ndarray:
        return al.quat_integrate(q, omega_body, dt, frame="body")

    @staticmethod
    def euler_zyx(q: Quat) -> np.ndarray:
        angles, _ = al.euler_from_quat(q, "zyx", intrinsic=True, return_lock=True)
        return angles


FLOAT = FloatOps()
PROJECT = ProjectOps()
BACKENDS = {"float": FLOAT, "project": PROJECT}


def get_ops(name: str) -> FloatOps | ProjectOps:
    """The backend called ``name`` (``"float"`` or ``"project"``)."""
    try:
        return BACKENDS[name]
    except KeyError:
        raise ValueError(f"unknown math backend {name!r}; expected one of "
                         f"{', '.join(BACKENDS)}") from None
