"""Events of a per-step flag: one "entered"/"left" pair per spell, close spells merged."""

from __future__ import annotations

import numpy as np

from attitude_lab.record.spells import MERGE_STEPS, FlagSpells


def _feed(spells: FlagSpells, on: list[tuple[int, int]], start: int, n: int):
    """Feed one chunk of ``n`` rows from ``start`` whose flag is on over the [a, b) ranges
    ``on`` (global steps); time = step / 1000."""
    step = np.arange(start, start + n)
    mask = np.zeros(n, dtype=bool)
    for a, b in on:
        mask[max(a - start, 0):max(b - start, 0)] = True
    return [(s, text) for s, _, _, text in spells.feed(mask, step, step / 1000.0)]


def test_one_spell_is_one_pair_and_its_times_are_the_rows():
    sp = FlagSpells("gimbal lock", "euler")
    step = np.arange(100)
    mask = (step >= 10) & (step < 20)
    ev = sp.feed(mask, step, step * 0.002 + 0.5)
    assert ev == [(10, 0.52, "WARN", "gimbal lock entered (euler)"),
                  (20, 0.54, "INFO", "gimbal lock left (euler)")]
    assert sp.flush() == []


def test_spells_closer_than_the_window_are_one_episode():
    sp = FlagSpells("gimbal lock", "euler")
    got = _feed(sp, [(10, 15), (20, 22), (30, 31)], 0, 200)
    assert got == [(10, "gimbal lock entered (euler)"),
                   (31, "gimbal lock left (euler; 3 spells from step 10)")]
    sp = FlagSpells("gimbal lock", "euler")
    gap = MERGE_STEPS
    got = _feed(sp, [(10, 15), (15 + gap, 20 + gap)], 0, 300)
    assert [t for _, t in got] == ["gimbal lock entered (euler)", "gimbal lock left (euler)"] * 2


def test_an_episode_runs_across_chunks_and_the_last_leave_is_flushed():
    sp = FlagSpells("gimbal lock", "euler")
    on = [(90, 100), (105, 110), (190, 195)]
    assert _feed(sp, on, 0, 100) == [(90, "gimbal lock entered (euler)")]   # inside at end
    assert _feed(sp, on, 100, 50) == []            # left at 110, but it may come back
    got = _feed(sp, on, 150, 50)                   # 190 is 80 steps later: a new spell
    assert got == [(110, "gimbal lock left (euler; 2 spells from step 90)"),
                   (190, "gimbal lock entered (euler)")]
    assert [(s, t) for s, _, _, t in sp.flush()] == [(195, "gimbal lock left (euler)")]
    assert sp.flush() == []


def test_a_run_that_ends_inside_says_no_leave():
    sp = FlagSpells("gimbal lock", "euler")
    assert _feed(sp, [(40, 100)], 0, 100) == [(40, "gimbal lock entered (euler)")]
    assert sp.flush() == []
