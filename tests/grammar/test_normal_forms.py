"""Core form, negation normal form and facts."""

from __future__ import annotations

from fractions import Fraction

from hypothesis import given, settings

from grammar import Formula, parse
from grammar.ast import Always, Eventually, Iff, Implies, Not, Prop, children
from grammar.facts import facts
from grammar.normal_forms import core, is_nnf, negate, nnf
from tests.grammar.strategies import formulas


def _has(f: Formula, types: tuple[type, ...]) -> bool:
    return isinstance(f, types) or any(_has(c, types) for c in children(f))


@settings(max_examples=300, derandomize=True, deadline=None)
@given(formulas)
def test_core_and_nnf_shapes(f: Formula) -> None:
    c = core(f)
    assert not _has(c, (Implies, Iff, Eventually, Always))
    n = nnf(f)
    assert is_nnf(n) and is_nnf(negate(f))
    assert nnf(n) == n
    assert is_nnf(negate(negate(f)))
    assert nnf(Not(f)) == negate(f)
    assert facts(n).propositions == facts(f).propositions


def test_duals() -> None:
    assert nnf(parse("!(p U[1,2] q)")) == parse("!p R[1,2] !q")
    assert nnf(parse("!(p R q)")) == parse("!p U !q")
    assert nnf(parse("!F[0,5] p")) == parse("G[0,5] !p")
    assert nnf(parse("!G(1,inf) p")) == parse("F(1,inf) !p")
    assert nnf(parse("!X[1,2) p")) == parse("WX[1,2) !p")
    assert nnf(parse("!WX p")) == parse("X !p")
    assert nnf(parse("!(p -> q)")) == parse("p & !q")
    assert nnf(parse("p <-> q")) == parse("(!p | q) & (p | !q)")
    assert nnf(parse("!(p <-> q)")) == parse("(p | q) & (!p | !q)")
    assert nnf(parse("!true | !!false")) == parse("false | false")


def test_core_of_derived_operators() -> None:
    assert core(parse("F[0,5] p")) == parse("true U[0,5] p")
    assert core(parse("G p")) == parse("false R p")
    assert core(parse("p -> q")) == parse("!p | q")


def test_facts_of_the_paper_formula() -> None:
    f = facts(parse("G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"))
    assert f.propositions == ("blue", "green", "obs")
    assert f.largest_constant == 50
    assert f.size == 9
    assert f.temporal_depth == 2
    assert f.temporal_operators == 3
    assert not f.untimed


def test_facts_untimed_and_constants() -> None:
    assert facts(parse("G F p & (q U r)")).untimed
    assert facts(parse("p")).temporal_depth == 0
    assert facts(parse("F(0.5,2.25) p")).largest_constant == Fraction(9, 4)
    assert facts(Prop("p")).largest_constant == 0
