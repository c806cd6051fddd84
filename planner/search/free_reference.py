"""The exhaustive reference of the free split (:mod:`planner.search.free_split`): every
reachable node of the product, exact distances, and each node's shortest cycle by the same
closing rules, without bounds (``docs/search.md``)."""

from __future__ import annotations

import heapq
from fractions import Fraction

from grammar.ast import Formula
from planner.automata.network import Network
from planner.search.free_split import FreeSplitSearch
from planner.search.product import ProductBudget
from planner.search.weighted import WeightedResult, WeightedSearch
from planner.search.wts import WTS

__all__ = ["free_split_exhaustive"]


def free_split_exhaustive(
    wts: WTS, network: Network, formula: Formula, alpha: Fraction, budget: ProductBudget,
) -> tuple[WeightedResult | None, WeightedSearch]:
    """The reference of :class:`FreeSplitSearch`: explore every reachable node of the
    (not degeneralised) product, take exact distances by Dijkstra, and for every node, in
    order of distance, its shortest cycle meeting every acceptance set by a plain Dijkstra
    over (node, sets met); minimise ``(dist + α · cyc, dist, cyc, regions)``. No bound is
    used but the trivial ``α · cyc ≥ 0``."""
    s = FreeSplitSearch(wts, network, formula, Fraction(alpha), budget)
    p, q = s.p, s.q
    dist: dict[int, int] = {}
    parent: dict[int, int] = {}
    heap: list[tuple[int, int]] = [(0, v) for v in s.sources()]
    for _, v in heap:
        dist[v] = 0
    heapq.heapify(heap)
    order: list[int] = []
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        order.append(v)
        s._check()
        for w, c, _ in s.successors(v):
            if w not in dist or d + c < dist[w]:
                dist[w], parent[w] = d + c, v
                heapq.heappush(heap, (d + c, w))
    best: tuple[int, int, int, tuple[int, ...]] | None = None
    found: WeightedResult | None = None
    for a in order:
        d = dist[a]
        if best is not None and q * d > best[0]:
            break
        cyc = _plain_cycle(s, a)
        if cyc is None:
            continue
        total = q * d + p * cyc[0]
        prefix = s._path(a, parent)
        seq = tuple(s.key[x][0] for x in prefix + cyc[1])
        if best is None or (total, d, cyc[0], seq) < best:
            best = (total, d, cyc[0], seq)
            found = WeightedResult(tuple(s.key[x][0] for x in prefix),
                                   tuple(s.key[x][0] for x in cyc[1]), d, cyc[0])
    return found, s


def _plain_cycle(s: FreeSplitSearch, a: int) -> tuple[int, list[int]] | None:
    """The shortest cycle from ``a`` by the closing rule of :meth:`FreeSplitSearch.cycle`
    (back at ``a`` having met every acceptance set, or back in ``a``'s region with a region
    cycle that :meth:`~FreeSplitSearch.repeats` accepts), by a plain Dijkstra over (node,
    sets met): no bound, no recurrent sets."""
    start = (a, 0, 0)
    home = s.key[a][0]
    g: dict[tuple[int, int, int], int] = {start: 0}
    parent: dict[tuple[int, int, int], tuple[int, int, int]] = {}
    heap: list[tuple[int, int, int, int, int]] = [(0, 0, a, 0, 0)]
    closes: dict[tuple[int, int, int, int], tuple[int, int, int]] = {}
    while heap:
        d, closing, v, acc, seen = heapq.heappop(heap)
        if closing:
            path = [v]
            at = closes[(v, acc, seen, d)]
            while at != start:
                path.append(at[0])
                at = parent[at]
            path.reverse()
            if (v == a and acc == s.all_sets) or s.repeats(a, path):
                return d, path
            continue
        if d > g[(v, acc, seen)]:
            continue
        for w, c, met in s.successors(v):
            nd, acc2 = d + c, acc | met
            seen2 = seen | s._letter(s.key[w][0])
            if s.key[w][0] == home and (w, acc2, seen2, nd) not in closes:
                closes[(w, acc2, seen2, nd)] = (v, acc, seen)
                heapq.heappush(heap, (nd, 1, w, acc2, seen2))
            old = g.get((w, acc2, seen2))
            if old is None or nd < old:
                g[(w, acc2, seen2)], parent[(w, acc2, seen2)] = nd, (v, acc, seen)
                heapq.heappush(heap, (nd, 0, w, acc2, seen2))
    return None
