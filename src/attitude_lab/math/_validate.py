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


def as_array(x: Any, name: str, tail: tuple[int, ...], *, plural: bool = False,
             finite: bool = True) -> np.ndarray:
    """Validate an array of items of shape ``tail`` with any leading batch shape.

    Returns a float64 array (never a view that the caller may write into the input).
    ``finite=False`` skips the NaN/Inf check, for a caller whose own check of the results
    fails on NaN/Inf and then calls :func:`check_finite` first (saving a pass over a large
    batch).
    """
    arr = as_float_array(x, name)
    n = len(tail)
    if arr.ndim < n or arr.shape[arr.ndim - n:] != tail:
        want = "(..., " + ", ".join(str(t) for t in tail) + ")"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if finite:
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


def check_tolerance(atol: Any, name: str = "atol") -> float:
    """A tolerance is a real number >= 0 (``inf`` allowed); NaN or negative is a ValueError."""
    if type(atol) is float and atol >= 0.0:
        return atol
    if isinstance(atol, bool | np.bool_) or not isinstance(atol, int | float | np.integer
                                                           | np.floating):
        raise TypeError(f"{name} must be a real number >= 0, got {type(atol).__name__} "
                        f"{atol!r}")
    value = float(atol)
    if not value >= 0.0:   # NaN fails this comparison too
        raise ValueError(f"{name} must be a number >= 0 (a tolerance), got {value!r}")
    return value


# --------------------------------------------------------------------------- fast path
# The single-input fast path of the public functions reads one item (or a few) as Python
# floats without creating arrays: a float64 ndarray of the item's shape, or a (nested)
# list/tuple of floats. Anything else — other dtypes, strings, NaN, shapes that need
# broadcasting, large batches — returns None and takes the batch path, which validates and
# raises exactly as before.

_F64 = np.dtype(np.float64)
_INT_EXACT = 2 ** 53

#: Batches of at most this many items are evaluated item by item on floats.
SMALL_BATCH = 8


def _convert(x: Any) -> list[float] | None:
    """Floats of a sequence holding ints or NumPy float64 scalars (exactly as np.asarray)."""
    out = []
    for c in x:
        t = type(c)
        if t is float or t is np.float64:
            out.append(float(c))
        elif t is int and -_INT_EXACT <= c <= _INT_EXACT:
            out.append(float(c))
        else:
            return None
    return out


_VEC_SHAPES = {n: (n,) for n in range(1, 17)}
_MAT_SHAPES = {n: (n, n) for n in range(1, 5)}


def fast_vec(x: Any, n: int) -> Any:
    """The n components of one vector/quaternion as floats, or None."""
    if type(x) is np.ndarray:
        if x.dtype is _F64 and x.shape == _VEC_SHAPES[n]:
            return x.tolist()
        return None
    t = type(x)
    if (t is tuple or t is list) and len(x) == n:
        for c in x:
            if type(c) is not float:
                return _convert(x)
        return x
    return None


def fast_mat(x: Any, n: int) -> Any:
    """The n*n entries (row-major) of one n x n matrix as floats, or None."""
    if type(x) is np.ndarray:
        if x.dtype is _F64 and x.shape == _MAT_SHAPES[n]:
            return x.ravel().tolist()
        return None
    t = type(x)
    if (t is list or t is tuple) and len(x) == n:
        flat: list[Any] = []
        for row in x:
            if (type(row) is list or type(row) is tuple) and len(row) == n:
                flat.extend(row)
            else:
                return None
        for c in flat:
            if type(c) is not float:
                return _convert(flat)
        return flat
    return None


def fast_scalar(x: Any) -> float | None:
    """One real number as a float, or None."""
    t = type(x)
    if t is float:
        return x
    if (t is int and -_INT_EXACT <= x <= _INT_EXACT) or t is np.float64:
        return float(x)
    if t is np.ndarray and x.ndim == 0 and x.dtype is _F64:
        return x.item()
    return None


def finite(v: Any) -> bool:
    """Whether every float in v is finite (a sum that overflows also says no)."""
    s = sum(v)
    return s - s == 0.0


def fast_items(x: Any, tail: tuple[int, ...]) -> tuple[tuple[int, ...], list[Any]] | None:
    """``(batch_shape, items)`` of a single item or a small float64 batch, else None.

    Each item is a flat list of floats (a float for ``tail == ()``); a single item has
    batch shape ``()``.
    """
    if not tail:
        v = fast_scalar(x)
        if v is not None:
            return (), [v]
    elif len(tail) == 1:
        v = fast_vec(x, tail[0])
        if v is not None:
            return (), [v]
    else:
        v = fast_mat(x, tail[0])
        if v is not None:
            return (), [v]
    if type(x) is not np.ndarray or x.dtype is not _F64:
        return None
    nt = len(tail)
    if x.ndim <= nt or x.shape[x.ndim - nt:] != tail:
        return None
    batch = x.shape[:x.ndim - nt]
    n = 1
    for d in batch:
        n *= d
    if not 0 < n <= SMALL_BATCH:
        return None
    k = 1
    for d in tail:
        k *= d
    return batch, (x.ravel() if nt == 0 else x.reshape(n, k)).tolist()


def fast_apply(fn: Any, specs: Any) -> tuple[tuple[int, ...], list[Any]] | None:
    """Apply ``fn`` item by item to small inputs; ``(batch_shape, results)`` or None.

    ``specs`` are ``(x, tail)`` pairs. Every input is a single item or a small batch, all
    batches of the same shape (a single item is used with every item of the others). ``fn``
    takes one item of each input and returns a tuple of floats, or None to refuse (the
    caller then takes the batch path).
    """
    parsed = []
    batch: tuple[int, ...] = ()
    for x, tail in specs:
        p = fast_items(x, tail)
        if p is None:
            return None
        if p[0]:
            if batch and p[0] != batch:
                return None
            batch = p[0]
        parsed.append(p)
    n = len(parsed[0][1]) if not batch else len(next(p[1] for p in parsed if p[0]))
    results = []
    for i in range(n):
        r = fn(*[p[1][i] if p[0] else p[1][0] for p in parsed])
        if r is None:
            return None
        results.append(r)
    return batch, results
