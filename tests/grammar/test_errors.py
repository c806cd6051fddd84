"""Bad input gets a FormulaError naming the problem and where it is."""

from __future__ import annotations

import pytest

from grammar import (
    FormulaError,
    FormulaSyntaxError,
    FormulaTooDeepError,
    FormulaTooLongError,
    IntervalError,
    parse,
)
from grammar.errors import excerpt


def _error(text: str, **limits: int) -> FormulaError:
    with pytest.raises(FormulaError) as info:
        parse(text, **limits)
    return info.value


@pytest.mark.parametrize(
    ("text", "kind", "words", "line", "column"),
    [
        ("(p & q", FormulaSyntaxError, "missing ')'", 1, 7),
        ("p & q)", FormulaSyntaxError, "')' without a matching '('", 1, 6),
        ("((p)", FormulaSyntaxError, "missing ')'", 1, 5),
        ("p ^ q", FormulaSyntaxError, "unexpected character '^'", 1, 3),
        ("p xor q", FormulaSyntaxError, "unexpected proposition 'xor'", 1, 3),
        (r"\until p", FormulaSyntaxError, "unknown command '\\until'", 1, 1),
        ("p & & q", FormulaSyntaxError, "unexpected '&'", 1, 5),
        ("p U", FormulaSyntaxError, "unexpected end of input", 1, 4),
        ("", FormulaSyntaxError, "empty formula", 1, 1),
        ("  \n ", FormulaSyntaxError, "empty formula", 1, 1),
        ("$ $", FormulaSyntaxError, "empty formula", 1, 1),
        ("F[3,3] p", IntervalError, "punctual interval [3,3]", 1, 2),
        ("G !obs & F(5,2] p", IntervalError, "empty interval (5,2]", 1, 11),
        ("F[0,inf] p", IntervalError, "cannot be closed at infinity", 1, 2),
        ("F[-1,2] p", FormulaSyntaxError, "negative bound", 1, 3),
        ("F[0,5 p", FormulaSyntaxError, "unexpected proposition 'p'", 1, 7),
        ("p\n& (q\n|)", FormulaSyntaxError, "unexpected ')'", 3, 2),
    ],
)
def test_error_names_problem_and_position(
    text: str, kind: type[FormulaError], words: str, line: int, column: int
) -> None:
    err = _error(text)
    assert type(err) is kind
    assert words in err.message
    assert (err.line, err.column) == (line, column)
    assert err.excerpt is not None
    src, caret = err.excerpt.split("\n")
    assert caret == " " * (column - 1) + "^"
    assert src == text.split("\n")[line - 1] or not text.strip()


def test_syntax_error_lists_expected_tokens() -> None:
    err = _error("p & & q")
    assert isinstance(err, FormulaSyntaxError)
    assert "'('" in err.expected and "a proposition" in err.expected and "'!'" in err.expected
    assert "expected one of" in str(err) and "line 1, column 5" in str(err)


def test_errors_are_value_errors() -> None:
    assert isinstance(_error("p &"), ValueError)


def test_non_string_input() -> None:
    with pytest.raises(FormulaError, match="string"):
        parse(42)  # type: ignore[arg-type]


def test_too_long() -> None:
    err = _error("p & " * 250_000 + "p")  # 1 MB
    assert isinstance(err, FormulaTooLongError)
    assert "1000001 characters" in err.message and "limit of 10000" in err.message


def test_length_limit_is_settable() -> None:
    assert isinstance(_error("p & q", max_length=3), FormulaTooLongError)
    parse("p & " * 3000 + "p", max_length=20_000, max_depth=5000)


@pytest.mark.parametrize(
    "text",
    [
        "(" * 10_000 + "p" + ")" * 10_000,
        "!" * 10_000 + "p",
        " -> ".join(["p"] * 10_000),
        "(" * 300 + " & ".join(["p"] * 300) + ")" * 300,
        "F " * 10_000 + "p",
        "p U " * 10_000 + "p",
    ],
)
def test_deep_input_is_refused_without_recursion_error(text: str) -> None:
    err = _error(text, max_length=10**7)
    assert isinstance(err, FormulaTooDeepError)
    assert "limit of 200" in err.message and err.line == 1 and err.column is not None


def test_a_flat_chain_counts_its_nesting_not_its_breadth() -> None:
    # issue 31: a flat 219-term conjunction was "deeper than 200"; a chain is associative and
    # is built balanced past 16 terms (grammar.ast.chain), so its depth is logarithmic
    from grammar.ast import And, Or, children

    def depth(f: object) -> int:
        return 1 + max((depth(c) for c in children(f)), default=0)  # type: ignore[arg-type]

    for op, cls in (("&", And), ("|", Or)):
        f = parse(f" {op} ".join(f"p{i}" for i in range(219)))
        assert isinstance(f, cls) and depth(f) == 18
        g = parse(f" {op} ".join(["p"] * 5000), max_length=10**7)
        assert depth(g) <= 30
    # nesting still counts: 219 levels of parentheses around the chain are refused
    err = _error("(" * 219 + "p & q" + ")" * 219)
    assert isinstance(err, FormulaTooDeepError)


def test_deep_input_over_the_default_length_is_refused_for_its_length() -> None:
    assert isinstance(_error("(" * 10_000 + "p" + ")" * 10_000), FormulaTooLongError)


def test_depth_limit_is_settable() -> None:
    assert isinstance(_error("!!!p", max_depth=3), FormulaTooDeepError)
    assert parse("!!!p", max_depth=4) is not None


def test_excerpt_of_a_long_line_is_a_window() -> None:
    text = "p & " * 50 + "^" + " & q" * 50
    col = text.index("^") + 1
    out = excerpt(text, 1, col)
    src, caret = out.split("\n")
    assert len(src) <= 72 and src[len(caret) - 1] == "^"
