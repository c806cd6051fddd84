"""Rewrites of a formula: the core form and the negation normal form.

* :func:`core` rewrites the derived operators (``->``, ``<->``, ``F``, ``G``)
  down to the core language: ``a -> b = !a | b``, ``a <-> b = (!a | b) & (a | !b)``,
  ``F_I a = true U_I a``, ``G_I a = false R_I a``.
* :func:`nnf` pushes every negation down to the atomic propositions using the
  duals ``!(a U_I b) = !a R_I !b``, ``!F_I a = G_I !a``,
  ``!X_I a = WX_I !a``; ``->`` and ``<->`` are expanded, ``F`` and ``G`` kept.
* :func:`negate` is the NNF of ``!f``.

>>> from grammar.parser import parse
>>> from grammar.printers import to_ascii
>>> to_ascii(nnf(parse("!(p U[0,5] q) | !G[1,2] p")))
'!p R[0,5] !q | F[1,2] !p'
>>> to_ascii(core(parse("G !obs")))
'false R !obs'
>>> to_ascii(nnf(parse("!X[1,2] p")))
'WX[1,2] !p'
"""

from __future__ import annotations

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)

__all__ = ["core", "is_nnf", "negate", "nnf"]

_TRUE = BoolConst(True)
_FALSE = BoolConst(False)


def core(f: Formula) -> Formula:
    """``f`` over the core operators only (no ``->``, ``<->``, ``F``, ``G``)."""
    match f:
        case BoolConst() | Prop():
            return f
        case Not(a):
            return Not(core(a))
        case And(a, b):
            return And(core(a), core(b))
        case Or(a, b):
            return Or(core(a), core(b))
        case Implies(a, b):
            return Or(Not(core(a)), core(b))
        case Iff(a, b):
            ca, cb = core(a), core(b)
            return And(Or(Not(ca), cb), Or(ca, Not(cb)))
        case Next(i, a):
            return Next(i, core(a))
        case WeakNext(i, a):
            return WeakNext(i, core(a))
        case Eventually(i, a):
            return Until(i, _TRUE, core(a))
        case Always(i, a):
            return Release(i, _FALSE, core(a))
        case Until(i, a, b):
            return Until(i, core(a), core(b))
        case Release(i, a, b):
            return Release(i, core(a), core(b))
    raise TypeError(f"not a formula: {f!r}")  # pragma: no cover


def nnf(f: Formula) -> Formula:
    """The negation normal form of ``f``: negations only on atomic propositions.

    ``true``/``false`` absorb negation; ``->``/``<->`` are expanded; ``F``/``G``
    stay (the automata construction treats them specially).
    """
    return _nnf(f, positive=True)


def negate(f: Formula) -> Formula:
    """The negation normal form of ``!f``."""
    return _nnf(f, positive=False)


def _nnf(f: Formula, positive: bool) -> Formula:
    match f:
        case BoolConst(v):
            return BoolConst(v if positive else not v)
        case Prop():
            return f if positive else Not(f)
        case Not(a):
            return _nnf(a, not positive)
        case And(a, b):
            cls_and = And if positive else Or
            return cls_and(_nnf(a, positive), _nnf(b, positive))
        case Or(a, b):
            cls_or = Or if positive else And
            return cls_or(_nnf(a, positive), _nnf(b, positive))
        case Implies(a, b):
            # a -> b = !a | b ; !(a -> b) = a & !b
            if positive:
                return Or(_nnf(a, False), _nnf(b, True))
            return And(_nnf(a, True), _nnf(b, False))
        case Iff(a, b):
            # a <-> b = (!a | b) & (a | !b) ; !(a <-> b) = (a | b) & (!a | !b)
            if positive:
                return And(Or(_nnf(a, False), _nnf(b, True)), Or(_nnf(a, True), _nnf(b, False)))
            return And(Or(_nnf(a, True), _nnf(b, True)), Or(_nnf(a, False), _nnf(b, False)))
        case Next(i, a):
            return Next(i, _nnf(a, True)) if positive else WeakNext(i, _nnf(a, False))
        case WeakNext(i, a):
            return WeakNext(i, _nnf(a, True)) if positive else Next(i, _nnf(a, False))
        case Eventually(i, a):
            return Eventually(i, _nnf(a, True)) if positive else Always(i, _nnf(a, False))
        case Always(i, a):
            return Always(i, _nnf(a, True)) if positive else Eventually(i, _nnf(a, False))
        case Until(i, a, b):
            if positive:
                return Until(i, _nnf(a, True), _nnf(b, True))
            return Release(i, _nnf(a, False), _nnf(b, False))
        case Release(i, a, b):
            if positive:
                return Release(i, _nnf(a, True), _nnf(b, True))
            return Until(i, _nnf(a, False), _nnf(b, False))
    raise TypeError(f"not a formula: {f!r}")  # pragma: no cover


def is_nnf(f: Formula) -> bool:
    """Whether ``f`` is in negation normal form (as :func:`nnf` produces it).

    >>> from grammar.parser import parse
    >>> is_nnf(parse("!p U G !q")), is_nnf(parse("!(p & q)")), is_nnf(parse("p -> q"))
    (True, False, False)
    """
    match f:
        case BoolConst() | Prop():
            return True
        case Not(a):
            return isinstance(a, Prop)
        case Implies() | Iff():
            return False
        case And(a, b) | Or(a, b) | Until(_, a, b) | Release(_, a, b):
            return is_nnf(a) and is_nnf(b)
        case Next(_, a) | WeakNext(_, a) | Eventually(_, a) | Always(_, a):
            return is_nnf(a)
    raise TypeError(f"not a formula: {f!r}")  # pragma: no cover
