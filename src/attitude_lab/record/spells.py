"""Events for a per-step flag (a check's ``step_flags``, e.g. near gimbal lock): one "entered"
and one "left" per spell, where spells less than :data:`MERGE_STEPS` apart count as one.

A flight's flip passes ZYX gimbal lock with the pitch wobbling about ±90°: the flag goes on
and off every few steps (ten events in 110 steps of the demo), which buries the events table.
The flag itself (the check's mask and counts) is not changed: only how it is told.
"""

from __future__ import annotations

import numpy as np

#: Spells of a flag this many steps apart or closer are told as one.
MERGE_STEPS = 50


class FlagSpells:
    """Turns the masks of one flag, chunk by chunk, into (step, time, level, text) events.

    Parameters
    ----------
    label : str
        What the flag means, e.g. ``"gimbal lock"``.
    check : str
        The check that raises it (named in each event).
    """

    def __init__(self, label: str, check: str) -> None:
        self.label, self.check = label, check
        self.inside = False
        self.spells = 0                       # spells in the episode going on
        self.first: int | None = None         # step the episode was entered
        self.out: tuple[int, float] | None = None   # (step, time) it was last left

    def feed(self, mask: np.ndarray, step: np.ndarray, time: np.ndarray
             ) -> list[tuple[int, float, str, str]]:
        """Events of one chunk's rows: ``mask`` (n,) bool, with their ``step``/``time``."""
        m = np.asarray(mask, dtype=bool)
        out: list[tuple[int, float, str, str]] = []
        if m.size == 0:
            return out
        if m.any() or self.inside:
            d = np.diff(np.concatenate([[self.inside], m]).astype(np.int8))
            for r in np.flatnonzero(d):
                s, t = int(step[r]), float(time[r])
                if d[r] > 0:
                    self._enter(s, t, out)
                else:
                    self.inside, self.out = False, (s, t)
        self.inside = bool(m[-1])
        if not self.inside and self.out is not None and \
                int(step[-1]) - self.out[0] >= MERGE_STEPS:
            out.append(self._left())
        return out

    def flush(self) -> list[tuple[int, float, str, str]]:
        """The end of the run: the last spell's "left", if it is still held back."""
        return [self._left()] if not self.inside and self.out is not None else []

    def _enter(self, s: int, t: float, out: list[tuple[int, float, str, str]]) -> None:
        self.inside = True
        if self.out is not None and s - self.out[0] < MERGE_STEPS:
            self.spells += 1                  # back in soon after: the same episode
            self.out = None
            return
        if self.out is not None:
            out.append(self._left())
        self.spells, self.first = 1, s
        out.append((s, t, "WARN", f"{self.label} entered ({self.check})"))

    def _left(self) -> tuple[int, float, str, str]:
        assert self.out is not None
        s, t = self.out
        self.out = None
        more = (f"; {self.spells} spells from step {self.first}" if self.spells > 1 else "")
        return s, t, "INFO", f"{self.label} left ({self.check}{more})"
