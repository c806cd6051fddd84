"""The weighted objective as the minimum over runs: ``prefix + α · cycle`` with a free split.

:class:`FreeSplitSearch` extends the goal-directed search of :mod:`planner.search.weighted`
(the accepting split, kept as ``split="accepting"``) to every accepting lasso of the product,
the cycle entered at any of its nodes; ``free_reference.free_split_exhaustive`` is its
reference over the whole product, and :func:`weighted_search` runs either split. The
algorithm and its proof:
``docs/search.md``, "The weighted objective with a free split".
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import numpy as np
import numpy.typing as npt

from grammar.ast import Eventually, Formula, Until, children
from grammar.facts import propositions
from grammar.normal_forms import nnf
from grammar.printers import to_ascii
from planner.automata.components_single import UntilYoungest
from planner.automata.network import NetState, Network
from planner.search.distances import as_row, seeded
from planner.search.lasso import scc_ids
from planner.search.objectives import is_propositional, keeping
from planner.search.product import ProductBudget
from planner.search.weighted import WeightedResult, WeightedSearch
from planner.search.wts import WTS

__all__ = ["FreeSplitSearch", "Split", "pending_witnesses", "weighted_search"]

Split = Literal["free", "accepting"]
"""Where a weighted lasso's cycle may start: anywhere (``"free"``, the minimum over runs) or
at a node entered by an accepting edge (``"accepting"``, the LTL planners' convention)."""


def pending_witnesses(network: Network, formula: Formula, wts: WTS,
                      mask: npt.NDArray[np.bool_] | None) -> dict[int, list[int]]:
    """For each unbounded until component of ``network`` (``φ U ψ``, ``F ψ``, anywhere in
    ``formula``) whose ``ψ`` is propositional: the regions where ``ψ`` holds (within
    ``mask``). While such a component is pending, every accepting continuation reaches one
    of them: its acceptance set is met only when it is idle or ``ψ`` holds."""
    wanted: dict[str, Formula] = {}
    todo = [nnf(formula)]
    while todo:
        g = todo.pop()
        todo.extend(children(g))
        if isinstance(g, (Eventually, Until)) and g.interval.hi is None:
            psi = g.arg if isinstance(g, Eventually) else g.right
            if is_propositional(psi):
                wanted[to_ascii(g)] = psi
    out: dict[int, list[int]] = {}
    for p, comp in enumerate(network.components):
        if isinstance(comp, UntilYoungest) and comp.name in wanted:
            out[p] = sorted(r for r in keeping(wts, [wanted[comp.name]])
                            if mask is None or mask[r])
    return out


@dataclass
class _Graph:
    """A small explicit graph for :func:`~planner.search.lasso.scc_ids`."""

    num_nodes: int
    succ: list[list[tuple[int, int, int]]]


class FreeSplitSearch(WeightedSearch):
    """The weighted objective as the minimum over runs: ``prefix + α · cycle`` over every
    accepting lasso of the product, the cycle entered at any of its nodes (``docs/search.md``,
    "The weighted objective with a free split").

    The product is not degeneralised: a node is ``(region, state)`` (level 0 throughout) and
    an edge carries the acceptance sets it meets (a bit mask). Every node is a candidate
    entry ``v``: its objective is ``dist(v) + α · cyc(v)``, ``cyc(v)`` the shortest cycle
    from ``v`` back to ``v`` whose edges meet every acceptance set (repeated, it is an
    accepting run of the generalised Büchi product). The first A* is the one of
    :class:`WeightedSearch` without the acceptance term (every node may be an entry); a
    popped node schedules its cycle search in the same heap, keyed by the lower bound
    ``q·dist(v) + p·P(r_v)``, so that cycle searches run cheapest-bound first and stop with
    the first A* once every key left is above the best objective."""

    def __post_init__(self) -> None:
        super().__post_init__()
        self._props = propositions(self.formula)
        self._letter_ids: dict[frozenset[str], int] = {}
        self._letter_of: dict[int, int] = {}
        self._witnesses = pending_witnesses(self.network, self.formula, self.wts, self.mask)
        self._idle = {p: self.network.components[p].initial() for p in self._witnesses}
        self._set_rows: dict[object, tuple[Sequence[float], Sequence[float]]] = {}
        self._gaps: dict[tuple[object, object], float] = {}
        self._state_bound: dict[tuple[int, tuple[int, ...]], float] = {}
        self.cut = False
        """Whether the last cycle search left walks out for its limit."""

    def _rows(self, key: object, ids: list[int]) -> tuple[Sequence[float], Sequence[float]]:
        """Per region: the least time to a region of ``ids`` and from one (computed once)."""
        out = self._set_rows.get(key)
        if out is None:
            to = as_row(seeded(self.wts, ids, [0] * len(ids), self.mask))
            frm = as_row(seeded(self.wts, ids, [0] * len(ids), self.mask, from_seeds=True))
            out = self._set_rows[key] = (to, frm)
        return out

    def _between(self, a: object, a_ids: list[int], b: object, b_ids: list[int]) -> float:
        """The least time from a region of set ``a`` to one of set ``b``."""
        out = self._gaps.get((a, b))
        if out is None:
            to_b = self._rows(b, b_ids)[0]
            out = self._gaps[(a, b)] = min((to_b[x] for x in a_ids), default=math.inf)
        return out

    def cycle_bound(self, v: int) -> float:
        """A lower bound (ticks) on every cycle ``c`` from ``v`` with ``c^ω`` accepted from
        ``v``'s state. ``c`` meets every recurrent set, and, for each until pending in the
        state (``φ U ψ`` or ``F ψ``, ``ψ`` propositional), a region where ``ψ`` holds: the
        run after ``v`` is ``c^ω``, and the until's acceptance set is met only when it is
        idle or ``ψ`` holds. Let ``S`` be the set a closed walk from ``r`` through sets
        ``S1..Sk`` (distinct) meets first and ``T`` the one it meets last for the first
        time: it takes at least ``time(r → S) + time(S → T) + time(T → r)`` (``T = S`` when
        ``k = 1``); the bound is the least of these over ordered pairs, and at least
        ``P(r)``."""
        region, qn, _ = self.key[v]
        parts = self.states[qn].parts
        pending = tuple(p for p in self._witnesses if parts[p] != self._idle[p])
        key = (region, pending)
        out = self._state_bound.get(key)
        if out is None:
            out = self._period_bound(region)
            if pending:
                contents = dict.fromkeys([*(tuple(sorted(r)) for r in self.recurrent),
                                          *(tuple(self._witnesses[p]) for p in pending)])
                sets: list[tuple[object, list[int]]] = [(c, list(c)) for c in contents]
                rows = [self._rows(k, ids) for k, ids in sets]
                if len(sets) == 1:
                    tour = rows[0][0][region] + rows[0][1][region]
                else:
                    tour = min(rows[i][0][region] + self._between(*sets[i], *sets[j])
                               + rows[j][1][region]
                               for i in range(len(sets)) for j in range(len(sets)) if i != j)
                out = max(out, tour)
            self._state_bound[key] = out
        return out

    def _node(self, region: int, q: NetState, level: int) -> int:
        return super()._node(region, q, 0)

    def _letter(self, region: int) -> int:
        """The bit of ``region``'s letter (its label restricted to the formula's
        propositions), numbered on first sight."""
        out = self._letter_of.get(region)
        if out is None:
            letter = self.wts.labels(region) & self._props
            k = self._letter_ids.setdefault(letter, len(self._letter_ids))
            out = self._letter_of[region] = 1 << k
        return out

    def successors(self, v: int) -> list[tuple[int, int, int]]:
        """``(node, ticks, acceptance sets met)`` out of ``v`` (computed once)."""
        known = self.succ[v]
        if known is not None:
            return known
        region, qn, _ = self.key[v]
        q = self.states[qn]
        out: list[tuple[int, int, int]] = []
        for target, duration, ticks, letter in self.moves[region]:
            for q2, sets in self.network.step(q, letter, duration):
                met = 0
                for k in sets:
                    met |= 1 << k
                out.append((self._node(target, q2, 0), ticks, met))
        self.edges += len(out)
        self.succ[v] = out
        return out

    def sources(self) -> list[int]:
        """The initial nodes (the sets met by the first letter do not count: a cycle never
        returns through the initial step)."""
        [q0] = self.network.initial()
        out: list[int] = []
        for r0 in self.wts.initial:
            for q, _sets in self.network.step(q0, self.wts.labels(r0), Fraction(0)):
                v = self._node(r0, q, 0)
                if v not in out:
                    out.append(v)
        return out

    def _f(self, g: int, v: int) -> float:
        return self.q * g + max(self.p * self.floor, self.q * self.head_bound[self.key[v][0]])

    def _period_bound(self, region: int) -> float:
        """``P(r)``: a lower bound (ticks) on every accepting cycle through ``region``."""
        out = self._periods.get(region)
        if out is None:
            out = self._periods[region] = float(self._period_row[region])
        return out

    def repeats(self, a: int, path: list[int]) -> bool:
        """Whether the region cycle of ``path`` (product nodes after ``a``, the last one in
        ``a``'s region), repeated forever from ``a``'s state, is accepted: the product of the
        network with that one cycle (nodes: a position in the cycle and a product node there)
        is explored from ``a`` and has a strongly connected component whose inner edges meet
        every acceptance set (the generalised Büchi emptiness check; exact)."""
        regions = [self.key[x][0] for x in path]
        m = len(regions)
        index: dict[tuple[int, int], int] = {(0, a): 0}
        nodes: list[tuple[int, int]] = [(0, a)]
        succ: list[list[tuple[int, int, int]]] = []
        i = 0
        while i < len(nodes):
            pos, v = nodes[i]
            want = regions[pos]
            out: list[tuple[int, int, int]] = []
            for w, _c, met in self.successors(v):
                if self.key[w][0] != want:
                    continue
                k = ((pos + 1) % m, w)
                j = index.get(k)
                if j is None:
                    j = index[k] = len(nodes)
                    nodes.append(k)
                out.append((j, 0, met))
            succ.append(out)
            i += 1
            if i % 256 == 0:
                self._check()
        comp, cyclic = scc_ids(_Graph(len(nodes), succ))
        met_in: dict[int, int] = {}
        for u, out in enumerate(succ):
            for j, _c, met in out:
                if comp[j] == comp[u]:
                    met_in[comp[u]] = met_in.get(comp[u], 0) | met
        return any(cyclic[c] and met_in.get(c, 0) == self.all_sets for c in met_in)

    def cycle(self, a: int, limit: int | None) -> tuple[int, list[int]] | None:
        """The shortest cycle from ``a`` found within ``limit`` (cost, nodes after ``a``,
        the last one in ``a``'s region): an A* over (node, acceptance sets met, recurrent
        sets met, letters seen since ``a``), bounded by the least time back home through
        every recurrent set still unmet (consistent: see :meth:`WeightedSearch.cycle`); the
        letters keep apart walks that later rounds read differently (``docs/search.md``,
        exactness (iv)). A return to ``a``
        itself having met every acceptance set closes at once (repeated, it is an accepting
        run); any other return to ``a``'s region having met every recurrent set is a
        candidate, checked cheapest first by :meth:`repeats` (the region cycle repeated from
        ``a``'s state may be accepted although the first pass does not end in ``a``: a
        task met once in the cycle, ``F b``, leaves the state after the first pass)."""
        self.cycle_searches += 1
        home = self.key[a][0]
        full, all_sets = self.full, self.all_sets
        start = (a, 0, 0, 0)
        h0 = self._cycle_h(home, 0, home)
        self.cut = False
        if h0 == math.inf:
            return None
        if limit is not None and h0 > limit:
            self.cut = True
            return None
        g: dict[tuple[int, int, int, int], int] = {start: 0}
        parent: dict[tuple[int, int, int, int], tuple[int, int, int, int]] = {}
        # (f, -cost, cost, node, sets met, recurrent met, letters seen,
        #  closing: 0 no, 1 at a, 2 check)
        heap: list[tuple[float, int, int, int, int, int, int, int]] = [
            (h0, 0, 0, a, 0, 0, 0, 0)]
        closed: set[tuple[int, int, int, int]] = set()
        tried: set[tuple[int, ...]] = set()
        closes: dict[tuple[int, int, int, int, int], tuple[int, int, int, int]] = {}
        while heap:
            f, _neg, d, v, acc, m, seen, closing = heapq.heappop(heap)
            if limit is not None and f > limit:
                self.cut = True
                break
            node = (v, acc, m, seen)
            if closing:
                path = [v]
                at = closes[(v, acc, m, seen, d)]
                while at != start:
                    path.append(at[0])
                    at = parent[at]
                path.reverse()
                if closing == 1:
                    return d, path
                regions = tuple(self.key[x][0] for x in path)
                if regions in tried:
                    continue
                tried.add(regions)
                if self.repeats(a, path):
                    return d, path
                continue
            if node in closed or d > g[node]:
                continue
            closed.add(node)
            self.popped += 1
            if self.popped % 256 == 0:
                self._check()
            for w, c, met in self.successors(v):
                nd = d + c
                if limit is not None and nd > limit:
                    self.cut = True
                    continue
                acc2 = acc | met
                rw = self.key[w][0]
                m2 = m | self._bits(rw)
                seen2 = seen | self._letter(rw)
                if rw == home and m2 == full:
                    kind = 1 if w == a and acc2 == all_sets else 2
                    ck = (w, acc2, m2, seen2, nd)
                    if ck not in closes:
                        closes[ck] = node
                        heapq.heappush(heap, (nd, -nd, nd, w, acc2, m2, seen2, kind))
                nxt = (w, acc2, m2, seen2)
                old = g.get(nxt)
                if old is None or nd < old:
                    h = self._cycle_h(rw, m2, home)
                    if h == math.inf:
                        continue
                    g[nxt], parent[nxt] = nd, node
                    heapq.heappush(heap, (nd + h, -nd, nd, w, acc2, m2, seen2, 0))
        return None

    def run(self) -> WeightedResult | None:
        """The optimal lasso with a free split, or ``None`` when there is none."""
        p, q = self.p, self.q
        g: dict[int, int] = {}
        parent: dict[int, int] = {}
        # (key, kind, -dist, node): kind 0 expands a node, kind 1 searches its cycle
        heap: list[tuple[float, int, int, int]] = []
        for v in self.sources():
            g[v] = 0
            f0 = self._f(0, v)
            if f0 != math.inf:
                heapq.heappush(heap, (f0, 0, 0, v))
        closed: set[int] = set()
        tried: dict[int, int] = {}  # cycle limits a node's search failed within
        best: tuple[int, int, int, tuple[int, ...]] | None = None  # scaled total, dist, cyc
        found: WeightedResult | None = None
        while heap:
            f, kind, neg, v = heapq.heappop(heap)
            if best is not None and f > best[0]:
                break
            d = -neg
            if kind == 1:
                if best is not None and q * d > best[0]:
                    continue
                if p == 0:
                    limit = None
                elif best is not None:
                    limit = (best[0] - q * d) // p
                else:  # deepening: no longer than the next key allows, at least twice the last
                    nxt = heap[0][0] if heap else math.inf
                    limit = None if nxt == math.inf else max(
                        int((nxt - q * d) // p), 2 * tried.get(v, 0) + 1)
                cyc = self.cycle(v, limit)
                if cyc is None:
                    if best is None and limit is not None and self.cut:
                        # every cycle from v is longer than limit: back with that bound
                        tried[v] = limit
                        heapq.heappush(heap, (q * d + p * (limit + 1), 1, neg, v))
                    continue
                total = q * d + p * cyc[0]
                if best is None or (total, d, cyc[0]) <= best[:3]:
                    prefix = self._path(v, parent)
                    seq = tuple(self.key[x][0] for x in prefix + cyc[1])
                    if best is None or (total, d, cyc[0], seq) < best:
                        best = (total, d, cyc[0], seq)
                        found = WeightedResult(
                            tuple(self.key[x][0] for x in prefix),
                            tuple(self.key[x][0] for x in cyc[1]), d, cyc[0])
                continue
            if v in closed or d > g[v]:
                continue
            closed.add(v)
            self.popped += 1
            if self.popped % 256 == 0:
                self._check()
            bound = q * d + p * self.cycle_bound(v)
            if bound != math.inf and (best is None or bound <= best[0]):
                heapq.heappush(heap, (bound, 1, neg, v))
            for w, c, _met in self.successors(v):
                nd = d + c
                old = g.get(w)
                if old is None or nd < old:
                    fw = self._f(nd, w)
                    if fw != math.inf:
                        g[w], parent[w] = nd, v
                        heapq.heappush(heap, (fw, 0, -nd, w))
        return found


def weighted_search(
    wts: WTS, network: Network, formula: Formula, alpha: Fraction, budget: ProductBudget,
    split: Split = "free",
) -> tuple[WeightedResult | None, WeightedSearch]:
    """Run the goal-directed weighted search; the result and the search (its statistics).

    ``split="free"`` (the minimum over runs, :class:`FreeSplitSearch`) or ``"accepting"``
    (the cycle starts at a node entered by an accepting edge, :class:`WeightedSearch`: the
    convention of the LTL planners P_MAS_TG and LOMAP)."""
    kind = FreeSplitSearch if split == "free" else WeightedSearch
    search = kind(wts, network, formula, Fraction(alpha), budget)
    return search.run(), search
