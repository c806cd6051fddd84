"""Hypothesis strategies for MITL formulas, shared by the grammar tests."""

from __future__ import annotations

from fractions import Fraction

from hypothesis import strategies as st

from grammar.ast import (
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
    children,
)

NAMES = ["p", "q", "obs", "green", "Fire", "x_1", "F", "true", "my region", "r2d2",
         # LaTeX's special characters and both quotes (issue 31: these made the printers fail)
         'a"b', "a}b{", "50% $x", "it's \"q\"", "x\\y", "a^b~c#d&e_f"]

_BOUNDS = [Fraction(0), Fraction(1), Fraction(1, 10), Fraction(5, 2), Fraction(3), Fraction(50),
           Fraction(500, 3)]  # no decimal spelling: printed as the fraction 500/3


@st.composite
def intervals(draw: st.DrawFn) -> Interval:
    """Any of the six interval kinds, with exact bounds (decimals and a fraction)."""
    lo = draw(st.sampled_from(_BOUNDS))
    bounded = draw(st.booleans())
    lo_closed = draw(st.booleans())
    if not bounded:
        return Interval(lo, None, lo_closed, False)
    hi = lo + draw(st.sampled_from([Fraction(1, 2), Fraction(1), Fraction(7), Fraction(20)]))
    return Interval(lo, hi, lo_closed, draw(st.booleans()))


def interval_kind(i: Interval) -> str:
    """One of the six names ``[a,b] [a,b) (a,b] (a,b) [a,inf) (a,inf)``."""
    left = "[" if i.lo_closed else "("
    if i.hi is None:
        return f"{left}a,inf)"
    return f"{left}a,b{']' if i.hi_closed else ')'}"


ALL_INTERVAL_KINDS = frozenset({"[a,b]", "[a,b)", "(a,b]", "(a,b)", "[a,inf)", "(a,inf)"})
ALL_NODE_KINDS = frozenset(
    cls.__name__
    for cls in (BoolConst, Prop, Not, And, Or, Implies, Iff, Next, WeakNext, Eventually, Always,
                Until, Release)
)

_maybe_interval = st.one_of(st.just(Interval()), intervals())

leaves: st.SearchStrategy[Formula] = st.one_of(
    st.builds(Prop, st.sampled_from(NAMES)),
    st.builds(BoolConst, st.booleans()),
)


def _extend(inner: st.SearchStrategy[Formula]) -> st.SearchStrategy[Formula]:
    return st.one_of(
        st.builds(Not, inner),
        st.builds(And, inner, inner),
        st.builds(Or, inner, inner),
        st.builds(Implies, inner, inner),
        st.builds(Iff, inner, inner),
        st.builds(Next, _maybe_interval, inner),
        st.builds(WeakNext, _maybe_interval, inner),
        st.builds(Eventually, _maybe_interval, inner),
        st.builds(Always, _maybe_interval, inner),
        st.builds(Until, _maybe_interval, inner, inner),
        st.builds(Release, _maybe_interval, inner, inner),
    )


formulas: st.SearchStrategy[Formula] = st.recursive(leaves, _extend, max_leaves=12)


def kinds(f: Formula) -> set[str]:
    """The node kinds and interval kinds occurring in ``f``."""
    out = {type(f).__name__}
    interval = getattr(f, "interval", None)
    if isinstance(interval, Interval):
        out.add(interval_kind(interval))
    for c in children(f):
        out |= kinds(c)
    return out
