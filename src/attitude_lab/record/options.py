"""Output flags for ``run``/``validate`` and the sink they select.

Flags, in rerun's usual spelling:

- ``--save FILE.rrd``: write the recording to a file. The default when no other output is
  chosen: ``runs/<model>-<UTC time>.rrd`` (the path is printed at the end).
- ``--spawn``: stream to a new native viewer (needs a display).
- ``--connect [URL]``: stream to a running viewer (default ``rerun+http://127.0.0.1:9876/proxy``).
- ``--serve``: serve the web viewer on 127.0.0.1 and print its URL; the server keeps running
  after the run so the page can be watched (its pid is printed to stop it).
- ``--no-record``: record nothing.

``--save`` combines with ``--spawn``/``--connect``/``--serve`` (both get the stream). The
output path is validated by :func:`open_sink` before anything is simulated: a path that
cannot be written raises :class:`~attitude_lab.errors.RecordingError`.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import re
import socket
from pathlib import Path
from typing import Any

from attitude_lab.errors import RecordingError, UsageError

DEFAULT_RUNS_DIR = "runs"
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--save/--spawn/--connect/--serve/--no-record`` to a run-like parser."""
    g = parser.add_argument_group("recording (rerun)")
    g.add_argument("--save", metavar="FILE.rrd", help="write the recording to FILE.rrd "
                   "(default when no other output is chosen: runs/<model>-<time>.rrd)")
    g.add_argument("--spawn", action="store_true", help="stream to a new native viewer "
                   "(needs a display)")
    g.add_argument("--connect", nargs="?", const=DEFAULT_CONNECT_URL, metavar="URL",
                   help=f"stream to a running viewer (default {DEFAULT_CONNECT_URL})")
    g.add_argument("--serve", action="store_true",
                   help="serve the web viewer on 127.0.0.1 and print its URL")
    g.add_argument("--no-record", action="store_true", help="record nothing")


def default_path(model: str, runs_dir: str | os.PathLike = DEFAULT_RUNS_DIR) -> Path:
    """``runs/<model>-<YYYYmmdd-HHMMSS>.rrd`` (UTC), with ``-2``, ``-3`` ... if taken."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", model) or "model"
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%d-%H%M%S")
    base = Path(runs_dir) / f"{stem}-{stamp}.rrd"
    path, k = base, 1
    while path.exists():
        k += 1
        path = base.with_name(f"{stem}-{stamp}-{k}.rrd")
    return path


def validate_output_path(path: str | os.PathLike, *, create_parent: bool = False) -> Path:
    """Check that a recording can be written to ``path`` (creating the file), or raise.

    Parameters
    ----------
    path : path-like
        Must end in ``.rrd``.
    create_parent : bool
        Create a missing parent directory (used for the default ``runs/``).

    Raises
    ------
    RecordingError
        Wrong suffix, parent directory missing, a directory in the way, or not writable.
    """
    p = Path(path)
    if p.suffix.lower() != ".rrd":
        raise RecordingError(f"recording file must end in .rrd, got {str(path)!r}")
    if p.is_dir():
        raise RecordingError(f"cannot write recording to {p}: it is a directory")
    parent = p.parent
    if create_parent:
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise RecordingError(f"cannot create directory {parent} for the recording: "
                                 f"{e.strerror or e}") from None
    if not parent.is_dir():
        raise RecordingError(f"cannot write recording to {p}: directory {parent} does not "
                             f"exist")
    try:
        with open(p, "ab"):
            pass
    except OSError as e:
        raise RecordingError(f"cannot write recording to {p}: {e.strerror or e}") from None
    return p


#: Files this process has recorded to: a second run asked to write the same file (``validate``
#: with several models and one ``--save``) gets ``<stem>-<model>.rrd`` instead of overwriting.
_USED_PATHS: set[Path] = set()


def _sibling(path: Path, model: str) -> Path:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", model) or "model"
    cand, k = path.with_name(f"{path.stem}-{stem}{path.suffix}"), 1
    while cand.resolve() in _USED_PATHS:
        k += 1
        cand = path.with_name(f"{path.stem}-{stem}-{k}{path.suffix}")
    return cand


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _check_url(url: str) -> str:
    """Validate a ``--connect`` URL and that something listens there (before simulating)."""
    m = re.match(r"^rerun(\+https?)?://([^/:]+|\[[^\]]+\])(?::(\d+))?/proxy/?$", url)
    if not m:
        raise UsageError(f"--connect URL must look like rerun+http://HOST:PORT/proxy, got "
                         f"{url!r}")
    host = m.group(2).strip("[]")
    port = int(m.group(3) or (443 if m.group(1) == "+https" else 9876))
    try:
        with socket.create_connection((host, port), timeout=3.0):
            pass
    except OSError as e:
        raise RecordingError(f"no rerun viewer is listening at {url} ({e.strerror or e}); "
                             f"start one with `rerun`, or use --spawn or --serve") from None
    return url


def open_sink(args: argparse.Namespace, info: Any, meta: dict[str, Any]) -> Any | None:
    """Return the sink for the run, or None (``--no-record``).

    Called before simulating, so a bad path or a missing display fails early. A sink has
    ``add(chunk, checks)``, ``finish(report) -> str | None`` (a message for the user, e.g.
    the file written) and ``abort(reason: str) -> str | None``.

    Parameters
    ----------
    args : argparse.Namespace
        With the attributes added by :func:`add_output_arguments` (missing ones = unset).
    info : ModelInfo
    meta : dict
        Run settings stored in the recording properties (seed, integrator, timestep,
        tolerances, keyframe, scenario, ...).
    """
    save = getattr(args, "save", None)
    spawn = bool(getattr(args, "spawn", False))
    connect = getattr(args, "connect", None)
    serve = bool(getattr(args, "serve", False))
    if getattr(args, "no_record", False):
        if save or spawn or connect or serve:
            raise UsageError("--no-record cannot be combined with --save/--spawn/--connect/"
                             "--serve")
        return None
    if sum([spawn, connect is not None, serve]) > 1:
        raise UsageError("choose one of --spawn, --connect and --serve")
    path: Path | None = None
    if save:
        path = Path(save)
        if path.resolve() in _USED_PATHS:     # validate A.xml B.xml --save x.rrd
            path = _sibling(path, info.name)
        path = validate_output_path(path)
        _USED_PATHS.add(path.resolve())
    elif not (spawn or connect is not None or serve):
        path = validate_output_path(default_path(info.name), create_parent=True)

    from attitude_lab.record import viewer
    from attitude_lab.record.sink import RerunSink

    url: str | None = None
    description = None
    if spawn:
        url = viewer.spawn_viewer()
        description = "the spawned viewer"
    elif connect is not None:
        url = _check_url(connect or DEFAULT_CONNECT_URL)
        description = f"the viewer at {url}"
    elif serve:
        web_url, url, pid = viewer.serve_web(_free_port(), _free_port())
        description = f"the web viewer at {web_url} (server pid {pid}; stop it with kill {pid})"
        print(f"attitude-lab: serving the web viewer at {web_url}", flush=True)
    try:
        return RerunSink(info, meta, save=path, grpc_url=url, description=description)
    except (OSError, RuntimeError) as e:
        raise RecordingError(f"cannot start the recording: {e}") from None
