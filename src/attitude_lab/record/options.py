"""Output flags for ``run``/``validate`` and the sink they select.

PLACEHOLDER until the recording issue lands: accepts the flags and records nothing.
The recording work replaces ``open_sink`` with the real rerun sink.
"""

from __future__ import annotations

import argparse
from typing import Any


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--save/--spawn/--connect/--serve/--no-record`` to a run-like parser."""
    g = parser.add_argument_group("recording (rerun)")
    x = g.add_mutually_exclusive_group()
    x.add_argument("--save", metavar="FILE.rrd", help="write the recording to FILE.rrd "
                   "(default: runs/<model>-<time>.rrd)")
    x.add_argument("--spawn", action="store_true", help="stream to a new native viewer")
    x.add_argument("--connect", nargs="?", const="", metavar="URL",
                   help="stream to a running viewer")
    x.add_argument("--serve", action="store_true",
                   help="serve the web viewer on 127.0.0.1 and print its URL")
    x.add_argument("--no-record", action="store_true", help="record nothing")


def open_sink(args: argparse.Namespace, info: Any, meta: dict[str, Any]) -> Any | None:
    """Return a sink for the run, or None. Called before simulating (so a bad path fails
    early). A sink has ``add(chunk, checks)``, ``finish(report) -> str | None`` (a message
    for the user, e.g. the file written) and ``abort(reason: str) -> str | None``."""
    return None
