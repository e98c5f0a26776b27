"""The grader's side of the wire protocol with the sandbox worker, and what a reply holds.

Frames are an 8-byte big-endian payload length, then the payload: a 4-byte big-endian header
length, a UTF-8 JSON header and the concatenated ``.npy`` blobs listed in the header under
``"blobs"`` (see :mod:`attitude_lab.grading.worker`). Replies are parsed with
``allow_pickle=False``; only numeric arrays are accepted. Nothing here runs student code.
"""

from __future__ import annotations

import io
import json
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np

MAX_REPLY_BYTES = 64 * 1024 * 1024


class WorkerError(Exception):
    """A request produced no reply: timeout, crash, closed pipe or malformed frame."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind
        self.message = message


@dataclass
class CallResult:
    """One call's outcome, as parsed from the worker (plain data only).

    ``value`` is a float64 array, or a list of them when the function returned a tuple of
    differently shaped things (e.g. ``(axis, angle)``). ``error`` is the exception type name
    when the call raised.
    """

    ok: bool
    value: Any = None
    error: str = ""
    message: str = ""
    traceback: str = ""
    stdout: str = ""
    stderr: str = ""
    seconds: float = 0.0


@dataclass
class ImportInfo:
    """How the submission's import went (the worker's ``hello``)."""

    ok: bool
    functions: list[str] = field(default_factory=list)
    error: str = ""
    message: str = ""
    traceback: str = ""
    stdout: str = ""
    stderr: str = ""
    failure: WorkerError | None = None


def encode_frame(obj: Any) -> bytes:
    blobs: list[bytes] = []

    def enc(x: Any) -> Any:
        if isinstance(x, np.ndarray):
            if x.dtype.kind not in "biuf":
                raise TypeError(f"cannot send array of dtype {x.dtype}")
            bio = io.BytesIO()
            np.save(bio, np.ascontiguousarray(x), allow_pickle=False)
            blobs.append(bio.getvalue())
            return {"__array__": len(blobs) - 1}
        if isinstance(x, np.generic):
            return x.item()
        if isinstance(x, dict):
            return {str(k): enc(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [enc(v) for v in x]
        if x is None or isinstance(x, bool | int | float | str):
            return x
        raise TypeError(f"cannot send {type(x).__name__} to the worker")

    header = json.dumps({"body": enc(obj), "blobs": [len(b) for b in blobs]}).encode()
    payload = struct.pack(">I", len(header)) + header + b"".join(blobs)
    return struct.pack(">Q", len(payload)) + payload


def decode_payload(payload: bytes) -> Any:
    """Parse one frame's payload; raise :class:`WorkerError` on anything unexpected.

    Only JSON and numeric ``.npy`` blobs are accepted (``allow_pickle=False``); arrays come
    back as float64.
    """
    try:
        (hlen,) = struct.unpack(">I", payload[:4])
        if hlen > len(payload) - 4:
            raise ValueError("header length beyond payload")
        header = json.loads(payload[4:4 + hlen].decode("utf-8"))
        sizes = header["blobs"]
        if not isinstance(sizes, list) or not all(isinstance(n, int) and n >= 0
                                                   for n in sizes):
            raise ValueError("bad blob table")
        if 4 + hlen + sum(sizes) != len(payload):
            raise ValueError("blob sizes do not add up to the payload")
        arrays = []
        pos = 4 + hlen
        for n in sizes:
            a = np.lib.format.read_array(io.BytesIO(payload[pos:pos + n]), allow_pickle=False)
            if a.dtype.kind not in "biuf":
                raise ValueError(f"array of dtype {a.dtype}")
            arrays.append(np.asarray(a, dtype=np.float64))
            pos += n
    except WorkerError:
        raise
    except Exception as e:
        raise WorkerError("garbled", f"the worker sent a malformed reply ({e})") from None

    def dec(x: Any, depth: int = 0) -> Any:
        if depth > 20:
            raise WorkerError("garbled", "the worker sent a too deeply nested reply")
        if isinstance(x, dict):
            if set(x) == {"__array__"}:
                i = x["__array__"]
                if not isinstance(i, int) or not 0 <= i < len(arrays):
                    raise WorkerError("garbled", "the worker sent a bad array reference")
                return arrays[i]
            return {k: dec(v, depth + 1) for k, v in x.items()}
        if isinstance(x, list):
            return [dec(v, depth + 1) for v in x]
        return x

    return dec(header.get("body"))


def text_field(d: dict, key: str, limit: int = 4000) -> str:
    v = d.get(key, "")
    return v[:limit] if isinstance(v, str) else ""


def call_result(d: Any) -> CallResult:
    if not isinstance(d, dict):
        raise WorkerError("garbled", "the worker sent a malformed call result")
    ok = d.get("ok") is True
    value = d.get("value") if ok else None
    if ok:
        bad = not (isinstance(value, np.ndarray) or (
            isinstance(value, list) and all(isinstance(v, np.ndarray) for v in value)))
        if bad:
            raise WorkerError("garbled", "the worker sent a result that is not an array")
    secs = d.get("seconds", 0.0)
    return CallResult(ok=ok, value=value, error=text_field(d, "error", 200),
                      message=text_field(d, "message"), traceback=text_field(d, "traceback"),
                      stdout=text_field(d, "stdout"), stderr=text_field(d, "stderr"),
                      seconds=float(secs) if isinstance(secs, int | float) else 0.0)
