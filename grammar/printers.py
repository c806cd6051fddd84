"""Print a formula in ASCII, Unicode or LaTeX, with the fewest parentheses that parse back to it.

For every style, ``parse(to_string(f, style)) == f``.

>>> from grammar.parser import parse
>>> f = parse("G[0,inf) !obs & F[0,50] (green & F[0,20] blue)")
>>> to_ascii(f)
'G !obs & F[0,50] (green & F[0,20] blue)'
>>> to_unicode(f)
'□ ¬obs ∧ ◇[0,50] (green ∧ ◇[0,20] blue)'
>>> print(to_latex(parse("G !obs & F[0,50] green")))
\\square \\neg \\mathsf{obs} \\land \\lozenge_{[0,50]} \\mathsf{green}
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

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
    chain,
    flatten,
    format_number,
)

__all__ = ["LATEX_ESCAPES", "STYLES", "Style", "to_ascii", "to_latex", "to_string", "to_unicode"]

Style = Literal["ascii", "unicode", "latex"]
STYLES: tuple[Style, ...] = ("ascii", "unicode", "latex")


@dataclass(frozen=True, slots=True)
class _Spelling:
    true: str
    false: str
    not_: str
    and_: str
    or_: str
    implies: str
    iff: str
    next_: str
    weaknext: str
    eventually: str
    always: str
    until: str
    release: str
    inf: str
    latex: bool


_SPELLINGS: dict[str, _Spelling] = {
    "ascii": _Spelling("true", "false", "!", "&", "|", "->", "<->", "X", "WX", "F", "G", "U", "R",
                       "inf", False),
    "unicode": _Spelling("⊤", "⊥", "¬", "∧", "∨", "→", "↔", "○", "⊙", "◇", "□", "𝒰", "ℛ", "∞",
                         False),
    "latex": _Spelling("\\top", "\\bot", "\\neg", "\\land", "\\lor", "\\rightarrow",
                       "\\leftrightarrow", "\\bigcirc", "\\odot", "\\lozenge", "\\square",
                       "\\mathcal{U}", "\\mathcal{R}", "\\infty", True),
}

# Binding strength: a child is parenthesised when it binds more loosely than its slot needs.
_IFF, _IMPLIES, _OR, _AND, _UNTIL, _UNARY, _ATOM = range(1, 8)

_IDENT = re.compile(r"[A-Za-z](?:[A-Za-z0-9_]*[A-Za-z0-9])?")
_KEYWORDS = frozenset({"X", "WX", "F", "G", "U", "R", "true", "false", "inf"})
_PLAIN_LATEX = re.compile(r"[A-Za-z0-9][A-Za-z0-9_]*")


LATEX_ESCAPES: dict[str, str] = {
    "\\": "\\backslash{}", "{": "\\{", "}": "\\}", "$": "\\$", "%": "\\%", "#": "\\#",
    "&": "\\&", "_": "\\_", " ": "\\ ", "^": "\\mbox{\\^{}}", "~": "\\mbox{\\~{}}",
    '"': "\\mbox{\\texttt{\\char34}}", "'": "\\mbox{'}",
}
"""How a name's LaTeX special characters are written inside ``\\mathsf{``...\"}`` (math mode,
core LaTeX only; the parser reads each back). A space is ``\\ `` since math mode drops spaces."""


def _latex_name(name: str) -> str:
    return "".join(LATEX_ESCAPES.get(ch, ch) for ch in name)


def _prop(name: str, sp: _Spelling) -> str:
    if "\n" in name:
        raise ValueError(f"proposition {name!r} cannot be written: it holds a line break")
    if sp.latex:
        if _PLAIN_LATEX.fullmatch(name) and name not in _KEYWORDS:
            return "\\mathsf{" + name.replace("_", "\\_") + "}"
        return '\\mathsf{``' + _latex_name(name) + '"}'
    if _IDENT.fullmatch(name) and name not in _KEYWORDS:
        return name
    if '"' not in name and "\\" not in name:
        return f'"{name}"'
    if "'" not in name and "\\" not in name:
        return f"'{name}'"
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _interval(i: Interval, sp: _Spelling) -> str:
    if i.is_full:
        return ""
    left = "[" if i.lo_closed else "("
    hi = sp.inf if i.hi is None else format_number(i.hi)
    right = "]" if i.hi_closed else ")"
    # a bound with no decimal spelling is the fraction p/q, which the grammar reads back
    text = f"{left}{format_number(i.lo)},{hi}{right}"
    return "_{" + text + "}" if sp.latex else text


def _prec(f: Formula) -> int:
    if isinstance(f, Iff):
        return _IFF
    if isinstance(f, Implies):
        return _IMPLIES
    if isinstance(f, Or):
        return _OR
    if isinstance(f, And):
        return _AND
    if isinstance(f, (Until, Release)):
        return _UNTIL
    if isinstance(f, (Not, Next, WeakNext, Eventually, Always)):
        return _UNARY
    return _ATOM


def _wrap(f: Formula, need: int, sp: _Spelling) -> str:
    text = _print(f, sp)
    return f"({text})" if _prec(f) < need else text


def _print(f: Formula, sp: _Spelling) -> str:
    match f:
        case BoolConst(v):
            return sp.true if v else sp.false
        case Prop(name):
            return _prop(name, sp)
        case Not(a):
            sep = " " if sp.latex else ""
            return f"{sp.not_}{sep}{_wrap(a, _UNARY, sp)}"
        case Next(i, a) | WeakNext(i, a) | Eventually(i, a) | Always(i, a):
            op = {Next: sp.next_, WeakNext: sp.weaknext, Eventually: sp.eventually,
                  Always: sp.always}[type(f)]
            return f"{op}{_interval(i, sp)} {_wrap(a, _UNARY, sp)}"
        case Until(i, a, b) | Release(i, a, b):
            op = sp.until if isinstance(f, Until) else sp.release
            return f"{_wrap(a, _UNARY, sp)} {op}{_interval(i, sp)} {_wrap(b, _UNTIL, sp)}"
        case And() | Or():
            return _chain_text(f, sp)
        case Implies(a, b):
            return f"{_wrap(a, _OR, sp)} {sp.implies} {_wrap(b, _IMPLIES, sp)}"
        case Iff(a, b):
            return f"{_wrap(a, _IFF, sp)} {sp.iff} {_wrap(b, _IMPLIES, sp)}"
    raise TypeError(f"not a formula: {f!r}")  # pragma: no cover


def _chain_text(f: And | Or, sp: _Spelling) -> str:
    """``f`` as a flat chain ``a & b & c`` when that is how the parser reads it back (see
    :func:`grammar.ast.chain`), else as ``left & right`` with a same-operator operand in
    parentheses (``p & (q & r)``)."""
    need = _prec(f) + 1
    items = flatten(f)
    if len(items) <= 2 or chain(type(f), items) != f:
        items = [f.left, f.right]
    op = sp.and_ if isinstance(f, And) else sp.or_
    return f" {op} ".join(_wrap(x, need, sp) for x in items)


def to_string(f: Formula, style: Style = "ascii") -> str:
    """``f`` in the given style: ``"ascii"``, ``"unicode"`` or ``"latex"``.

    Every bound is spelled exactly (a decimal, else ``p/q`` such as ``500/3``) and every
    proposition the parser can read is spelled so that it reads back (quotes and
    backslashes escaped in ASCII and Unicode, LaTeX's special characters escaped in LaTeX).
    Raises ``ValueError`` only for a name with a line break, which no style can spell.
    """
    try:
        sp = _SPELLINGS[style]
    except KeyError:
        raise ValueError(f"unknown style {style!r}; expected one of {', '.join(STYLES)}") from None
    return _print(f, sp)


def to_ascii(f: Formula) -> str:
    """``f`` in ASCII, e.g. ``G !obs & F[0,50] green``."""
    return to_string(f, "ascii")


def to_unicode(f: Formula) -> str:
    """``f`` in Unicode, e.g. ``□ ¬obs ∧ ◇[0,50] green``."""
    return to_string(f, "unicode")


def to_latex(f: Formula) -> str:
    """``f`` in LaTeX math, e.g. ``\\square \\neg \\mathsf{obs}``."""
    return to_string(f, "latex")
