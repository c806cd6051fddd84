"""Printers: every style parses back to the same formula (hypothesis round trip)."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings

from grammar import Eventually, Formula, Interval, Prop, parse
from grammar.printers import STYLES, to_ascii, to_latex, to_string, to_unicode
from tests.grammar.strategies import ALL_INTERVAL_KINDS, ALL_NODE_KINDS, formulas, kinds

SEEN: set[str] = set()
COUNT = [0]


@settings(max_examples=600, derandomize=True, deadline=None)
@given(formulas)
def _round_trip(f: Formula) -> None:
    for style in STYLES:
        text = to_string(f, style)
        assert parse(text, max_depth=1000) == f, (style, text)
    SEEN.update(kinds(f))
    COUNT[0] += 1


def test_round_trip_through_every_printer() -> None:
    _round_trip()
    print(f"round trip: {COUNT[0]} formulas x {len(STYLES)} styles")
    assert COUNT[0] >= 500
    assert ALL_NODE_KINDS <= SEEN, ALL_NODE_KINDS - SEEN
    assert ALL_INTERVAL_KINDS <= SEEN, ALL_INTERVAL_KINDS - SEEN


PAPER = parse("G[0,inf) !obs & F[0,50] (green & F[0,20] blue)")


def test_paper_formula_in_each_style() -> None:
    assert to_ascii(PAPER) == "G !obs & F[0,50] (green & F[0,20] blue)"
    assert to_unicode(PAPER) == "□ ¬obs ∧ ◇[0,50] (green ∧ ◇[0,20] blue)"
    assert to_latex(PAPER) == (
        r"\square \neg \mathsf{obs} \land \lozenge_{[0,50]} "
        r"(\mathsf{green} \land \lozenge_{[0,20]} \mathsf{blue})"
    )


@pytest.mark.parametrize(
    ("text", "ascii"),
    [
        ("(p & q) & r", "p & q & r"),
        ("p & (q & r)", "p & (q & r)"),
        ("(p -> q) -> r", "(p -> q) -> r"),
        ("p -> (q -> r)", "p -> q -> r"),
        ("(p U q) U r", "(p U q) U r"),
        ("p U (q U r)", "p U q U r"),
        ("!(p U q)", "!(p U q)"),
        ("(F p) U q", "F p U q"),
        ("F (p U q)", "F (p U q)"),
        ("p U[1,inf) q", "p U[1,inf) q"),
        ("X(1,2) p", "X(1,2) p"),
        ('"F" & "my region" & Fire', '"F" & "my region" & Fire'),
        ("F[0.10,2.5) p", "F[0.1,2.5) p"),
    ],
)
def test_minimal_parentheses(text: str, ascii: str) -> None:
    assert to_ascii(parse(text)) == ascii


def test_latex_escapes_underscores_and_quotes_odd_names() -> None:
    f = parse('x_1 & "my region" & "F"')
    assert to_latex(f) == r'\mathsf{x\_1} \land \mathsf{``my region"} \land \mathsf{``F"}'
    assert parse(to_latex(f)) == f


def test_unprintable_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="decimal"):
        to_ascii(Eventually(Interval(Fraction(1, 3), 1, True, True), Prop("p")))
    with pytest.raises(ValueError, match="style"):
        to_string(PAPER, "html")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="quote"):
        to_ascii(Prop("a\"b'c"))
