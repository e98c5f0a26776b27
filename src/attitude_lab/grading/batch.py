"""Grade many submissions, serially or in parallel, with every sandbox cleaned up on a signal.

:func:`grade_many` grades files with one lab run (same seed, same inputs for all) and hands
each :class:`~attitude_lab.grading.grader.SubmissionResult` to a callback as soon as it is
graded (to print it, and to append its CSV row). With ``jobs > 1`` the files are graded by a
pool of forked grader processes that share the already built checks, so the results are
the ones serial grading gives; they are handed over in the order of ``files``.

Signals: :func:`interrupts` turns SIGINT, SIGTERM and SIGHUP (unless it is ignored, as under
``nohup``) into :class:`Interrupted`; whatever was running is then killed with everything
it started, and every sandbox folder removed, before the exception leaves. Pool processes
clean up their own sandboxes when the pool is terminated, and when the parent dies.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from attitude_lab.grading import sandbox
from attitude_lab.grading.grader import GradingRun, SubmissionResult, grade
from attitude_lab.grading.sandbox import Limits


class Interrupted(KeyboardInterrupt):
    """Grading was stopped by a signal; ``signum`` says which (exit status 128 + signum)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


_HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextlib.contextmanager
def interrupts() -> Iterator[None]:
    """Raise :class:`Interrupted` on SIGINT/SIGTERM/SIGHUP; close every sandbox on the way out.

    A signal whose disposition is "ignore" when entering (``nohup`` ignores SIGHUP) stays
    ignored. Only the main thread can install handlers; elsewhere this only cleans up.
    """
    def handler(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    old: dict[int, Any] = {}
    try:
        for s in _HANDLED:
            try:
                if signal.getsignal(s) is signal.SIG_IGN:
                    continue
                old[s] = signal.signal(s, handler)
            except ValueError:  # not the main thread
                break
        yield
    finally:
        try:
            sandbox.close_all()
        finally:
            for s, h in old.items():
                signal.signal(s, h)


# ---- the pool ------------------------------------------------------------------------------

_RUN: GradingRun | None = None
_LIMITS: Limits | None = None


def _pool_init(run: GradingRun, limits: Limits) -> None:
    """In each forked grader process: the shared run, and clean-up on SIGTERM/parent death."""
    global _RUN, _LIMITS
    _RUN, _LIMITS = run, limits

    def on_term(signum: int, frame: Any) -> None:
        sandbox.close_all()
        os._exit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGHUP, on_term)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides; it terminates us
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)  # PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover
        pass


def _pool_grade(item: tuple[int, str]) -> tuple[int, SubmissionResult]:
    i, path = item
    assert _RUN is not None
    return i, grade(_RUN, path, _LIMITS)


def grade_many(run: GradingRun, files: Sequence[str | os.PathLike[str]],
               limits: Limits | None = None, *, jobs: int = 1,
               on_result: Callable[[SubmissionResult], None] | None = None
               ) -> list[SubmissionResult]:
    """Grade ``files`` with ``run``; call ``on_result`` for each, in the order of ``files``.

    Parameters
    ----------
    run : GradingRun
        The lab's checks, built once (one seed for the whole batch).
    files : sequence of path
        Submissions.
    limits : Limits, optional
    jobs : int
        Grader processes; 1 grades in this process.
    on_result : callable, optional
        Called with each result as soon as it and all earlier files are graded.

    Returns
    -------
    list of SubmissionResult
        In the order of ``files``.
    """
    paths = [str(Path(f)) for f in files]
    out: list[SubmissionResult | None] = [None] * len(paths)
    if jobs <= 1 or len(paths) <= 1:
        for i, p in enumerate(paths):
            res = grade(run, p, limits)
            out[i] = res
            if on_result is not None:
                on_result(res)
        return [r for r in out if r is not None]
    ctx = multiprocessing.get_context("fork")
    pool = ctx.Pool(processes=min(jobs, len(paths)), initializer=_pool_init,
                    initargs=(run, limits))
    try:
        shown = 0
        for i, res in pool.imap_unordered(_pool_grade, list(enumerate(paths))):
            out[i] = res
            while shown < len(out) and out[shown] is not None:
                if on_result is not None:
                    on_result(out[shown])  # type: ignore[arg-type]
                shown += 1
        pool.close()
    except BaseException:
        pool.terminate()  # SIGTERM: each grader process closes its sandboxes
        raise
    finally:
        pool.join()
    return [r for r in out if r is not None]
