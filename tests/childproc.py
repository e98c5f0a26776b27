"""Child processes that a test signals: started with the default dispositions of SIGINT,
SIGTERM and SIGHUP, whatever this process inherited.

A process started under ``nohup``, as a background job of a non-interactive shell, or by
some CI runners inherits SIGINT (and SIGHUP) as *ignored*; its children inherit that too,
and Python does not install its KeyboardInterrupt handler for a signal that starts ignored.
A test that sends SIGINT to such a child would wait for an exit that never comes.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from typing import Any


def default_signals() -> None:
    """``preexec_fn``: SIGINT, SIGTERM and SIGHUP back to their default dispositions."""
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)


def attitude_lab(*args: str, **kw: Any) -> subprocess.Popen:
    """``python -m attitude_lab ARGS`` as a child with default signal dispositions
    (``kw`` go to :class:`subprocess.Popen`)."""
    return subprocess.Popen([sys.executable, "-m", "attitude_lab", *args],
                            preexec_fn=default_signals, **kw)


def signal_after(proc: subprocess.Popen, sig: int, delay: float,
                 timeout: float = 30) -> tuple[Any, Any]:
    """Send ``sig`` to ``proc`` after ``delay`` seconds (it must still be running then) and
    wait for it to exit; return ``(stdout, stderr)``. Killed if it is still alive after."""
    try:
        time.sleep(delay)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(sig)
        return proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
