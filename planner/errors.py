"""Errors of the planner: one root, :class:`PlannerError`, and specific subclasses.

Shared by every planner module; add a subclass at the end when a new kind of
failure needs its own name (and its own stable error type in the API).
"""

from __future__ import annotations

__all__ = [
    "AutomatonFormatError",
    "BudgetExceededError",
    "InitialPoseError",
    "PlannerError",
    "TBAFormatError",
    "WordError",
    "WorkspaceError",
]


class PlannerError(Exception):
    """Root of every error the planner raises."""


class WordError(PlannerError, ValueError):
    """A timed word that is not well formed (times not strictly increasing, bad period, ...)."""


class BudgetExceededError(PlannerError):
    """A computation would exceed a configured budget; ``budget`` names it, ``limit`` its value."""

    def __init__(self, message: str, *, budget: str, limit: int | float) -> None:
        super().__init__(message)
        self.budget = budget
        self.limit = limit


class AutomatonFormatError(PlannerError, ValueError):
    """An exported automaton that cannot be read back: says which line and why."""


class TBAFormatError(PlannerError, ValueError):
    """A timed Büchi automaton that is not well formed (unknown location, clock, set, ...)."""


class WorkspaceError(PlannerError, ValueError):
    """A workspace, partition or WTS that is not well formed; the message names the field."""


class InitialPoseError(WorkspaceError):
    """The initial object pose is not in its region in the sense of the paper's Definition 1."""
