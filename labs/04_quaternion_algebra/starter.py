"""Lab 04 - Quaternion algebra: Hamilton product, Q(p), conjugate, norm, inverse (eqs. 8-17).

Implement every function with NumPy only. Grade with ``attitude-lab grade 04 starter.py``.

Conventions (docs/conventions.md): a quaternion is a (4,) float64 array in SCALAR-FIRST order
(w, x, y, z) = (q0, q1, q2, q3) as in eq. (10) and MuJoCo; the product is Hamilton's
(i² = j² = k² = ijk = -1, eq. 9). Inputs need NOT have unit norm unless stated.
"""

import numpy as np


def quat_multiply(p, q):
    """Hamilton product p ⊗ q (eq. 12).

    Parameters
    ----------
    p, q : (4,) arrays
        (w, x, y, z), any norm.

    Returns
    -------
    (4,) array
        p ⊗ q, (w, x, y, z). For rotations: apply q first, then p (q_a_c = q_a_b ⊗ q_b_c).
    """
    raise NotImplementedError


def quat_product_matrix(p):
    """The matrix Q(p) with Q(p) @ q = p ⊗ q (eqs. 13-14).

    Parameters
    ----------
    p : (4,) array

    Returns
    -------
    Q : (4, 4) array
    """
    raise NotImplementedError


def quat_conjugate(q):
    """Conjugate q* (eq. 11): the vector part negated. (4,) -> (4,)."""
    raise NotImplementedError


def quat_norm(q):
    """Norm ||q|| (eq. 15). (4,) -> float."""
    raise NotImplementedError


def quat_inverse(q):
    """Inverse q⁻¹ (eq. 16) of a quaternion of any non-zero norm.

    Returns
    -------
    (4,) array
        With q ⊗ q⁻¹ = q⁻¹ ⊗ q = (1, 0, 0, 0) (eq. 17).
    """
    raise NotImplementedError
