"""The goal-directed search for the weighted objective ``prefix + α · cycle`` with the
*accepting split* (``PlanOptions(split="accepting")``): the cycle starts at a product node
entered by an accepting edge, the convention of P_MAS_TG and LOMAP. The default, the minimum
over runs with the split free, is :mod:`planner.search.free_split`, built on this search.

The reference (:func:`planner.search.lasso.best_alpha_lasso` over the whole explored
product) takes every accepting product node ``a`` on a cycle (a *head*), its distance
``dist(a)`` from the start and its shortest cycle ``cyc(a)`` back to itself, and minimises
``dist(a) + α · cyc(a)``, then ``dist(a)``. This search finds the same minimum without
building the product:

1. an A* from the start over the product nodes ``(region, state, level)``, in order of a
   lower bound ``f`` on the objective of every head reached through a node (below);
   every head popped gets its shortest cycle, by a second A* back to it; the search stops
   when the least ``f`` left is above the best objective found;
2. the bounds are consistent, so a node is popped at its exact distance, and every head
   whose objective is at most the optimum is popped before the search stops (proof in
   ``docs/search.md``).

**The bounds.** Times are ticks; with ``α = p / q`` every objective is scaled by ``q`` so
that all arithmetic is on integers. ``P(x)`` is a lower bound on any accepting cycle
through region ``x``: the least cycle of the WTS, the recurrent sets' tour
(:func:`planner.search.bounds.recurrent_tour`), and, for each recurrent set ``S``,
``time(x -> S) + time(S -> x)``. ``H(r) = min over x of time(r -> x) + ⌊α P(x)⌋`` (one
seeded C Dijkstra). A node that is not accepting must still meet the acceptance sets its
level has not met: for a set that belongs to an unbounded ``F ψ`` / ``φ U ψ`` conjunct of
a top-level ``G`` (triggered at every step, so met exactly by the steps where ``ψ``
holds), no earlier than the next move into a ``ψ`` region. ``f = q·g + max(q·h_acc +
p·L, q·H(r))``, with ``L`` the global least cycle. The cycle search's bound is the time
back to the head's region, through a ``ψ`` region for each set its level still misses.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from grammar.ast import Formula
from planner.automata.network import NetState, Network
from planner.errors import BudgetExceededError
from planner.search.bounds import Tours, recurrent_tour, tours
from planner.search.distances import Distances, after_move, as_row, keep_mask, least_cycle, seeded
from planner.search.objectives import (
    holds_on,
    implied_recurrent_regions,
    keeping_regions,
    triggered_sets,
)
from planner.search.product import Moves, ProductBudget
from planner.search.wts import WTS

__all__ = ["WeightedResult", "WeightedSearch"]

Key = tuple[int, int, int]
"""(region, network state number, level)."""


@dataclass(frozen=True, slots=True)
class WeightedResult:
    """The optimal lasso as regions, with its costs (ticks)."""

    prefix: tuple[int, ...]
    cycle: tuple[int, ...]
    prefix_ticks: int
    cycle_ticks: int


@dataclass
class WeightedSearch:
    """The state of one weighted search; :func:`weighted_search` runs it."""

    wts: WTS
    network: Network
    formula: Formula
    alpha: Fraction
    budget: ProductBudget
    started: float = field(default_factory=time.monotonic)
    key: list[Key] = field(default_factory=list)
    states: list[NetState] = field(default_factory=list)
    index: dict[Key, int] = field(default_factory=dict)
    succ: list[list[tuple[int, int, int]] | None] = field(default_factory=list)
    edges: int = 0
    popped: int = 0
    cycle_searches: int = 0

    def __post_init__(self) -> None:
        wts, net = self.wts, self.network
        self.all_sets = (1 << net.num_acceptance_sets) - 1
        self.p, self.q = self.alpha.numerator, self.alpha.denominator
        keep = keeping_regions(self.formula, wts)
        self.mask = keep_mask(wts, keep)
        self.moves = Moves(wts, None)
        self._numbers: dict[int, int] = {}
        self._by_value: dict[NetState, int] = {}
        self._alive: list[NetState] = []
        recurrent = [s & keep for s in implied_recurrent_regions(self.formula, wts)]
        self.recurrent = list(dict.fromkeys(recurrent))
        self.full = (1 << len(self.recurrent)) - 1
        self._region_bits: dict[int, int] = {}
        self.floor = max(least_cycle(wts, self.mask), recurrent_tour(wts, recurrent, keep))
        n = wts.num_regions
        period = np.full(n + 1, float(self.floor))
        if self.mask is not None:
            period[~self.mask] = math.inf
        for s in recurrent:
            ids = sorted(s)
            to = seeded(wts, ids, [0] * len(ids), self.mask)
            frm = seeded(wts, ids, [0] * len(ids), self.mask, from_seeds=True)
            period = np.maximum(period, (to + frm).astype(np.float64))
        self._period_row = period
        self._periods: dict[int, float] = {}
        finite = np.flatnonzero(np.isfinite(period))
        finite = finite[finite > 0]
        costs = [self.p * int(v) // self.q for v in period[finite].tolist()]
        self.head_bound = as_row(seeded(wts, finite.tolist(), costs, self.mask))
        """``H(r)``: ticks, a lower bound on ``(dist(a) - g) + α cyc(a)`` for heads ahead."""
        self.psi_regions: dict[int, list[int]] = {}
        self._to_psi: dict[int, Sequence[float]] = {}
        for k, psi in triggered_sets(net, self.formula).items():
            good = np.fromiter((holds_on(psi, letter) for letter in wts.workspace.letters),
                               dtype=bool, count=len(wts.workspace.letters))
            where = good[wts.workspace.letter_of]
            where[0] = False
            if self.mask is not None:
                where &= self.mask
            ids = np.flatnonzero(where).tolist()
            self.psi_regions[k] = ids
        self.recognised = sum(1 << k for k in self.psi_regions)
        self._home: dict[int, Distances] = {}
        self._detour: dict[tuple[int, int], Sequence[float]] = {}
        self._tours: dict[int, Tours | None] = {}
        self.acc_tours = tours(wts, self.psi_regions, self.mask, None)

    # ------------------------------------------------------------ budget
    def _check(self) -> None:
        if len(self.key) >= self.budget.max_nodes:
            raise BudgetExceededError(
                f"the product search stored {self.budget.max_nodes} states without finishing",
                budget="max_states", limit=self.budget.max_nodes)
        if time.monotonic() - self.started > self.budget.max_seconds:
            raise BudgetExceededError(
                f"the product search took more than {self.budget.max_seconds:g} s "
                f"({len(self.key)} states stored)",
                budget="max_seconds", limit=self.budget.max_seconds)

    # ------------------------------------------------------------ the product, lazily
    def _node(self, region: int, q: NetState, level: int) -> int:
        qn = self._numbers.get(id(q))
        if qn is None:  # states are numbered by value; the object is kept alive (its id)
            qn = self._by_value.get(q)
            if qn is None:
                qn = self._by_value[q] = len(self.states)
                self.states.append(q)
            self._numbers[id(q)] = qn
            self._alive.append(q)
        k = (region, qn, level)
        v = self.index.get(k)
        if v is None:
            if len(self.key) >= self.budget.max_nodes or len(self.key) % 512 == 0:
                self._check()
            v = self.index[k] = len(self.key)
            self.key.append(k)
            self.succ.append(None)
        return v

    def _level_after(self, level: int, sets: frozenset[int]) -> tuple[int, bool]:
        base = 0 if level == self.all_sets else level
        for k in sets:
            base |= 1 << k
        return base, base == self.all_sets

    def successors(self, v: int) -> list[tuple[int, int, int]]:
        """``(node, ticks, accepting)`` out of ``v`` (computed once; ``accepting`` a bool)."""
        out = self.succ[v]
        if out is None:
            region, qn, level = self.key[v]
            q = self.states[qn]
            out = []
            for target, duration, ticks, letter in self.moves[region]:
                for q2, sets in self.network.step(q, letter, duration):
                    lv, acc = self._level_after(level, sets)
                    out.append((self._node(target, q2, lv), ticks, acc))
            self.edges += len(out)
            self.succ[v] = out
        return out

    def sources(self) -> list[int]:
        """The initial nodes."""
        [q0] = self.network.initial()
        out: list[int] = []
        for r0 in self.wts.initial:
            for q, sets in self.network.step(q0, self.wts.labels(r0), Fraction(0)):
                lv, _ = self._level_after(0, sets)
                v = self._node(r0, q, lv)
                if v not in out:
                    out.append(v)
        return out

    # ------------------------------------------------------------ bounds
    def _unmet(self, level: int) -> int:
        return self.all_sets if level == self.all_sets else self.all_sets & ~level

    def _acc_bound(self, region: int, level: int) -> float:
        """Least ticks until a step meets every set ``level`` still misses."""
        unmet = self._unmet(level) & self.recognised
        if not unmet:
            return 0.0
        if self.acc_tours is not None:
            return self.acc_tours.row(unmet)[region]
        worst = 0.0
        for k in self.psi_regions:
            if unmet >> k & 1:
                v = self.to_psi(k)[region]
                if v > worst:
                    worst = v
        return worst

    def _f(self, g: int, v: int) -> float:
        region, _qn, level = self.key[v]
        h_reg = self.head_bound[region]
        acc = 0.0 if level == self.all_sets else self._acc_bound(region, level)
        return self.q * g + max(self.q * acc + self.p * self.floor, self.q * h_reg)

    def to_psi(self, k: int) -> Sequence[float]:
        """Least ticks from each region to a later step in a region of set ``k``."""
        out = self._to_psi.get(k)
        if out is None:
            ids = self.psi_regions[k]
            out = self._to_psi[k] = as_row(after_move(
                self.wts, seeded(self.wts, ids, [0] * len(ids), self.mask), self.mask))
        return out

    def _to_home(self, home: int) -> Distances:
        out = self._home.get(home)
        if out is None:  # a Dijkstra per new home region (and its tours): check the budget
            self._check()
            out = self._home[home] = Distances(seeded(self.wts, [home], [0], self.mask))
        return out

    def _detour_row(self, i: int, home: int) -> Sequence[float]:
        """Per region: the least time to ``home`` through a later step into recurrent set
        ``i`` (one seeded Dijkstra)."""
        out = self._detour.get((i, home))
        if out is None:
            to_home = self._to_home(home)
            seeds = [(r, to_home[r]) for r in sorted(self.recurrent[i]) if r in to_home]
            out = self._detour[(i, home)] = as_row(after_move(self.wts, seeded(
                self.wts, [r for r, _ in seeds], [c for _, c in seeds], self.mask), self.mask))
        return out

    def _bits(self, region: int) -> int:
        out = self._region_bits.get(region)
        if out is None:
            out = self._region_bits[region] = sum(
                1 << i for i, s in enumerate(self.recurrent) if region in s)
        return out

    def _cycle_h(self, region: int, mask: int, home: int) -> float:
        """Least ticks from ``region`` back home through every recurrent set not in
        ``mask``: the best order when :func:`~planner.search.bounds.tours` can enumerate the
        sets, else the farthest single detour."""
        h = self._to_home(home).get(region)
        if h is None:
            return math.inf
        best = float(h)
        unmet = self.full & ~mask
        if not unmet:
            return best
        if home not in self._tours:
            self._tours[home] = tours(self.wts, dict(enumerate(sorted(s) for s in
                                                           self.recurrent)),
                                      self.mask, self._to_home(home))
        found = self._tours[home]
        if found is not None:
            return max(best, found.row(unmet)[region])
        for i in range(len(self.recurrent)):
            if unmet >> i & 1:
                d = self._detour_row(i, home)[region]
                if d > best:
                    best = d
        return best

    # ------------------------------------------------------------ the cycle of a head
    def cycle(self, a: int, limit: int | None) -> tuple[int, list[int]] | None:
        """The shortest cycle from head ``a`` back to it (cost, nodes after ``a`` ending with
        ``a``), if one costs at most ``limit``: an A* over (node, recurrent sets met since
        ``a``) with a consistent bound; only a return that has met every set closes (every
        cycle through a head is accepting, so it meets them all: ``docs/search.md``)."""
        self.cycle_searches += 1
        home = self.key[a][0]
        full = self.full
        start = (a, 0)
        g: dict[tuple[int, int], int] = {start: 0}
        parent: dict[tuple[int, int], tuple[int, int]] = {}
        heap: list[tuple[float, int, int, int, int]] = [
            (self._cycle_h(home, 0, home), 0, 0, a, 0)]
        closed: set[tuple[int, int]] = set()
        best: tuple[int, tuple[int, int]] | None = None  # (cost, predecessor of a)
        while heap:
            f, _neg, d, v, m = heapq.heappop(heap)
            if best is not None and f >= best[0]:
                break
            if limit is not None and f > limit:
                break
            node = (v, m)
            if node in closed or d > g[node]:
                continue
            closed.add(node)
            self.popped += 1
            if self.popped % 256 == 0:
                self._check()
            for w, c, _acc in self.successors(v):
                nd = d + c
                if limit is not None and nd > limit:
                    continue
                m2 = m | self._bits(self.key[w][0])
                if w == a:
                    if m2 == full and (best is None or nd < best[0]):
                        best = (nd, node)
                    continue
                nxt = (w, m2)
                old = g.get(nxt)
                if old is None or nd < old:
                    h = self._cycle_h(self.key[w][0], m2, home)
                    if h == math.inf:
                        continue
                    g[nxt], parent[nxt] = nd, node
                    heapq.heappush(heap, (nd + h, -nd, nd, w, m2))
        if best is None:
            return None
        path = [a]
        at = best[1]
        while at != start:
            path.append(at[0])
            at = parent[at]
        path.reverse()
        return best[0], path

    # ------------------------------------------------------------ the search
    def run(self) -> WeightedResult | None:
        """The optimal lasso (see the module doc), or ``None`` when there is none."""
        p, q = self.p, self.q
        g: dict[int, int] = {}
        parent: dict[int, int] = {}
        heap: list[tuple[float, int, int]] = []
        for v in self.sources():
            g[v] = 0
            f0 = self._f(0, v)
            if f0 != math.inf:
                heapq.heappush(heap, (f0, 0, v))
        closed: set[int] = set()
        best: tuple[int, int, int, tuple[int, ...]] | None = None  # scaled total, dist, cyc
        found: WeightedResult | None = None
        while heap:
            f, neg, v = heapq.heappop(heap)
            if best is not None and f > best[0]:
                break
            d = -neg
            if v in closed or d > g[v]:
                continue
            closed.add(v)
            self.popped += 1
            if self.popped % 256 == 0:
                self._check()
            region, _qn, level = self.key[v]
            if best is not None and f >= best[0] and level != self.all_sets and (
                    d + self._acc_bound(region, level) >= best[1]):
                continue  # every head through v costs at least as much, with no less prefix
            if level == self.all_sets and (best is None or q * d + p * self.floor <= best[0]):
                limit = None if best is None or p == 0 else (best[0] - q * d) // p
                cyc = self.cycle(v, limit)
                if cyc is not None:
                    total = q * d + p * cyc[0]
                    if best is None or (total, d, cyc[0]) <= best[:3]:
                        prefix = self._path(v, parent)
                        seq = tuple(self.key[x][0] for x in prefix + cyc[1])
                        if best is None or (total, d, cyc[0], seq) < best:
                            best = (total, d, cyc[0], seq)
                            found = WeightedResult(
                                tuple(self.key[x][0] for x in prefix),
                                tuple(self.key[x][0] for x in cyc[1]), d, cyc[0])
            for w, c, _acc in self.successors(v):
                nd = d + c
                old = g.get(w)
                if old is None or nd < old:
                    fw = self._f(nd, w)
                    if fw != math.inf:  # no head can be reached from there
                        g[w], parent[w] = nd, v
                        heapq.heappush(heap, (fw, -nd, w))
        return found

    def _path(self, v: int, parent: dict[int, int]) -> list[int]:
        out = [v]
        while out[-1] in parent:
            out.append(parent[out[-1]])
        out.reverse()
        return out
