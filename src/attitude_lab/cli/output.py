"""What every command writes: the console for tables, and ``--json`` files; and SIGTERM
turned into the interrupt that a long command answers with what it got through."""

from __future__ import annotations

import errno
import json
import os
import signal
import sys
import tempfile
from pathlib import Path
from typing import Any

from attitude_lab.errors import UsageError


class SigtermAsInterrupt:
    """Turn SIGTERM into KeyboardInterrupt inside the ``with`` block (``run``, ``validate``,
    ``inspect``): the command reports what it got through and exits 143, not 130
    (``terminated``)."""

    def __init__(self) -> None:
        self.terminated = False
        self._old: Any = None

    def __enter__(self) -> SigtermAsInterrupt:
        def handler(signum, frame):
            self.terminated = True
            raise KeyboardInterrupt

        try:
            self._old = signal.signal(signal.SIGTERM, handler)
        except ValueError:  # not the main thread
            self._old = None
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)


def console() -> Any:
    """A rich console; pipes and files get a wide table instead of rich's 80-column
    default."""
    from rich.console import Console

    return Console(width=None if sys.stdout.isatty() else 132)


def check_json_target(path: str | None, option: str = "--json") -> None:
    """Fail before any work if ``--json PATH`` cannot be written (UsageError).

    The check is the real thing: the missing folders are created (as :func:`write_json`
    would) and a probe file is created in the folder and removed again, so that a folder
    that looks writable but is not (``/proc``, a read-only mount, a full disk) fails now,
    not after the simulation.
    """
    if not path:
        return
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{option} {path} is a folder; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        if p.exists() and not os.access(p, os.W_OK):
            raise PermissionError(errno.EACCES, "permission denied")
        fd, probe = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".probe", dir=parent)
        try:
            os.write(fd, b"{}\n")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as e:
        raise UsageError(f"cannot write {option} {path}: {e.strerror or e}") from None


def write_json(path: str, payload: Any, option: str = "--json") -> None:
    """Write ``payload`` as strict JSON (no NaN) to ``path``, creating its folder.

    Written to a temporary file beside ``path`` and renamed onto it, so that ``path`` is
    either its old content or the whole new file (never half of one, e.g. on a full disk).
    """
    p = Path(path)
    text = json.dumps(payload, indent=2, allow_nan=False) + "\n"
    tmp: str | None = None
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
        os.fchmod(fd, _file_mode(p))         # mkstemp's 0600 would stick after the rename
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, p)
        tmp = None
    except OSError as e:
        raise UsageError(f"cannot write {option} {path}: {e.strerror or e}") from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def _file_mode(p: Path) -> int:
    """The mode a new file gets (0666 less the umask), or ``p``'s own if it exists."""
    try:
        return p.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask
