"""The exact pointwise semantics of MITL on lasso words, and a sound verdict on finite words.

Semantics (design note, section 1). A timed word is ``(σ0,τ0)(σ1,τ1)…`` with
``τ0 = 0`` and ``τ`` strictly increasing; a formula holds of the word iff it
holds at position 0. At position ``i``:

* ``p`` iff ``p ∈ σi``; ``!``, ``&``, ``|``, ``->``, ``<->`` as usual;
* ``X_I φ`` iff ``τ(i+1) − τi ∈ I`` and ``φ`` at ``i+1``;
* ``WX_I φ`` iff ``τ(i+1) − τi ∉ I`` or ``φ`` at ``i+1``;
* ``φ U_I ψ`` iff some ``j ≥ i`` has ``τj − τi ∈ I``, ``ψ`` at ``j`` and ``φ`` at
  every ``k`` with ``i ≤ k < j`` (non-strict, LTL style; the paper's reading,
  which also asks ``φ`` at ``j``, is ``φ U_I (φ & ψ)``);
* ``φ R_I ψ = !(!φ U_I !ψ)``, ``F_I φ = true U_I φ``, ``G_I φ = !F_I !φ``.

An operator written without an interval has ``[0, inf)``.

:func:`holds` and :func:`truth_vector` evaluate exactly on a
:class:`~planner.words.LassoWord` ``u·v^ω``. Future MITL is invariant under
shifting time, so a subformula has the same value at every copy of a loop
position: one truth vector of length ``n = |u| + |v|`` per subformula is exact.
Subformulas are evaluated bottom-up, equal subformulas once (the memo is keyed
by structural equality). ``φ U_I ψ`` at ``i`` scans forward through the unrolled
word until a witness is found, ``φ`` fails, the delay is past ``I``, or a whole
copy of the loop has been scanned inside ``I`` (from then on only repeats of
positions already seen, all without ``ψ``, can follow). While the delay is
still below ``I`` and ``φ`` holds all around the loop, whole copies of the loop
are skipped at once, so one scan costs ``O(n)`` steps whatever the constants.

>>> from grammar import parse
>>> w = LassoWord.from_pairs([(set(), 0), (set(), 10), (set(), 20)], [({"p"}, 30)], period=5)
>>> holds(parse("F p"), w), holds(parse("F[0,30) p"), w), truth_vector(parse("F[0,10] p"), w)
(True, False, (False, False, True, True))

:func:`evaluate_finite` judges a :class:`~planner.words.FiniteWord` by its
infinite timed extensions (any letters, any strictly increasing later times):
see its docstring for exactly what is guaranteed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import Enum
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
from planner.words import FiniteWord, LassoWord

__all__ = [
    "FiniteEvaluator",
    "Kleene",
    "LassoEvaluator",
    "Verdict",
    "evaluate_finite",
    "finite_truth_vector",
    "holds",
    "truth_vector",
]

_V = TypeVar("_V")

_NODE_TYPES = (
    BoolConst, Prop, Not, And, Or, Implies, Iff, Next, WeakNext, Until, Release, Eventually, Always,
)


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


# ============================================================================ lasso words


class LassoEvaluator:
    """Exact truth vectors of formulas on one lasso word, memoised across calls.

    >>> from grammar import parse
    >>> w = LassoWord.from_delays([({"p"}, 1)], [({"q"}, 2)])
    >>> ev = LassoEvaluator(w)
    >>> ev.vector(parse("X[1,2] q")), ev.vector(parse("X(1,2] q")), ev.holds(parse("G F q"))
    ((True, True), (False, True), True)
    """

    def __init__(self, word: LassoWord) -> None:
        if not isinstance(word, LassoWord):
            raise TypeError(f"expected a LassoWord, not {type(word).__name__}")
        self.word = word
        n = len(word)
        self._n = n
        self._succ = [i + 1 if i + 1 < n else word.loop_start for i in range(n)]
        self._delay = [word.delay_after(i) for i in range(n)]
        self._memo: dict[Formula, list[bool]] = {}

    def vector(self, f: Formula) -> tuple[bool, ...]:
        """The truth value of ``f`` at each stored position ``0..n-1``."""
        vec: list[bool] = _bottom_up(f, self._memo, self._node)
        return tuple(vec)

    def holds(self, f: Formula) -> bool:
        """Whether ``f`` holds of the word (at position 0)."""
        return _bottom_up(f, self._memo, self._node)[0]

    def _node(self, f: Formula, kids: list[list[bool]]) -> list[bool]:
        n = self._n
        match f:
            case BoolConst(v):
                return [v] * n
            case Prop(name):
                return [name in s for s in self.word.letters]
            case Not():
                return [not x for x in kids[0]]
            case And():
                return [x and y for x, y in zip(kids[0], kids[1], strict=True)]
            case Or():
                return [x or y for x, y in zip(kids[0], kids[1], strict=True)]
            case Implies():
                return [not x or y for x, y in zip(kids[0], kids[1], strict=True)]
            case Iff():
                return [x == y for x, y in zip(kids[0], kids[1], strict=True)]
            case Next(interval):
                a = kids[0]
                return [interval.contains(self._delay[i]) and a[self._succ[i]] for i in range(n)]
            case WeakNext(interval):
                a = kids[0]
                return [
                    not interval.contains(self._delay[i]) or a[self._succ[i]] for i in range(n)
                ]
            case Until(interval):
                return self._until(interval, kids[0], kids[1])
            case Release(interval):
                neg = self._until(interval, [not x for x in kids[0]], [not x for x in kids[1]])
                return [not x for x in neg]
            case Eventually(interval):
                return self._until(interval, [True] * n, kids[0])
            case Always(interval):
                return [not x for x in self._until(interval, [True] * n, [not x for x in kids[0]])]
        raise TypeError(f"not a formula: {f!r}")

    def _until(self, interval: Interval, phi: list[bool], psi: list[bool]) -> list[bool]:
        start = self.word.loop_start
        phi_on_loop = all(phi[start:])
        return [self._until_at(i, interval, phi, psi, phi_on_loop) for i in range(self._n)]

    def _until_at(
        self, i: int, interval: Interval, phi: list[bool], psi: list[bool], phi_on_loop: bool
    ) -> bool:
        """``φ U_I ψ`` at stored position ``i``, by a forward scan of the unrolled word."""
        word, n = self.word, self._n
        times, start, period = word.times, word.loop_start, word.period
        loop_len = n - start
        t0 = times[i]
        p, copy = i, 0  # the scanned unrolled position is copy `copy` of stored position p
        inside = 0  # consecutive loop positions scanned with the delay in (not below) I
        while True:
            d = times[p] + copy * period - t0
            if interval.above(d):
                return False
            below = interval.below(d)
            if not below:
                if psi[p]:
                    return True
                if p >= start:
                    inside += 1
                    if inside >= loop_len:
                        # Every loop position has been seen in I without ψ: the rest
                        # repeats them (in I without ψ, or past I).
                        return False
            if not phi[p]:
                return False
            if below and p >= start and phi_on_loop:
                # Skip whole copies of the loop while the delay stays below I: φ holds
                # there and no position can be a witness.
                skip = math.ceil((interval.lo - d) / period) - 1
                if skip > 0:
                    copy += skip
            p += 1
            if p == n:
                p, copy = start, copy + 1


def holds(f: Formula, word: LassoWord) -> bool:
    """Whether ``f`` holds of the lasso word ``word`` (at position 0), exactly.

    >>> from grammar import parse
    >>> run = LassoWord.from_delays([({"a"}, 5)], [({"b"}, 5)])
    >>> holds(parse("a & F[5,5.5] b"), run), holds(parse("a & F(5,6] b"), run)
    (True, False)
    """
    return LassoEvaluator(word).holds(f)


def truth_vector(f: Formula, word: LassoWord) -> tuple[bool, ...]:
    """The truth value of ``f`` at each stored position ``0..n-1`` of ``word``.

    Position ``p ≥ loop_start`` stands for every copy of ``p``.

    >>> from grammar import parse
    >>> w = LassoWord.from_delays([(set(), 1)], [({"p"}, 1), (set(), 1)])
    >>> truth_vector(parse("p"), w), truth_vector(parse("X p"), w)
    ((False, True, False), (True, False, True))
    """
    return LassoEvaluator(word).vector(f)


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

    >>> from grammar import parse
    >>> ev = FiniteEvaluator(FiniteWord.from_delays([{"p"}, set()], [3]))
    >>> ev.vector(parse("F[0,2] !p")), ev.vector(parse("X true")), ev.vector(parse("X[0,1] true"))
    ((False, True), (True, True), (False, None))
    """

    def __init__(self, word: FiniteWord) -> None:
        if not isinstance(word, FiniteWord):
            raise TypeError(f"expected a FiniteWord, not {type(word).__name__}")
        self.word = word
        self._n = len(word)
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

    def _node(self, f: Formula, kids: list[_Vec3]) -> _Vec3:
        n, times = self._n, self.word.times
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
                (a, a_beyond), weak = kids[0], isinstance(f, WeakNext)
                # A delay after the last position is any positive number: it is
                # surely in I only when I contains every positive delay.
                in_unknown: Kleene = True if interval.lo == 0 and interval.hi is None else None
                vec: list[Kleene] = []
                for i in range(n):
                    if i + 1 < n:
                        in_i: Kleene = interval.contains(times[i + 1] - times[i])
                        nxt = a[i + 1]
                    else:
                        in_i, nxt = in_unknown, a_beyond
                    vec.append(_or(_not(in_i), nxt) if weak else _and(in_i, nxt))
                beyond = _or(_not(in_unknown), a_beyond) if weak else _and(in_unknown, a_beyond)
                return vec, beyond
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

    def _until(self, interval: Interval, phi: _Vec3, psi: _Vec3) -> _Vec3:
        (phis, phi_beyond), (psis, psi_beyond) = phi, psi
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
        # At a position after the end: witness there (delay 0) or later (unknown delay).
        here = _and(interval.contains_zero, psi_beyond)
        later = _and(None, _and(psi_beyond, phi_beyond))
        return vec, _or(here, later)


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
