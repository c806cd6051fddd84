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
:class:`~planner.logic.words.LassoWord` ``u·v^ω``. Future MITL is invariant under
shifting time, so a subformula has the same value at every copy of a loop
position: one truth vector of length ``n = |u| + |v|`` per subformula is exact.
Subformulas are evaluated bottom-up, equal subformulas once (the memo is keyed
by structural equality).

**How until is computed.** Times and interval bounds are first put on an exact
integer scale (see :mod:`planner.logic.semantics_finite`: each interval becomes a
closed integer range ``[lo, hi]``). On the unrolled word (index ``k``, copy
``c`` of a loop position at time ``τ + c·T``) the witnesses of ``φ U_I ψ`` at
``i`` are the ``j`` with

* ``first(i) ≤ j ≤ last(i)``: the unrolled indices with delay in ``[lo, hi]``,
  found by arithmetic on the copy number and a binary search in the loop's
  times (``last = ∞`` when ``I`` is unbounded), and
* ``j ≤ fail(i)``, the first unrolled index ``≥ i`` where ``φ`` fails: one
  backward pass, wrapping into the next copy of the loop (``∞`` when ``φ``
  never fails again);

and ``φ U_I ψ`` holds iff some ``ψ`` position lies in that index range, which
a prefix count of ``ψ`` over the stored positions answers in ``O(1)`` for any
unrolled range (``c`` whole copies contribute ``c`` times the loop's count).
So every temporal operator costs ``O(n log n)`` integer steps, whatever the
constants, the period or the number of loop copies a window spans.
``LassoEvaluator(word, reference=True)`` keeps the original forward scan
(``O(n²)``, exact Fractions) as the oracle of the property tests.

>>> from grammar import parse
>>> w = LassoWord.from_pairs([(set(), 0), (set(), 10), (set(), 20)], [({"p"}, 30)], period=5)
>>> holds(parse("F p"), w), holds(parse("F[0,30) p"), w), truth_vector(parse("F[0,10] p"), w)
(True, False, (False, False, True, True))

:func:`evaluate_finite` judges a :class:`~planner.logic.words.FiniteWord` by its
infinite timed extensions (any letters, any strictly increasing later times):
see its docstring for exactly what is guaranteed.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from itertools import accumulate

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
)
from planner.logic.semantics_finite import (
    FiniteEvaluator,
    IntBounds,
    Kleene,
    Verdict,
    _bottom_up,
    _in_range,
    _int_bounds,
    _scale,
    _scaled,
    evaluate_finite,
    finite_truth_vector,
)
from planner.logic.words import LassoWord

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


class LassoEvaluator:
    """Exact truth vectors of formulas on one lasso word, memoised across calls.

    ``reference=True`` selects the original quadratic scan with Fractions for
    the temporal operators (same results; the oracle of tests and benchmarks).

    >>> from grammar import parse
    >>> w = LassoWord.from_delays([({"p"}, 1)], [({"q"}, 2)])
    >>> ev = LassoEvaluator(w)
    >>> ev.vector(parse("X[1,2] q")), ev.vector(parse("X(1,2] q")), ev.holds(parse("G F q"))
    ((True, True), (False, True), True)
    """

    def __init__(self, word: LassoWord, *, reference: bool = False) -> None:
        if not isinstance(word, LassoWord):
            raise TypeError(f"expected a LassoWord, not {type(word).__name__}")
        self.word = word
        n, s = len(word), word.loop_start
        self._n = n
        self._reference = reference
        self._succ = [i + 1 if i + 1 < n else s for i in range(n)]
        self._memo: dict[Formula, list[bool]] = {}
        self._bounds: dict[Interval, IntBounds] = {}
        # The integer time scale: scaled times, period and delays.
        self._scale = _scale([*word.times, word.period])
        t = [_scaled(x, self._scale) for x in word.times]
        self._t = t
        self._period = _scaled(word.period, self._scale)
        self._loop_t = t[s:]
        self._idelay = [t[i + 1] - t[i] for i in range(n - 1)] + [t[s] + self._period - t[-1]]

    def vector(self, f: Formula) -> tuple[bool, ...]:
        """The truth value of ``f`` at each stored position ``0..n-1``."""
        vec: list[bool] = _bottom_up(f, self._memo, self._node)
        return tuple(vec)

    def holds(self, f: Formula) -> bool:
        """Whether ``f`` holds of the word (at position 0)."""
        return _bottom_up(f, self._memo, self._node)[0]

    def _int(self, interval: Interval) -> IntBounds:
        b = self._bounds.get(interval)
        if b is None:
            b = self._bounds[interval] = _int_bounds(interval, self._scale)
        return b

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
                inside = self._inside(interval)
                return [x and a[j] for x, j in zip(inside, self._succ, strict=True)]
            case WeakNext(interval):
                a = kids[0]
                inside = self._inside(interval)
                return [not x or a[j] for x, j in zip(inside, self._succ, strict=True)]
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

    def _inside(self, interval: Interval) -> list[bool]:
        """Whether the delay after each stored position lies in ``interval``."""
        if self._reference:
            return [interval.contains(self.word.delay_after(i)) for i in range(self._n)]
        lo, hi, _ = self._int(interval)
        return [_in_range(d, lo, hi) for d in self._idelay]

    def _until(self, interval: Interval, phi: list[bool], psi: list[bool]) -> list[bool]:
        if self._reference:
            return self._reference_until(interval, phi, psi)
        return self._fast_until(interval, phi, psi)

    def _fast_until(self, interval: Interval, phi: list[bool], psi: list[bool]) -> list[bool]:
        """``φ U_I ψ`` at every stored position in ``O(n log n)`` (see the module docstring)."""
        lo, hi, _ = self._int(interval)
        n, s = self._n, self.word.loop_start
        m = n - s
        t, loop_t, period = self._t, self._loop_t, self._period
        t_s = t[s]
        # fail[k]: the first unrolled index ≥ k where φ fails, -1 if none.
        loop_fail = next((k for k in range(s, n) if not phi[k]), -1)
        nxt = loop_fail + m if loop_fail >= 0 else -1  # seen from copy 1 of the loop
        fail = [0] * n
        for k in range(n - 1, -1, -1):
            if not phi[k]:
                nxt = k
            fail[k] = nxt
        # count[k]: ψ positions among stored positions 0..k-1.
        count = [0, *accumulate(psi)]
        per_copy = count[n] - count[s]

        def index_from(x: int) -> int:
            """The first unrolled index whose (scaled) time is ≥ ``x``."""
            if x <= t_s:
                return bisect_left(t, x)
            c = (x - t_s) // period
            return s + c * m + bisect_left(loop_t, x - c * period)

        def psi_before(k: int) -> int:
            """ψ positions among unrolled indices 0..k-1."""
            if k <= n:
                return count[k]
            c, r = divmod(k - s, m)
            return c * per_copy + count[s + r]

        vec: list[bool] = []
        for i in range(n):
            ti = t[i]
            first = index_from(ti + lo)  # ≥ i, since lo ≥ 0
            f = fail[i]
            if hi is None and f < 0:
                # Every later position is a candidate: a ψ in the loop recurs for ever.
                vec.append(per_copy > 0 or (first < s and count[first] < count[s]))
                continue
            last = f if hi is None else index_from(ti + hi + 1) - 1
            if 0 <= f < last:
                last = f
            vec.append(first <= last and psi_before(last + 1) > psi_before(first))
        return vec

    def _reference_until(self, interval: Interval, phi: list[bool], psi: list[bool]) -> list[bool]:
        """``φ U_I ψ`` by the original forward scan from each position (``O(n²)``)."""
        start = self.word.loop_start
        phi_on_loop = all(phi[start:])
        return [
            self._reference_until_at(i, interval, phi, psi, phi_on_loop) for i in range(self._n)
        ]

    def _reference_until_at(
        self, i: int, interval: Interval, phi: list[bool], psi: list[bool], phi_on_loop: bool
    ) -> bool:
        """``φ U_I ψ`` at stored position ``i``, by a forward scan of the unrolled word.

        The scan stops at a witness, where ``φ`` fails, when the delay is past
        ``I``, or once a whole copy of the loop has been scanned inside ``I``
        (from then on only repeats of positions already seen, all without ``ψ``,
        can follow). While the delay is still below ``I`` and ``φ`` holds all
        around the loop, whole copies of the loop are skipped at once.
        """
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
                        return False
            if not phi[p]:
                return False
            if below and p >= start and phi_on_loop:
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
