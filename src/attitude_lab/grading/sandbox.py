"""Run untrusted student code in a separate, limited process and get plain arrays back.

The grader never imports a submission. :class:`Sandbox` copies the submission into a fresh
temporary directory, starts ``python -I worker.py`` there (a new session, minimal
environment, resource limits applied by the worker before any student code runs) and talks
to it over two dedicated pipes, so nothing the student prints can be mistaken for an answer.
Student ``stdout``/``stderr`` at the file-descriptor level go to pipes drained by threads that
keep only the first :data:`STREAM_LIMIT` bytes.

Every request has a wall-clock timeout; a worker that misses it, dies, closes its pipe or
sends a malformed frame is killed (its whole process group) and replaced by a fresh one for
the next request. An overall deadline bounds the total time spent on one submission.

Replies are parsed with ``np.load(..., allow_pickle=False)`` under a size limit; only
numeric arrays are accepted. See :mod:`attitude_lab.grading.worker` for the wire format.
"""

from __future__ import annotations

import contextlib
import functools
import os
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from attitude_lab.grading.protocol import (
    MAX_REPLY_BYTES,
    CallResult,
    ImportInfo,
    WorkerError,
    call_result,
    decode_payload,
    encode_frame,
    text_field,
)

WORKER_SCRIPT = Path(__file__).with_name("worker.py")

STREAM_LIMIT = 16 * 1024


@dataclass
class Limits:
    """Resource limits for one submission.

    Attributes
    ----------
    call_timeout : float
        Wall-clock seconds allowed for one request (one check's calls), seconds.
    import_timeout : float
        Wall-clock seconds allowed for starting Python and importing the submission.
    total_timeout : float
        Hard wall-clock budget for the whole submission; afterwards every remaining request
        fails at once.
    memory_mb : int
        Address-space limit (``RLIMIT_AS``) of the worker, MiB.
    file_mb : int
        Largest file the worker may write (``RLIMIT_FSIZE``), MiB.
    drop_privileges : bool or None
        Run student code as ``nobody``; None: when root and Python is world-readable.
    forbidden_imports : tuple of str
        Top-level packages the submission may not import (e.g. ``("attitude_lab",
        "scipy")``): a deterrent against handing in the reference, not a security wall.
    python : str, optional
        Interpreter for the workers (with NumPy); default ``sys.executable``.
    """

    call_timeout: float = 10.0
    import_timeout: float = 20.0
    total_timeout: float = 300.0
    memory_mb: int = 2048
    file_mb: int = 8
    drop_privileges: bool | None = None
    forbidden_imports: tuple[str, ...] = ()
    python: str | None = None

    @property
    def interpreter(self) -> str:
        """The Python that runs the workers (needs NumPy); default: the grader's own."""
        return self.python or sys.executable

    def should_drop(self) -> bool:
        """Run the worker as ``nobody``? ``None`` = when root and Python is readable by all."""
        if self.drop_privileges is not None:
            return self.drop_privileges
        return (hasattr(os, "geteuid") and os.geteuid() == 0
                and _python_world_readable(self.interpreter))


def _world_readable(path: str) -> bool:
    p = Path(path).resolve()
    try:
        for parent in [*reversed(p.parents), p]:
            mode = parent.stat().st_mode
            if not mode & 0o001:  # others may not traverse
                return False
        return bool(p.stat().st_mode & 0o004)
    except OSError:
        return False


@functools.lru_cache(maxsize=8)
def _python_world_readable(python: str) -> bool:
    """Could user ``nobody`` run ``python`` with NumPy (binary, stdlib, NumPy's folder)?"""
    if python == sys.executable:
        import sysconfig

        paths = [sys.executable, sysconfig.get_paths()["stdlib"],
                 os.path.dirname(np.__file__)]
    else:
        try:
            out = subprocess.run(
                [python, "-I", "-c", "import sys, sysconfig, os, numpy; print(sys.executable);"
                 "print(sysconfig.get_paths()['stdlib']); print(os.path.dirname("
                 "numpy.__file__))"], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            return False
        paths = out.stdout.split("\n")[:3]
        if out.returncode != 0 or len(paths) < 3:
            return False
    return all(_world_readable(p) for p in paths)


_SUBREAPER = False


def _become_subreaper() -> None:
    """Make this process the reaper of orphaned descendants (Linux ``PR_SET_CHILD_SUBREAPER``).

    A student process that double-forks (even with ``setsid``, leaving the worker's process
    group) is then re-parented to the grader instead of init, and :func:`_kill_orphans`
    finds and kills it when the worker is closed.
    """
    global _SUBREAPER
    if _SUBREAPER or not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        _SUBREAPER = libc.prctl(36, 1, 0, 0, 0) == 0  # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):  # pragma: no cover
        _SUBREAPER = False


def _proc_children_since(start_ticks: int) -> list[int]:
    """PIDs whose parent is this process and which started at or after ``start_ticks``."""
    me = os.getpid()
    out = []
    try:
        entries = os.listdir("/proc")
    except OSError:  # pragma: no cover
        return out
    for e in entries:
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/stat", "rb") as f:
                stat = f.read().decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rfind(")") + 2:].split()
        try:
            ppid, started = int(fields[1]), int(fields[19])
        except (IndexError, ValueError):
            continue
        if ppid == me and started >= start_ticks:
            out.append(int(e))
    return out


def _start_ticks(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat = f.read().decode(errors="replace")
        return int(stat[stat.rfind(")") + 2:].split()[19])
    except (OSError, IndexError, ValueError):
        return -1


def _kill_orphans(start_ticks: int, keep: set[int]) -> int:
    """Kill and reap re-parented descendants of a closed worker; return how many."""
    if start_ticks < 0 or not _SUBREAPER:
        return 0
    n = 0
    for _ in range(3):  # a dying orphan may leave orphans of its own
        pids = [p for p in _proc_children_since(start_ticks) if p not in keep]
        if not pids:
            break
        for pid in pids:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
            with contextlib.suppress(ChildProcessError, OSError):
                os.waitpid(pid, 0)
            n += 1
    return n


class _Drain(threading.Thread):
    """Read a pipe to EOF, keeping the first ``limit`` bytes."""

    def __init__(self, stream: Any, limit: int) -> None:
        super().__init__(daemon=True)
        self.stream = stream
        self.limit = limit
        self.buf = bytearray()
        self.total = 0

    def run(self) -> None:
        try:
            while True:
                chunk = self.stream.read1(65536)
                if not chunk:
                    break
                self.total += len(chunk)
                room = self.limit - len(self.buf)
                if room > 0:
                    self.buf += chunk[:room]
        except (OSError, ValueError):
            pass

    def text(self) -> str:
        out = self.buf.decode("utf-8", errors="replace")
        if self.total > len(self.buf):
            out += f"\n... [{self.total - len(self.buf)} more bytes not shown]"
        return out


class Sandbox:
    """One submission's worker process (restarted after a failure).

    Parameters
    ----------
    submission : path
        The student's ``.py`` file; it is copied, never imported here.
    limits : Limits

    Use as a context manager; :meth:`call` sends one request (a list of calls) and returns
    one :class:`CallResult` per call, or raises :class:`WorkerError`.
    """

    def __init__(self, submission: str | os.PathLike[str], limits: Limits | None = None) -> None:
        self.submission = Path(submission)
        self.source = self.submission.read_bytes()
        self.limits = limits or Limits()
        self.deadline = time.monotonic() + self.limits.total_timeout
        self._proc: subprocess.Popen[bytes] | None = None
        self._dir: str | None = None
        self._req_w = -1
        self._resp_r = -1
        self._drains: list[_Drain] = []
        self._next_id = 0
        self.import_info: ImportInfo | None = None
        self.restarts = 0
        self.stream_stdout = ""
        self.stream_stderr = ""
        self.orphans_killed = 0
        self._worker_ticks = -1

    # ---- lifecycle ----------------------------------------------------------------------
    def __enter__(self) -> Sandbox:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _time_left(self) -> float:
        return self.deadline - time.monotonic()

    def start(self) -> ImportInfo:
        """Start a worker and import the submission; returns (and keeps) the import info."""
        self._kill()
        if self._time_left() <= 0:
            info = ImportInfo(ok=False, failure=WorkerError(
                "budget", "the grading time budget for this submission is used up"))
            self.import_info = info
            return info
        _become_subreaper()
        self._dir = tempfile.mkdtemp(prefix="attitude-lab-sandbox-")
        os.chmod(self._dir, 0o777)
        target = Path(self._dir) / "submission.py"
        target.write_bytes(self.source)
        os.chmod(target, 0o644)
        req_r, req_w = os.pipe()
        resp_r, resp_w = os.pipe()
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": self._dir,
               "TMPDIR": self._dir, "LANG": "C.UTF-8", "PYTHONDONTWRITEBYTECODE": "1",
               "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "MPLBACKEND": "Agg"}
        cpu = int(self.limits.total_timeout) + 5
        cmd = [self.limits.interpreter, "-I", str(WORKER_SCRIPT), str(target), str(req_r),
               str(resp_w),
               str(self.limits.memory_mb), str(self.limits.file_mb), str(cpu),
               "1" if self.limits.should_drop() else "0",
               ",".join(self.limits.forbidden_imports)]
        try:
            self._proc = subprocess.Popen(
                cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                cwd=self._dir, env=env, pass_fds=(req_r, resp_w), start_new_session=True)
        finally:
            os.close(req_r)
            os.close(resp_w)
        self._req_w, self._resp_r = req_w, resp_r
        self._worker_ticks = _start_ticks(self._proc.pid)
        self._drains = [_Drain(self._proc.stdout, STREAM_LIMIT),
                        _Drain(self._proc.stderr, STREAM_LIMIT)]
        for d in self._drains:
            d.start()
        try:
            hello = self._read_frame(min(self.limits.import_timeout, self._time_left()),
                                     what="starting Python and importing your file")
        except WorkerError as f:
            self._kill()
            info = ImportInfo(ok=False, failure=f)
            self.import_info = info
            return info
        if not isinstance(hello, dict) or hello.get("kind") != "hello":
            self._kill()
            info = ImportInfo(ok=False, failure=WorkerError(
                "garbled", "the worker sent a malformed start-up message"))
        elif hello.get("ok") is True:
            funcs = hello.get("functions", [])
            info = ImportInfo(ok=True, functions=[f for f in funcs if isinstance(f, str)]
                              if isinstance(funcs, list) else [],
                              stdout=text_field(hello, "stdout"),
                              stderr=text_field(hello, "stderr"))
        else:
            info = ImportInfo(ok=False, error=text_field(hello, "error", 200),
                              message=text_field(hello, "message"),
                              traceback=text_field(hello, "traceback"),
                              stdout=text_field(hello, "stdout"),
                              stderr=text_field(hello, "stderr"))
            self._kill()
        self.import_info = info
        return info

    def close(self) -> None:
        """Kill the worker and remove its directory."""
        self._kill()

    def _kill(self) -> None:
        proc = self._proc
        if proc is not None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            with contextlib.suppress(ProcessLookupError):
                proc.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=5)
            self.orphans_killed += _kill_orphans(self._worker_ticks, keep={proc.pid})
            for d in self._drains:
                d.join(timeout=2)
            if self._drains:
                self.stream_stdout += self._drains[0].text()
                self.stream_stderr += self._drains[1].text()
            for s in (proc.stdout, proc.stderr):
                with contextlib.suppress(OSError):
                    if s is not None:
                        s.close()
            self._proc = None
            self._drains = []
        for fd in (self._req_w, self._resp_r):
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._req_w = self._resp_r = -1
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None

    # ---- protocol -----------------------------------------------------------------------
    def _exit_description(self) -> str:
        proc = self._proc
        if proc is None:
            return "the worker is gone"
        try:
            rc = proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            return "your code closed the grader's channel"
        if rc < 0:
            try:
                name = signal.Signals(-rc).name
            except ValueError:
                name = f"signal {-rc}"
            hint = {"SIGXFSZ": " (wrote a file larger than allowed)",
                    "SIGXCPU": " (CPU time limit)", "SIGKILL": " (killed)",
                    "SIGSEGV": " (crashed)"}.get(name, "")
            return f"your code was terminated by {name}{hint}"
        return f"your code ended the process (exit status {rc}: sys.exit, os._exit or similar)"

    def _read_exact(self, n: int, end: float, what: str) -> bytes:
        buf = bytearray()
        while len(buf) < n:
            left = end - time.monotonic()
            if left <= 0:
                raise WorkerError("timeout", f"timed out {what}")
            r, _, _ = select.select([self._resp_r], [], [], left)
            if not r:
                continue
            chunk = os.read(self._resp_r, min(n - len(buf), 1 << 20))
            if not chunk:
                raise WorkerError("died", self._exit_description())
            buf += chunk
        return bytes(buf)

    def _read_frame(self, timeout: float, what: str) -> Any:
        end = time.monotonic() + max(timeout, 0.0)
        (n,) = struct.unpack(">Q", self._read_exact(8, end, what))
        if n > MAX_REPLY_BYTES:
            raise WorkerError("garbled", f"the reply is too large ({n} bytes)")
        return decode_payload(self._read_exact(n, end, what))

    def call(self, calls: list[dict[str, Any]], timeout: float | None = None) -> list[CallResult]:
        """Run ``calls`` (``{"func", "args", "kwargs"}`` each) in the worker.

        Returns one :class:`CallResult` per call. Raises :class:`WorkerError` when the worker
        does not answer in time (it is then killed and restarted for the next request),
        when the submission failed to import, or when the time budget is used up.
        """
        if self._proc is None:
            if self.import_info is not None and not self.import_info.ok \
                    and self.import_info.failure is None:
                raise WorkerError("import", "your file failed to import")
            if self.import_info is not None:
                self.restarts += 1
            info = self.start()
            if not info.ok:
                raise info.failure or WorkerError("import", "your file failed to import")
        left = self._time_left()
        if left <= 0:
            self._kill()
            raise WorkerError("budget", "the grading time budget for this submission is used up")
        timeout = min(self.limits.call_timeout if timeout is None else timeout, left)
        rid = self._next_id
        self._next_id += 1
        frame = encode_frame({"id": rid, "calls": calls})
        try:
            self._send(frame, timeout)
            reply = self._read_frame(timeout, f"after {timeout:g} s (infinite loop, or far "
                                     "too slow?)")
            if not isinstance(reply, dict) or reply.get("id") != rid \
                    or reply.get("kind") != "reply":
                raise WorkerError("garbled", "the worker sent a reply that does not match the "
                              "request (did your code write to the grader's channel?)")
            results = reply.get("results")
            if not isinstance(results, list) or len(results) != len(calls):
                raise WorkerError("garbled", "the worker sent the wrong number of results")
            return [call_result(r) for r in results]
        except WorkerError:
            self._kill()
            raise

    def _send(self, frame: bytes, timeout: float) -> None:
        end = time.monotonic() + timeout
        view = memoryview(frame)
        while view:
            left = end - time.monotonic()
            if left <= 0:
                raise WorkerError("timeout", f"timed out after {timeout:g} s (the worker stopped "
                              "reading requests)")
            _, w, _ = select.select([], [self._req_w], [], left)
            if not w:
                continue
            try:
                n = os.write(self._req_w, view[:65536])
            except BrokenPipeError:
                raise WorkerError("died", self._exit_description()) from None
            view = view[n:]
