"""Bodies of ``POST /v1/automata``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from app.models.base import Out, Strict, strict_with_examples


class AutomatonRequest(Strict):
    """A formula and the format to export its timed Büchi automaton in."""

    model_config = strict_with_examples({"formula": "G (p -> F[0,2] q)", "format": "tchecker"})

    formula: str = Field(..., description="The MITL formula; interval bounds in seconds.")
    format: Literal["json", "dot", "tchecker", "hoa", "uppaal"] = Field(
        "json",
        description="json (this service's schema), dot (Graphviz), tchecker (for tck-liveness; "
        "acceptance degeneralised into a location label), hoa (untimed formulas only, for "
        "Spot), uppaal (XML for viewing and simulating; UPPAAL has no Büchi query).",
    )
    non_zeno: bool = Field(
        True,
        description="Export the non-Zeno form: one more clock (_zeno) and acceptance set "
        "('time progress', the edges' copies guarded by _zeno >= one scaled unit, resetting "
        "it), so every accepting run lets time diverge and an accepting-cycle check such as "
        "tck-liveness answers for timed words. false: the plain automaton, whose accepting "
        "cycles may be Zeno. HOA is untimed and needs no such form (ignored there).",
    )


class AutomatonFacts(Out):
    """Sizes of the explicit automaton."""

    locations: int
    edges: int
    clocks: int
    acceptance_sets: int
    max_constants: dict[str, str] = Field(
        ..., description="Largest constant each clock is compared with (s, exact)."
    )


class AutomatonResponse(Out):
    """The exported automaton and its facts."""

    formula: str
    format: str
    media_type: str
    content: str = Field(..., description="The automaton in the requested format.")
    non_zeno: bool = Field(
        ..., description="Whether 'content' is the non-Zeno form (then it has one more clock, "
        "one more acceptance set and twice the edges of 'facts', which describe the "
        "formula's automaton).",
    )
    facts: AutomatonFacts
