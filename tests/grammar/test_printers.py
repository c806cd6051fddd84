"""Printers: every style parses back to the same formula (hypothesis round trip)."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings

from grammar import Eventually, Formula, FormulaError, Interval, Prop, parse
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
    # math mode drops spaces: a space is written "\ "
    assert to_latex(f) == r'\mathsf{x\_1} \land \mathsf{``my\ region"} \land \mathsf{``F"}'
    assert parse(to_latex(f)) == f


# issue 31: a proposition with " or } made POST /v1/formulas/parse answer 500; $ and % gave
# invalid LaTeX (a $ ends math mode, a % comments out the rest of the line)
ODD_NAMES = ['a"b', "a}b", "a{b", "a$b", "50%", "a#b&c", "x^2~y", "it's", 'a"b\'c', "x\\y",
             "x\\_y", "a b"]


@pytest.mark.parametrize("name", ODD_NAMES)
def test_every_name_prints_in_every_style_and_reads_back(name: str) -> None:
    f = Eventually(Interval(0, 5, True, True), Prop(name))
    for style in STYLES:
        assert parse(to_string(f, style)) == f, (style, to_string(f, style))
    latex = to_latex(f)
    body = latex[latex.index("``") + 2:latex.rindex('"')]
    # inside \mathsf{``..."} no special character is left bare: each follows a backslash or
    # sits in an \mbox{...} written by the printer
    bare = body.replace("\\backslash{}", "").replace("\\mbox{\\^{}}", "").replace(
        "\\mbox{\\~{}}", "").replace("\\mbox{\\texttt{\\char34}}", "").replace("\\mbox{'}", "")
    for i, ch in enumerate(bare):
        if ch in "#$%&_{}^~\"' ":
            assert i > 0 and bare[i - 1] == "\\", (name, latex)


def test_a_name_written_with_escapes_reads_as_the_name() -> None:
    assert parse(r'F "a\"b\\c"') == parse(r"F 'a\"b\\c'") == Eventually(Interval(), Prop('a"b\\c'))
    assert parse(r'\lozenge \mathsf{``50\%\ \$x"}') == Eventually(Interval(), Prop("50% $x"))
    # an unknown escape is still an error in ASCII quotes
    with pytest.raises(FormulaError):
        parse(r'F "a\qb"')


@pytest.mark.parametrize("bound", [Fraction(500, 3), Fraction(1, 3), Fraction(7, 6)])
def test_a_bound_without_decimal_prints_as_a_fraction(bound: Fraction) -> None:
    # issue 31: the paper's task with F[0,3] relaxes to F[0,500/3]; the printers refused it
    f = Eventually(Interval(0, bound, True, True), Prop("p"))
    assert to_ascii(f) == f"F[0,{bound.numerator}/{bound.denominator}] p"
    for style in STYLES:
        assert parse(to_string(f, style)) == f
    with pytest.raises(FormulaError, match="divides by zero"):
        parse("F[0,1/0] p")


def test_unprintable_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="style"):
        to_string(PAPER, "html")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="line break"):
        to_ascii(Prop("a\nb"))
