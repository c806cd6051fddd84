"""Errors of the planner: one root, :class:`PlannerError`, and specific subclasses.

Shared by every planner module: this module stays at the top of the package, the
foundation that all three layers (:mod:`planner.logic`, :mod:`planner.automata`,
:mod:`planner.search`) import, and imports nothing of them. Add a subclass at the end
when a new kind of failure needs its own name (and its own stable error type in the API).
"""

from __future__ import annotations

__all__ = [
    "AutomatonFormatError",
    "BudgetExceededError",
    "FormatNotSupportedError",
    "InitialPoseError",
    "PlannerError",
    "TBAFormatError",
    "WordError",
    "WorkspaceError",
]


def _restore(cls: type[BaseException], args: tuple[object, ...], state: dict[str, object]) -> (
    BaseException
):
    obj = cls.__new__(cls)
    BaseException.__init__(obj, *args)
    obj.__dict__.update(state)
    return obj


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

    def __reduce__(self) -> tuple[object, ...]:
        # Picklable across process boundaries (the service plans in worker processes).
        return (_restore, (type(self), self.args, self.__dict__))


class AutomatonFormatError(PlannerError, ValueError):
    """An exported automaton that cannot be read back: says which line and why."""


class TBAFormatError(PlannerError, ValueError):
    """A timed Büchi automaton that is not well formed (unknown location, clock, set, ...)."""


class WorkspaceError(PlannerError, ValueError):
    """A workspace, partition or WTS that is not well formed; the message names the field."""


class InitialPoseError(WorkspaceError):
    """The initial object pose is not in its region in the sense of the paper's Definition 1."""


class FormatNotSupportedError(AutomatonFormatError):
    """An export or reader that cannot handle the request: an unknown format name, a reader
    for a write-only format, or an automaton the format cannot express (clocks in HOA)."""
