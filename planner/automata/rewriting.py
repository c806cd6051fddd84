"""The rewriting before the translation, and the facts of a rewritten formula it needs.

:func:`rewrite` puts a formula in negation normal form and reduces the bilateral
until/release to unilateral pieces, ``φ U_⟨a,b⟩ ψ ≡ F_⟨a,b⟩ ψ ∧ φ U_⟨a,∞) ψ`` and
``φ R_⟨a,b⟩ ψ ≡ G_⟨a,b⟩ ψ ∨ φ R_⟨a,∞) ψ``, simplifying the Boolean constants on the
way; ``true U`` and ``false R`` become ``F`` and ``G``. The component network of
:mod:`planner.automata.network` is built from the rewritten formula, with its
constants (:func:`collect_constants`, for the time scale), its propositions
(:func:`collect_props`), its top-level conjuncts (:func:`top_conjuncts`, for the
invariants) and a readable name per subformula (:func:`subformula_name`).

>>> from grammar import parse
>>> from grammar.printers import to_ascii
>>> to_ascii(rewrite(parse("a U[2,5] b & true U c")))
'F[2,5] b & a U[2,inf) b & F c'
"""

from __future__ import annotations

from fractions import Fraction

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from grammar.normal_forms import nnf

__all__ = ["collect_constants", "collect_props", "rewrite", "subformula_name", "top_conjuncts"]

_T, _F = BoolConst(True), BoolConst(False)



def _and(a: Formula, b: Formula) -> Formula:
    if a == _F or b == _F:
        return _F
    if a == _T:
        return b
    if b == _T:
        return a
    return And(a, b)


def _or(a: Formula, b: Formula) -> Formula:
    if a == _T or b == _T:
        return _T
    if a == _F:
        return b
    if b == _F:
        return a
    return Or(a, b)


def _from(iv: Interval) -> Interval:
    return Interval(iv.lo, None, iv.lo_closed, False)


def rewrite(f: Formula) -> Formula:
    """NNF with the bilateral U/R reduced and ``true U``/``false R`` as ``F``/``G``.

    >>> from grammar import parse
    >>> rewrite(parse("!(p U[1,2] q)")) == parse("G[1,2] !q | !p R[1,inf) !q")
    True
    """
    return _rw(nnf(f), {})


def _rw(f: Formula, memo: dict[Formula, Formula]) -> Formula:
    done = memo.get(f)
    if done is not None:
        return done
    out: Formula
    match f:
        case BoolConst() | Prop() | Not():
            out = f
        case And(a, b):
            out = _and(_rw(a, memo), _rw(b, memo))
        case Or(a, b):
            out = _or(_rw(a, memo), _rw(b, memo))
        case Next(i, a):
            out = Next(i, _rw(a, memo))
        case WeakNext(i, a):
            out = WeakNext(i, _rw(a, memo))
        case Eventually(i, a):
            ra = _rw(a, memo)
            out = _F if ra == _F else (_T if ra == _T and i.contains_zero else Eventually(i, ra))
        case Always(i, a):
            ra = _rw(a, memo)
            out = _T if ra == _T else Always(i, ra)
        case Until(i, a, b):
            ra, rb = _rw(a, memo), _rw(b, memo)
            if ra == _T:
                out = _rw(Eventually(i, rb), memo)
            elif rb == _F:
                out = _F
            elif i.lo > 0 and i.hi is not None:
                out = _and(_rw(Eventually(i, rb), memo), Until(_from(i), ra, rb))
            else:
                out = Until(i, ra, rb)
        case Release(i, a, b):
            ra, rb = _rw(a, memo), _rw(b, memo)
            if ra == _F:
                out = _rw(Always(i, rb), memo)
            elif rb == _T:
                out = _T
            elif i.lo > 0 and i.hi is not None:
                out = _or(_rw(Always(i, rb), memo), Release(_from(i), ra, rb))
            else:
                out = Release(i, ra, rb)
        case _:  # pragma: no cover
            raise TypeError(f"not an NNF formula: {f!r}")
    memo[f] = out
    return out


def collect_constants(f: Formula, acc: set[Fraction]) -> None:
    """Add to ``acc`` the interval bounds of the temporal operators of ``f`` (NNF)."""
    match f:
        case Next(i, a) | WeakNext(i, a) | Eventually(i, a) | Always(i, a):
            acc.update(i.constants())
            collect_constants(a, acc)
        case Until(i, a, b) | Release(i, a, b):
            acc.update(i.constants())
            collect_constants(a, acc)
            collect_constants(b, acc)
        case And(a, b) | Or(a, b):
            collect_constants(a, acc)
            collect_constants(b, acc)
        case _:
            pass


def collect_props(f: Formula, acc: set[str]) -> None:
    """Add to ``acc`` the atomic propositions of ``f`` (NNF)."""
    match f:
        case Prop(name):
            acc.add(name)
        case Not(a) | Next(_, a) | WeakNext(_, a) | Eventually(_, a) | Always(_, a):
            collect_props(a, acc)
        case And(a, b) | Or(a, b) | Until(_, a, b) | Release(_, a, b):
            collect_props(a, acc)
            collect_props(b, acc)
        case _:
            pass


def top_conjuncts(f: Formula) -> list[Formula]:
    """The top-level conjuncts of ``f``, left to right.

    >>> from grammar import parse
    >>> from grammar.printers import to_ascii
    >>> [to_ascii(g) for g in top_conjuncts(parse("G !o & (F a & G F b)"))]
    ['G !o', 'F a', 'G F b']
    """
    out: list[Formula] = []
    todo = [f]
    while todo:
        g = todo.pop()
        if isinstance(g, And):
            todo += [g.right, g.left]
        else:
            out.append(g)
    return out


def subformula_name(f: Formula) -> str:
    """A readable name of a subformula (ASCII; ``repr`` if a bound has no decimal spelling)."""
    from grammar.printers import to_ascii

    try:
        return to_ascii(f)
    except ValueError:
        return repr(f)
