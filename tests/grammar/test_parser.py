"""The parser: every spelling of every operator, precedence, intervals, propositions."""

from __future__ import annotations

from fractions import Fraction

import pytest

from grammar import (
    Always,
    And,
    BoolConst,
    Eventually,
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
    parse,
)

p, q, r = Prop("p"), Prop("q"), Prop("r")
FULL = Interval()

PAPER_ASCII = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"
PAPER_UNICODE = "□[0,∞) ¬obs ∧ ◇[0,50] (green ∧ ◇[0,20] blue)"
PAPER_LATEX = (
    r'$\phi=(\square_{[0,\infty)}\neg\mathsf{``obs"})\land\lozenge_{[0,50]}'
    r'(\mathsf{``green"}\land\lozenge_{[0,20]}\mathsf{``blue"})$'
)
PAPER = And(
    Always(FULL, Not(Prop("obs"))),
    Eventually(
        Interval(0, 50, True, True),
        And(Prop("green"), Eventually(Interval(0, 20, True, True), Prop("blue"))),
    ),
)


@pytest.mark.parametrize("text", [PAPER_ASCII, PAPER_UNICODE, PAPER_LATEX])
def test_paper_formula_in_every_spelling(text: str) -> None:
    assert parse(text) == PAPER


def test_paper_latex_from_the_scenario_file() -> None:
    text = r"(\square_{[0,\infty)}\neg obs)\land\lozenge_{[0,50]}(green\land\lozenge_{[0,20]} blue)"
    assert parse(text) == PAPER


SPELLINGS = {
    Not(p): ["!p", "~p", "¬p", r"\neg p", r"\lnot p", r"\neg\mathsf{p}"],
    And(p, q): ["p & q", "p && q", "p ∧ q", r"p \land q", r"p \wedge q"],
    Or(p, q): ["p | q", "p || q", "p ∨ q", r"p \lor q", r"p \vee q"],
    Implies(p, q): ["p -> q", "p => q", "p → q", "p ⇒ q", r"p \rightarrow q", r"p \to q"],
    Iff(p, q): ["p <-> q", "p <=> q", "p ↔ q", "p ⇔ q", r"p \leftrightarrow q"],
    Next(FULL, p): ["X p", "○ p", "◯p", r"\bigcirc p", "X(p)"],
    WeakNext(FULL, p): ["WX p", "⊙ p", r"\odot p"],
    Eventually(FULL, p): ["F p", "◇ p", "<> p", r"\lozenge p", r"\Diamond p", "F[0,inf) p"],
    Always(FULL, p): ["G p", "□ p", "[] p", r"\square p", r"\Box p", r"G_{[0,\infty)} p"],
    Until(FULL, p, q): ["p U q", "p 𝒰 q", r"p \mathcal{U} q", r"p\mathcal U q"],
    Release(FULL, p, q): ["p R q", "p ℛ q", r"p \mathcal{R} q"],
    BoolConst(True): ["true", "⊤", r"\top", "(true)"],
    BoolConst(False): ["false", "⊥", r"\bot"],
}


@pytest.mark.parametrize(
    ("expected", "text"), [(f, t) for f, texts in SPELLINGS.items() for t in texts]
)
def test_operator_spellings(expected: object, text: str) -> None:
    assert parse(text) == expected


@pytest.mark.parametrize(
    ("text", "interval"),
    [
        ("F[1,2] p", Interval(1, 2, True, True)),
        ("F[1,2) p", Interval(1, 2, True, False)),
        ("F(1,2] p", Interval(1, 2, False, True)),
        ("F(1,2) p", Interval(1, 2, False, False)),
        ("F[1,inf) p", Interval(1, None, True, False)),
        ("F(1,∞) p", Interval(1, None, False, False)),
        (r"F_{(1,\infty)} p", Interval(1, None, False, False)),
        ("F_[1,2] p", Interval(1, 2, True, True)),
        ("F_{[1,2]} p", Interval(1, 2, True, True)),
        ("F[ 0.1 , 2.50 ] p", Interval(Fraction(1, 10), Fraction(5, 2), True, True)),
        ("F[.5,1.] p", Interval(Fraction(1, 2), 1, True, True)),
        (r"\lozenge_{\left[0,5\right)} p", Interval(0, 5, True, False)),
    ],
)
def test_interval_kinds(text: str, interval: Interval) -> None:
    assert parse(text) == Eventually(interval, p)


def test_decimals_are_exact() -> None:
    f = parse("F[0.1,0.3] p")
    assert isinstance(f, Eventually)
    assert f.interval.lo == Fraction(1, 10) and f.interval.hi == Fraction(3, 10)


def test_missing_interval_means_zero_to_infinity() -> None:
    assert parse("p U q") == parse("p U[0,inf) q") == Until(FULL, p, q)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("!p & q", And(Not(p), q)),
        ("F p & q", And(Eventually(FULL, p), q)),
        ("!p U q", Until(FULL, Not(p), q)),
        ("p U q U r", Until(FULL, p, Until(FULL, q, r))),
        ("p R q U r", Release(FULL, p, Until(FULL, q, r))),
        ("p & q U r", And(p, Until(FULL, q, r))),
        ("p & q & r", And(And(p, q), r)),
        ("p | q & r", Or(p, And(q, r))),
        ("p | q | r", Or(Or(p, q), r)),
        ("p -> q | r", Implies(p, Or(q, r))),
        ("p -> q -> r", Implies(p, Implies(q, r))),
        ("p <-> q -> r", Iff(p, Implies(q, r))),
        ("p <-> q <-> r", Iff(Iff(p, q), r)),
        ("X F G p", Next(FULL, Eventually(FULL, Always(FULL, p)))),
        ("(p -> q) -> r", Implies(Implies(p, q), r)),
        ("F (p U q)", Eventually(FULL, Until(FULL, p, q))),
        ("X(1,2) p", Next(Interval(1, 2, False, False), p)),
        ("X (p | q)", Next(FULL, Or(p, q))),
    ],
)
def test_precedence_and_associativity(text: str, expected: object) -> None:
    assert parse(text) == expected


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("obs", "obs"),
        ('"obs"', "obs"),
        ('"my region"', "my region"),
        ('"F"', "F"),
        ("'it''s'", None),
        ("“blue”", "blue"),
        (r"\mathsf{obs}", "obs"),
        (r'\mathsf{``obs"}', "obs"),
        (r'\mathsf{"obs"}', "obs"),
        (r"\mathsf{x\_1}", "x_1"),
        (r"\mathit{goal}", "goal"),
        ("x_1", "x_1"),
        ("Fire", "Fire"),
        ("Goal2", "Goal2"),
    ],
)
def test_propositions(text: str, name: str | None) -> None:
    if name is None:
        with pytest.raises(ValueError):
            parse(text)
    else:
        assert parse(text) == Prop(name)


def test_keywords_need_quotes_but_prefixes_do_not() -> None:
    assert parse("Fx & Gy & Xz & Ux & Rx & WXy & truex & inf") == And(
        And(
            And(And(And(And(And(Prop("Fx"), Prop("Gy")), Prop("Xz")), Prop("Ux")), Prop("Rx")),
                Prop("WXy")),
            Prop("truex"),
        ),
        Prop("inf"),
    )


def test_latex_commands_need_a_word_boundary() -> None:
    # \top is true, not \to followed by "p"
    assert parse(r"\top") == BoolConst(True)
    assert parse(r"p \to q") == Implies(p, q)


def test_latex_spacing_is_ignored() -> None:
    assert parse(r"p \, \land \; q \quad \lor \: r") == Or(And(p, q), r)


def test_multiline_input() -> None:
    assert parse("G !obs\n  & F[0,50] green\n") == And(
        Always(FULL, Not(Prop("obs"))), Eventually(Interval(0, 50, True, True), Prop("green"))
    )


def test_wrapping_dollars_and_phi() -> None:
    assert parse("$p$") == p
    assert parse(r"\varphi = p") == p
    assert parse("φ := p U q") == Until(FULL, p, q)
