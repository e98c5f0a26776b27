"""Exceptions for user errors.

Every error a user can cause (bad input, a missing file, a malformed model, a diverging
simulation, a corrupt recording) is raised as a subclass of :class:`AttitudeLabError`. The
command line catches these and prints one clear message, never a traceback.

Math functions raise plain ``ValueError``/``TypeError`` (the NumPy convention); the CLI treats
those as user errors too when they come from user input.
"""

from __future__ import annotations


class AttitudeLabError(Exception):
    """Base class of every user-facing error. ``exit_code`` is what the CLI exits with."""

    exit_code: int = 2


class ModelError(AttitudeLabError):
    """A model cannot be found, parsed or used (missing file, malformed MJCF, no moving body)."""


class UsageError(AttitudeLabError):
    """A bad command-line value: unknown keyframe/integrator, non-positive duration, ..."""


class SimulationDiverged(AttitudeLabError):  # noqa: N818 (an event, not an "Error")
    """The simulation produced NaN/Inf or a MuJoCo warning. Data captured before is kept."""

    exit_code = 1

    def __init__(self, message: str, *, step: int, time: float) -> None:
        super().__init__(message)
        self.step = step
        self.time = time


class RecordingError(AttitudeLabError):
    """A .rrd file cannot be written or read (unwritable path, corrupt, other rerun version)."""
