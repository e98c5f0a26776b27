"""Checks: what to call in the student's code, what the answer should be, and feedback.

A lab's ``checks.py`` (``labs/NN_topic/checks.py``) builds a list of :class:`Check` from a
seeded random generator and from MuJoCo samples. A check names one student function, the
inputs of every call (plain arrays and scalars), the expected answer of every call (from
MuJoCo or from the attitude_lab library), a comparison and the common mistakes whose
answers it recognises. :func:`evaluate` turns the worker's plain-array replies into a
:class:`Outcome`: points and feedback. It runs in the grader's process only.

Comparison kinds
----------------
``"array"``
    max |out - expected| over all components, shapes must agree (size-1 axes ignored).
``"quat"``
    as ``"array"`` but up to the sign (q and -q are the same rotation).
``"bool"``
    the answer is read as a truth value (non-zero = True) and must equal the expected one.
A check may instead give ``error_fn(output, case) -> float`` (e.g. reconstruct a matrix
from returned Euler angles) with ``shape`` for the expected output shapes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from attitude_lab.grading import mistakes as _mistakes
from attitude_lab.grading.protocol import CallResult, WorkerError

Value = Any  # an array, or a list of arrays (a tuple return)

# A mistake is named only when it explains at least this share of the wrong answers (a
# student with two bugs still hears about the dominant one; a coincidence on a few inputs
# is not blamed on a mistake).
MISTAKE_SHARE = 0.8


@dataclass
class Mistake:
    """A recognised wrong answer.

    Attributes
    ----------
    key : str
        Key into :data:`attitude_lab.grading.mistakes.MESSAGES` (or a lab's own key).
    outputs : list
        Per case, what that mistake returns (same structure as the expected answer), or
        ``None`` where the mistake gives no answer.
    message : str
        Feedback; defaults to the catalogue's message for ``key``.
    match : callable, optional
        ``match(output, i) -> bool`` instead of ``outputs``: whether the (fitted) wrong
        answer to case ``i`` shows this mistake (e.g. "contains NaN", "angle > π").
    """

    key: str
    outputs: list[Value | None] | None = None
    message: str = ""
    match: Callable[[Value, int], bool] | None = None

    def __post_init__(self) -> None:
        if not self.message:
            self.message = _mistakes.message(self.key)


@dataclass
class Ghost:
    """How to show the student's orientation beside MuJoCo's body in a recording.

    Attributes
    ----------
    body : str
        MuJoCo body name, for the entity paths.
    time : (N,) array
        Simulation time of each case, seconds.
    q_world_body : (N, 4) array
        MuJoCo's ``xquat`` (w, x, y, z) at those times.
    p_world_body : (N, 3) array
        MuJoCo's ``xpos``.
    to_quat : callable
        ``to_quat(outputs) -> (N, 4)``: the student's orientation (w, x, y, z) from the
        per-case outputs (``None`` for a failed case; return NaN rows there).
    half_size : (3,) array
        Half extents of the box drawn for the body, metres.
    """

    body: str
    time: np.ndarray
    q_world_body: np.ndarray
    p_world_body: np.ndarray
    to_quat: Callable[[list[Value | None]], np.ndarray]
    half_size: tuple[float, float, float] = (0.15, 0.1, 0.05)


@dataclass
class Check:
    """One graded check: calls of one student function and their expected answers.

    Attributes
    ----------
    name : str
        Short stable name shown in results (``"quat_multiply: MuJoCo orientations"``).
    func : str
        The student function called.
    cases : list of tuple
        Positional arguments of each call (arrays, floats, ints, strings, bools).
    expected : list
        Expected answer of each call: an array, or a list of arrays for tuple returns.
    points : float
    description : str
        What is compared with what (shown in the feedback).
    kind : str
        ``"array"``, ``"quat"`` or ``"bool"`` (see module doc).
    tol : float
        Largest accepted error.
    mistakes : list of Mistake
        Recognised wrong answers, tried in order.
    error_fn : callable, optional
        ``error_fn(output, i) -> float`` replacing the comparison (output is the structure
        validated against ``expected[i]``'s shapes first).
    labels : list of str, optional
        A short description of each input for the feedback (``"MuJoCo step 250"``).
    kwargs : list of dict, optional
        Keyword arguments of each call.
    ghost : Ghost, optional
        Enables ``--record`` for this check.
    visibility : str
        Gradescope visibility of the test.
    mistake_tol : float, optional
        How close a wrong answer must be to a mistake's answer to be named; default
        ``max(100 tol, 1e-6)`` (``tol`` for ``"bool"`` checks).
    arg_names : list of str, optional
        Parameter names for the feedback; the grader fills them in from the lab's starter.
    """

    name: str
    func: str
    cases: list[tuple]
    expected: list[Value]
    points: float = 1.0
    description: str = ""
    kind: str = "array"
    tol: float = 1e-9
    mistakes: list[Mistake] = field(default_factory=list)
    error_fn: Callable[[Value, int], float] | None = None
    labels: list[str] | None = None
    kwargs: list[dict[str, Any]] | None = None
    ghost: Ghost | None = None
    visibility: str = "visible"
    mistake_tol: float | None = None
    arg_names: list[str] | None = None

    def __post_init__(self) -> None:
        if len(self.cases) != len(self.expected):
            raise ValueError(f"check {self.name!r}: {len(self.cases)} cases but "
                             f"{len(self.expected)} expected answers")
        for m in self.mistakes:
            if m.outputs is None and m.match is None:
                raise ValueError(f"check {self.name!r}: mistake {m.key!r} needs outputs or "
                                 "match")
            if m.outputs is not None and len(m.outputs) != len(self.cases):
                raise ValueError(f"check {self.name!r}: mistake {m.key!r} has "
                                 f"{len(m.outputs)} outputs for {len(self.cases)} cases")

    def calls(self) -> list[dict[str, Any]]:
        """The request sent to the worker."""
        kw = self.kwargs or [{}] * len(self.cases)
        return [{"func": self.func, "args": list(a), "kwargs": dict(k)}
                for a, k in zip(self.cases, kw, strict=True)]


@dataclass
class Outcome:
    """Result of one check for one submission (plain data; JSON- and CSV-ready)."""

    name: str
    score: float
    max_score: float
    status: str  # "passed", "failed", "not_implemented", "error", "timeout", "crashed"
    feedback: str
    mistake: str = ""
    visibility: str = "visible"
    outputs: list[Value | None] | None = None  # kept for --record only

    @property
    def passed(self) -> bool:
        return self.status == "passed"


# ---- comparison ------------------------------------------------------------------------

def _as_parts(v: Value) -> list[np.ndarray]:
    if isinstance(v, list):
        return [np.asarray(p, dtype=np.float64) for p in v]
    return [np.asarray(v, dtype=np.float64)]


def _fit(out: Value, expected: Value) -> tuple[Value | None, str]:
    """Bring ``out`` to the structure of ``expected``; return (value, problem)."""
    if isinstance(expected, list):
        parts = out if isinstance(out, list) else None
        if parts is None:
            a = np.asarray(out)
            # e.g. (yaw, pitch, roll) returned as one array where a tuple was expected
            if a.ndim >= 1 and a.shape[0] == len(expected):
                parts = [a[i] for i in range(len(expected))]
            else:
                return None, (f"expected a tuple of {len(expected)} values, got an array of "
                              f"shape {a.shape}")
        if len(parts) != len(expected):
            return None, f"expected a tuple of {len(expected)} values, got {len(parts)}"
        fitted = []
        for i, (o, e) in enumerate(zip(parts, expected, strict=True)):
            f, problem = _fit(o, e)
            if problem:
                return None, f"element {i} of the returned tuple: {problem}"
            fitted.append(f)
        return fitted, ""
    if isinstance(out, list):
        # a tuple of scalars/arrays for an array answer
        try:
            out = np.stack([np.asarray(p) for p in out])
        except ValueError:
            return None, f"expected one array of shape {np.shape(expected)}, got a tuple"
    o = np.asarray(out, dtype=np.float64)
    e = np.asarray(expected, dtype=np.float64)
    if o.shape != e.shape:
        if o.size == e.size and tuple(s for s in o.shape if s != 1) == \
                tuple(s for s in e.shape if s != 1):
            o = o.reshape(e.shape)
        else:
            return None, f"expected shape {e.shape}, got shape {o.shape}"
    return o, ""


def _distance(out: Value, expected: Value, kind: str) -> float:
    """Error between two already fitted structures."""
    if isinstance(expected, list):
        return max(_distance(o, e, kind) for o, e in zip(out, expected, strict=True))
    o = np.asarray(out, dtype=np.float64)
    e = np.asarray(expected, dtype=np.float64)
    if not np.all(np.isfinite(o)):
        return float("inf")
    if kind == "bool":
        return 0.0 if bool(np.all((o != 0) == (e != 0))) else 1.0
    d = float(np.max(np.abs(o - e))) if o.size else 0.0
    if kind == "quat":
        d = min(d, float(np.max(np.abs(o + e))) if o.size else 0.0)
    return d


def _fmt(v: Any) -> str:
    if isinstance(v, list | tuple):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    if isinstance(v, np.ndarray | float | int | np.generic):
        a = np.asarray(v, dtype=np.float64)
        if a.ndim == 0:
            return np.format_float_positional(float(a), precision=6, trim="-") \
                if np.isfinite(a) else str(float(a))
        return np.array2string(a, precision=6, suppress_small=True, max_line_width=90,
                               separator=", ").replace("\n", "\n      ")
    return repr(v)


def _fmt_value(v: Any, kind: str) -> str:
    if kind == "bool":
        return str(bool(np.all(np.asarray(v) != 0)))
    return _fmt(v)


def _fmt_args(args: Sequence[Any], names: Sequence[str] | None = None) -> str:
    def name(i: int) -> str:
        return names[i] if names is not None and i < len(names) else f"arg{i + 1}"

    return "; ".join(f"{name(i)} = {_fmt(a)}" for i, a in enumerate(args))


def _call_output(r: CallResult) -> str:
    text = ""
    if r.stdout.strip():
        text += "\n  your code printed:\n    " + r.stdout.strip()[:800].replace("\n", "\n    ")
    return text


def evaluate(check: Check, results: list[CallResult] | WorkerError) -> Outcome:
    """Score one check from the worker's replies (or the failure that replaced them)."""
    head = f"{check.description}\n" if check.description else ""
    if isinstance(results, WorkerError):
        status = {"timeout": "timeout", "died": "crashed", "garbled": "crashed",
                  "import": "error", "budget": "timeout"}.get(results.kind, "error")
        return Outcome(check.name, 0.0, check.points, status,
                       head + f"No answer: {results.message}.", visibility=check.visibility)

    n = len(check.cases)
    errors = [r for r in results if not r.ok]
    if errors and all(r.error == "NotImplementedError" for r in errors) and len(errors) == n:
        return Outcome(check.name, 0.0, check.points, "not_implemented",
                       head + f"Not implemented: {check.func}() still raises "
                       "NotImplementedError.", visibility=check.visibility)
    if errors:
        i = next(i for i, r in enumerate(results) if not r.ok)
        r = results[i]
        label = f" ({check.labels[i]})" if check.labels else ""
        msg = (f"{check.func}() raised {r.error}: {r.message}\n"
               f"  on {len(errors)} of {n} inputs; first on input {i + 1}{label}: "
               f"{_fmt_args(check.cases[i], check.arg_names)}")
        if r.error in ("SystemExit", "KeyboardInterrupt"):
            msg += "\n  (do not call sys.exit or exit() in a graded function)"
        if r.error == "MemoryError":
            msg += "\n  (the memory limit was exceeded)"
        if r.traceback.strip():
            msg += "\n  traceback (last lines):\n    " + \
                r.traceback.strip()[-1500:].replace("\n", "\n    ")
        msg += _call_output(r)
        return Outcome(check.name, 0.0, check.points, "error", head + msg,
                       visibility=check.visibility,
                       outputs=[x.value if x.ok else None for x in results])

    fitted: list[Value | None] = []
    errs = np.zeros(n)
    for i, (r, e) in enumerate(zip(results, check.expected, strict=True)):
        f, problem = _fit(r.value, e)
        if problem:
            label = f" ({check.labels[i]})" if check.labels else ""
            return Outcome(check.name, 0.0, check.points, "failed",
                           head + f"Wrong shape from {check.func}() on input {i + 1}{label}: "
                           f"{problem}.\n  input: {_fmt_args(check.cases[i], check.arg_names)}"
                           + _call_output(r), mistake="shape", visibility=check.visibility,
                           outputs=[x.value for x in results])
        fitted.append(f)
        if check.error_fn is not None:
            errs[i] = float(check.error_fn(f, i))
        else:
            errs[i] = _distance(f, e, check.kind)
    errs = np.where(np.isnan(errs), np.inf, errs)
    bad = np.flatnonzero(errs > check.tol)
    outputs = [x.value for x in results]
    if bad.size == 0:
        return Outcome(check.name, check.points, check.points, "passed",
                       head + f"All {n} inputs correct (max error {errs.max():.2g}, "
                       f"tolerance {check.tol:.0e}).", visibility=check.visibility,
                       outputs=outputs)

    # which common mistake explains the wrong answers?
    found: Mistake | None = None
    mtol = check.mistake_tol if check.mistake_tol is not None else (
        check.tol if check.kind == "bool" else max(100 * check.tol, 1e-6))
    for m in check.mistakes:
        if m.match is not None:
            hits = 0
            for i in bad:
                try:
                    hits += bool(fitted[i] is not None and m.match(fitted[i], int(i)))
                except (ValueError, TypeError, IndexError, FloatingPointError):
                    pass
            if hits and hits >= MISTAKE_SHARE * len(bad):
                found = m
                break
            continue
        cand = [i for i in bad if m.outputs[i] is not None]
        if not cand:
            continue
        hits = 0
        for i in cand:
            mf, problem = _fit(m.outputs[i], check.expected[i])
            if problem or fitted[i] is None:
                continue
            if _distance(fitted[i], mf, check.kind) <= mtol:
                hits += 1
        if hits and hits >= MISTAKE_SHARE * len(bad):
            found = m
            break
    i = int(bad[0])
    label = f" ({check.labels[i]})" if check.labels else ""
    msg = f"Wrong on {bad.size} of {n} inputs (max error {errs.max():.3g}, tolerance " \
          f"{check.tol:.0e})."
    if found is not None:
        msg += f"\n  Likely mistake: {found.message}"
    msg += (f"\n  First wrong input {i + 1}{label}: {_fmt_args(check.cases[i], check.arg_names)}"
            f"\n    expected {_fmt_value(check.expected[i], check.kind)}"
            f"\n    got      {_fmt_value(fitted[i], check.kind)}")
    msg += _call_output(results[i])
    return Outcome(check.name, 0.0, check.points, "failed", head + msg,
                   mistake=found.key if found else "", visibility=check.visibility,
                   outputs=outputs)


class StudentCallError(Exception):
    """A student call inside a closed-loop check raised (carries the worker's report)."""

    def __init__(self, result: CallResult) -> None:
        super().__init__(result.error)
        self.result = result


@dataclass
class LoopResult:
    """What a closed-loop simulation made of the student's function.

    Attributes
    ----------
    error : float
        The figure of merit compared with the check's tolerance (e.g. final attitude error).
    detail : str
        One or more lines for the feedback (what happened in the simulation).
    ghost_q : (N, 4) array, optional
        The student's simulated orientation for ``--record`` (MuJoCo's body is the same
        body here: the ghost shows the reference flight when ``ghost`` is set).
    """

    error: float
    detail: str
    ghost_q: np.ndarray | None = None


@dataclass
class LoopCheck:
    """A check whose inputs depend on the student's previous answers (closed loop).

    ``simulate(ask)`` runs a MuJoCo simulation in the grader's process and calls
    ``ask(*args)`` - one round trip to the worker, the student's ``func`` - whenever it
    needs the student's answer (e.g. a torque every control step); ``ask`` returns the
    answer as a float64 array (or list of arrays) and raises :class:`StudentCallError` or
    ``WorkerError``. The check passes when ``LoopResult.error <= tol``.
    """

    name: str
    func: str
    simulate: Callable[[Callable[..., Value]], LoopResult]
    points: float = 1.0
    description: str = ""
    tol: float = 1.0
    unit: str = ""
    visibility: str = "visible"
    ghost: Ghost | None = None


def run_loop(check: LoopCheck, call: Callable[[list[dict[str, Any]]], list[CallResult]]
             ) -> Outcome:
    """Run a :class:`LoopCheck` with ``call`` (the sandbox's request function)."""
    head = f"{check.description}\n" if check.description else ""
    calls = [0]

    def ask(*args: Any) -> Value:
        calls[0] += 1
        (r,) = call([{"func": check.func, "args": list(args), "kwargs": {}}])
        if not r.ok:
            raise StudentCallError(r)
        return r.value

    try:
        res = check.simulate(ask)
    except StudentCallError as e:
        r = e.result
        if r.error == "NotImplementedError":
            return Outcome(check.name, 0.0, check.points, "not_implemented",
                           head + f"Not implemented: {check.func}() still raises "
                           "NotImplementedError.", visibility=check.visibility)
        msg = (f"{check.func}() raised {r.error}: {r.message} (call {calls[0]} of the "
               "simulation)")
        if r.traceback.strip():
            msg += "\n  traceback (last lines):\n    " + \
                r.traceback.strip()[-1500:].replace("\n", "\n    ")
        return Outcome(check.name, 0.0, check.points, "error", head + msg,
                       visibility=check.visibility)
    except WorkerError as f:
        status = {"timeout": "timeout", "budget": "timeout"}.get(f.kind, "crashed")
        return Outcome(check.name, 0.0, check.points, status,
                       head + f"No answer at call {calls[0]} of the simulation: "
                       f"{f.message}.", visibility=check.visibility)
    err = res.error if np.isfinite(res.error) else np.inf
    passed = bool(err <= check.tol)
    text = head + res.detail + (f"\n  ({calls[0]} calls of {check.func}(); figure of merit "
                                f"{err:.3g}{check.unit}, needed <= {check.tol:g}{check.unit})")
    out = [res.ghost_q] if res.ghost_q is not None else None
    return Outcome(check.name, check.points if passed else 0.0, check.points,
                   "passed" if passed else "failed", text, visibility=check.visibility,
                   outputs=out)
