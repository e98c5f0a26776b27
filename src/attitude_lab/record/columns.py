"""Arrow columns for ``send_columns``: the recorder's building blocks, built directly.

rerun's archetype ``.columns()`` helpers convert row by row; these build the Arrow arrays in
one go from NumPy (zero-copy for contiguous float64), ~4-10x cheaper. Every function takes
an ``(n, ...)`` array, one row per time step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr

from attitude_lab.record import schema as sc


def fixed_size_lists(values: np.ndarray, dtype: Any = np.float64) -> pa.Array:
    """(n, ...) array -> Arrow FixedSizeList of the row width (zero-copy for contiguous
    float64)."""
    values = np.ascontiguousarray(values, dtype=dtype)
    flat = values.reshape(values.shape[0], int(np.prod(values.shape[1:])))
    return pa.FixedSizeListArray.from_arrays(pa.array(flat.reshape(-1)), flat.shape[1])


def float32_vectors(values: np.ndarray, width: int) -> pa.Array:
    """(n, width) array -> Arrow FixedSizeList<width, float32 not null>, the type of rerun's
    Vec3D/Quaternion components (what ``rr.Transform3D.columns`` builds, ~4x cheaper)."""
    flat = pa.array(np.ascontiguousarray(values, dtype=np.float32).reshape(-1))
    return pa.FixedSizeListArray.from_arrays(
        flat, type=pa.list_(pa.field("item", pa.float32(), nullable=False), width))


def row_lists(values: np.ndarray) -> pa.Array:
    """An (n, w) float64 array as n lists of w numbers (one instance per row: a list, not a
    fixed-size list, so that a blueprint's ``.[i]`` selector can pick one series out of it).
    Used for ``MujocoState:dense`` and ``FlightSeries:dense``."""
    v = np.ascontiguousarray(values, dtype=np.float64)
    n, w = v.shape
    return pa.ListArray.from_arrays(pa.array(np.arange(0, n * w + 1, w, dtype=np.int32)),
                                    pa.array(v.reshape(-1)))


def raw_column(field: str, values: pa.Array, lengths: np.ndarray | None = None
               ) -> rr.ComponentColumn:
    """A column of ``/raw/mujoco`` (component ``MujocoState:<field>``)."""
    desc = rr.ComponentDescriptor(sc.raw_component(field), archetype=sc.RAW_ARCHETYPE)
    return rr.ComponentColumn(desc, rr.AnyBatchValue(desc, values), lengths=lengths)


def component_column(component: str, archetype: str, values: pa.Array) -> rr.ComponentColumn:
    """A column of one custom component (e.g. ``FlightSeries:dense``)."""
    desc = rr.ComponentDescriptor(component, archetype=archetype)
    return rr.ComponentColumn(desc, rr.AnyBatchValue(desc, values))


def list_column(component: str | rr.ComponentDescriptor, archetype: str | None,
                values: np.ndarray, dtype: Any = np.float64) -> rr.ComponentColumn:
    """An (n, k) array as a column of k numbers per row (a list per row, like ``Scalars``:
    a time series view plots it as k series through a component mapping)."""
    v = np.ascontiguousarray(values, dtype=dtype)
    n = v.shape[0]
    v = v.reshape(n, -1)
    desc = component if isinstance(component, rr.ComponentDescriptor) else \
        rr.ComponentDescriptor(component, archetype=archetype)
    offsets = np.arange(0, n * v.shape[1] + 1, v.shape[1], dtype=np.int32)
    return rr.ComponentColumn(desc, rr.AnyBatchValue(desc, pa.array(v.reshape(-1))),
                              offsets=offsets)


def scalars(values: np.ndarray) -> list[rr.ComponentColumn]:
    """``rr.Scalars.columns(scalars=values)`` for an (n, k) float64 array, built directly
    (k scalars per row, zero-copy)."""
    return [list_column(rr.Scalars.descriptor_scalars(), None, values)]


_TEXT, _LEVEL = rr.TextLog.descriptor_text(), rr.TextLog.descriptor_level()


def text_log_columns(text: list[str], level: list[str]) -> list[rr.ComponentColumn]:
    """``rr.TextLog.columns(text=..., level=...)`` (one entry per row), built directly as
    two Arrow string arrays (~10x cheaper than converting entry by entry)."""
    return [rr.ComponentColumn(_TEXT, rr.AnyBatchValue(_TEXT, pa.array(text, pa.utf8()))),
            rr.ComponentColumn(_LEVEL, rr.AnyBatchValue(_LEVEL, pa.array(level, pa.utf8())))]


_TRANSLATION = rr.Transform3D.descriptor_translation()
_QUATERNION = rr.Transform3D.descriptor_quaternion()


def pose_columns(p: np.ndarray, q_xyzw: np.ndarray) -> list[rr.ComponentColumn]:
    """``Transform3D`` translation (n, 3) and quaternion (n, 4) columns, float32.

    ``q_xyzw`` is already in rerun's (x, y, z, w) order (converted by the caller with
    :func:`attitude_lab.quat_wxyz_to_xyzw`)."""
    return [rr.ComponentColumn(_TRANSLATION,
                               rr.AnyBatchValue(_TRANSLATION, float32_vectors(p, 3))),
            rr.ComponentColumn(_QUATERNION,
                               rr.AnyBatchValue(_QUATERNION, float32_vectors(q_xyzw, 4)))]


def time_columns(step: np.ndarray, time: np.ndarray) -> list[rr.TimeColumn]:
    """The two timelines of every temporal column: step (sequence) and simulated time."""
    return [rr.TimeColumn(sc.TIMELINE_STEP, sequence=step),
            rr.TimeColumn(sc.TIMELINE_TIME, duration=time)]
