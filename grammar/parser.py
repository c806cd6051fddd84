r"""Parse MITL text (ASCII, Unicode or LaTeX) into the AST of :mod:`grammar.ast`.

The grammar is the data file ``mitl.lark`` beside this module, compiled once
into an LALR parser whose transformer runs inline: the AST is built during the
parse, without recursion, so very long or very deep input never overflows the
Python stack. Limits on length and nesting depth are checked on the way and
answered with :class:`~grammar.errors.FormulaTooLongError` and
:class:`~grammar.errors.FormulaTooDeepError`; a number literal longer than ``max_number_digits``
digits is refused before it is converted, with
:class:`~grammar.errors.FormulaNumberTooLongError`.

>>> paper = r'$\phi=(\square_{[0,\infty)}\neg\mathsf{``obs"})\land\lozenge_{[0,50]}(' \
...     r'\mathsf{``green"}\land\lozenge_{[0,20]}\mathsf{``blue"})$'
>>> parse(paper) == parse("G[0,inf) !obs & F[0,50] (green & F[0,20] blue)")
True
>>> f = parse("p U[1,2) q")
>>> f.interval.ascii(), f.left, f.right
('[1,2)', Prop(name='p'), Prop(name='q'))
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
from contextvars import ContextVar
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import lark
from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

import grammar.ast as ast
from grammar.errors import (
    FormulaError,
    FormulaNumberTooLongError,
    FormulaSyntaxError,
    FormulaTooDeepError,
    FormulaTooLongError,
    IntervalError,
    excerpt,
)

__all__ = ["DEFAULT_MAX_DEPTH", "DEFAULT_MAX_LENGTH", "DEFAULT_MAX_NUMBER_DIGITS", "parse"]

DEFAULT_MAX_LENGTH = 10_000
"""Default limit on the length of a formula, in characters."""

DEFAULT_MAX_DEPTH = 200
"""Default limit on nesting depth: operators and parentheses, counted from the root."""

DEFAULT_MAX_NUMBER_DIGITS = 50
"""Default limit on the digits of one number literal (an interval bound)."""


@dataclass(frozen=True, slots=True)
class _Limits:
    text: str
    max_depth: int
    max_digits: int = DEFAULT_MAX_NUMBER_DIGITS


@dataclass(frozen=True, slots=True)
class _Built:
    """A node under construction, with its nesting depth and a position for messages."""

    node: ast.Formula
    depth: int


@dataclass(slots=True)
class _Chain:
    """A flat chain ``a & b & ...`` (or ``|``) being read: its operands, built into a tree
    by :func:`grammar.ast.chain` once the chain ends, so that its depth counts nesting,
    not the number of terms."""

    cls: type[ast.And] | type[ast.Or]
    items: list[_Built]
    op: Token | None


def _done(x: _Built | _Chain) -> _Built:
    """``x`` as a node: a chain is built (balanced past :data:`grammar.ast.CHAIN_RUN`)."""
    if isinstance(x, _Built):
        return x
    node = ast.chain(x.cls, [b.node for b in x.items])
    return _Built(node, _check_depth(_chain_depth(x.items), x.op))


def _chain_depth(items: list[_Built]) -> int:
    """The depth of the tree :func:`grammar.ast.chain` builds of ``items``."""
    n = len(items)
    if n <= ast.CHAIN_RUN:
        depth = items[0].depth
        for b in items[1:]:
            depth = 1 + max(depth, b.depth)
        return depth
    mid = n // 2
    return 1 + max(_chain_depth(items[:mid]), _chain_depth(items[mid:]))


_limits: ContextVar[_Limits] = ContextVar("_limits")

# What each terminal looks like, for "expected ..." lists and messages.
_DISPLAY: dict[str, str] = {
    "NOT": "'!'",
    "AND": "'&'",
    "OR": "'|'",
    "IMPLIES": "'->'",
    "IFF": "'<->'",
    "NEXT": "'X'",
    "KW_X": "'X'",
    "WEAKNEXT": "'WX'",
    "KW_WX": "'WX'",
    "EVENTUALLY": "'F'",
    "KW_F": "'F'",
    "ALWAYS": "'G'",
    "KW_G": "'G'",
    "UNTIL": "'U'",
    "KW_U": "'U'",
    "RELEASE": "'R'",
    "KW_R": "'R'",
    "TRUE": "'true'",
    "KW_TRUE": "'true'",
    "FALSE": "'false'",
    "KW_FALSE": "'false'",
    "LPAR": "'('",
    "RPAR": "')'",
    "LBRACKET": "'['",
    "RBRACKET": "']'",
    "LBRACE": "'{'",
    "RBRACE": "'}'",
    "COMMA": "','",
    "SUB": "'_'",
    "INF": "'inf'",
    "KW_INF": "'inf'",
    "NUMBER": "a number",
    "NAME": "a proposition",
    "QUOTED": "a proposition",
    "MATHSF": "a proposition",
    "DOLLAR": "'$'",
    "PHI": "'\\phi'",
    "EQUALS": "'='",
    "$END": "end of input",
}


_WRAPPERS = frozenset({"DOLLAR", "PHI", "EQUALS"})
_ORDER = list(dict.fromkeys(_DISPLAY.values()))


def _display_expected(names: set[str] | frozenset[str] | list[str]) -> tuple[str, ...]:
    """Readable, de-duplicated, stably ordered names for the terminals in ``names``."""
    shown = {_DISPLAY.get(n, n) for n in names if n not in _WRAPPERS} or {
        _DISPLAY.get(n, n) for n in names
    }
    return tuple(sorted(shown, key=lambda d: (_ORDER.index(d) if d in _ORDER else len(_ORDER), d)))


def _position(tok: Token) -> tuple[int, int]:
    return (tok.line or 1, tok.column or 1)


def _error(cls: type[FormulaError], message: str, line: int, column: int) -> FormulaError:
    text = _limits.get().text
    return cls(message, line=line, column=column, excerpt=excerpt(text, line, column))


def _check_depth(depth: int, tok: Token | None) -> int:
    limits = _limits.get()
    if depth > limits.max_depth:
        line, column = _position(tok) if tok is not None else (1, 1)
        raise _error(
            FormulaTooDeepError,
            f"formula nests deeper than the limit of {limits.max_depth} "
            "(operators and parentheses)",
            line,
            column,
        )
    return depth


def _number(tok: Token) -> Fraction:
    text = str(tok)
    limit = _limits.get().max_digits
    digits = len(text) - text.count(".") - text.count("/")
    if digits > limit:
        shown = text if len(text) <= 24 else text[:20] + "…"
        raise _error(
            FormulaNumberTooLongError,
            f"number {shown} has {digits} digits, over the limit of {limit}",
            *_position(tok),
        )
    if "/" in text and int(text.partition("/")[2]) == 0:
        raise _error(IntervalError, f"number {text} divides by zero", *_position(tok))
    return Fraction(text)


_MATHSF = re.compile(
    r"\\[a-z]+\s*\{\s*(?:``(?P<q1>[^\"]+)\"|\"(?P<q2>[^\"]+)\"|(?P<plain>[^}]+?))\s*\}"
)


# The escapes of a quoted name: \" \' \\ in ASCII; in LaTeX those of
# :data:`grammar.printers.LATEX_ESCAPES` (an unknown command stays as it is written).
_QUOTED_ESCAPE = re.compile(r"\\([\"'\\])")
_LATEX_ESCAPE = re.compile(
    r"\\([#$%&_{} ])|\\backslash\{\}|\\mbox\{(\\\^\{\}|\\~\{\}|\\texttt\{\\char34\}|')\}")
_LATEX_BOXED = {"\\^{}": "^", "\\~{}": "~", "\\texttt{\\char34}": '"', "'": "'"}


def _latex_unescape(m: re.Match[str]) -> str:
    if m.group(1) is not None:
        return m.group(1)
    if m.group(2) is not None:
        return _LATEX_BOXED[m.group(2)]
    return "\\"


def _prop_name(tok: Token) -> str:
    text = str(tok)
    if tok.type == "NAME":
        return text
    if tok.type == "QUOTED":
        inner = text[1:-1]
        return inner if text[0] == "“" else _QUOTED_ESCAPE.sub(r"\1", inner)
    m = _MATHSF.fullmatch(text)
    if m is None:  # pragma: no cover - the terminal's regex guarantees the shape
        raise _error(FormulaSyntaxError, f"malformed proposition {text!r}", *_position(tok))
    if m.group("plain") is not None:
        return m.group("plain").replace("\\_", "_")
    if m.group("q1") is not None:
        return _LATEX_ESCAPE.sub(_latex_unescape, m.group("q1"))
    return m.group("q2")


class _Builder(Transformer[Token, Any]):
    """Callbacks of the LALR parser: each builds one AST node from its children."""

    # -- helpers
    @staticmethod
    def _op(children: list[Any]) -> Token | None:
        for c in children:
            if isinstance(c, Token):
                return c
        return None

    @staticmethod
    def _parts(children: list[Any]) -> tuple[ast.Interval, list[_Built]]:
        interval = ast.FULL
        operands: list[_Built] = []
        for c in children:
            if isinstance(c, ast.Interval):
                interval = c
            elif isinstance(c, (_Built, _Chain)):
                operands.append(_done(c))
        return interval, operands

    def _chain(self, children: list[Any], cls: type[ast.And] | type[ast.Or]) -> _Chain:
        left, op, right = children
        assert isinstance(right, (_Built, _Chain)) and isinstance(op, Token)
        if isinstance(left, _Chain) and left.cls is cls:
            left.items.append(_done(right))
            return left
        return _Chain(cls, [_done(left), _done(right)], op)

    def _make(self, children: list[Any], build: Any) -> _Built:
        interval, operands = self._parts(children)
        depth = _check_depth(1 + max(o.depth for o in operands), self._op(children))
        nodes = [o.node for o in operands]
        if build in (ast.Next, ast.WeakNext, ast.Eventually, ast.Always, ast.Until, ast.Release):
            return _Built(build(interval, *nodes), depth)
        return _Built(build(*nodes), depth)

    # -- start
    def start(self, children: list[Any]) -> ast.Formula:
        for c in children:
            if isinstance(c, (_Built, _Chain)):
                return _done(c).node
        raise AssertionError("no formula")  # pragma: no cover

    # -- Boolean connectives
    def iff(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Iff)

    def implies(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Implies)

    def disj(self, c: list[Any]) -> _Chain:
        return self._chain(c, ast.Or)

    def conj(self, c: list[Any]) -> _Chain:
        return self._chain(c, ast.And)

    def neg(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Not)

    # -- temporal operators
    def until(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Until)

    def release(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Release)

    def next(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Next)

    def weaknext(self, c: list[Any]) -> _Built:
        return self._make(c, ast.WeakNext)

    def eventually(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Eventually)

    def always(self, c: list[Any]) -> _Built:
        return self._make(c, ast.Always)

    # -- atoms
    def true(self, c: list[Any]) -> _Built:
        return _Built(ast.BoolConst(True), 1)

    def false(self, c: list[Any]) -> _Built:
        return _Built(ast.BoolConst(False), 1)

    def name(self, c: list[Token]) -> _Built:
        return _Built(ast.Prop(_prop_name(c[0])), 1)

    quoted = name
    mathsf = name

    def group(self, c: list[Any]) -> _Built:
        inner = _done(c[1])
        return _Built(inner.node, _check_depth(inner.depth + 1, c[0]))

    # -- intervals
    def bound(self, c: list[Token]) -> Fraction | None:
        tok = c[0]
        return _number(tok) if tok.type == "NUMBER" else None

    def interval(self, c: list[Any]) -> ast.Interval:
        toks = [x for x in c if isinstance(x, Token) and x.type not in ("SUB", "LBRACE", "RBRACE")]
        opening, lo_tok, closing = toks[0], toks[1], toks[-1]
        hi_values = [x for x in c if not isinstance(x, Token)]
        hi: Fraction | None = hi_values[0] if hi_values else None
        try:
            return ast.Interval(
                _number(lo_tok), hi, opening.type == "LBRACKET", closing.type == "RBRACKET"
            )
        except IntervalError as exc:
            raise _error(IntervalError, exc.message, *_position(opening)) from None


def _cache_folders() -> list[Path]:
    """Where the compiled parser may be kept: beside the bytecode of this package, else in
    the user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``)."""
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return [Path(__file__).resolve().parent / "__pycache__", Path(home) / "mitl-planner"]


def cache_file(text: str, folders: list[Path]) -> str | bool:
    """The file the LALR tables of grammar ``text`` are cached in, or False (no cache).

    The name carries a digest of the grammar, of lark's version and of Python's, and lark
    checks its own digest of them on loading: a cache from another grammar or version is
    never used (it is rebuilt), and a torn or unreadable one is rebuilt too. The first
    folder that holds the file, or that can be created and written, is used; one that cannot
    even be looked into (another user's) is passed over.
    """
    key = hashlib.sha256(
        f"{text}\0{lark.__version__}\0{sys.version_info[:2]}".encode()).hexdigest()[:20]
    name = f"mitl-{key}.lark-cache"
    for folder in folders:
        try:
            if (folder / name).is_file():
                return str(folder / name)
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        except OSError:  # one this user may not enter or create (another user's): the next
            continue
        if os.access(folder, os.W_OK):
            return str(folder / name)
    return False


def build_parser(folders: list[Path] | None = None) -> Lark:
    """The LALR parser of ``mitl.lark``, loaded from its cache when one is current (building
    the tables takes about 0.2 s; loading them a few ms), built and cached otherwise."""
    text = resources.files("grammar").joinpath("mitl.lark").read_text(encoding="utf-8")
    return Lark(
        text, parser="lalr", lexer="contextual", transformer=_Builder(), maybe_placeholders=False,
        cache=cache_file(text, _cache_folders() if folders is None else folders),
    )


def parser_cache_file() -> str | None:
    """The file :func:`build_parser` keeps its tables in (by default), or None (no folder is
    writable: each process builds them)."""
    text = resources.files("grammar").joinpath("mitl.lark").read_text(encoding="utf-8")
    found = cache_file(text, _cache_folders())
    return found if isinstance(found, str) else None


@cache
def _parser() -> Lark:
    return build_parser()


_COMMAND = re.compile(r"\\[A-Za-z]+")


def _syntax_error(exc: UnexpectedInput, text: str) -> FormulaSyntaxError:
    line, column = exc.line or 1, exc.column or 1
    if isinstance(exc, UnexpectedCharacters):
        expected = _display_expected(exc.allowed or set())
        pos = exc.pos_in_stream or 0
        cmd = _COMMAND.match(text, pos)
        if cmd is not None:
            message = f"unknown command {_quote(cmd.group())}"
        elif text[pos] == "-" and expected == ("a number",):
            message = "negative bound in an interval: delays are non-negative"
        else:
            message = f"unexpected character {_quote(text[pos])}"
    else:
        assert isinstance(exc, UnexpectedToken)
        expected = _display_expected(exc.expected or set())
        tok = exc.token
        if tok.type == "$END":
            line, column = _end_position(text)
            if expected == ("')'",):
                message = "unbalanced parentheses: missing ')'"
            else:
                message = "unexpected end of input"
        elif tok.type == "RPAR" and _unmatched_close(text, tok.start_pos or 0):
            message = "unbalanced parentheses: ')' without a matching '('"
        elif tok.type in ("NAME", "QUOTED", "MATHSF"):
            message = f"unexpected proposition {_quote(str(tok))}"
        else:
            message = f"unexpected {_quote(str(tok))}"
    if expected:
        message += "; expected " + (
            expected[0] if len(expected) == 1 else "one of " + ", ".join(expected)
        )
    return FormulaSyntaxError(
        message, line=line, column=column, excerpt=excerpt(text, line, column), expected=expected
    )


def _quote(s: str) -> str:
    """``s`` in single quotes, backslashes as they are (LaTeX reads better that way)."""
    return "'" + s.replace("\n", "\\n") + "'"


def _unmatched_close(text: str, pos: int) -> bool:
    before = text[:pos]
    return before.count("(") <= before.count(")")


def _end_position(text: str) -> tuple[int, int]:
    stripped = text.rstrip()
    lines = stripped.split("\n")
    return len(lines), len(lines[-1]) + 1


def parse(
    text: str,
    *,
    max_length: int = DEFAULT_MAX_LENGTH,
    max_depth: int = DEFAULT_MAX_DEPTH,
    max_number_digits: int = DEFAULT_MAX_NUMBER_DIGITS,
) -> ast.Formula:
    """Parse an MITL formula written in ASCII, Unicode or LaTeX.

    Raises :class:`~grammar.errors.FormulaError` (a subclass of it) when the
    text is not a formula; the error carries line, column and an excerpt.
    Each number literal has at most ``max_number_digits`` digits.

    >>> parse("!p -> q")
    Implies(left=Not(arg=Prop(name='p')), right=Prop(name='q'))
    """
    if not isinstance(text, str):
        raise FormulaError(f"a formula is a string, not {type(text).__name__}")
    if len(text) > max_length:
        line = text.count("\n", 0, max_length) + 1
        column = max_length - (text.rfind("\n", 0, max_length) + 1) + 1
        raise FormulaTooLongError(
            f"formula is {len(text)} characters long, over the limit of {max_length}",
            line=line,
            column=column,
            excerpt=excerpt(text, line, column),
        )
    if not text.strip() or _only_wrapping(text):
        raise FormulaSyntaxError(
            "empty formula", line=1, column=1, excerpt=excerpt(text, 1, 1), expected=("a formula",)
        )
    token = _limits.set(_Limits(text, max_depth, max_number_digits))
    try:
        result = _parser().parse(text)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, text) from None
    finally:
        _limits.reset(token)
    if not isinstance(result, ast.FORMULA_TYPES):  # pragma: no cover - start() returns a node
        raise AssertionError(f"parser returned {type(result).__name__}")
    return result


def _only_wrapping(text: str) -> bool:
    return _WRAPPING_ONLY.fullmatch(text) is not None


_WRAPPING_ONLY = re.compile(r"\s*\$?\s*(?:(?:\\phi|\\varphi|φ|ϕ)\s*(?:=|:=))?\s*\$?\s*")
