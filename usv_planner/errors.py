"""The planner's errors: one module that the replanner and the schedule both use."""

from __future__ import annotations

__all__ = ['ReplannerError']


class ReplannerError(ValueError):
    """A Replanner argument is invalid (names the argument and the value)."""
