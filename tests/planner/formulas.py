"""Seeded random MITL formulas and lasso words, shared by the planner tests.

Plain ``random.Random`` generators (deterministic for a fixed seed), so that
cross-checks with thousands of cases stay fast and reproducible:

* :func:`random_formula` covers every AST node type (core and derived) and all
  six interval kinds ``[a,b] [a,b) (a,b] (a,b) [a,inf) (a,inf)``;
* :func:`random_lasso` draws a lasso word with given delays.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from fractions import Fraction

from grammar.ast import (
    FULL,
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Iff,
    Implies,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from planner.logic.words import LassoWord

__all__ = [
    "INTERVAL_KINDS",
    "OPERATORS",
    "random_formula",
    "random_interval",
    "random_lasso",
    "random_letter",
]

INTERVAL_KINDS = ("[a,b]", "[a,b)", "(a,b]", "(a,b)", "[a,inf)", "(a,inf)")
"""The six interval shapes of MITL."""

OPERATORS: tuple[type, ...] = (
    Not, And, Or, Implies, Iff, Next, WeakNext, Eventually, Always, Until, Release,
)
"""The node types with operands; :func:`random_formula` draws them uniformly."""


def random_interval(
    rng: random.Random, max_const: int, step: Fraction = Fraction(1), kind: str | None = None
) -> Interval:
    """A random non-punctual interval with bounds that are multiples of ``step``, ≤ ``max_const``.

    ``kind`` picks one of :data:`INTERVAL_KINDS` (random when ``None``).
    """
    kind = kind if kind is not None else rng.choice(INTERVAL_KINDS)
    steps = int(Fraction(max_const) / step)
    lo_closed = kind.startswith("[")
    if kind.endswith("inf)"):
        return Interval(rng.randint(0, steps) * step, None, lo_closed, False)
    a = rng.randint(0, steps - 1)
    b = rng.randint(a + 1, steps)
    return Interval(a * step, b * step, lo_closed, kind.endswith("]"))


def random_formula(
    rng: random.Random,
    depth: int,
    props: Sequence[str],
    max_const: int,
    untimed: bool = False,
    step: Fraction = Fraction(1),
) -> Formula:
    """A random formula of nesting depth at most ``depth`` over ``props``.

    Operators are drawn uniformly from :data:`OPERATORS` (an atom ends a branch
    early with probability 1/(depth+2)); with ``untimed`` every interval is
    ``[0, inf)``, otherwise intervals come from :func:`random_interval`.
    """
    if depth <= 0 or rng.random() < 1 / (depth + 2):
        if rng.random() < 0.1:
            return BoolConst(rng.random() < 0.5)
        return Prop(rng.choice(props))
    op = rng.choice(OPERATORS)

    def sub() -> Formula:
        return random_formula(rng, depth - 1, props, max_const, untimed, step)

    def interval() -> Interval:
        return FULL if untimed else random_interval(rng, max_const, step)

    if op is Not:
        return Not(sub())
    if op in (And, Or, Implies, Iff):
        return op(sub(), sub())  # type: ignore[no-any-return]
    if op in (Next, WeakNext, Eventually, Always):
        return op(interval(), sub())  # type: ignore[no-any-return]
    return op(interval(), sub(), sub())  # type: ignore[no-any-return]


def random_letter(rng: random.Random, props: Sequence[str]) -> frozenset[str]:
    """A random subset of ``props``."""
    return frozenset(p for p in props if rng.random() < 0.5)


def random_lasso(
    rng: random.Random,
    props: Sequence[str],
    max_prefix: int = 4,
    max_loop: int = 4,
    delays: Sequence[int | Fraction] = (1, 2, 3),
) -> LassoWord:
    """A random lasso word: prefix of 0..max_prefix, loop of 1..max_loop positions.

    Every delay (including the one closing the loop) is drawn from ``delays``.
    """
    def entry() -> tuple[frozenset[str], int | Fraction]:
        return random_letter(rng, props), rng.choice(delays)

    prefix = [entry() for _ in range(rng.randint(0, max_prefix))]
    loop = [entry() for _ in range(rng.randint(1, max_loop))]
    return LassoWord.from_delays(prefix, loop)
