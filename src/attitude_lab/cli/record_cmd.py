"""``attitude-lab inspect``, ``replay`` and ``snapshot``: recordings after the run.

- ``inspect FILE.rrd [--json FILE]``: read the recording (no viewer, no display), re-run
  every check on its float64 MuJoCo data, print the same summary table as the run that made
  it, and say whether it agrees with the report stored in the file. Exit status as for
  ``run``: 0 every check passed (and the re-check agrees), 1 a check failed or the re-check
  disagrees with the stored report, 2 bad input (not a recording, corrupt, truncated, other
  rerun version), 130/143 interrupted (SIGINT/SIGTERM): the checks of the steps re-checked so
  far are printed and written to ``--json`` (``partial``, not a pass), not compared with the
  stored report.
  A ghost recording (``grade --record``) has no MuJoCo run to re-check: ``inspect`` prints
  what was graded and recomputes the angle between the student's orientation and MuJoCo's
  from its float64 data (exit 0: the graded check passed and the recomputation agrees).
- ``replay FILE.rrd [--web]``: open the native viewer on it, or serve the web viewer on
  127.0.0.1.
- ``snapshot FILE.rrd -o image.png [--step N] [--report]``: a PNG of the recording in its
  default layout, rendered without a display by rerun's headless viewer (needs software
  Vulkan: Debian's ``mesa-vulkan-drivers`` and ``libvulkan1``). ``--report``: a figure for
  a lab report instead, an A4 portrait page (about 1240 x 1754 px, text zoomed to read when
  printed): the 3D view at the step above the attitude and check-error plots of the whole
  run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from attitude_lab.cli.output import (
    SigtermAsInterrupt,
    check_json_target,
    console,
    write_json,
)
from attitude_lab.errors import AttitudeLabError, UsageError


def register(subparsers: Any) -> None:
    """Add ``inspect``, ``replay`` and ``snapshot`` to the ``attitude-lab`` parser."""
    ins = subparsers.add_parser(
        "inspect", help="re-check a recording (.rrd) at full precision, print its report",
        description="Read a recording made by `attitude-lab run`, re-run every check on the "
        "float64 MuJoCo data stored in it, print the summary table and say whether it "
        "agrees with the report stored in the file. For a ghost recording made by "
        "`attitude-lab grade --record`: what was graded, and the angle errors recomputed "
        "from its float64 data. No viewer or display is needed.")
    ins.add_argument("file", metavar="FILE.rrd", help="recording to inspect")
    ins.add_argument("--json", default=None, metavar="FILE",
                     help="write the re-check report as JSON")
    ins.add_argument("--verbose", action="store_true",
                     help="also print rerun's own message when it cannot read the file")
    ins.set_defaults(func=cmd_inspect)

    rep = subparsers.add_parser("replay", help="open a recording in the rerun viewer",
                                description="Open a recording in the native rerun viewer, "
                                "or serve it with the web viewer on 127.0.0.1 (--web).")
    rep.add_argument("file", metavar="FILE.rrd")
    rep.add_argument("--web", action="store_true",
                     help="serve the web viewer on 127.0.0.1 instead (Ctrl-C to stop)")
    rep.add_argument("--port", type=int, default=0, metavar="N",
                     help="web viewer port with --web (default: a free port)")
    rep.set_defaults(func=cmd_replay)

    snap = subparsers.add_parser(
        "snapshot", help="write a PNG of a recording in its default layout (no display)",
        description="Render a recording in its default layout to a PNG with rerun's "
        "headless viewer, for lab reports. Needs software Vulkan without a GPU: on "
        "Debian/Ubuntu `apt-get install mesa-vulkan-drivers libvulkan1`.")
    snap.add_argument("file", metavar="FILE.rrd")
    snap.add_argument("-o", "--output", required=True, metavar="IMAGE.png")
    snap.add_argument("--step", type=int, default=None, metavar="N",
                      help="time cursor on this step (default: the last recorded step)")
    snap.add_argument("--report", action="store_true",
                      help="a figure for a lab report: an A4 portrait page with the 3D view "
                      "at the step above the attitude and check-error plots of the whole "
                      "run (a grading ghost: its angle error and what was graded)")
    snap.set_defaults(func=cmd_snapshot)


# ------------------------------------------------------------------------------ inspect
def recheck(path: str | Path) -> tuple[Any, Any, dict[str, Any], list[str]]:
    """Re-run the checks on a recording's float64 data (the run's own check loop,
    :meth:`attitude_lab.checks.checker.RunChecker.check_chunks`).

    Returns
    -------
    (report, stored_report, properties, differences)
        ``report`` is the re-check (its ``info`` is the stored one, plus ``recheck``
        fields); ``stored_report`` may be None; ``differences`` lists every check field on
        which they disagree (empty: bit-identical).

    Raises
    ------
    KeyboardInterrupt
        Interrupted while re-checking: ``e.partial_recheck`` is ``(report, stored_report,
        properties)`` of the steps re-checked so far (``report.info["partial"]`` True,
        ``info["recheck"]["steps"]`` of ``info["recheck"]["steps_recorded"]``, None when no
        report is stored; ``info["recheck"]["interrupted"]`` True); it is not compared
        with the stored report, which covers the whole run.
    """
    from attitude_lab.checks.checker import RunChecker
    from attitude_lab.checks.report import compare_reports
    from attitude_lab.checks.suite import LIVE_ONLY_CHECKS
    from attitude_lab.record.reader import read_recording

    rec = read_recording(path)
    stored = rec.report
    props = rec.properties
    checker = RunChecker(rec.info, tolerances=_tolerances(props))
    # an interrupted run: chunks sent while it was being stopped, after its report was made
    limit = stored.steps if (stored is not None and props.get("status") != "complete") else None
    steps = 0
    # the run's settings as recorded (the "meta" property), under what the stored report says:
    # a run killed before its report keeps its model, integrator, timestep, seed ...
    info = {**_meta(props), **(stored.info if stored is not None else {})}
    try:
        for chunk, _checks in checker.check_chunks(rec.chunks, limit=limit):
            steps += len(chunk)
    except KeyboardInterrupt as e:
        # the run's settings as recorded, not the stored report's results: those describe
        # the whole run
        partial = checker.report({**_meta(props), "partial": True,
                                  "reason": f"re-check interrupted after {steps} steps"})
        # the run's own count where it finished (a killed writer's file does not say)
        total = stored.steps if stored is not None else None
        partial.info["recheck"] = {"file": str(path), "steps": steps,
                                   "steps_recorded": total, "interrupted": True,
                                   "status": props.get("status", "")}
        e.partial_recheck = (partial, stored, props)
        raise
    report = checker.report(info)
    if stored is not None:
        for c in stored.checks:
            if c.name == "divergence":   # the diverged step itself is not recorded
                report.checks.append(c)
        # checks against MuJoCo data a recording does not hold: the stored rows stand
        live = {c.name: c for c in stored.checks if c.name in LIVE_ONLY_CHECKS}
        report.checks = [live.get(c.name, c) for c in report.checks]
    report.info["recheck"] = {"file": str(path), "steps": steps,
                              "status": props.get("status", ""),
                              "rows_regenerated_by_mujoco": rec.chunks.regenerated_rows}
    whole = stored is not None and props.get("status") in ("complete", "interrupted",
                                                           "diverged") \
        and steps == stored.steps
    if not props.get("has_footer", True) and not whole:   # killed writer, or cut short
        report.info["recheck"]["incomplete"] = {
            "rows_left_out": rec.chunks.dropped_rows, **(props.get("truncated") or {})}
    diffs = compare_reports(stored, report) if stored is not None else []
    return report, stored, props, diffs


def _meta(props: dict[str, Any]) -> dict[str, Any]:
    try:
        meta = json.loads(props.get("meta") or "{}")
    except ValueError:
        return {}
    return meta if isinstance(meta, dict) else {}


def _tolerances(props: dict[str, Any]) -> dict[str, float] | None:
    try:
        tol = json.loads(props.get("tolerances") or "null")
    except ValueError:
        return None
    return tol or None


def cmd_inspect(args: argparse.Namespace) -> int:
    """``attitude-lab inspect FILE.rrd``."""
    from attitude_lab.errors import RecordingError

    check_json_target(args.json)
    try:
        return _inspect(args)
    except RecordingError as e:
        if getattr(args, "verbose", False) and getattr(e, "detail", None):
            print(f"attitude-lab: rerun says: {e.detail}", file=sys.stderr)
        raise


def _inspect(args: argparse.Namespace) -> int:
    from attitude_lab.cli.summary import print_report
    from attitude_lab.record import schema as sc
    from attitude_lab.record.reader import open_recording

    kind, _ = open_recording(args.file)
    if kind == sc.KIND_GRADE_GHOST:
        return _inspect_ghost(args)
    con = console()
    with SigtermAsInterrupt() as sig:
        try:
            report, stored, props, diffs = recheck(args.file)
        except KeyboardInterrupt as e:
            return _inspect_interrupted(args, con, sig, e)
    _print_header(con, args.file, props)
    print_report(report, con)
    regen = report.info["recheck"]["rows_regenerated_by_mujoco"]
    con.print(f"float64 MuJoCo data of {report.info['recheck']['steps']} steps verified "
                  f"against its row hashes; xmat and site poses rebuilt bit-exactly"
                  + (f" ({regen} rows by MuJoCo's mj_kinematics)" if regen else ""),
                  highlight=False)
    agrees = stored is not None and not diffs
    if stored is None:
        con.print("[yellow]no report stored in the recording (the run did not finish); "
                      "nothing to compare with[/yellow]")
    elif agrees:
        what = "partial report" if props.get("status") == "interrupted" else "report"
        con.print(f"re-check agrees with the {what} stored in the recording "
                      f"({len(report.checks)} checks, {report.steps} steps, bit-identical)",
                      highlight=False)
    else:
        con.print(f"[bold red]re-check DISAGREES with the report stored in the "
                      f"recording[/bold red] ({len(diffs)} differences):")
        for d in diffs[:20]:
            con.print(f"  {d}", highlight=False, markup=False)
    incomplete = report.info["recheck"].get("incomplete")
    if incomplete is not None:
        steps = report.info["recheck"]["steps"]
        cut = (f"truncated: {incomplete['bytes_readable']:,} of {incomplete['bytes']:,} bytes "
               "are whole records" if "bytes" in incomplete else "no footer")
        con.print(f"[yellow]incomplete recording ({cut}): read up to its last complete "
                  f"chunk, {steps} steps" + (f" (0-{steps - 1})" if steps else "")
                  + (f"; {incomplete['rows_left_out']} rows of a partly written chunk left "
                     "out" if incomplete["rows_left_out"] else "") + "[/yellow]",
                  highlight=False)
    if args.json:
        payload = report.to_dict()
        payload["agrees_with_stored_report"] = agrees
        payload["differences"] = diffs
        payload["incomplete"] = incomplete is not None
        write_json(args.json, payload)
    if incomplete is not None:
        return 1          # incomplete: what was read is checked, but the run is not all there
    return 0 if (report.passed and (agrees or stored is None)) else 1


def _print_header(con: Any, path: str, props: dict[str, Any]) -> None:
    """The first line of ``inspect``: who recorded the file, and how the run ended."""
    status = props.get("status", "")
    con.print(f"{path}: recorded with attitude-lab {props.get('project_version', '?')}"
              f", MuJoCo {props.get('mujoco_version', '?')}, rerun "
              f"{props.get('rerun_version', '?')}; status {status or '?'}"
              + (f" ({props['reason']})" if props.get("reason") else ""),
              highlight=False)


def _inspect_interrupted(args: argparse.Namespace, con: Any, sig: SigtermAsInterrupt,
                         e: KeyboardInterrupt) -> int:
    """``inspect`` stopped by Ctrl-C or SIGTERM: the checks of the steps re-checked so far
    (printed, and to ``--json`` with ``partial``), not compared with the stored report;
    130, or 143 for SIGTERM. The recording is only read: nothing to save."""
    from attitude_lab.cli.summary import print_report

    got = getattr(e, "partial_recheck", None)
    if got is not None:
        report, _stored, props = got
        done = report.info["recheck"]["steps"]
        total = report.info["recheck"].get("steps_recorded")
        _print_header(con, args.file, props)
        if report.steps:
            print_report(report, con, replay=False)
        con.print(f"partial re-check: interrupted after {done:,} of "
                  + (f"{int(total):,}" if isinstance(total, int) else "?")
                  + " recorded steps; not compared with the report stored in the "
                  "recording (it covers the whole run)", highlight=False)
        if args.json:
            payload = report.to_dict()
            payload["passed"] = False        # a re-check that did not finish is no pass
            payload["agrees_with_stored_report"] = None
            payload["differences"] = []
            payload["incomplete"] = False
            try:
                write_json(args.json, payload)
            except AttitudeLabError as err:   # the interrupt is the news; say this too
                print(f"attitude-lab: error: {err}", file=sys.stderr)
    print("attitude-lab: interrupted" + (" (SIGTERM)" if sig.terminated else ""),
          file=sys.stderr)
    return 143 if sig.terminated else 130


def _inspect_ghost(args: argparse.Namespace) -> int:
    """``inspect`` of a ``grade --record`` recording: what was graded, errors recomputed."""
    import numpy as np

    from attitude_lab.record.ghost import angle_errors, read_ghost, usable_rows

    g = read_ghost(args.file)
    p = g.properties
    err = angle_errors(g.q_reference, g.q_student)
    worst = float(err.max()) if err.size else float("nan")
    stored = float(p.get("max_angle_error_deg", float("nan")))
    agrees = bool(np.isclose(worst, stored, rtol=0.0, atol=0.0, equal_nan=True))
    status = str(p.get("grade_status", "?"))
    lab, check = p.get("grade_lab", "?"), p.get("grade_check", "?")
    print(f"{args.file}: grading ghost recording made by attitude-lab "
          f"{p.get('project_version', '?')} (rerun {p.get('rerun_version', '?')})")
    print(f"  lab {lab}, check {check!r}: {status} ({p.get('grade_score', '?')}/"
          f"{p.get('grade_max_score', '?')}), seed {p.get('grade_seed', '?')}, file "
          f"{p.get('grade_submission', '?')}")
    n, usable = len(g.time), int(usable_rows(g.q_student).sum())
    span = f"t = {g.time[0]:.3f} to {g.time[-1]:.3f} s" if n else "no samples"
    print(f"  MuJoCo's {p.get('body', '?')} and the student's orientation at {n} samples "
          f"({span}); {usable} usable")
    if usable:
        print(f"  angle between them: max {worst:.6g} deg, median "
              f"{float(np.median(err)):.6g} deg (recomputed from the float64 data: "
              + ("agrees with the recording" if agrees else
                 f"DISAGREES with the stored {stored!r}") + ")")
    if args.json:
        write_json(args.json, {"kind": "grade_ghost", "file": str(args.file),
                                "properties": {k: v for k, v in p.items()
                                               if isinstance(v, str | int | float | bool)
                                               and not (isinstance(v, float)
                                                        and not np.isfinite(v))},
                                "samples": n, "usable": usable,
                                "max_angle_error_deg": worst if usable else None,
                                "agrees_with_recording": agrees})
    return 0 if (status == "passed" and agrees) else 1






# ------------------------------------------------------------------------ replay, snapshot
def cmd_replay(args: argparse.Namespace) -> int:
    """``attitude-lab replay FILE.rrd [--web]``."""
    from attitude_lab.record.reader import open_recording
    from attitude_lab.record.viewer import replay

    open_recording(args.file)   # a clear message for a bad file before starting a viewer
    status = replay(args.file, web=args.web, web_port=args.port)
    return 130 if status == 130 else (0 if status == 0 else 1)


def cmd_snapshot(args: argparse.Namespace) -> int:
    """``attitude-lab snapshot FILE.rrd -o image.png [--step N] [--report]``."""
    from attitude_lab.record.figure import report_caption
    from attitude_lab.record.reader import open_recording
    from attitude_lab.record.viewer import snapshot

    _, props = open_recording(args.file)   # a run or a grading ghost
    recorded = int(props.get("steps_recorded", 0) or 0)
    step = args.step
    if step is None:
        step = max(recorded - 1, 0)
    elif recorded and not 0 <= step < recorded:
        raise UsageError(f"--step {step} is outside the recording (steps 0-{recorded - 1})")
    out = snapshot(args.file, args.output, step=step, report=args.report,
                   caption=report_caption(props, step) if args.report else None)
    what = "report figure" if args.report else "snapshot"
    print(f"{what} of {args.file} at step {step} written to {out}")
    return 0
