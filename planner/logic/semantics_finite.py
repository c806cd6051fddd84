"""Finite-word verdicts, and the machinery both evaluators of :mod:`planner.logic.semantics` share.

Import the public names from :mod:`planner.logic.semantics`; this module exists to
keep that one short. Shared here: the bottom-up walk over distinct subformulas
(:func:`_bottom_up`) and the exact integer time scale (:func:`_scale`,
:func:`_int_bounds`).

**Integer times.** A word's times are exact fractions; with ``L`` the least
common multiple of their denominators (and the period's), every scaled time
``L·τ`` is an integer, and so is every delay ``L·(τj − τi)``. An interval
constant ``c`` need not be a multiple of ``1/L``, but for an integer delay
``d`` a bound check only needs the integer next to ``L·c``: ``d ≥ x ⟺ d ≥ ⌈x⌉``,
``d > x ⟺ d ≥ ⌊x⌋+1``, ``d ≤ x ⟺ d ≤ ⌊x⌋``, ``d < x ⟺ d ≤ ⌈x⌉−1``. So each
interval becomes a closed integer range ``[lo, hi]`` (possibly empty, ``hi``
``None`` when unbounded), computed once per interval, and the inner loops
compare Python ints only. Nothing is ever rounded to a float.

**Fast finite until.** With ``Kleene`` values, ``φ U_I ψ`` at ``i`` is the
disjunction over ``j`` in the time window ``W(i) = {j ≥ i : τj − τi ∈ I}`` of
``(∧_{i≤k<j} φk) ∧ ψj``, plus a term for witnesses after the end of the word.
The conjunction is ``False`` exactly for ``j`` past the first ``φ = False``
at or after ``i`` (``nf``), and ``True`` exactly up to the first ``φ ≠ True``.
So the disjunction is ``True`` iff some ``ψ = True`` lies in ``W(i)`` up to
both pointers, else unknown iff some ``ψ ≠ False`` lies in ``W(i)`` up to
``nf``: two prefix counts, two backward pointer passes and two binary searches
for the ends of ``W(i)`` give ``O(n log n)`` for the whole vector. The
original forward scan is kept as ``FiniteEvaluator(word, reference=True)``,
the oracle of the property tests.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Iterable
from enum import Enum
from fractions import Fraction
from itertools import accumulate
from typing import TypeVar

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
    children,
)
from planner.logic.words import FiniteWord

__all__ = ["FiniteEvaluator", "Kleene", "Verdict", "evaluate_finite", "finite_truth_vector"]

_V = TypeVar("_V")

_NODE_TYPES = (
    BoolConst, Prop, Not, And, Or, Implies, Iff, Next, WeakNext, Until, Release, Eventually, Always,
)

IntBounds = tuple[int, int | None, int | None]
"""An interval on the integer time scale: least and greatest integer delay in it
(``None``: unbounded), and the greatest integer strictly below its upper bound."""


def _bottom_up(
    root: Formula, memo: dict[Formula, _V], node: Callable[[Formula, list[_V]], _V]
) -> _V:
    """The value of ``root``, computing each distinct subformula once, without recursion.

    ``memo`` maps subformulas (by structural equality, so equal subtrees are
    shared) to values; ``node(f, child_values)`` computes one node.
    """
    seen: dict[int, _V] = {}  # by identity, to avoid rehashing a node object twice
    stack: list[tuple[Formula, bool]] = [(root, False)]
    while stack:
        f, ready = stack.pop()
        if id(f) in seen:
            continue
        if not isinstance(f, _NODE_TYPES):
            raise TypeError(f"not a formula: {f!r}")
        if not ready:
            if f in memo:
                seen[id(f)] = memo[f]
                continue
            stack.append((f, True))
            stack.extend((c, False) for c in children(f) if id(c) not in seen)
            continue
        value = memo.get(f)
        if value is None:
            value = node(f, [seen[id(c)] for c in children(f)])
            memo[f] = value
        seen[id(f)] = value
    return seen[id(root)]


def _scale(values: Iterable[Fraction]) -> int:
    """The least ``L ≥ 1`` with ``L·x`` an integer for every ``x`` in ``values``.

    >>> _scale([Fraction(1, 2), Fraction(5, 3), Fraction(7)])
    6
    """
    return math.lcm(1, *(x.denominator for x in values))


def _scaled(x: Fraction, scale: int) -> int:
    """``scale·x``, which must be an integer."""
    return x.numerator * (scale // x.denominator)


def _int_bounds(interval: Interval, scale: int) -> IntBounds:
    """``interval`` on the time scale ``scale`` (see the module docstring).

    >>> _int_bounds(Interval(Fraction(1, 3), Fraction(2), False, False), 2)
    (1, 3, 3)
    >>> _int_bounds(Interval(Fraction(0), Fraction(1), False, False), 1)  # (0,1): no integer
    (1, 0, 0)
    """
    lo = interval.lo * scale
    least = math.ceil(lo) if interval.lo_closed else math.floor(lo) + 1
    if interval.hi is None:
        return least, None, None
    hi = interval.hi * scale
    below = math.ceil(hi) - 1
    return least, math.floor(hi) if interval.hi_closed else below, below


def _in_range(d: int, lo: int, hi: int | None) -> bool:
    return lo <= d and (hi is None or d <= hi)


# ============================================================================ finite words

Kleene = bool | None
"""A three-valued truth value: ``True``, ``False`` or ``None`` (unknown)."""


class Verdict(Enum):
    """What a finite prefix says about a formula."""

    SATISFIED = "satisfied"
    """Every infinite timed extension of the prefix satisfies the formula."""
    VIOLATED = "violated"
    """No infinite timed extension of the prefix satisfies the formula."""
    UNDETERMINED = "undetermined"
    """Not decided by the three-valued evaluation (see :func:`evaluate_finite`)."""


def _not(a: Kleene) -> Kleene:
    return None if a is None else not a


def _and(a: Kleene, b: Kleene) -> Kleene:
    if a is False or b is False:
        return False
    if a is True and b is True:
        return True
    return None


def _or(a: Kleene, b: Kleene) -> Kleene:
    if a is True or b is True:
        return True
    if a is False and b is False:
        return False
    return None


def _iff(a: Kleene, b: Kleene) -> Kleene:
    return None if a is None or b is None else a == b


_Vec3 = tuple[list[Kleene], Kleene]
"""Kleene values at positions ``0..n-1`` and one value sound for every position ≥ n."""


class FiniteEvaluator:
    """Three-valued (Kleene) truth values of formulas on a finite word, memoised.

    Each subformula gets a value at each position of the word and one value
    ``beyond`` for the unknown positions after it; ``None`` means unknown.
    ``reference=True`` selects the original quadratic forward scan for until
    (same results; kept as the oracle of the tests and benchmarks).

    >>> from grammar import parse
    >>> ev = FiniteEvaluator(FiniteWord.from_delays([{"p"}, set()], [3]))
    >>> ev.vector(parse("F[0,2] !p")), ev.vector(parse("X true")), ev.vector(parse("X[0,1] true"))
    ((False, True), (True, True), (False, None))
    """

    def __init__(self, word: FiniteWord, *, reference: bool = False) -> None:
        if not isinstance(word, FiniteWord):
            raise TypeError(f"expected a FiniteWord, not {type(word).__name__}")
        self.word = word
        self._n = len(word)
        self._reference = reference
        self._scale = _scale(word.times)
        self._t = [_scaled(x, self._scale) for x in word.times]
        self._bounds: dict[Interval, IntBounds] = {}
        self._memo: dict[Formula, _Vec3] = {}

    def vector(self, f: Formula) -> tuple[Kleene, ...]:
        """The Kleene value of ``f`` at each position ``0..n-1``."""
        vec: _Vec3 = _bottom_up(f, self._memo, self._node)
        return tuple(vec[0])

    def verdict(self, f: Formula) -> Verdict:
        """The verdict on ``f`` (its Kleene value at position 0)."""
        value = _bottom_up(f, self._memo, self._node)[0][0]
        if value is None:
            return Verdict.UNDETERMINED
        return Verdict.SATISFIED if value else Verdict.VIOLATED

    def _int(self, interval: Interval) -> IntBounds:
        b = self._bounds.get(interval)
        if b is None:
            b = self._bounds[interval] = _int_bounds(interval, self._scale)
        return b

    def _node(self, f: Formula, kids: list[_Vec3]) -> _Vec3:
        n = self._n
        match f:
            case BoolConst(v):
                return [v] * n, v
            case Prop(name):
                return [name in s for s in self.word.letters], None
            case Not():
                return _map1(_not, kids[0])
            case And():
                return _map2(_and, kids[0], kids[1])
            case Or():
                return _map2(_or, kids[0], kids[1])
            case Implies():
                return _map2(lambda x, y: _or(_not(x), y), kids[0], kids[1])
            case Iff():
                return _map2(_iff, kids[0], kids[1])
            case Next(interval) | WeakNext(interval):
                return self._next(interval, kids[0], isinstance(f, WeakNext))
            case Until(interval):
                return self._until(interval, kids[0], kids[1])
            case Release(interval):
                neg3 = self._until(interval, _map1(_not, kids[0]), _map1(_not, kids[1]))
                return _map1(_not, neg3)
            case Eventually(interval):
                return self._until(interval, ([True] * n, True), kids[0])
            case Always(interval):
                neg = self._until(interval, ([True] * n, True), _map1(_not, kids[0]))
                return _map1(_not, neg)
        raise TypeError(f"not a formula: {f!r}")

    def _next(self, interval: Interval, arg: _Vec3, weak: bool) -> _Vec3:
        (a, a_beyond), n = arg, self._n
        # A delay after the last position is any positive number: it is
        # surely in I only when I contains every positive delay.
        in_unknown: Kleene = True if interval.lo == 0 and interval.hi is None else None
        if self._reference:
            times = self.word.times
            inside = [interval.contains(times[i + 1] - times[i]) for i in range(n - 1)]
        else:
            t, (lo, hi, _) = self._t, self._int(interval)
            inside = [_in_range(t[i + 1] - t[i], lo, hi) for i in range(n - 1)]
        vec: list[Kleene] = []
        for i in range(n):
            if i + 1 < n:
                in_i: Kleene = inside[i]
                nxt = a[i + 1]
            else:
                in_i, nxt = in_unknown, a_beyond
            vec.append(_or(_not(in_i), nxt) if weak else _and(in_i, nxt))
        beyond = _or(_not(in_unknown), a_beyond) if weak else _and(in_unknown, a_beyond)
        return vec, beyond

    def _until(self, interval: Interval, phi: _Vec3, psi: _Vec3) -> _Vec3:
        vec = (self._reference_until if self._reference else self._fast_until)(
            interval, phi[0], psi
        )
        # At a position after the end: witness there (delay 0) or later (unknown delay).
        psi_beyond = psi[1]
        here = _and(interval.contains_zero, psi_beyond)
        later = _and(None, _and(psi_beyond, phi[1]))
        return vec, _or(here, later)

    def _fast_until(self, interval: Interval, phis: list[Kleene], psi: _Vec3) -> list[Kleene]:
        """``φ U_I ψ`` at every position in ``O(n log n)`` (see the module docstring)."""
        psis, psi_beyond = psi
        n, t = self._n, self._t
        lo, hi, below_hi = self._int(interval)
        # The first position ≥ k where φ is False / is not True (n: none in the word).
        next_false, next_open = [n] * n, [n] * n
        nf = no = n
        for k in range(n - 1, -1, -1):
            x = phis[k]
            if x is not True:
                no = k
                if x is False:
                    nf = k
            next_false[k], next_open[k] = nf, no
        # ψ True / ψ not False among positions 0..k-1.
        sure = [0, *accumulate(x is True for x in psis)]
        maybe = [0, *accumulate(x is not False for x in psis)]
        late = psi_beyond is not False
        t_last = t[n - 1]
        vec: list[Kleene] = []
        for i in range(n):
            ti = t[i]
            first = bisect_left(t, ti + lo, i)
            last = n - 1 if hi is None else bisect_right(t, ti + hi, i) - 1
            nf = next_false[i]
            stop = last if last < nf else nf  # witnesses j ≤ stop: φ not False before j
            known = stop if stop < next_open[i] else next_open[i]  # φ True before j
            if first <= known and sure[known + 1] > sure[first]:
                vec.append(True)
            elif first <= stop and maybe[stop + 1] > maybe[first]:
                vec.append(None)
            elif late and nf == n and (below_hi is None or t_last - ti <= below_hi):
                vec.append(None)  # a witness after the end, with φ never False
            else:
                vec.append(False)
        return vec

    def _reference_until(
        self, interval: Interval, phis: list[Kleene], psi: _Vec3
    ) -> list[Kleene]:
        """``φ U_I ψ`` by the original forward scan from each position (quadratic)."""
        psis, psi_beyond = psi
        n, times = self._n, self.word.times
        vec: list[Kleene] = []
        for i in range(n):
            value: Kleene = False  # disjunction over the witnesses j scanned so far
            before: Kleene = True  # conjunction of φ over [i, j)
            for j in range(i, n):
                d = times[j] - times[i]
                if interval.above(d):
                    break
                if interval.contains(d):
                    value = _or(value, _and(before, psis[j]))
                before = _and(before, phis[j])
                if value is True or before is False:
                    break
            else:
                # Witnesses after the end: their delays are unknown numbers above
                # τ(n-1) − τi, possibly in I unless I ends by then.
                last = times[n - 1] - times[i]
                if interval.hi is None or last < interval.hi:
                    value = _or(value, _and(before, _and(None, psi_beyond)))
            vec.append(value)
        return vec


def _map1(op: Callable[[Kleene], Kleene], a: _Vec3) -> _Vec3:
    return [op(x) for x in a[0]], op(a[1])


def _map2(op: Callable[[Kleene, Kleene], Kleene], a: _Vec3, b: _Vec3) -> _Vec3:
    return [op(x, y) for x, y in zip(a[0], b[0], strict=True)], op(a[1], b[1])


def evaluate_finite(f: Formula, word: FiniteWord) -> Verdict:
    """The verdict of a finite prefix on ``f``: sound, by three-valued evaluation.

    The *extensions* of ``word`` are the infinite timed words that start with it:
    any letters after the end, at any strictly increasing times after its last
    time (Zeno or not). Guarantee:

    * ``SATISFIED`` only if every extension satisfies ``f``;
    * ``VIOLATED`` only if no extension satisfies ``f``;
    * ``UNDETERMINED`` otherwise, and also for some prefixes that are in fact
      decided, because values are combined position by position in Kleene's
      logic: ``F q | G !q`` on a prefix without ``q`` is undetermined, though
      every extension satisfies it. Without temporal operators, or when every
      temporal operator is decided inside the word, the verdict is exact.

    What is decided: propositions at positions of the word; ``X_I`` / ``WX_I``
    before the last position; a bounded until whose window ends by the last
    time (``τ(n−1) − τi ≥ b``) or whose ``φ`` fails inside the word; any until
    with a witness inside the word. After the end propositions are unknown,
    constants stay known, and the delay after the last position is an unknown
    positive number (so ``X true`` is decided there but ``X[0,1] true`` is not).

    >>> from grammar import parse
    >>> w = FiniteWord.from_pairs([(set(), 0), ({"green"}, 25), (set(), 30)])
    >>> [evaluate_finite(parse(s), w).value for s in ("F[0,30] green", "F[0,20] green", "G !obs")]
    ['satisfied', 'violated', 'undetermined']
    """
    return FiniteEvaluator(word).verdict(f)


def finite_truth_vector(f: Formula, word: FiniteWord) -> tuple[Kleene, ...]:
    """The Kleene value of ``f`` at each position of ``word`` (``None``: unknown).

    Soundness as in :func:`evaluate_finite`, at every position: a ``True`` or
    ``False`` is the value in every extension.
    """
    return FiniteEvaluator(word).vector(f)
