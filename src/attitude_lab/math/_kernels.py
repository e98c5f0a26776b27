"""The rotation formulas, written once on components, for one rotation and for a million.

Every operation of the math package is a *kernel* here: a function of the components of its
inputs (``w, x, y, z`` of a quaternion, the nine entries of a matrix, ...) that returns the
components of its outputs as a tuple, using only ``+ − * /``, comparisons and the functions
of a namespace ``M`` passed as the first argument. The same code runs in two ways:

- on Python floats with ``M = SCALAR``: one rotation, no array is created until the result
  (the single-input fast path of every public function, ~1–5 µs a call);
- on NumPy arrays with ``M = ARRAY``: a batch, evaluated by :func:`blockwise` on row blocks
  of a few thousand rows so that the temporaries stay in cache.

Both give the same bits. ``+ − * /`` and ``sqrt`` are correctly rounded IEEE operations in
the interpreter and in NumPy alike; a formula is evaluated in the order it is written (NumPy
does not fuse ``a * b + c``, neither does CPython). The transcendental functions (``sin``,
``cos``, ``arctan2``, ...) are NumPy's ufuncs on both paths — NumPy may use its own SIMD
code where ``math`` uses the C library (``arctan2`` differs from ``math.atan2`` in the last
bit for ~8% of inputs on AVX-512 machines), so ``math`` is never used for them. Reductions
(``np.sum``, ``matmul``, ``einsum``) are not used: their summation order is NumPy's choice.
``tests/test_math_fastpath.py`` compares the two paths on 10,000 random inputs per function.

Conditionals are ``M.where`` (``a if c else b`` on floats) and ``M.any``; both branches are
evaluated, so a kernel never relies on short-circuiting to avoid a bad operation. On floats
a division by zero raises ``ZeroDivisionError``: the fast path then hands the input to the
batch path, which raises the error message (or returns NaN) exactly as before.

Kernels on blocks see component-major data: an input of shape (n, k) arrives as k
contiguous rows of a (k, b) block, ``w, x, y, z = qT``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

#: Rows per block: 4096 rows x a few dozen float64 temporaries (32 kB each) stay in L2 cache
#: (8192 is already slower for the mid-size batches of the checks, ~25,000 rows).
BLOCK = 4096

_sin, _cos, _arctan2 = np.sin, np.cos, np.arctan2
_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_EPS = float(np.finfo(np.float64).eps)

#: Squared norms outside [N2_MIN, N2_MAX] are recomputed on components scaled by a power of
#: two (exact), so that squaring neither overflows (|q| > 1e150) nor underflows (< 1e-146).
N2_MAX = 2.0 ** 1000
N2_MIN = 2.0 ** -968


# --------------------------------------------------------------------------- namespaces
class SCALAR:
    """Functions on Python floats (the single-rotation path)."""

    sqrt = staticmethod(math.sqrt)            # correctly rounded, same as np.sqrt
    copysign = staticmethod(math.copysign)    # exact
    frexp = staticmethod(math.frexp)          # exact
    ldexp = staticmethod(math.ldexp)          # exact

    @staticmethod
    def sin(x: float) -> float:
        return float(_sin(x))

    @staticmethod
    def cos(x: float) -> float:
        return float(_cos(x))

    @staticmethod
    def atan2(y: float, x: float) -> float:
        return float(_arctan2(y, x))

    @staticmethod
    def atan2s(ys: tuple[float, ...], xs: tuple[float, ...]) -> list[float]:
        """Several ``atan2`` in one NumPy call (the same loop as on a block)."""
        return _arctan2(ys, xs).tolist()

    @staticmethod
    def where(c: bool, a: Any, b: Any) -> Any:
        return a if c else b

    any = staticmethod(bool)

    @staticmethod
    def maximum(a: float, b: float) -> float:
        return a if a >= b else b

    @staticmethod
    def select(keys: Sequence[float], rows: Sequence[tuple[Any, ...]]) -> tuple[Any, ...]:
        """The row of the first largest key (``np.argmax`` semantics)."""
        best, i = keys[0], 0
        for k in range(1, len(keys)):
            if keys[k] > best:
                best, i = keys[k], k
        return rows[i]


class ARRAY:
    """The same functions on NumPy arrays (the batch path)."""

    sqrt = staticmethod(np.sqrt)
    copysign = staticmethod(np.copysign)
    frexp = staticmethod(np.frexp)
    ldexp = staticmethod(np.ldexp)
    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    atan2 = staticmethod(np.arctan2)
    where = staticmethod(np.where)
    maximum = staticmethod(np.maximum)

    @staticmethod
    def atan2s(ys: tuple[Any, ...], xs: tuple[Any, ...]) -> list[Any]:
        return [np.arctan2(y, x) for y, x in zip(ys, xs, strict=True)]

    @staticmethod
    def any(c: Any) -> bool:
        return bool(np.any(c))

    @staticmethod
    def select(keys: Sequence[np.ndarray], rows: Sequence[tuple[Any, ...]]) -> tuple[Any, ...]:
        """Elementwise :meth:`SCALAR.select`: the row of the first largest key, by the same
        comparisons (``keys[k] > best``), so both paths pick the same row, NaN included.

        A chain of ``np.where`` (about 3x faster than stacking the candidates and gathering
        with ``argmax`` on the checks' blocks, whose choice rarely changes from row to row).
        """
        best = keys[0]
        out = list(rows[0])
        for key, row in zip(keys[1:], rows[1:], strict=True):
            m = key > best
            best = np.where(m, key, best)
            out = [np.where(m, r, o) for r, o in zip(row, out, strict=True)]
        return tuple(out)


def blockwise(kernel: Callable[..., Sequence[Any]], inputs: Sequence[np.ndarray],
              out_dims: Sequence[int], block: int = BLOCK, **static: Any) -> list[np.ndarray]:
    """Evaluate ``kernel(ARRAY, *components, **static)`` on row blocks; return the outputs.

    ``inputs`` are 2-D (n, k_i) arrays (broadcast views are fine), all with the same n. The
    kernel returns ``sum(out_dims)`` components (a tuple, or one value): arrays of the
    block's length, or Python numbers for constants. They are returned as (n, d_j) float64
    arrays, one per entry of ``out_dims``.
    """
    n = inputs[0].shape[0]
    outs = [np.empty((n, d)) for d in out_dims]
    if n == 0:
        return outs
    b = min(block, n)
    # an input broadcast along the rows (stride 0: a constant vector, a fixed axis) enters
    # the kernel as NumPy scalars: the same IEEE operations, without copying it per block
    # and with scalar-by-array arithmetic (np.float64, never Python floats, so that a
    # division by zero gives inf under errstate as on arrays, not ZeroDivisionError)
    const = [n > 1 and a.strides[0] == 0 for a in inputs]
    fixed = [list(np.asarray(a[0], dtype=np.float64)) if c else None
             for a, c in zip(inputs, const, strict=True)]
    bufs = [None if c else np.empty((a.shape[1], b))     # component-major input blocks
            for a, c in zip(inputs, const, strict=True)]
    tmp = np.empty((sum(out_dims), b))                    # component-major output block
    for s in range(0, n, b):
        e = min(s + b, n)
        m = e - s
        comps: list[Any] = []
        for a, buf, f in zip(inputs, bufs, fixed, strict=True):
            if buf is None:
                comps.extend(f)
                continue
            np.copyto(buf[:, :m], a[s:e].T)
            comps.extend(buf[:, :m])
        res = kernel(ARRAY, *comps, **static)
        if not isinstance(res, tuple):
            res = (res,)
        for j, r in enumerate(res):
            tmp[j, :m] = r
        c = 0
        for o, d in zip(outs, out_dims, strict=True):
            np.copyto(o[s:e], tmp[c:c + d, :m].T)
            c += d
        if c != len(res):
            raise ValueError(f"kernel returned {len(res)} components, expected {c}")
    return outs


# --------------------------------------------------------------------------- quaternions
def norm2(M: Any, w: Any, x: Any, y: Any, z: Any) -> Any:
    """``w² + x² + y² + z²``."""
    return w * w + x * x + y * y + z * z


def pow2_rescale(M: Any, n2: Any, comps: tuple[Any, ...]) -> tuple[tuple[Any, ...], Any, Any]:
    """Components scaled by an exact power of two where ``n2`` would over/underflow.

    Returns ``(scaled components, their squared norm, e)``: ``comps · 2^-e`` with ``e = 0``
    where ``n2`` is within [N2_MIN, N2_MAX] (those results keep their bits) and elsewhere
    the ``e`` that puts the largest |component| in [0.5, 1). Zero stays zero (e = 0).
    Undo with ``M.ldexp(value, e)`` (a length) or ``M.ldexp(value, -e)`` (an inverse).
    ``e`` is None when no component needed scaling (nothing to undo).
    """
    bad = (n2 > N2_MAX) | (n2 < N2_MIN)
    if not M.any(bad):
        return comps, n2, None
    m = abs(comps[0])
    for c in comps[1:]:
        m = M.maximum(m, abs(c))
    e = M.where(bad, M.frexp(m)[1], 0)
    comps = tuple(M.ldexp(c, -e) for c in comps)
    n2 = comps[0] * comps[0]
    for c in comps[1:]:
        n2 = n2 + c * c
    return comps, n2, e


def quat_norm(M: Any, w: Any, x: Any, y: Any, z: Any) -> Any:
    """``|q|`` without overflow or underflow (``sqrt(n2)`` where that is exact)."""
    n2 = w * w + x * x + y * y + z * z
    _, n2, e = pow2_rescale(M, n2, (w, x, y, z))
    n = M.sqrt(n2)
    return n if e is None else M.ldexp(n, e)


def quat_unit(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """``q / |q|`` and ``|q|`` (scaled where needed): 5 components."""
    n2 = w * w + x * x + y * y + z * z
    if M.any((n2 > N2_MAX) | (n2 < N2_MIN)):   # (the test of pow2_rescale, inlined: hot)
        (w, x, y, z), n2, e = pow2_rescale(M, n2, (w, x, y, z))
        n = M.sqrt(n2)
        return w / n, x / n, y / n, z / n, M.ldexp(n, e)
    n = M.sqrt(n2)
    return w / n, x / n, y / n, z / n, n


def quat_multiply(M: Any, pw: Any, px: Any, py: Any, pz: Any,
                  qw: Any, qx: Any, qy: Any, qz: Any) -> tuple[Any, ...]:
    """Hamilton product ``p ⊗ q`` (eq. 12)."""
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def quat_conjugate(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    return w, -x, -y, -z


def quat_product_matrix(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """``Q(p)`` of eq. (14), row-major."""
    return (w, -x, -y, -z,
            x, w, -z, y,
            y, z, w, -x,
            z, -y, x, w)


def quat_inverse(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """``q* / |q|²`` and the (scaled) squared norm, 0 only for q = 0: 5 components."""
    n2 = w * w + x * x + y * y + z * z
    (w, x, y, z), n2, e = pow2_rescale(M, n2, (w, x, y, z))
    if e is None:
        return w / n2, -x / n2, -y / n2, -z / n2, n2
    # with q' = q 2^-e: q'* / |q'|² · 2^-e = q* / |q|²
    return (M.ldexp(w / n2, -e), M.ldexp(-x / n2, -e), M.ldexp(-y / n2, -e),
            M.ldexp(-z / n2, -e), n2)


def quat_canonical(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """The sign with ``w > 0`` (for ``w == 0``: first non-zero of x, y, z positive)."""
    lead = M.where(w != 0, w, M.where(x != 0, x, M.where(y != 0, y, z)))
    neg = lead < 0
    return M.where(neg, -w, w), M.where(neg, -x, x), M.where(neg, -y, y), M.where(neg, -z, z)


def quat_rotate(M: Any, w: Any, ux: Any, uy: Any, uz: Any, vx: Any, vy: Any, vz: Any,
                conjugate: bool = False) -> tuple[Any, ...]:
    """``v + 2w (u × v) + 2u × (u × v)`` = q ⊗ [0, v] ⊗ q* for a unit q = (w, u).

    ``conjugate=True`` rotates by q* (u negated).
    """
    if conjugate:
        ux, uy, uz = -ux, -uy, -uz
    tx = 2.0 * (uy * vz - uz * vy)
    ty = 2.0 * (uz * vx - ux * vz)
    tz = 2.0 * (ux * vy - uy * vx)
    return (vx + w * tx + (uy * tz - uz * ty),
            vy + w * ty + (uz * tx - ux * tz),
            vz + w * tz + (ux * ty - uy * tx))


def matrix_from_quat(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """Row-major rotation matrix of q (any non-zero norm, ``s = 2 / |q|²``), then ``|q|²``.

    The caller checks the returned squared norm (zero gives a division by zero here).
    """
    n2 = w * w + x * x + y * y + z * z
    s = 2.0 / n2
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    return (1.0 - (yy + zz), xy - wz, xz + wy,
            xy + wz, 1.0 - (xx + zz), yz - wx,
            xz - wy, yz + wx, 1.0 - (xx + yy),
            n2)


def rotation_stats(M: Any, r00: Any, r01: Any, r02: Any, r10: Any, r11: Any, r12: Any,
                   r20: Any, r21: Any, r22: Any) -> tuple[Any, Any]:
    """``max |RᵀR − I|`` (from the column dot products) and ``det R``."""
    c0c0 = r00 * r00 + r10 * r10 + r20 * r20 - 1.0
    c1c1 = r01 * r01 + r11 * r11 + r21 * r21 - 1.0
    c2c2 = r02 * r02 + r12 * r12 + r22 * r22 - 1.0
    c0c1 = r00 * r01 + r10 * r11 + r20 * r21
    c0c2 = r00 * r02 + r10 * r12 + r20 * r22
    c1c2 = r01 * r02 + r11 * r12 + r21 * r22
    err = abs(c0c0)
    for c in (c1c1, c2c2, c0c1, c0c2, c1c2):
        err = M.maximum(err, abs(c))
    det = (r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20)
           + r02 * (r10 * r21 - r11 * r20))
    return err, det


def quat_from_matrix(M: Any, r00: Any, r01: Any, r02: Any, r10: Any, r11: Any, r12: Any,
                     r20: Any, r21: Any, r22: Any) -> tuple[Any, ...]:
    """Shepperd's method, branch-free; then ``max |RᵀR − I|`` and ``det R``: 6 components.

    The four candidate vectors (each proportional to the quaternion, one per largest
    component of ``4w², 4x², 4y², 4z²``) are formed and the best-conditioned one is taken;
    the result is normalized with ``w >= 0``.
    """
    tr = r00 + r11 + r22
    d21, d02, d10 = r21 - r12, r02 - r20, r10 - r01
    s10, s02, s21 = r10 + r01, r02 + r20, r21 + r12
    k0 = 1.0 + tr
    k1 = 1.0 + 2.0 * r00 - tr
    k2 = 1.0 + 2.0 * r11 - tr
    k3 = 1.0 + 2.0 * r22 - tr
    a, b, c, d = M.select((k0, k1, k2, k3), ((k0, d21, d02, d10), (d21, k1, s10, s02),
                                             (d02, s10, k2, s21), (d10, s02, s21, k3)))
    scale = M.copysign(1.0, a) / M.sqrt(a * a + b * b + c * c + d * d)
    err, det = rotation_stats(M, r00, r01, r02, r10, r11, r12, r20, r21, r22)
    return a * scale, b * scale, c * scale, d * scale, err, det


def quat_from_axis_angle(M: Any, ax: Any, ay: Any, az: Any, angle: Any) -> tuple[Any, ...]:
    """``(cos(θ/2), ê sin(θ/2))`` with ê = axis / |axis| (scaled where |axis|² would
    over/underflow), then ``|axis|`` (scaled; 0 only for a zero axis): 5 components."""
    n2 = ax * ax + ay * ay + az * az
    (ax, ay, az), n2, _ = pow2_rescale(M, n2, (ax, ay, az))
    n = M.sqrt(n2)
    half = 0.5 * angle
    s = M.sin(half) / n
    return M.cos(half), ax * s, ay * s, az * s, n


def axis_angle_from_quat(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """Axis (3) and angle in [0, π] of a unit quaternion; axis (1, 0, 0) for no rotation."""
    w, x, y, z = quat_canonical(M, w, x, y, z)
    n = M.sqrt(x * x + y * y + z * z)
    angle = 2.0 * M.atan2(n, w)
    safe = n > 0
    nn = M.where(safe, n, 1.0)
    return (M.where(safe, x / nn, 1.0), M.where(safe, y / nn, 0.0), M.where(safe, z / nn, 0.0),
            angle)


def quat_exp(M: Any, rx: Any, ry: Any, rz: Any) -> tuple[Any, ...]:
    """``(cos(θ/2), r sin(θ/2)/θ)`` for the rotation vector r, θ = |r| (no overflow).

    ``sin(θ/2)/θ = ½ sinc(θ/(2π))`` computed as NumPy's ``sinc`` does, exact at θ = 0.
    """
    n2 = rx * rx + ry * ry + rz * rz
    if M.any((n2 > N2_MAX) | (n2 < N2_MIN)):   # (the test of pow2_rescale, inlined: hot)
        _, n2, e = pow2_rescale(M, n2, (rx, ry, rz))
        theta = M.ldexp(M.sqrt(n2), e)
    else:
        theta = M.sqrt(n2)
    half = 0.5 * theta
    y = _PI * (half / _PI)
    y = M.where(y != 0, y, _EPS)
    k = 0.5 * (M.sin(y) / y)
    return M.cos(half), rx * k, ry * k, rz * k


def quat_log(M: Any, w: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """Rotation vector of a unit quaternion, |θ| in [0, π]."""
    sign = M.where(w < 0, -1.0, 1.0)
    w = w * sign
    x, y, z = x * sign, y * sign, z * sign
    n = M.sqrt(x * x + y * y + z * z)
    safe = n > 0
    k = M.where(safe, 2.0 * M.atan2(n, w) / M.where(safe, n, 1.0), 2.0 / M.maximum(w, 1.0))
    return x * k, y * k, z * k


def quat_angle_between(M: Any, pw: Any, px: Any, py: Any, pz: Any,
                       qw: Any, qx: Any, qy: Any, qz: Any) -> Any:
    """``2 atan2(|vec(p* ⊗ q)|, |w(p* ⊗ q)|)`` for unit p, q."""
    dw, dx, dy, dz = quat_multiply(M, pw, -px, -py, -pz, qw, qx, qy, qz)
    n = M.sqrt(dx * dx + dy * dy + dz * dz)
    return 2.0 * M.atan2(n, abs(dw))


def quat_slerp(M: Any, pw: Any, px: Any, py: Any, pz: Any, qw: Any, qx: Any, qy: Any,
               qz: Any, t: Any) -> tuple[Any, ...]:
    """``p ⊗ exp(t · log(p* ⊗ q'))`` with ``q' = ±q``, ``p · q' >= 0``; p, q unit: 4 + 1.

    The fifth component is 0, or NaN where ``t · log(p* ⊗ q')`` is not finite (``t`` so
    large that it overflows).
    """
    dot = pw * qw + px * qx + py * qy + pz * qz
    neg = dot < 0
    qw, qx, qy, qz = (M.where(neg, -qw, qw), M.where(neg, -qx, qx), M.where(neg, -qy, qy),
                      M.where(neg, -qz, qz))
    d = quat_multiply(M, pw, -px, -py, -pz, qw, qx, qy, qz)
    dw, dx, dy, dz, _ = quat_unit(M, *d)
    rx, ry, rz = quat_log(M, dw, dx, dy, dz)
    rx, ry, rz = rx * t, ry * t, rz * t
    flag = rx * 0.0 + ry * 0.0 + rz * 0.0   # NaN iff a component is not finite
    return (*quat_multiply(M, pw, px, py, pz, *quat_exp(M, rx, ry, rz)), flag)


def quat_integrate(M: Any, w: Any, x: Any, y: Any, z: Any, ox: Any, oy: Any, oz: Any,
                   dt: Any, *, body: bool) -> tuple[Any, ...]:
    """``q ⊗ exp(ω dt/2)`` (body) or ``exp(ω dt/2) ⊗ q`` (world), normalized; unit q: 4 + 1.

    The fifth component is 0, or NaN where ``ω dt`` is not finite (the caller checks).
    """
    rx, ry, rz = ox * dt, oy * dt, oz * dt
    flag = rx * 0.0 + ry * 0.0 + rz * 0.0   # NaN iff a component is not finite
    d = quat_exp(M, rx, ry, rz)
    o = quat_multiply(M, w, x, y, z, *d) if body else quat_multiply(M, *d, w, x, y, z)
    n = M.sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3])
    return o[0] / n, o[1] / n, o[2] / n, o[3] / n, flag


# --------------------------------------------------------------------------- Euler angles
def quat_from_euler(M: Any, a0: Any, a1: Any, a2: Any, *, axes: tuple[int, int, int],
                    intrinsic: bool) -> tuple[Any, ...]:
    """``q0 ⊗ q1 ⊗ q2`` (intrinsic) or ``q2 ⊗ q1 ⊗ q0`` (extrinsic), each an elementary
    rotation about ``axes[i]`` by angle ``a_i``, multiplied out with their sparsity."""
    half = (0.5 * a0, 0.5 * a1, 0.5 * a2)
    c = [M.cos(h) for h in half]
    s = [M.sin(h) for h in half]
    order = (0, 1, 2) if intrinsic else (2, 1, 0)
    i0 = order[0]
    q = [c[i0], 0.0, 0.0, 0.0]
    q[1 + axes[i0]] = s[i0]
    for k in order[1:]:
        ax = axes[k]
        ck, sk = c[k], s[k]
        w, v = q[0], q[1:]
        # (w, v) ⊗ (ck, sk e_ax) = (w ck − sk v_ax, ck v + w sk e_ax + sk (v × e_ax))
        out = [w * ck - sk * v[ax], v[0] * ck, v[1] * ck, v[2] * ck]
        out[1 + ax] = out[1 + ax] + w * sk
        j, m = (ax + 1) % 3, (ax + 2) % 3
        # v × e_ax: component j gets v_m, component m gets −v_j
        out[1 + j] = out[1 + j] + sk * v[m]
        out[1 + m] = out[1 + m] - sk * v[j]
        q = out
    return tuple(q)


def euler_from_quat(M: Any, w: Any, x: Any, y: Any, z: Any, *, i: int, j: int, k: int,
                    symmetric: bool, sign: int, intrinsic: bool, lock_tol: float,
                    exact_tol: float) -> tuple[Any, ...]:
    """Bernardes–Viollet decomposition of a quaternion (any non-zero scale).

    ``i, j, k`` are the axes of the equivalent EXTRINSIC sequence (k already replaced for
    symmetric sequences), ``sign`` the permutation parity. Rotations whose middle angle is
    within ``lock_tol`` of the singularity are flagged; within ``exact_tol`` (where the split
    of first and third angle is lost to rounding) the third angle is set to 0. Returns the
    3 angles in the caller's order (first/third in (−π, π]), the lock flag and ``|q|²``.
    """
    v = (x, y, z)
    qi, qj, qk = v[i], v[j], v[k] * sign
    if symmetric:
        a, b, c, d = w, qi, qj, qk
    else:
        a, b, c, d = w - qj, qi + qk, qj + w, qk - qi
    half_mid, half_sum, half_diff = M.atan2s((M.sqrt(c * c + d * d), b, d),
                                             (M.sqrt(a * a + b * b), a, c))
    mid = 2.0 * half_mid
    lock = (abs(mid) <= lock_tol) | (abs(mid - _PI) <= lock_tol)
    # the angle about the first axis of the extrinsic sequence is half_sum − half_diff
    if intrinsic:
        out0, out2 = half_sum + half_diff, half_sum - half_diff
    else:
        out0, out2 = half_sum - half_diff, half_sum + half_diff
    lock0 = abs(mid) <= exact_tol
    lockpi = abs(mid - _PI) <= exact_tol
    exact = lock0 | lockpi
    if M.any(exact):
        # only the sum (at 0) or difference (at π) is defined: third angle := 0
        out2 = M.where(exact, 0.0, out2)
        out0 = M.where(lock0, 2.0 * half_sum,
                       M.where(lockpi, (2.0 * half_diff) * (1.0 if intrinsic else -1.0), out0))
    out1 = mid
    if not symmetric:
        if intrinsic:
            out0 = out0 * sign
        else:
            out2 = out2 * sign
        out1 = out1 - _HALF_PI
    angles = []
    for a_ in (out0, out1, out2):
        a_ = M.where(a_ <= -_PI, a_ + _TWO_PI, a_)
        angles.append(M.where(a_ > _PI, a_ - _TWO_PI, a_))
    return angles[0], angles[1], angles[2], lock, w * w + x * x + y * y + z * z


# --------------------------------------------------------------------------- matrices
def basic_rotation(M: Any, angle: Any, *, axis: int) -> tuple[Any, ...]:
    """Rotation about x, y or z (eq. 5), row-major."""
    c, s = M.cos(angle), M.sin(angle)
    if axis == 0:
        return (1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    if axis == 1:
        return (c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


def skew(M: Any, x: Any, y: Any, z: Any) -> tuple[Any, ...]:
    """Cross-product matrix, row-major."""
    return (0.0, -z, y, z, 0.0, -x, -y, x, 0.0)


def matmul33(M: Any, *ab: Any) -> tuple[Any, ...]:
    """``A @ B`` of row-major 3x3 matrices given as 18 components (sums left to right)."""
    a, b = ab[:9], ab[9:]
    return tuple(a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c]
                 for r in range(3) for c in range(3))


def rotation_angle_between(M: Any, *ab: Any) -> Any:
    """Angle of ``R1ᵀ R2``: ``atan2(|vee(skew part)|, (tr − 1)/2)`` (18 components in)."""
    a, b = ab[:9], ab[9:]

    def d(r: int, c: int) -> Any:   # (R1ᵀ R2)[r, c]
        return a[r] * b[c] + a[3 + r] * b[3 + c] + a[6 + r] * b[6 + c]

    cos = 0.5 * (d(0, 0) + d(1, 1) + d(2, 2) - 1.0)
    ex, ey, ez = d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1)
    sin = 0.5 * M.sqrt(ex * ex + ey * ey + ez * ez)
    return M.atan2(sin, cos)


# --------------------------------------------------------------------------- transforms
def transform_from(M: Any, *rp: Any) -> tuple[Any, ...]:
    """``[[R, p], [0, 1]]`` row-major from 9 + 3 components."""
    r, p = rp[:9], rp[9:]
    return (r[0], r[1], r[2], p[0], r[3], r[4], r[5], p[1], r[6], r[7], r[8], p[2],
            0.0, 0.0, 0.0, 1.0)


def transform_last_row_error(M: Any, *t: Any) -> Any:
    """``max |T[3, :] − (0, 0, 0, 1)|`` of a row-major 4x4 (16 components in)."""
    err = M.maximum(M.maximum(abs(t[12]), abs(t[13])), abs(t[14]))
    return M.maximum(err, abs(t[15] - 1.0))


def transform_inverse(M: Any, *t: Any) -> tuple[Any, ...]:
    """``[[Rᵀ, −Rᵀ p], [0, 1]]`` of a row-major 4x4 (16 components in and out)."""
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = t[:12]
    return (r00, r10, r20, -(r00 * px + r10 * py + r20 * pz),
            r01, r11, r21, -(r01 * px + r11 * py + r21 * pz),
            r02, r12, r22, -(r02 * px + r12 * py + r22 * pz),
            0.0, 0.0, 0.0, 1.0)


def transform_points(M: Any, *tp: Any) -> tuple[Any, ...]:
    """``R p + t`` from a row-major 4x4 (16 components) and a point (3)."""
    r00, r01, r02, tx, r10, r11, r12, ty, r20, r21, r22, tz = tp[:12]
    px, py, pz = tp[16:19]
    return (r00 * px + r01 * py + r02 * pz + tx,
            r10 * px + r11 * py + r12 * pz + ty,
            r20 * px + r21 * py + r22 * pz + tz)


def run(kernel: Callable[..., Sequence[Any]], inputs: Sequence[tuple[np.ndarray, tuple[int, ...]]],
        shape: tuple[int, ...], out_dims: Sequence[int], **static: Any) -> list[np.ndarray]:
    """:func:`blockwise` on validated arrays broadcast to the batch shape ``shape``.

    ``inputs`` are ``(array, item_shape)`` pairs, e.g. ``(q, (4,))``, ``(R, (3, 3))``,
    ``(angle, ())``. Returns (n, d_j) outputs, n = prod(shape).
    """
    n = math.prod(shape)
    flat = [np.broadcast_to(a, (*shape, *tail)).reshape(n, math.prod(tail))
            for a, tail in inputs]
    return blockwise(kernel, flat, out_dims, **static)
