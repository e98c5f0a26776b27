"""Row hashes of a recording's MuJoCo data: one uint64 per step over every captured array.

The recorder stores :func:`row_hash` of each step (computed from its packed arrays by
:class:`HashPlan`); the reader recomputes it over the rows it read and rebuilt, so that a
corrupt stored value and a rebuilt value off by one bit are both detected.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from attitude_lab.record.schema import HASHED_FIELDS, dense_layout


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64 finalizer on uint64 (wrapping arithmetic): well-mixed constants."""
    with np.errstate(over="ignore"):
        z = x + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


_HASH_KEYS: dict[tuple[int, int], np.ndarray] = {}


def _words(a: Any, n: int) -> np.ndarray:
    """The float64 bit patterns of ``a`` as an (n, words) uint64 array: a view where the
    rows' words are contiguous (the harness's chunks view MuJoCo's output rows), else a
    copy."""
    a = np.asarray(a, dtype=np.float64).reshape(n, -1)
    if a.strides[-1] != 8:
        a = np.ascontiguousarray(a)
    return a.view(np.uint64)


def _dot(words: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """``words @ keys`` mod 2^64, (n, w) x (w,) -> (n,): einsum's loop (~2x NumPy's integer
    matmul, on strided rows too)."""
    return np.einsum("ij,j->i", words, keys)


def _hash_keys(field_index: int, width: int) -> np.ndarray:
    """Odd uint64 multipliers for one field's ``width`` words (fixed: part of the format)."""
    key = (field_index, width)
    k = _HASH_KEYS.get(key)
    if k is None:
        ids = np.uint64(field_index) << np.uint64(32) | np.arange(width, dtype=np.uint64)
        k = _splitmix64(ids) | np.uint64(1)
        _HASH_KEYS[key] = k
    return k


def row_hash(chunk: Any) -> np.ndarray:
    """One uint64 per row: a position-weighted sum (mod 2^64) of the float64 bit patterns of
    every :data:`HASHED_FIELDS` array of the row.

    ``sum_f sum_i bits(f)[i] * K_f[i]`` with fixed odd multipliers ``K``: any single changed
    word changes the hash (odd multipliers are invertible mod 2^64), and so does a swap of
    two words (a transposed matrix, x, y, z, w order). Products carry bits only upwards, so
    changes confined to the sign bits of an even number of words cancel: two zeros of
    flipped sign (-0.0 for 0.0) go unseen, which is why the rebuild reproduces the capture's
    signed zeros itself (:func:`predict_kinematics`). Mixing the high bits in first would
    close that gap at 2.5x the cost (28 instead of 11 ms per 100,000 rows of 134 words).
    Not cryptographic: it detects corruption and rebuild errors, not tampering.

    Parameters
    ----------
    chunk : Chunk (or any object with the :data:`HASHED_FIELDS` attributes)

    Returns
    -------
    (n,) uint64 array
    """
    n = len(chunk.step)
    h = np.zeros(n, dtype=np.uint64)
    for i, f in enumerate(HASHED_FIELDS):
        a = np.asarray(getattr(chunk, f), dtype=np.float64)
        if a.size == 0:
            continue
        words = _words(a, n)
        with np.errstate(over="ignore"):
            h += _dot(words, _hash_keys(i, words.shape[1]))
    return h


class HashPlan:
    """:func:`row_hash` computed from the recorder's packed arrays, without regrouping them.

    The hash is a sum of word x key products, so any grouping of the words gives the same
    value as long as every word keeps its key: the keys are laid out here to match the dense
    matrix (:func:`dense_layout`, bodies 1..nbody-1), the world body's xpos/xquat, and the
    other fields whole. Wide products are cheaper (~0.5 ns per word at 74 words, 1-4 ns at
    1-6 words), and the dense matrix is already contiguous. The other fields are hashed where
    they are (views of MuJoCo's output rows), without a copy.
    """

    def __init__(self, info: Any) -> None:
        nb = info.nbody
        width = {"time": 1, "qpos": info.nq, "qvel": info.nv, "ctrl": info.nu,
                 "sensordata": sum(w for f, w in dense_layout(info) if f == "sensordata"),
                 "xpos": 3 * nb, "xquat": 4 * nb, "xmat": 9 * nb, "site_xpos": 3 * info.nsite,
                 "site_xmat": 9 * info.nsite, "qpos_next": info.nq, "qvel_next": info.nv}
        keys = {f: _hash_keys(i, width[f]) for i, f in enumerate(HASHED_FIELDS)}
        parts = []
        for f, _w in dense_layout(info):
            k = keys[f]
            parts.append(k[3:] if f == "xpos" else k[4:] if f == "xquat" else k)
        self.dense = np.concatenate(parts)
        self.world = np.concatenate([keys["xpos"][:3], keys["xquat"][:4]])
        self.whole = {f: keys[f] for f in ("xmat", "site_xpos", "site_xmat", "qpos_next",
                                           "qvel_next")}

    def __call__(self, dense: np.ndarray, world_pose: np.ndarray, chunk: Any) -> np.ndarray:
        """The row hash of a chunk from its dense matrix (n, W), the world body's pose
        (n, 7: xpos, xquat) and the chunk's other fields; equal to ``row_hash(chunk)``."""
        n = dense.shape[0]
        with np.errstate(over="ignore"):
            h = _dot(dense.view(np.uint64), self.dense)
            h += _dot(_words(world_pose, n), self.world)
            for f, k in self.whole.items():
                if k.size:
                    h += _dot(_words(getattr(chunk, f), n), k)
        return h
