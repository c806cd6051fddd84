"""Lower bounds on the time a run still needs to complete a task (the search's heuristic).

For each component of the task (those outside the invariants, see
:mod:`planner.search.objectives`) the bounds say how long, at least, a run must still
go from a region before the component is discharged:

* a component that needs a *witness* (``F``, ``U``, ``X``, the release of an
  unbounded ``R``) is discharged no earlier than the next event at a region where
  its witness skeleton can hold, plus what the witness itself triggers there (its
  children must be discharged in turn: the maximum over a term's triggers, the
  minimum over the terms);
* a bounded ``G`` is discharged no earlier than the end of its window; a bounded
  ``R`` no earlier than the end of its window or its release, whichever comes first.

Distances are shortest WTS times (exact integer ticks) restricted to the regions
every run must stay in (the propositional invariants), computed once per request
with one backward Dijkstra per component. A node's bound is the largest over its
pending components, so it is admissible (never above the true remaining time)
and, along a transition, drops by at most the transition's duration: the search
that uses it stays exact. :meth:`Bounds.dead` also says when a pending deadline
(``F[0,b]``, ``U[0,b]``, ``F[a,b]``) can no longer be met, whatever the run does.

>>> from grammar import parse
>>> from planner.automata.network import translate
>>> from planner.search.workspace import Workspace
>>> from planner.search.wts import build_wts
>>> wts = build_wts(Workspace(cells=(4, 1), l_hat=1, l0=1, labels={4: {"a"}}), 2)
>>> net = translate(parse("F[0,9] a"), separate_invariants=True)
>>> b = Bounds(net, wts, frozenset(wts.regions), tick_scale=1)
>>> [s0] = net.initial()
>>> [(q, _)] = net.step(s0, wts.labels(1), 0)
>>> b.remaining(1, q), b.remaining(3, q)
(6, 2)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from planner.automata.components import Component, LocalState
from planner.automata.components_groups import FGroups, FLattice, GWindows
from planner.automata.components_single import NextComp, ReleaseComp, UntilOldest, UntilYoungest
from planner.automata.network import NetState, Network
from planner.search.distances import (
    Array,
    Distances,
    after_move,
    as_row,
    keep_mask,
    pairwise,
    seeded,
)
from planner.search.wts import WTS

__all__ = ["Bounds", "Tours", "recurrent_tour", "tours"]

_INF = math.inf
"""Unreachable. Every finite value here is an exact whole number of ticks (an ``int``, or a
float64 holding one exactly, :mod:`planner.search.distances`); ``inf`` is only ever the
sentinel, and int/float comparisons in Python are exact."""


class Bounds:
    """Per-request lower bounds (in ticks of ``1 / tick_scale`` s) for the task's components.

    ``keep`` is the set of regions runs may visit (the others are never entered). Every
    per-region table is an array over region ids, built by vectorised code and C Dijkstras
    (:mod:`planner.search.distances`), read through Python lists in the search's hot path.
    """

    def __init__(
        self, network: Network, wts: WTS, keep: frozenset[int], tick_scale: int,
        check_time: Callable[[], None] = lambda: None,
    ) -> None:
        self.network, self.wts = network, wts
        self._check_time = check_time
        self.tick_scale = tick_scale
        # network time units -> ticks: exact ratio
        self._ratio = Fraction(tick_scale, network.scale)
        self._keep = keep_mask(wts, keep)
        kept = np.ones(wts.num_regions + 1, dtype=bool) if self._keep is None else self._keep
        kept[0] = False
        self._kept = kept
        self.outside = tuple(p for p, inv in enumerate(network.in_invariant) if not inv)
        n = len(network.components)
        self._fresh_const: list[float | None] = [None] * n  # a bound the same everywhere
        self._fresh: list[Array | None] = [None] * n  # per region id, else
        # from the next event on: least time to a witness (and its triggers), or to a
        # region where the witness can hold at all; per region id
        self.next_witness: list[Sequence[float]] = [[] for _ in range(n)]
        self.next_possible: list[Sequence[float]] = [[] for _ in range(n)]
        # Children come after their parents in processing order: build them first.
        for p in reversed(range(n)):
            self._build(p)
            check_time()  # one pass over the regions per component: the budget applies

    # ------------------------------------------------------------ construction
    def _ticks(self, units: Fraction | int) -> int:
        """Network time units as whole ticks, rounded up (a lower bound stays one)."""
        return math.ceil(Fraction(units) * self._ratio)

    def skeleton_costs(self, skel: int) -> Array:
        """Per region id: the least time, from an event there making ``skel`` true, until
        every component it triggers is discharged; ``inf`` where it cannot hold (or the
        region is not kept). The same for every region of one label: computed per label."""
        ws = self.wts.workspace
        out = np.full(self.wts.num_regions + 1, _INF)
        letter_of = ws.letter_of
        for li, letter in enumerate(ws.letters):
            where = (letter_of == li) & self._kept
            if not where.any():
                continue
            terms = self.network.skeletons.letter_dnf((skel,), letter)
            if all(self._fresh_const[q] is not None for t in terms for q in t):
                out[where] = min((max((self._fresh_const[q] or 0 for q in t), default=0)
                                  for t in terms), default=_INF)
                continue
            best = np.full(int(where.sum()), _INF)
            for t in terms:
                worst = np.zeros(len(best))
                for q in t:
                    worst = np.maximum(worst, self._fresh_array(q)[where])
                best = np.minimum(best, worst)
            out[where] = best
        return out

    def _fresh_array(self, p: int) -> Array:
        const = self._fresh_const[p]
        if const is not None:
            return np.full(self.wts.num_regions + 1, float(const))
        arr = self._fresh[p]
        assert arr is not None
        return arr

    def _witness(self, c: Component) -> int | None:
        if isinstance(c, (UntilOldest, UntilYoungest)):
            return c.right
        if isinstance(c, (FLattice, FGroups, NextComp)):
            return c.arg
        if isinstance(c, ReleaseComp):
            return c.left  # the release; a bounded one also ends with its window
        return None

    def _backward(self, at: Array) -> Array:
        """Least ``time(x -> r') + at[r']`` over the kept regions, for every region ``x``."""
        ids = np.flatnonzero(np.isfinite(at.astype(np.float64)) & self._kept)
        costs = [int(v) for v in at[ids].tolist()]
        return seeded(self.wts, ids.tolist(), costs, self._keep)

    def _build(self, p: int) -> None:
        c = self.network.components[p]
        if isinstance(c, GWindows):
            hi = c.iv.hi
            assert hi is not None
            self._fresh_const[p] = self._ticks(hi)
            return
        wit = self._witness(c)
        if wit is None or (isinstance(c, NextComp) and c.weak):
            self._fresh_const[p] = 0
            return
        here = self.skeleton_costs(wit)
        possible_here = np.where(np.isfinite(here), 0.0, _INF)
        if isinstance(c, NextComp):
            nxt = after_move(self.wts, here, self._keep)
            possible = after_move(self.wts, possible_here, self._keep)
        else:
            nxt = after_move(self.wts, self._backward(here), self._keep)
            possible = after_move(self.wts, self._backward(possible_here), self._keep)
        self.next_witness[p], self.next_possible[p] = as_row(nxt), as_row(possible)
        # A release may come at the trigger itself; U and F with 0 in the interval too.
        zero = isinstance(c, ReleaseComp) or (
            isinstance(c, (UntilOldest, UntilYoungest)) and c.iv.contains_zero)
        # The witness of F[a,b], U[a,inf) and X[a,b] comes at a delay >= a.
        if isinstance(c, ReleaseComp):
            lo: Fraction | int = 0
        else:
            assert isinstance(c, (UntilOldest, UntilYoungest, FLattice, FGroups, NextComp))
            lo = c.iv.lo
        floor = self._ticks(lo) if lo > 0 else 0
        v = np.minimum(nxt, here) if zero else nxt
        if isinstance(c, ReleaseComp) and c.bounded:
            assert c.iv.hi is not None
            v = np.minimum(v, float(self._ticks(c.iv.hi)))
        self._fresh[p] = np.where(np.isfinite(v), np.maximum(v, float(floor)), _INF)

    def fresh(self, p: int, region: int) -> float:
        """Least time from an event at ``region`` that triggers component ``p`` until it
        is discharged."""
        const = self._fresh_const[p]
        if const is not None:
            return const
        arr = self._fresh[p]
        assert arr is not None
        return float(arr[region])

    # ------------------------------------------------------------ queries
    def pending(self, p: int, region: int, state: LocalState) -> float:
        """Least time from the event at ``region`` until component ``p`` (in local
        ``state``, not discharged) is discharged; ``inf`` if it never can be."""
        c = self.network.components[p]
        ages = state[1]
        if isinstance(c, ReleaseComp) and c.bounded:  # the window closes, or a release
            age = ages[0]
            assert age is not None and c.iv.hi is not None
            return min(max(0, self._ticks(c.iv.hi - age)), self.next_witness[p][region])
        if isinstance(c, GWindows):
            ends = [hi for _lo, _lc, hi, _hc in c.windows(state)]
            return self._ticks(max(ends)) if ends else 0
        if isinstance(c, NextComp) and c.weak:
            return 0
        v = self.next_witness[p][region]
        if isinstance(c, FLattice):
            waits = [w for w in ages if w is not None]
            if waits:  # the youngest waiting request needs a witness at age >= a
                v = max(v, self._ticks(c.iv.lo - min(waits)))
        elif isinstance(c, UntilYoungest) and c.nslots and ages[0] is not None:
            v = max(v, self._ticks(c.iv.lo - ages[0]))
        return v

    def dead(self, p: int, region: int, state: LocalState) -> bool:
        """Whether the pending deadline of component ``p`` can no longer be met: its
        oldest request's age plus the least time to a possible witness passes the
        upper bound."""
        c = self.network.components[p]
        age: Fraction | int | None
        if isinstance(c, UntilOldest):
            age = state[1][0]
        elif isinstance(c, FLattice):
            act, waits = state
            age = act if act is not None else (waits[0] if waits else None)  # type: ignore[assignment]
        else:
            return False
        hi = c.iv.hi
        if age is None or hi is None:
            return False
        t = self.next_possible[p][region]
        if t == _INF:
            return True
        # arrival = age + t / ratio, compared with hi after multiplying by ratio's numerator
        # (exact: ints, or a Fraction age, against hi times that numerator)
        num, den = self._ratio.numerator, self._ratio.denominator
        arrival = age * num + int(t) * den
        limit = hi * num
        return arrival > limit or (arrival == limit and not c.iv.hi_closed)

    def remaining(self, region: int, q: NetState) -> int | None:
        """The bound for a node: the largest over the task's pending components, in
        ticks; ``None`` when some deadline can no longer be met."""
        worst: float = 0
        comps = self.network.components
        for p in self.outside:
            s = q.parts[p]
            c = comps[p]
            if c.discharged(s):
                continue
            if self.dead(p, region, s):
                return None
            v = self.pending(p, region, s)
            if v == _INF:
                return None
            if v > worst:
                worst = v
        return int(worst)


def recurrent_tour(wts: WTS, recurrent: list[frozenset[int]], keep: frozenset[int]) -> int:
    """A lower bound (ticks) on every cycle of an accepting run: a closed walk through the
    regions of ``keep`` meeting each set of ``recurrent`` (:func:`planner.search.objectives.
    recurrent_regions`). The shortest such tour when there are at most four sets and few
    choices of members, else the longest over pairs of sets; sets of more than 64 regions
    are left out (their distances would cost a Dijkstra each). 0 when nothing constrains.

    >>> from planner.search.workspace import Workspace
    >>> from planner.search.wts import build_wts
    >>> wts = build_wts(Workspace(cells=(4, 1), l_hat=1, l0=1), 1)
    >>> recurrent_tour(wts, [frozenset({1}), frozenset({4})], frozenset(wts.regions))
    6
    >>> recurrent_tour(wts, [frozenset({1}), frozenset({4})], frozenset({1, 2, 4}))
    0
    """
    sets = [sorted(s & keep) for s in recurrent if len(s & keep) <= 64]
    if len(sets) < 2:
        return 0
    if any(not s for s in sets):
        return 0  # no accepting cycle at all: the search finds none, cheaply
    dist = pairwise(wts, sorted({r for s in sets for r in s}), keep_mask(wts, keep))

    def far(a: int, b: int) -> float:
        return dist[a].get(b, _INF)

    def tour(picks: Iterable[int]) -> float:
        seq = list(picks)
        return sum(far(a, b) for a, b in zip(seq, seq[1:] + seq[:1], strict=True))

    best: float = 0
    for i, a in enumerate(sets):
        for b in sets[i + 1:]:
            best = max(best, min(far(x, y) + far(y, x) for x in a for y in b))
    if len(sets) <= 4 and math.prod(len(s) for s in sets) <= 4096:
        first, rest = sets[0], sets[1:]
        best = max(best, min(tour((x, *ys)) for order in itertools.permutations(rest)
                             for x in first for ys in itertools.product(*order)))
    return 0 if best == _INF else int(best)


_MAX_TOUR_SETS = 5
_MAX_TOUR_MEMBERS = 64


class Tours:
    """Per non-empty subset ``U`` (a bit mask over the keys of ``sets``), per region ``r``:
    the least time from ``r`` through a later step in a member of every set of ``U`` (in
    the best order) and then, with ``end``, on to ``end``'s target.

    ``T[U][s]``, the least path from member ``s`` through ``U`` (then home), comes from the
    members' pairwise distances, by subsets of increasing size; the row of a subset is one
    seeded C Dijkstra (the members, with cost ``T[U - k][s]``), computed when first read.
    :func:`tours` gives ``None`` past a few sets or members (the caller then takes one set
    at a time)."""

    def __init__(self, wts: WTS, sets: dict[int, list[int]],
                 mask: npt.NDArray[np.bool_] | None, end: Distances | None) -> None:
        self.wts, self.sets, self.mask = wts, sets, mask
        members = sorted({r for k in sets for r in sets[k]})
        pair = pairwise(wts, members, mask)
        inf = math.inf
        t: dict[int, dict[int, float]] = {0: {s: float(end[s]) if end is not None and s in end
                                              else (0.0 if end is None else inf)
                                              for s in members}}
        self.seeds: dict[int, dict[int, float]] = {}
        keys = sorted(sets)
        for size in range(1, len(keys) + 1):
            for combo in itertools.combinations(keys, size):
                u = sum(1 << k for k in combo)
                seeds: dict[int, float] = {}
                for k in combo:
                    rest = t[u & ~(1 << k)]
                    for s2 in sets[k]:
                        seeds[s2] = min(seeds.get(s2, inf), rest[s2])
                t[u] = {s: min((pair[s][s2] + c for s2, c in seeds.items() if s2 in pair[s]),
                               default=inf) if s in pair else inf for s in members}
                self.seeds[u] = seeds
        self._rows: dict[int, Sequence[float]] = {}

    def row(self, u: int) -> Sequence[float]:
        """The row of subset ``u`` (by region id)."""
        out = self._rows.get(u)
        if out is None:
            finite = [(r, int(c)) for r, c in self.seeds[u].items() if c != math.inf]
            out = self._rows[u] = as_row(after_move(self.wts, seeded(
                self.wts, [r for r, _ in finite], [c for _, c in finite], self.mask),
                self.mask))
        return out


def tours(wts: WTS, sets: dict[int, list[int]], mask: npt.NDArray[np.bool_] | None,
          end: Distances | None) -> Tours | None:
    """:class:`Tours` of ``sets``, or ``None`` when there are too many to enumerate."""
    members = {r for k in sets for r in sets[k]}
    if not sets or len(sets) > _MAX_TOUR_SETS or len(members) > _MAX_TOUR_MEMBERS:
        return None
    return Tours(wts, sets, mask, end)
