"""Print a :class:`attitude_lab.checks.report.Report` as rich tables (run, validate, inspect).

By default a run prints what it was about: the checks, the run's facts, the headline metrics
of a flight (its objectives and errors, at most :data:`MAX_HEADLINE_METRICS`), the verdict
and the command that shows the recording. ``--verbose`` prints every metric; ``--json FILE``
has them all.
"""

from __future__ import annotations

import math
import os
import re
import sys
from typing import Any

from rich.console import Console
from rich.table import Table

from attitude_lab.checks.report import Report


def _num(x: Any, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, float):
        if math.isinf(x):
            return "inf"
        s = f"{x:.3g}" if x != 0 else "0"
    else:
        s = str(x)
    return f"{s} {unit}".strip()


#: Metrics printed without --verbose: at most this many, chosen by :func:`headline_metrics`.
MAX_HEADLINE_METRICS = 8
#: What a flight was about, most telling first: a metric whose name contains one of these
#: words (earlier word = higher rank) is a headline.
HEADLINE_WORDS = ("completed", "within", "tracking_error", "recovery_error", "position_error",
                  "overshoot", "settling", "rise_time", "final_error", "rate_error",
                  "estimator_error_max", "estimator_error_rms")
#: Metrics describing the flight's set-up (printed as one line, not as rows).
SETUP_METRICS = ("scenario", "controller", "estimator", "fly_on_estimate")


def _status(c: Any) -> str:
    if c.samples == 0 and not math.isinf(c.max_error if c.max_error is not None else 0):
        return "[dim]n/a[/dim]"
    if c.informational:
        over = c.max_error is not None and c.tolerance is not None and \
            not math.isnan(c.max_error) and c.max_error > c.tolerance
        return "[yellow]info: over reference[/yellow]" if over else "[cyan]info[/cyan]"
    return "[green]PASS[/green]" if c.passed else "[bold red]FAIL[/bold red]"


def headline_metrics(metrics: dict[str, Any]) -> list[str]:
    """The names of the metrics that say what a flight was about (see
    :data:`HEADLINE_WORDS`), at most :data:`MAX_HEADLINE_METRICS`, in rank order."""
    ranked = []
    for k, v in metrics.items():
        if k in SETUP_METRICS or not isinstance(v, bool | int | float):
            continue
        rank = next((i for i, w in enumerate(HEADLINE_WORDS) if w in k), None)
        if rank is not None:
            ranked.append((rank, k))
    # stable within a rank: the flight's own order
    order = {k: i for i, k in enumerate(metrics)}
    ranked.sort(key=lambda rk: (rk[0], order[rk[1]]))
    return [k for _, k in ranked[:MAX_HEADLINE_METRICS]]


def recording_path(report: Report) -> str | None:
    """The .rrd file the run was saved to (from the recorder's message), or None."""
    for m in report.info.get("messages", []):
        hit = re.search(r"saved to (\S+\.rrd)", str(m))
        if hit:
            return hit.group(1)
    return None


def replay_hint(report: Report) -> str | None:
    """The command that shows the run's recording (native viewer, or a browser)."""
    path = recording_path(report)
    if path is None:
        return None
    return (f"watch it: attitude-lab replay {path}    (in a browser: attitude-lab replay "
            f"{path} --web; a PNG: attitude-lab snapshot {path} -o run.png)")


def offer_viewer(report: Report, console: Console | None = None) -> int | None:
    """With a display and an interactive terminal, offer to open the recording in the
    viewer; returns the viewer's status if it was opened, else None."""
    from attitude_lab.record.viewer import has_display, replay

    path = recording_path(report)
    if path is None or not has_display() or not (sys.stdin.isatty() and sys.stdout.isatty()):
        return None
    if os.environ.get("CI"):
        return None
    try:
        answer = input("open it in the viewer now? [y/N] ").strip().lower()
    except (EOFError, KeyboardInterrupt):
        return None
    if answer not in ("y", "yes"):
        return None
    return replay(path)


def print_report(report: Report, console: Console | None = None, *,
                 verbose: bool = False, replay: bool = True) -> None:
    """Print the checks table, the run facts, the flight's metrics (its headline metrics
    unless ``verbose``), the verdict and the command that shows the recording."""
    console = console or Console()
    info = report.info
    title = f"{report.model}: {report.steps} steps"
    if info.get("integrator"):
        title += f", {info['integrator']}, dt = {_num(info.get('timestep'), 's')}"
    t = Table(title=title, title_justify="left")
    for col, kw in (("check", {}), ("max error", {"justify": "right"}),
                    ("rms", {"justify": "right"}), ("tolerance", {"justify": "right"}),
                    ("at step", {"justify": "right"}), ("time", {"justify": "right"}),
                    ("where", {}), ("result", {})):
        t.add_column(col, **kw)
    for c in report.checks:
        applicable = c.samples > 0 or c.name == "divergence"
        t.add_row(
            c.name,
            _num(c.max_error, c.unit) if applicable else "—",
            _num(c.rms_error, c.unit) if applicable else "—",
            _num(c.tolerance, c.unit),
            str(c.step) if applicable and c.step >= 0 else "—",
            _num(c.time, "s") if applicable else "—",
            c.body or "",
            _status(c),
        )
    console.print(t)
    facts = []
    if info.get("partial"):
        facts.append(f"partial report: {info.get('reason') or 'the run stopped early'}")
    if "wall_time_s" in info:
        facts.append(f"wall {info['wall_time_s']:.2f} s")
    if info.get("steps_per_s"):
        facts.append(f"{info['steps_per_s']:,.0f} steps/s")
    if info.get("seed") is not None:
        facts.append(f"seed {info['seed']}")
    if info.get("keyframe"):
        facts.append(f"keyframe {info['keyframe']}")
    if "gimbal_lock_steps" in info:
        facts.append(f"gimbal-lock steps {info['gimbal_lock_steps']}")
    if "angular_momentum_drift" in info:
        facts.append(f"|ΔL|/|L| {_num(info['angular_momentum_drift'])}")
    if "kinetic_energy_drift" in info:
        facts.append(f"|ΔE|/E {_num(info['kinetic_energy_drift'])}")
    sleep = max((int(c.counted.get("steps_sleep_mismatch", 0)) for c in report.checks),
                default=0)
    if sleep:
        facts.append(f"momentum and energy not compared on {sleep} steps where a tree sleeps "
                     "in MuJoCo's velocity stage but not in qvel")
    if info.get("rk4_steps_checked") is not None and info.get("rk4_check_every"):
        every = int(info["rk4_check_every"])
        con = int(info.get("rk4_steps_constrained") or 0)
        facts.append(f"RK4 step check on {info['rk4_steps_checked']} steps ("
                     + ("every step" if every == 1 else f"every {every}th step; --every-step "
                        "for all")
                     + (f"; {con} of them with active contacts, limits or equalities"
                        if con else "")
                     + (f"; {info['rk4_steps_asleep']} more with a sleeping tree, not "
                        "compared" if info.get("rk4_steps_asleep") else "")
                     + (f"; {info['rk4_steps_sensitive']} more where contacts make the step "
                        "move with the last bit of its stages, not compared"
                        if info.get("rk4_steps_sensitive") else "") + ")")
    if facts:
        console.print(", ".join(facts))
    metrics = info.get("metrics")
    if metrics:
        setup = [f"{k} {metrics[k]}" for k in SETUP_METRICS
                 if k in metrics and metrics[k] not in (False, None, "")]
        if setup:
            console.print("flight: " + ", ".join(setup), highlight=False)
        keys = list(metrics) if verbose else headline_metrics(metrics)
        keys = [k for k in keys if verbose or k not in SETUP_METRICS]
        if keys:
            mt = Table(title="metrics" if verbose else "what the flight was about",
                       title_justify="left")
            mt.add_column("metric")
            mt.add_column("value", justify="right")
            for k in keys:
                v = metrics[k]
                mt.add_row(str(k), _num(v) if isinstance(v, int | float) and
                           not isinstance(v, bool) else str(v))
            console.print(mt)
        rest = len(metrics) - len(keys) - (0 if verbose else len(
            [k for k in SETUP_METRICS if k in metrics]))
        if rest > 0 and not verbose:
            console.print(f"[dim]{rest} more metrics: --verbose, or all in --json FILE[/dim]")
    for m in info.get("messages", []):
        console.print(m)
    if report.passed:
        console.print("[bold green]all checks passed[/bold green]"
                      + ((" on the steps checked before the "
                          + ("re-check" if (info.get("recheck") or {}).get("interrupted")
                             else "run") + " stopped")
                         if info.get("partial") else ""))
    else:
        bad = [c.name for c in report.checks if not c.passed]
        console.print(f"[bold red]FAILED[/bold red]: {', '.join(bad)}")
    if replay:
        print_replay_hint(report, console)


def print_replay_hint(report: Report, console: Console) -> None:
    """The command that shows the run's recording, if it was saved to a file (the last line
    of a run's output)."""
    hint = replay_hint(report)
    if hint:
        console.print(hint, highlight=False, markup=False, soft_wrap=True)
