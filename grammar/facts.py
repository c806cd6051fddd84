"""Facts about a formula: its propositions, constants, size and temporal depth.

>>> from grammar.parser import parse
>>> f = facts(parse("G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"))
>>> f.propositions, f.largest_constant, f.size, f.temporal_depth, f.untimed
(('blue', 'green', 'obs'), Fraction(50, 1), 9, 2, False)
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from grammar.ast import (
    Always,
    Eventually,
    Formula,
    Next,
    Prop,
    Release,
    Until,
    WeakNext,
    children,
)

__all__ = ["FormulaFacts", "constants", "facts", "propositions"]

_TEMPORAL = (Next, WeakNext, Eventually, Always, Until, Release)


@dataclass(frozen=True, slots=True)
class FormulaFacts:
    """What :func:`facts` reports about a formula."""

    propositions: tuple[str, ...]
    """The atomic propositions, sorted."""
    largest_constant: Fraction
    """The largest finite interval bound (0 when there is none)."""
    size: int
    """The number of nodes of the syntax tree (operators and leaves)."""
    temporal_depth: int
    """The nesting depth of temporal operators (0 for a propositional formula)."""
    untimed: bool
    """True when every interval is ``[0, inf)``: the formula is plain LTL."""
    temporal_operators: int
    """The number of temporal operators."""


def propositions(f: Formula) -> frozenset[str]:
    """The atomic propositions of ``f``."""
    if isinstance(f, Prop):
        return frozenset({f.name})
    out: frozenset[str] = frozenset()
    for c in children(f):
        out |= propositions(c)
    return out


def constants(f: Formula) -> frozenset[Fraction]:
    """Every finite interval bound in ``f``."""
    out: frozenset[Fraction] = frozenset()
    if isinstance(f, _TEMPORAL):
        out = frozenset(f.interval.constants())
    for c in children(f):
        out |= constants(c)
    return out


def facts(f: Formula) -> FormulaFacts:
    """Compute :class:`FormulaFacts` for ``f``."""
    size = 0
    temporal = 0
    untimed = True

    def depth(g: Formula) -> int:
        nonlocal size, temporal, untimed
        size += 1
        below = max((depth(c) for c in children(g)), default=0)
        if isinstance(g, _TEMPORAL):
            temporal += 1
            untimed = untimed and g.interval.is_full
            return below + 1
        return below

    d = depth(f)
    consts = constants(f)
    props = propositions(f)
    return FormulaFacts(
        propositions=tuple(sorted(props)),
        largest_constant=max(consts, default=Fraction(0)),
        size=size,
        temporal_depth=d,
        untimed=untimed,
        temporal_operators=temporal,
    )
