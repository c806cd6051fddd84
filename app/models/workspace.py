"""The workspace as it travels over the wire: grid, labels, transitions, initial pose."""

from __future__ import annotations

from typing import Annotated, Literal, TypeVar

from pydantic import AfterValidator, Field, StringConstraints, WithJsonSchema
from pydantic_core import PydanticCustomError

from app.core.config import get_settings
from app.models.base import Strict, strict_with_examples
from planner import NumberBounds, NumberBoundsError, check_number, exact

_N = TypeVar("_N", int, float, str)
_SETTING = {"max_digits": "max_number_digits", "max_exponent": "max_number_exponent"}


def bounded(value: _N) -> _N:
    """A wire number checked on its text against the configured bounds (digits, exponent)
    before anything converts it; a 422 names the field and the bound."""
    settings = get_settings()
    try:
        check_number(value, "the number",
                     NumberBounds(settings.max_number_digits, settings.max_number_exponent))
    except NumberBoundsError as exc:
        raise PydanticCustomError(
            "number_too_long", "{detail}",
            {"detail": str(exc), "bound": _SETTING[exc.bound], "limit": exc.limit},
        ) from None
    return value


Number = Annotated[
    int | float | str,
    AfterValidator(bounded),
    Field(description="A number; decimal text such as \"0.1\" is kept exact (at most "
          "max_number_digits digits and an exponent within max_number_exponent)."),
]
"""A number: exact when written as a decimal string, read from its shortest decimal otherwise."""

def _sign(minimum: str) -> AfterValidator:
    """A check that a (bounded) wire number is > 0 (``minimum`` "exclusive") or >= 0."""

    def check(value: _N) -> _N:
        try:
            x = exact(value, "the number", allow_float=True)
        except ValueError:
            return value  # not a number: the converter names the problem
        if (x <= 0) if minimum == "exclusive" else (x < 0):
            raise PydanticCustomError(
                "number_sign", "must be {op} 0, got {value}",
                {"op": ">" if minimum == "exclusive" else ">=", "value": str(value)})
        return value

    return AfterValidator(check)


def _signed_schema(minimum: str, description: str) -> WithJsonSchema:
    key, op = ("exclusiveMinimum", ">") if minimum == "exclusive" else ("minimum", ">=")
    return WithJsonSchema({
        "anyOf": [{"type": "integer", key: 0}, {"type": "number", key: 0},
                  {"type": "string", "pattern": r"^\s*\+?[0-9.]",
                   "description": f"Decimal text, {op} 0."}],
        "description": description})


Positive = Annotated[int | float | str, AfterValidator(bounded), _sign("exclusive"),
                     _signed_schema("exclusive", "A number > 0 (decimal text is exact).")]
"""A :data:`Number` that must be > 0 (and says so in the schema: ``exclusiveMinimum``)."""
NonNegative = Annotated[int | float | str, AfterValidator(bounded), _sign("inclusive"),
                        _signed_schema("inclusive", "A number >= 0 (decimal text is exact).")]
"""A :data:`Number` that must be >= 0 (``minimum`` in the schema)."""

NumberText = Annotated[str, AfterValidator(bounded)]
"""A number written as text only (the exact spelling of a value)."""

Name = Annotated[str, StringConstraints(min_length=1, max_length=200)]


class LabelBox(Strict):
    """Label every region whose cell overlaps this axis-aligned box (m)."""

    name: Name = Field(..., description="The atomic proposition.")
    lower: list[Number] = Field(..., min_length=2, max_length=3, description="Lower corner (m).")
    upper: list[Number] = Field(..., min_length=2, max_length=3, description="Upper corner (m).")


class LabelPoint(Strict):
    """Label the region whose cell contains this point (m)."""

    name: Name = Field(..., description="The atomic proposition.")
    point: list[Number] = Field(..., min_length=2, max_length=3, description="The point (m).")


class WorkspaceIn(Strict):
    """A workspace partitioned into cells of side D = 2 l_hat + 2 l0 (the paper's partition)."""

    model_config = strict_with_examples({
                "cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]},
            })

    cells: list[Annotated[int, Field(ge=1)]] = Field(
        ..., min_length=2, max_length=3,
        description="Cells along x, y (planar: x-y squares, height held) or x, y, z (3-D).",
    )
    l_hat: NonNegative = Field(..., description="L̂ (m): bound on the distance from the object's "
                          "centre to any point of the object-agents system.")
    l0: Positive = Field(..., description="l0 (m): margin, > 0; cell side D = 2 l_hat + 2 l0.")
    origin: list[Number] = Field(
        default_factory=lambda: list[Number]([0, 0, 0]), min_length=3, max_length=3,
        description="Lower corner of the grid (m).",
    )
    numbering: Literal["boustrophedon", "row-major"] = Field(
        "boustrophedon",
        description="Region ids from 1: the paper's boustrophedon order (consecutive ids "
        "adjacent) or row-major.",
    )
    height: Number | None = Field(
        None, description="Planar grids: the object's height (m); default origin z + l_hat + l0."
    )
    labels: dict[str, list[Name]] = Field(
        default_factory=dict, description="Atomic propositions by region id (keys are ids)."
    )
    label_boxes: list[LabelBox] = Field(default_factory=list, max_length=1000)
    label_points: list[LabelPoint] = Field(default_factory=list, max_length=1000)


class EdgeDuration(Strict):
    """The duration of one transition (and of its reverse, unless that is given too)."""

    source: int = Field(..., ge=1, description="Region id.")
    target: int = Field(..., ge=1, description="Region id (adjacent to source).")
    duration: Number = Field(..., description="Seconds, > 0.")


class TransitionsIn(Strict):
    """Durations δt of the transitions between adjacent regions (s)."""

    duration: Number | None = Field(
        "5", description="Uniform δt (s) of every transition, unless given per edge."
    )
    durations: list[EdgeDuration] = Field(default_factory=list, max_length=100_000)
    stay: Number | None = Field(
        None, description="Adds a self-loop of this duration (s) to every region (not in the "
        "paper)."
    )


class InitialIn(Strict):
    """Where the run starts: a region id, or the object's position checked against Definition 1."""

    region: int | None = Field(None, ge=1, description="The initial region id.")
    position: list[Number] | None = Field(
        None, min_length=3, max_length=3,
        description="The object's initial position p_O(0) (m); it must be within l0 of the "
        "centre of its region (x-y only on planar grids).",
    )
