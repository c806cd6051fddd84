"""Helpers shared by the exports: reversible identifiers and boolean guard expressions.

* :func:`escape_ident` / :func:`unescape_ident` turn any name into a C-like
  identifier (``[A-Za-z0-9_]``) and back, so that the TChecker and UPPAAL
  exports can use proposition and clock names whatever characters they hold.
* :class:`BoolExpr` is a small boolean expression tree over proposition names
  (what HOA labels and the JSON ``guard`` strings denote); :func:`to_letter_guard`
  puts it in the disjunctive normal form of :class:`~planner.automata.tba.LetterGuard`,
  and :func:`parse_guard_text` reads the spelling ``str(LetterGuard)`` prints
  (``p & !q | r``, ``true``, ``false``, parentheses).

>>> escape_ident("x3_0"), unescape_ident(escape_ident("F[2,inf) q"))
('x3__0', 'F[2,inf) q')
>>> str(parse_guard_text("!(p | q) | r"))
'(!p & !q) | r'
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from planner.automata.tba import Cube, LetterGuard
from planner.errors import AutomatonFormatError, TBAFormatError

__all__ = [
    "BoolExpr",
    "escape_ident",
    "parse_guard_text",
    "quote",
    "to_letter_guard",
    "unescape_ident",
]


# ------------------------------------------------------------------ identifiers


def escape_ident(name: str) -> str:
    """A reversible spelling of ``name`` with letters, digits and ``_`` only.

    Letters and digits stay, ``_`` becomes ``__`` and any other character
    ``_<hex code>_``; the result is never empty (``""`` → ``_``).

    >>> escape_ident("a.b"), escape_ident("")
    ('a_2e_b', '_')
    """
    if not name:
        return "_"
    out: list[str] = []
    for ch in name:
        if ch.isascii() and ch.isalnum():
            out.append(ch)
        elif ch == "_":
            out.append("__")
        else:
            out.append(f"_{ord(ch):x}_")
    return "".join(out)


def unescape_ident(ident: str) -> str:
    """The inverse of :func:`escape_ident`; raises ``ValueError`` on a malformed spelling.

    >>> unescape_ident("a__b_2e_c")
    'a_b.c'
    """
    if ident == "_":
        return ""
    out: list[str] = []
    i = 0
    while i < len(ident):
        ch = ident[i]
        if ch != "_":
            if not (ch.isascii() and ch.isalnum()):
                raise ValueError(f"bad character {ch!r} in identifier {ident!r}")
            out.append(ch)
            i += 1
        elif ident.startswith("__", i):
            out.append("_")
            i += 2
        else:
            end = ident.find("_", i + 1)
            code = ident[i + 1 : end]
            if end < 0 or not re.fullmatch(r"[0-9a-f]+", code):
                raise ValueError(f"bad escape in identifier {ident!r}")
            out.append(chr(int(code, 16)))
            i = end + 1
    return "".join(out)


def quote(text: str) -> str:
    """``text`` as a double-quoted string with ``\\`` and ``"`` escaped (HOA, DOT).

    >>> print(quote('a "b"'))
    "a \\"b\\""
    """
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


# ------------------------------------------------------------------ boolean expressions


@dataclass(frozen=True, slots=True)
class BoolExpr:
    """A boolean expression: ``op`` in ``true false var not and or``.

    ``name`` is the proposition of a ``var``; ``args`` the operands of the others.
    """

    op: str
    name: str = ""
    args: tuple[BoolExpr, ...] = ()


TRUE = BoolExpr("true")
FALSE = BoolExpr("false")


def _dnf(e: BoolExpr, negated: bool) -> list[Cube]:
    op = e.op
    if op == "not":
        return _dnf(e.args[0], not negated)
    if op == "var":
        return [Cube((), (e.name,))] if negated else [Cube((e.name,), ())]
    if op in ("true", "false"):
        return [Cube()] if (op == "true") != negated else []
    conj = (op == "and") != negated  # De Morgan under a negation
    parts = [_dnf(a, negated) for a in e.args]
    if not conj:
        return [c for p in parts for c in p]
    acc = [Cube()]
    for p in parts:
        nxt: list[Cube] = []
        for c in acc:
            for d in p:
                cd = c.conjoin(d)
                if cd is not None:
                    nxt.append(cd)
        acc = list(LetterGuard(tuple(nxt)).cubes)
    return acc


def to_letter_guard(e: BoolExpr) -> LetterGuard:
    """The :class:`LetterGuard` (DNF) equivalent to ``e``.

    >>> str(to_letter_guard(BoolExpr("not", args=(BoolExpr("var", "p"),))))
    '!p'
    """
    return LetterGuard(tuple(_dnf(e, False)))


_TOKEN = re.compile(
    r'\s*(?:(?P<punct>[!&|()])|"(?P<quoted>(?:[^"\\]|\\.)*)"|(?P<word>[^\s!&|()"]+))')
_UNQUOTE = re.compile(r"\\(.)")


def parse_guard_text(text: str) -> LetterGuard:
    """Read a guard spelled like ``str(LetterGuard)``: ``!``, ``&``, ``|``, parentheses,
    ``true``, ``false`` and proposition names (any run of other non-space characters, or a
    name in double quotes with ``\\`` and ``"`` escaped, as :func:`~planner.automata.tba.guard_name`
    writes a name with a space or an operator character).

    Raises :class:`~planner.errors.AutomatonFormatError` naming the column.

    >>> str(parse_guard_text("(a & !b) | c")), str(parse_guard_text("false"))
    ('(a & !b) | c', 'false')
    """
    tokens: list[tuple[str, int]] = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            break  # only trailing white space is left
        if m.group("quoted") is not None:  # a name in quotes: never an operator or a keyword
            tokens.append(("\0" + _UNQUOTE.sub(r"\1", m.group("quoted")), m.start() + 1))
        else:
            tokens.append((m.group("punct") or m.group("word"), m.start(m.lastindex or 0) + 1))
        pos = m.end()
    tokens.append(("", len(text) + 1))
    i = 0

    def fail(msg: str) -> AutomatonFormatError:
        return AutomatonFormatError(f"column {tokens[i][1]}: {msg} in guard {text!r}")

    def disj() -> BoolExpr:
        nonlocal i
        args = [conj()]
        while tokens[i][0] == "|":
            i += 1
            args.append(conj())
        return args[0] if len(args) == 1 else BoolExpr("or", args=tuple(args))

    def conj() -> BoolExpr:
        nonlocal i
        args = [unary()]
        while tokens[i][0] == "&":
            i += 1
            args.append(unary())
        return args[0] if len(args) == 1 else BoolExpr("and", args=tuple(args))

    def unary() -> BoolExpr:
        nonlocal i
        tok = tokens[i][0]
        if tok == "!":
            i += 1
            return BoolExpr("not", args=(unary(),))
        if tok == "(":
            i += 1
            e = disj()
            if tokens[i][0] != ")":
                raise fail("expected ')'")
            i += 1
            return e
        if tok in ("", "&", "|", ")"):
            raise fail(f"expected a proposition, found {tok or 'the end'!r}")
        i += 1
        if tok in ("true", "false"):
            return BoolExpr(tok)
        return BoolExpr("var", tok.removeprefix("\0"))

    e = disj()
    if tokens[i][0] != "":
        raise fail(f"unexpected {tokens[i][0]!r}")
    try:
        return to_letter_guard(e)
    except TBAFormatError as exc:  # pragma: no cover - cubes are built consistently
        raise AutomatonFormatError(str(exc)) from None
