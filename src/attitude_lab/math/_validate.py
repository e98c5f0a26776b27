"""Input validation shared by the math modules: shapes, dtypes, finiteness, messages.

Every message names the argument, what was expected and what was found, e.g.
``"q must have shape (..., 4), got (3,)"`` or ``"angles contain NaN at index 2"``.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def format_index(flat_index: int, batch_shape: tuple[int, ...]) -> str:
    """``" at index 7"`` / ``" at index (1, 0)"`` / ``""`` for a scalar batch."""
    if len(batch_shape) == 0:
        return ""
    idx = np.unravel_index(int(flat_index), batch_shape)
    if len(idx) == 1:
        return f" at index {int(idx[0])}"
    return f" at index {tuple(int(i) for i in idx)}"


def as_float_array(x: Any, name: str) -> np.ndarray:
    """Convert ``x`` to a float64 array (a new array if a conversion is needed).

    Raises ``TypeError`` for non-numeric input (strings, objects, complex, None).
    """
    if isinstance(x, np.ndarray):
        arr = x
    else:
        try:
            arr = np.asarray(x)
        except (ValueError, TypeError) as e:  # ragged nested sequences
            raise ValueError(f"{name} must be a numeric array, got {type(x).__name__}: {e}") \
                from None
    if arr.dtype.kind == "c":
        raise TypeError(f"{name} must be real-valued, got complex dtype {arr.dtype}")
    if arr.dtype.kind not in "fiub":
        raise TypeError(f"{name} must be numeric, got {type(x).__name__} with dtype "
                        f"{arr.dtype}")
    return arr.astype(np.float64, copy=False)


def check_finite(arr: np.ndarray, name: str, item_ndim: int, *, plural: bool = False) -> None:
    """Raise if ``arr`` has NaN or Inf; name the first batch index where it does."""
    if np.isfinite(arr).all():
        return
    batch_shape = arr.shape[: arr.ndim - item_ndim]
    bad = ~np.isfinite(arr)
    if item_ndim:
        bad_items = bad.reshape(*batch_shape, -1).any(axis=-1) if batch_shape else bad.any()
    else:
        bad_items = bad
    flat = int(np.flatnonzero(np.ravel(bad_items))[0])
    item = np.reshape(arr, (-1, *arr.shape[arr.ndim - item_ndim:]))[flat]
    what = "NaN" if np.isnan(item).any() else "Inf"
    verb = "contain" if plural else "contains"
    raise ValueError(f"{name} {verb} {what}{format_index(flat, batch_shape)}")


def as_array(x: Any, name: str, tail: tuple[int, ...], *, plural: bool = False) -> np.ndarray:
    """Validate an array of items of shape ``tail`` with any leading batch shape.

    Returns a float64 array (never a view that the caller may write into the input).
    """
    arr = as_float_array(x, name)
    n = len(tail)
    if arr.ndim < n or arr.shape[arr.ndim - n:] != tail:
        want = "(..., " + ", ".join(str(t) for t in tail) + ")"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    check_finite(arr, name, n, plural=plural)
    return arr


def as_scalars(x: Any, name: str, *, plural: bool = True) -> np.ndarray:
    """Validate an array of scalars (any shape, e.g. angles of basic rotations)."""
    arr = as_float_array(x, name)
    check_finite(arr, name, 0, plural=plural)
    return arr


def first_index(mask: np.ndarray) -> str:
    """The `` at index ...`` text of the first True of a batch mask."""
    mask = np.asarray(mask)
    flat = int(np.flatnonzero(np.ravel(mask))[0])
    return format_index(flat, mask.shape)


def broadcast_batch(name_a: str, a: np.ndarray, tail_a: int, name_b: str, b: np.ndarray,
                    tail_b: int) -> tuple[int, ...]:
    """Broadcast the batch shapes of two arrays or raise naming both."""
    sa = a.shape[: a.ndim - tail_a]
    sb = b.shape[: b.ndim - tail_b]
    try:
        return np.broadcast_shapes(sa, sb)
    except ValueError:
        raise ValueError(f"cannot broadcast {name_a} with batch shape {sa} against "
                         f"{name_b} with batch shape {sb}") from None
