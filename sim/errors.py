"""Errors of the simulation package: one root, :class:`SimulationError`, and specific subclasses.

>>> try:
...     raise ParameterError("mass", "must be positive, got -1.0")
... except SimulationError as exc:
...     print(exc)
mass: must be positive, got -1.0
"""

from __future__ import annotations

import math

__all__ = [
    "KinematicSingularityError",
    "ParameterError",
    "SimulationError",
    "StateError",
]


class SimulationError(Exception):
    """Root of every error raised by :mod:`sim`."""


class ParameterError(SimulationError, ValueError):
    """A model parameter is out of range, of the wrong shape or not finite.

    ``field`` names the offending parameter (dotted for nested ones, e.g.
    ``agents[1].translational_mass``) and is the first word of the message.
    """

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"{field}: {problem}")
        self.field = field
        self.problem = problem


class StateError(SimulationError, ValueError):
    """A state, pose or input vector of the wrong shape or with non-finite entries."""


class KinematicSingularityError(SimulationError):
    """An orientation is too close to the roll-pitch-yaw representation singularity.

    ZYX Euler angles are singular at pitch ``±90°``; the package refuses any frame
    (object or end effector) whose pitch magnitude exceeds the guard, ``80°`` by default.
    ``frame`` names the frame and ``pitch`` is its pitch in radians.
    """

    def __init__(self, frame: str, pitch: float, limit: float) -> None:
        super().__init__(
            f"{frame} pitch {math.degrees(pitch):.3f} deg is beyond the +/-"
            f"{math.degrees(limit):.1f} deg guard: roll-pitch-yaw (ZYX) Euler angles are "
            "singular at +/-90 deg pitch, so J(eta) cannot be inverted reliably"
        )
        self.frame = frame
        self.pitch = pitch
        self.limit = limit
