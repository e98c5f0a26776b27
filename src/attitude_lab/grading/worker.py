"""The sandbox worker: the only process that ever runs student code.

This file is executed as a script (``python -I worker.py ...``) by
:mod:`attitude_lab.grading.sandbox`; it is never imported by the grader. It imports only the
standard library and NumPy, and nothing from ``attitude_lab``, so nothing the student changes
here can reach the grader: the grader lives in another process and only ever reads the plain
arrays this worker sends back.

Start-up, before any student code runs:

1. apply resource limits (address space, file size, core dumps, CPU time) and, when started
   as root (Gradescope), drop to an unprivileged user;
2. ``chdir`` into the fresh temporary directory the grader made;
3. import the submission from its copy in that directory and send a ``hello`` frame listing
   the callables it defines (or the import error).

Then it answers requests on the request pipe, one per check. A request lists calls
``{"func", "args", "kwargs"}``; the reply holds, per call, either the return value converted
to float64 arrays or the exception (type, message, traceback tail), plus anything the call
printed to ``sys.stdout``/``sys.stderr`` (bounded).

Wire format (both directions): an 8-byte big-endian payload length, then the payload: a 4-byte
big-endian header length, a UTF-8 JSON header, and the concatenated ``.npy`` blobs (written
with ``np.save(..., allow_pickle=False)``) whose byte lengths are listed in the header under
``"blobs"``. Inside the JSON an array is ``{"__array__": i}``. The grader parses replies with
``allow_pickle=False`` and never unpickles anything.
"""

from __future__ import annotations

import io
import json
import os
import struct
import sys
import time
import traceback

MAX_OUTPUT_ELEMENTS = 1_000_000  # per call; more is certainly not an answer
CAPTURE_LIMIT = 4096  # characters of stdout/stderr kept per call


class _BoundedText(io.TextIOBase):
    """A text sink that keeps the first ``limit`` characters and counts the rest."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.parts: list[str] = []
        self.kept = 0
        self.dropped = 0

    def writable(self) -> bool:
        return True

    def write(self, s: str) -> int:
        s = str(s)
        room = self.limit - self.kept
        if room > 0:
            self.parts.append(s[:room])
            self.kept += min(room, len(s))
        self.dropped += max(0, len(s) - max(room, 0))
        return len(s)

    def text(self) -> str:
        out = "".join(self.parts)
        if self.dropped:
            out += f"\n... [{self.dropped} more characters not shown]"
        return out


def _apply_limits(mem_mb: int, fsize_mb: int, cpu_s: int) -> None:
    import resource

    def setlim(which: int, value: int) -> None:
        try:
            resource.setrlimit(which, (value, value))
        except (ValueError, OSError):  # pragma: no cover - platform without the limit
            pass

    if mem_mb > 0:
        setlim(resource.RLIMIT_AS, mem_mb * 1024 * 1024)
    setlim(resource.RLIMIT_FSIZE, fsize_mb * 1024 * 1024)
    setlim(resource.RLIMIT_CORE, 0)
    if cpu_s > 0:
        setlim(resource.RLIMIT_CPU, cpu_s)


def _drop_privileges(workdir: str) -> None:
    """When running as root (e.g. on Gradescope), become ``nobody`` before student code."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        return
    import resource

    uid = gid = 65534
    try:
        import pwd

        pw = pwd.getpwnam("nobody")
        uid, gid = pw.pw_uid, pw.pw_gid
    except (ImportError, KeyError):
        pass
    os.chown(workdir, uid, gid)
    for name in os.listdir(workdir):
        os.chown(os.path.join(workdir, name), uid, gid)
    os.setgroups([])
    os.setgid(gid)
    os.setuid(uid)
    try:  # a fork bomb as nobody stays bounded
        resource.setrlimit(resource.RLIMIT_NPROC, (64, 64))
    except (ValueError, OSError):  # pragma: no cover
        pass


class _ForbiddenImports:
    """A meta-path finder refusing some top-level packages (a deterrent, not a wall: the
    student's process could remove it; the instructor guide says so)."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.names = names

    def find_spec(self, fullname: str, path=None, target=None):
        if fullname.split(".")[0] in self.names:
            raise ImportError(f"importing {fullname} is not allowed in this lab: write the "
                              "math yourself with NumPy")
        return None


def _forbid_imports(names: tuple[str, ...]) -> None:
    for n in list(sys.modules):
        if n.split(".")[0] in names:
            del sys.modules[n]
    sys.meta_path.insert(0, _ForbiddenImports(names))


def _read_exact(fd: int, n: int) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        chunk = os.read(fd, n - len(buf))
        if not chunk:
            raise EOFError("request pipe closed")
        buf += chunk
    return bytes(buf)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _encode(obj, np) -> bytes:
    blobs: list[bytes] = []

    def enc(x):
        if isinstance(x, np.ndarray):
            bio = io.BytesIO()
            np.save(bio, x, allow_pickle=False)
            blobs.append(bio.getvalue())
            return {"__array__": len(blobs) - 1}
        if isinstance(x, dict):
            return {str(k): enc(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [enc(v) for v in x]
        return x

    header = json.dumps({"body": enc(obj), "blobs": [len(b) for b in blobs]}).encode()
    payload = struct.pack(">I", len(header)) + header + b"".join(blobs)
    return struct.pack(">Q", len(payload)) + payload


def _decode(payload: bytes, np):
    (hlen,) = struct.unpack(">I", payload[:4])
    header = json.loads(payload[4:4 + hlen].decode())
    arrays = []
    pos = 4 + hlen
    for n in header["blobs"]:
        arrays.append(np.load(io.BytesIO(payload[pos:pos + n]), allow_pickle=False))
        pos += n

    def dec(x):
        if isinstance(x, dict):
            if set(x) == {"__array__"}:
                return arrays[x["__array__"]]
            return {k: dec(v) for k, v in x.items()}
        if isinstance(x, list):
            return [dec(v) for v in x]
        return x

    return dec(header["body"])


def _to_arrays(value, np):
    """Student return value -> a float64 array, or a list of them for tuple returns."""
    try:
        arr = np.array(value, dtype=np.float64)
    except Exception:  # ragged tuple such as (axis, angle): convert element by element
        if isinstance(value, tuple | list):
            return [_to_arrays(v, np) for v in value]
        raise TypeError(f"returned {type(value).__name__}, which is not a number or "
                        f"an array of numbers") from None
    if arr.size > MAX_OUTPUT_ELEMENTS:
        raise ValueError(f"returned an array of {arr.size} numbers; that is not an answer")
    return arr  # np.array(...) is already a fresh C-contiguous copy, 0-d kept 0-d


def _tb_tail(exc: BaseException, limit: int = 6) -> str:
    try:
        lines = traceback.format_exception(type(exc), exc, exc.__traceback__, limit=-limit)
        return "".join(lines)[-3000:]
    except BaseException:
        return ""


def _safe_str(exc: BaseException) -> str:
    try:
        return str(exc)[:2000]
    except BaseException:
        return "<exception message could not be printed>"


def main(argv: list[str]) -> int:
    (submission, req_fd, resp_fd, mem_mb, fsize_mb, cpu_s, drop) = (
        argv[0], int(argv[1]), int(argv[2]), int(argv[3]), int(argv[4]), int(argv[5]),
        argv[6] == "1")
    forbidden = tuple(m for m in (argv[7] if len(argv) > 7 else "").split(",") if m)
    workdir = os.path.dirname(os.path.abspath(submission))
    _apply_limits(mem_mb, fsize_mb, cpu_s)
    os.chdir(workdir)
    import importlib.util

    import numpy as np  # before privileges drop and before student code

    if drop:
        _drop_privileges(workdir)
    if forbidden:
        _forbid_imports(forbidden)
    sys.dont_write_bytecode = True  # -I ignores PYTHONDONTWRITEBYTECODE
    sys.argv = [submission]
    sys.path.insert(0, workdir)

    # --- import the submission ---------------------------------------------------------
    out, err = _BoundedText(CAPTURE_LIMIT), _BoundedText(CAPTURE_LIMIT)
    real_out, real_err = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = out, err
    hello: dict = {"kind": "hello"}
    namespace = None
    t0 = time.perf_counter()
    try:
        spec = importlib.util.spec_from_file_location("submission", submission)
        module = importlib.util.module_from_spec(spec)
        sys.modules["submission"] = module
        spec.loader.exec_module(module)
        namespace = module
        hello["ok"] = True
        hello["functions"] = sorted(k for k, v in vars(module).items()
                                    if callable(v) and not k.startswith("_"))
    except BaseException as e:
        hello["ok"] = False
        hello["error"] = type(e).__name__
        hello["message"] = _safe_str(e)
        hello["traceback"] = _tb_tail(e)
    finally:
        sys.stdout, sys.stderr = real_out, real_err
    hello["seconds"] = time.perf_counter() - t0
    hello["stdout"], hello["stderr"] = out.text(), err.text()
    _write_all(resp_fd, _encode(hello, np))
    if namespace is None:
        return 0

    # --- serve requests ----------------------------------------------------------------
    while True:
        try:
            (n,) = struct.unpack(">Q", _read_exact(req_fd, 8))
            request = _decode(_read_exact(req_fd, n), np)
        except EOFError:
            return 0
        results = []
        for call in request["calls"]:
            out, err = _BoundedText(CAPTURE_LIMIT), _BoundedText(CAPTURE_LIMIT)
            sys.stdout, sys.stderr = out, err
            t0 = time.perf_counter()
            res: dict = {}
            try:
                fn = getattr(namespace, call["func"], None)
                if fn is None or not callable(fn):
                    res = {"ok": False, "error": "MissingFunction",
                           "message": f"your file defines no function {call['func']!r}",
                           "traceback": ""}
                else:
                    value = fn(*call["args"], **call["kwargs"])
                    res = {"ok": True, "value": _to_arrays(value, np)}
            except BaseException as e:
                res = {"ok": False, "error": type(e).__name__, "message": _safe_str(e),
                       "traceback": _tb_tail(e)}
            finally:
                sys.stdout, sys.stderr = real_out, real_err
            res["seconds"] = time.perf_counter() - t0
            res["stdout"], res["stderr"] = out.text(), err.text()
            results.append(res)
        _write_all(resp_fd, _encode({"kind": "reply", "id": request["id"],
                                     "results": results}, np))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
