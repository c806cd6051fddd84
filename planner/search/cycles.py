"""The continuation after completion: the cycle of least period, then the nearest one.

After the task is discharged only the invariants remain, and every step is
accepting (:mod:`planner.search.goal`). A *cycle* from a node ``a`` is a path back to
a node ``w`` of the same region whose network state covers ``a``'s
(:meth:`~planner.automata.translate.Network._covers`): repeating the region cycle from
``a`` then goes on forever (``w`` can do all that ``a`` did, and so on), so the
run ``link · cycle^ω`` is accepted; the exact evaluator certifies it anyway. The
exhaustive reference (:func:`planner.search.lasso.best_completion_lasso`) uses the
same notion.

Both searches here prune by dominance (a node reached strictly earlier, in the
same region, whose state covers the other's) and the cycle search is an A*
towards the head's region. Without it, non-round durations make every age a new
state and the number of states explodes (design note in ``docs/search.md``).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable

from planner.automata.translate import NetState, Network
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
        to_region: Callable[[int], dict[int, int]],
        cycle_lb: int,
        check_time: Callable[[], None],
        from_region: Callable[[int], dict[int, int]],
        recurrent: list[frozenset[int]],
    ) -> None:
        self.post, self.expand, self.network = post, expand, network
        self.group, self.to_region, self.cycle_lb = group, to_region, cycle_lb
        self.check_time = check_time
        self.from_region, self.recurrent = from_region, recurrent
        self._lb: dict[int, float] = {}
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

        ``prune=False`` keeps every node of the link search (no dominance there)."""
        post = self.post
        dist: dict[int, int] = {s: 0}
        pred: dict[int, list[int]] = {s: []}
        heap: list[tuple[int, int, int]] = [(0, post.region(s), s)]
        settled: set[int] = set()
        kept: dict[tuple[object, ...], list[int]] = {}
        best: tuple[int, int] | None = None
        out: Found | None = None
        while heap:
            d, _r, a = heapq.heappop(heap)
            if a in settled or d > dist[a]:
                continue
            if best is not None and best[0] <= self.cycle_lb and d >= best[1]:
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
            found = self.cycle(a, None if best is None else best[0])
            if found is None:
                continue
            cost, cycle = found
            if best is not None and (cost, d) >= best:
                continue
            link = [s] if a == s else _lex_path(post, dist.get, pred, [s], pred[a], a, d)
            best = (cost, d)
            out = (cost, d, link, cycle)
        return out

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

    def cycle(self, a: int, limit: int | None) -> tuple[int, list[int]] | None:
        """The cheapest cycle from ``a`` found within ``limit``: a path back to ``a``'s
        region ending in a node ``w`` that covers ``a``, or from which the same region
        cycle, read once more, ends covering ``w`` (then the run repeats it forever from
        ``w``). An A* with the WTS distance to ``a``'s region as its bound, pruning nodes
        that a node reached earlier covers; closing candidates are checked cheapest first."""
        post = self.post
        home = post.region(a)
        h = self.to_region(home)
        g: dict[int, int] = {a: 0}
        parent: dict[int, int] = {}
        # (f, cost, region, node, closing predecessor or -1)
        heap: list[tuple[int, int, int, int, int]] = [(h.get(home, 0), 0, home, a, -1)]
        kept: dict[tuple[object, ...], list[int]] = {}
        closed: set[int] = set()
        while heap:
            f, d, _r, v, via = heapq.heappop(heap)
            if limit is not None and f > limit:
                break
            if via >= 0:  # a closing candidate: v reached from via, back home
                path = [v, via]
                while path[-1] != a:
                    path.append(parent[path[-1]])
                path.reverse()
                qa, qv = post.key[a][1], post.key[v][1]
                if (qv == qa or self.network._covers(qv.parts, qa.parts)
                        or self._repeats([post.region(x) for x in path], qv)):
                    return d, path
                continue
            if v in closed or d > g[v]:
                continue
            members = kept.setdefault(self.group(v), [])
            if v != a and any(g[u] < d and self._covers(u, v) for u in members):
                continue
            members.append(v)
            closed.add(v)
            self._tick()
            self.expand(v)
            for w, c, _ in post.succ[v]:
                nd = d + c
                if limit is not None and nd > limit:
                    continue
                rw = post.region(w)
                if rw == home:
                    heapq.heappush(heap, (nd, nd, rw, w, v))
                    if w == a:
                        continue
                hw = h.get(rw)
                if hw is None:
                    continue
                old = g.get(w)
                if old is None or nd < old:
                    g[w], parent[w] = nd, v
                    heapq.heappush(heap, (nd + hw, nd, rw, w, -1))
        return None
