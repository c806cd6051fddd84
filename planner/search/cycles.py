"""The continuation after completion: the cycle of least period, then the nearest one.

After the task is discharged only the invariants remain, and every step is
accepting (:mod:`planner.search.goal`). A *cycle* from a node ``a`` is a path back to
a node ``w`` of the same region whose network state covers ``a``'s
(:meth:`~planner.automata.network.Network._covers`): repeating the region cycle from
``a`` then goes on forever (``w`` can do all that ``a`` did, and so on), so the
run ``link · cycle^ω`` is accepted; the exact evaluator certifies it anyway. The
exhaustive reference (:func:`planner.search.lasso.best_completion_lasso`) uses the
same notion.

Both searches here prune by dominance (a node reached strictly earlier, in the
same region, whose state covers the other's) and the cycle search is an A*
back to the head's region through the recurrent sets it has not met yet, over
(node, sets met): a node prunes another only when both have met the same sets.
Without pruning, non-round durations make every age a new state and the number
of states explodes (design note in ``docs/search.md``).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Mapping

from planner.automata.network import NetState, Network
from planner.search.lasso import _lex_path
from planner.search.product import ProductGraph

__all__ = ["Continuation"]

Found = tuple[int, int, list[int], list[int]]
"""(period, link cost, link nodes from the start, cycle nodes from the head)."""


class Continuation:
    """Best continuations in a lazily explored graph after completion."""

    def __init__(
        self,
        post: ProductGraph,
        expand: Callable[[int], list[int]],
        network: Network,
        group: Callable[[int], tuple[object, ...]],
        to_region: Callable[[int], Mapping[int, int]],
        cycle_lb: int,
        check_time: Callable[[], None],
        from_region: Callable[[int], Mapping[int, int]],
        recurrent: list[frozenset[int]],
        floor: int = 0,
        detour: Callable[[int, int], Mapping[int, int]] | None = None,
    ) -> None:
        self.post, self.expand, self.network = post, expand, network
        self.group, self.to_region, self.cycle_lb = group, to_region, cycle_lb
        self.floor = max(cycle_lb, floor)
        """A lower bound on every period, wherever the cycle is (e.g. the recurrent sets'
        tour, :func:`planner.search.bounds.recurrent_tour`)."""
        self.check_time = check_time
        self.from_region, self.recurrent = from_region, recurrent
        self.detour = detour
        """``detour(i, home)[r]``: the least time from ``r`` to ``home`` through a member of
        recurrent set ``i`` (one multi-source Dijkstra per set and home)."""
        self._lb: dict[int, float] = {}
        self._h: dict[tuple[int, int, int], int | None] = {}
        self._region_bits: dict[int, int] = {}
        self.expanded = 0

    def period_bound(self, home: int) -> float:
        """A lower bound on the period of any cycle through region ``home``: at least the
        WTS's least cycle, and a closed walk through ``home`` meeting every recurrent set
        (:func:`planner.search.objectives.recurrent_regions`); ``inf`` if none exists."""
        out = self._lb.get(home)
        if out is None:
            out = float(self.cycle_lb)
            to, frm = self.to_region(home), self.from_region(home)
            sets = [[r for r in regions if r in to and r in frm] for regions in self.recurrent]
            if any(not s for s in sets):
                out = float("inf")
            elif sets:
                out = max(out, *(min(frm[r] + to[r] for r in s) for s in sets))
                if 1 < len(sets) <= 3 and math.prod(len(s) for s in sets) <= 4096:
                    out = max(out, self._tour(home, sets))
            self._lb[home] = out
        return out

    def _tour(self, home: int, sets: list[list[int]]) -> float:
        """The shortest closed walk from ``home`` meeting every set, in some order."""
        best = float("inf")
        for order in itertools.permutations(sets):
            for picks in itertools.product(*order):
                t, at = 0, home
                for r in picks:
                    t += self.from_region(at)[r]
                    at = r
                best = min(best, t + self.to_region(home)[at])
        return best

    def _covers(self, w: int, a: int) -> bool:
        qw, qa = self.post.key[w][1], self.post.key[a][1]
        return qw == qa or self.network._covers(qw.parts, qa.parts)

    def _tick(self) -> None:
        self.expanded += 1
        if self.expanded % 64 == 0:
            self.check_time()

    def best(self, s: int, prune: bool = True) -> Found | None:
        """From ``s``: the least period, then the least link (see the module doc).

        Heads are taken by increasing link. While no cycle is known and the task has
        recurrent sets, only heads whose period bound is at most :attr:`floor` are
        searched, and only for a cycle of period :attr:`floor`: the first such cycle has
        the least period there is, and the least link among those. The other heads wait;
        if no head reaches the floor, they are searched in their order once the link
        search is over (the same heads, bounds and limits as searching them at once).

        ``prune=False`` keeps every node of the link search (no dominance there)."""
        post = self.post
        dist: dict[int, int] = {s: 0}
        pred: dict[int, list[int]] = {s: []}
        heap: list[tuple[int, int, int]] = [(0, post.region(s), s)]
        settled: set[int] = set()
        kept: dict[tuple[object, ...], list[int]] = {}
        best: tuple[int, int] | None = None
        out: Found | None = None
        optimistic = bool(self.recurrent)
        waiting: list[tuple[int, int]] = []
        while heap:
            d, _r, a = heapq.heappop(heap)
            if a in settled or d > dist[a]:
                continue
            if best is not None and best[0] <= self.floor and d >= best[1]:
                break
            members = kept.setdefault(self.group(a), [])
            if prune and any(dist[u] < d and self._covers(u, a) for u in members):
                continue  # a node reached earlier does all this one does
            members.append(a)
            settled.add(a)
            self._tick()
            self.expand(a)
            for w, c, _ in post.succ[a]:
                nd = d + c
                old = dist.get(w)
                if old is None or nd < old:
                    dist[w], pred[w] = nd, [a]
                    heapq.heappush(heap, (nd, post.region(w), w))
                elif nd == old and a not in pred[w]:
                    pred[w].append(a)
            bound = self.period_bound(post.region(a))
            if best is not None and bound >= best[0]:
                continue  # no cycle from here is shorter (and the link is no shorter)
            if bound == float("inf"):
                continue
            if optimistic and best is None:
                if bound > self.floor or (found := self.cycle(a, self.floor)) is None:
                    waiting.append((d, a))
                    continue
            else:
                found = self.cycle(a, None if best is None else best[0])
            if found is not None and (best is None or (found[0], d) < best):
                best, out = (found[0], d), self._found(s, a, d, found, dist, pred)
        if best is None:
            for d, a in waiting:
                if best is not None and self.period_bound(post.region(a)) >= best[0]:
                    continue
                found = self.cycle(a, None if best is None else best[0])
                if found is not None and (best is None or (found[0], d) < best):
                    best, out = (found[0], d), self._found(s, a, d, found, dist, pred)
        return out

    def _found(self, s: int, a: int, d: int, cycle: tuple[int, list[int]],
               dist: dict[int, int], pred: dict[int, list[int]]) -> Found:
        """The continuation through head ``a`` (link ``d`` from ``s``) and its cycle."""
        link = [s] if a == s else _lex_path(self.post, dist.get, pred, [s], pred[a], a, d)
        return (cycle[0], d, link, cycle[1])

    def _maximal(self, states: list[NetState]) -> list[NetState]:
        covers = self.network._covers
        uniq = list(dict.fromkeys(states))
        return [x for i, x in enumerate(uniq)
                if not any(j != i and covers(y.parts, x.parts) for j, y in enumerate(uniq))]

    def _repeats(self, regions: list[int], q: NetState) -> bool:
        """Whether the region cycle ``regions`` (from the home region back to it), read once
        more from state ``q``, can end in a state covering ``q``: then it repeats forever
        from there."""
        states = [q]
        for r, r2 in itertools.pairwise(regions):
            d = self.post.wts.duration(r, r2)
            letter = self.post.wts.labels(r2)
            step = self.network.step
            states = self._maximal([q2 for x in states for q2, _ in step(x, letter, d)])
            if not states:
                return False
        return any(x == q or self.network._covers(x.parts, q.parts) for x in states)

    def _bits(self, region: int) -> int:
        """The recurrent sets ``region`` meets, as a bit mask."""
        out = self._region_bits.get(region)
        if out is None:
            out = sum(1 << i for i, s in enumerate(self.recurrent) if region in s)
            self._region_bits[region] = out
        return out

    def _to_home(self, region: int, mask: int, home: int) -> int | None:
        """A lower bound on the time from ``region`` back to ``home`` through every recurrent
        set not in ``mask`` (the least detour through the nearest member of each, taken
        one at a time); ``None`` if some set cannot be met on the way."""
        key = (region, mask, home)
        if key in self._h:
            return self._h[key]
        to_home = self.to_region(home)
        out = to_home.get(region)
        for i, regions in enumerate(self.recurrent):
            if out is None or mask >> i & 1:
                continue
            if self.detour is not None:
                via_i = self.detour(i, home).get(region)
                out = None if via_i is None else max(out, via_i)
                continue
            if len(regions) > 64:
                continue
            via = [self.to_region(r)[region] + to_home[r] for r in regions
                   if r in to_home and region in self.to_region(r)]
            out = max(out, min(via)) if via else None
        self._h[key] = out
        return out

    def cycle(self, a: int, limit: int | None) -> tuple[int, list[int]] | None:
        """The cheapest cycle from ``a`` found within ``limit``: a path back to ``a``'s
        region ending in a node ``w`` that covers ``a``, or from which the same region
        cycle, read once more, ends covering ``w`` (then the run repeats it forever from
        ``w``). Only paths that meet every recurrent set close (a cycle repeated forever
        must). An A* over (node, recurrent sets met since ``a``), bounded by the least
        time back home through the sets still unmet; a path is pruned when one reached
        earlier with the same sets met covers it. Keeping the sets met apart is what
        lets the "read once more" closing survive the pruning: a node reached early,
        before the cycle has met anything, no longer hides the same region on the way
        back. Closing candidates are checked cheapest first."""
        post = self.post
        home = post.region(a)
        full = (1 << len(self.recurrent)) - 1
        m0 = self._bits(home)
        h0 = self._to_home(home, m0, home)
        if h0 is None:
            return None
        start = (a, m0)
        g: dict[tuple[int, int], int] = {start: 0}
        parent: dict[tuple[int, int], tuple[int, int]] = {}
        # (f, cost, region, node, mask, closing predecessor's node or -1, its mask)
        heap: list[tuple[int, int, int, int, int, int, int]] = [(h0, 0, home, a, m0, -1, 0)]
        kept: dict[tuple[object, ...], list[tuple[int, int]]] = {}
        closed: set[tuple[int, int]] = set()
        while heap:
            f, d, _r, v, m, via, via_m = heapq.heappop(heap)
            if limit is not None and f > limit:
                break
            if via >= 0:  # a closing candidate: v reached from via, back home
                path = [v, via]
                at = (via, via_m)
                while at != start:
                    at = parent[at]
                    path.append(at[0])
                path.reverse()
                qa, qv = post.key[a][1], post.key[v][1]
                if (qv == qa or self.network._covers(qv.parts, qa.parts)
                        or self._repeats([post.region(x) for x in path], qv)):
                    return d, path
                continue
            node = (v, m)
            if node in closed or d > g[node]:
                continue
            members = kept.setdefault((*self.group(v), m), [])
            if node != start and any(g[u] < d and self._covers(u[0], v) for u in members):
                continue
            members.append(node)
            closed.add(node)
            self._tick()
            self.expand(v)
            for w, c, _ in post.succ[v]:
                nd = d + c
                if limit is not None and nd > limit:
                    continue
                rw = post.region(w)
                m2 = m | self._bits(rw)
                if rw == home and m2 == full:
                    heapq.heappush(heap, (nd, nd, rw, w, m2, v, m))
                    if w == a:
                        continue
                hw = self._to_home(rw, m2, home)
                if hw is None:
                    continue
                nxt = (w, m2)
                old = g.get(nxt)
                if old is None or nd < old:
                    g[nxt], parent[nxt] = nd, node
                    heapq.heappush(heap, (nd + hw, nd, rw, w, m2, -1, 0))
        return None
