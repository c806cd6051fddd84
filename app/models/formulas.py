"""Bodies of ``POST /v1/formulas/parse``."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from app.models.base import Out, Strict, strict_with_examples

PAPER_FORMULA = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"


class ParseRequest(Strict):
    """A formula to parse."""

    model_config = strict_with_examples({"formula": PAPER_FORMULA})

    formula: str = Field(
        ...,
        description="The MITL formula in ASCII, Unicode or LaTeX (a surrounding $...$ and a "
        "leading \\phi= are ignored). Interval bounds are in seconds.",
        examples=[PAPER_FORMULA],
    )


class Spellings(Out):
    """A formula printed in each style."""

    ascii: str
    unicode: str
    latex: str


class FormulaFactsOut(Out):
    """Facts about a formula."""

    propositions: list[str] = Field(..., description="Atomic propositions, sorted.")
    largest_constant: str = Field(..., description="Largest finite interval bound (s), exact.")
    size: int = Field(..., description="Nodes of the syntax tree.")
    temporal_depth: int = Field(..., description="Nesting depth of temporal operators.")
    temporal_operators: int = Field(..., description="Number of temporal operators.")
    untimed: bool = Field(..., description="True when every interval is [0,inf): plain LTL.")


class ParseResponse(Out):
    """The parsed formula: its syntax tree, spellings, negation normal form and facts."""

    ast: dict[str, Any] = Field(
        ..., description="The syntax tree: nodes with 'op', operands, 'name', 'interval'."
    )
    text: Spellings = Field(..., description="The formula in ASCII, Unicode and LaTeX.")
    nnf: Spellings = Field(..., description="Its negation normal form, in each style.")
    nnf_ast: dict[str, Any] = Field(..., description="The syntax tree of the NNF.")
    facts: FormulaFactsOut
