"""The goal-directed search for the completion objective.

The product of the WTS and the component network is searched best-first on
time (A*), with the admissible bounds of :mod:`planner.search.bounds` as heuristic,
and stops at the earliest *complete* node (:mod:`planner.search.objectives`) from
which an accepting continuation exists; then the continuation is chosen (the
accepting cycle of least period, then the nearest), as in the exhaustive
search of :func:`planner.search.lasso.best_completion_lasso`, which is kept as the
reference and gives the same objective.

A node is ``(region, network state)``: the level of the degeneralised
acceptance is left out before completion, because the task's acceptance sets
(its unbounded eventualities, all outside the invariants in the deadline shape)
are all met on every step once the task is discharged, so the acceptance of a
continuation does not depend on what the prefix met.

**Dominance.** A node ``v`` is not expanded when a node ``u`` of the same region
was reached strictly earlier and ``u``'s network state *covers* ``v``'s (the
network's simulation, :meth:`~planner.automata.network.Network._covers`: every timed
continuation accepted from ``v`` is accepted from ``u``, and discharge is
monotone in it). Following from ``u`` the region path that ``v`` would follow
reaches, earlier by the same amount, a node at least as complete and as live, so
no run through ``v`` completes at the optimal time: pruning ``v`` changes
neither the completion time nor the set of optimal complete nodes (proof in
``docs/search.md``). This is what makes the cost independent of how round the
durations are: ages that differ only because paths took different times are
compared instead of enumerated.

Ties are broken as in the exhaustive search: among optimal lassos the prefix's
region sequence is the smallest step by step.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

from planner.automata.components_groups import FLattice
from planner.automata.network import NetState, Network
from planner.errors import BudgetExceededError
from planner.search.bounds import Bounds, recurrent_tour
from planner.search.cycles import Continuation, Found
from planner.search.distances import Distances, keep_mask, least_cycle, seeded
from planner.search.objectives import Completion
from planner.search.product import Moves, ProductBudget, ProductGraph
from planner.search.wts import WTS

__all__ = ["CompletionSearch", "SearchResult", "completion_search"]

Key = tuple[int, NetState]


@dataclass(frozen=True, slots=True)
class SearchResult:
    """The optimal lasso as region sequences and exact tick counts.

    ``prefix`` ends at the first region of the cycle's repetition (the cycle's
    last region); ``cycle`` lists the regions after it, back to it.
    """

    prefix: tuple[int, ...]
    cycle: tuple[int, ...]
    completion_ticks: int
    link_ticks: int
    period_ticks: int


@dataclass
class CompletionSearch:
    """The state of one search; :func:`completion_search` runs it."""

    wts: WTS
    network: Network
    complete: Completion
    bounds: Bounds
    keep: frozenset[int]
    budget: ProductBudget
    tick_scale: int
    recurrent: list[frozenset[int]] = field(default_factory=list)
    started: float = field(default_factory=time.monotonic)
    # phase 1: (region, state) nodes before completion
    key: list[Key] = field(default_factory=list)
    index: dict[Key, int] = field(default_factory=dict)
    g: list[int] = field(default_factory=list)
    pred: list[list[int]] = field(default_factory=list)
    groups: dict[tuple[object, ...], list[int]] = field(default_factory=dict)
    expanded: int = 0
    pruned: int = 0
    edges: int = 0
    # phase 2: the graph after completion (all edges accepting), explored lazily
    post: ProductGraph | None = None
    live: dict[int, bool] = field(default_factory=dict)
    post_done: set[int] = field(default_factory=set)
    _per_final: dict[int, Found] = field(default_factory=dict)
    _cont: Continuation | None = None
    def __post_init__(self) -> None:
        wts, keep = self.wts, self.keep
        self.moves = Moves(wts, keep)
        self.post = ProductGraph(wts, self.network, 0, self.tick_scale)
        self._mask = keep_mask(wts, keep)
        self._dist_to: dict[int, Distances] = {}
        self._dist_from: dict[int, Distances] = {}
        self._detours: dict[tuple[int, int], Distances] = {}

    # ------------------------------------------------------------ budget
    def stored(self) -> int:
        """Nodes stored in both phases."""
        assert self.post is not None
        return len(self.key) + self.post.num_nodes

    def _check_budget(self) -> None:
        if self.stored() >= self.budget.max_nodes:
            raise BudgetExceededError(
                f"the product search stored {self.budget.max_nodes} states without finishing",
                budget="max_states", limit=self.budget.max_nodes,
            )

    def _check_time(self) -> None:
        if time.monotonic() - self.started > self.budget.max_seconds:
            raise BudgetExceededError(
                f"the product search took more than {self.budget.max_seconds:g} s "
                f"({self.stored()} states stored)",
                budget="max_seconds", limit=self.budget.max_seconds,
            )

    # ------------------------------------------------------------ dominance
    def _group(self, k: Key) -> tuple[object, ...]:
        r, q = k
        shape: list[object] = [r]
        for c, (mode, ages) in zip(self.network.components, q.parts, strict=True):
            if isinstance(c, FLattice):
                shape.append((mode is None, len(ages)))
            else:
                shape.append((mode, tuple(a is None for a in ages)))
        return tuple(shape)

    def _dominated(self, k: Key, t: int, members: list[int]) -> bool:
        parts = k[1].parts
        net = self.network
        for u in members:
            if self.g[u] < t:
                other = self.key[u][1].parts
                if other == parts or net._covers(other, parts):
                    return True
        return False

    # ------------------------------------------------------------ phase 2
    def _post_node(self, k: Key) -> int:
        post = self.post
        assert post is not None
        full = (k[0], k[1], 0)
        v = post.index.get(full)
        if v is None:
            self._check_budget()
            v = post._node(full, self.budget)
        return v

    def _post_expand(self, v: int) -> list[int]:
        post = self.post
        assert post is not None
        out = post.succ[v]
        if out or v in self.post_done:
            return [w for w, _, _ in out]
        self.post_done.add(v)
        region, q, _ = post.key[v]
        for target, duration, ticks, letter in self.moves[region]:
            for q2, _sets in self.network.step(q, letter, duration):
                w = self._post_node((target, q2))
                out.append((w, ticks, True))
                self.edges += 1
        return [w for w, _, _ in out]

    def is_live(self, k: Key) -> bool:
        """Whether an accepting continuation exists from a complete node (every edge after
        completion is accepting, so: whether a cycle is reachable). A depth-first search
        that stops at the first cycle; its verdicts are kept across calls."""
        root = self._post_node(k)
        known = self.live
        if root in known:
            return known[root]
        post = self.post
        assert post is not None
        on_path: dict[tuple[object, ...], list[int]] = {}  # group -> nodes on the path
        path: list[int] = []
        work: list[tuple[int, list[int], int]] = []
        covers = self.network._covers

        def closes(w: int) -> bool:
            """``w`` covers a node on the path: the path from it repeats forever."""
            qw = post.key[w][1]
            return any(u == w or covers(qw.parts, post.key[u][1].parts)
                       for u in on_path.get(self._group(post.key[w][:2]), ()))

        def enter(v: int) -> None:
            on_path.setdefault(self._group(post.key[v][:2]), []).append(v)
            path.append(v)
            work.append((v, self._post_expand(v), 0))

        enter(root)
        steps = 0
        while work:
            v, out, i = work[-1]
            if i < len(out):
                work[-1] = (v, out, i + 1)
                w = out[i]
                if known.get(w, False) or closes(w):
                    for u in path:  # every node on the path reaches that cycle
                        known[u] = True
                    return True
                if w not in known and w not in path:
                    enter(w)
                    steps += 1
                    if steps % 64 == 0:
                        self._check_time()
                continue
            work.pop()
            path.pop()
            on_path[self._group(post.key[v][:2])].pop()
            known[v] = False  # everything it reaches was explored: no cycle
        return known[root]

    # ------------------------------------------------------------ phase 1
    def _reach(self, k: Key, t: int, via: int | None) -> int | None:
        """Reach ``k`` at time ``t`` from node ``via``: the node to (re)push, or ``None``
        (no earlier than known, or pruned as dominated)."""
        v = self.index.get(k)
        if v is not None:
            if t > self.g[v]:
                return None
            if t == self.g[v]:
                if via is not None and via not in self.pred[v]:
                    self.pred[v].append(via)
                return None
            self.g[v] = t
            self.pred[v] = [] if via is None else [via]
            return v
        group = self.groups.setdefault(self._group(k), [])
        if self._dominated(k, t, group):
            self.pruned += 1
            return None
        self._check_budget()
        v = len(self.key)
        self.index[k] = v
        self.key.append(k)
        self.g.append(t)
        self.pred.append([] if via is None else [via])
        group.append(v)
        return v

    def run(self) -> SearchResult | None:
        """Search; the optimal lasso, or ``None`` when no run completes the task."""
        net, bounds = self.network, self.bounds
        heap: list[tuple[int, int, int]] = []
        sources: list[int] = []
        [q0] = net.initial()
        for r0 in self.wts.initial:
            if r0 not in self.keep:
                continue
            for q, _sets in net.step(q0, self.wts.labels(r0), 0):
                h = bounds.remaining(r0, q)
                if h is None:
                    continue
                v = self._reach((r0, q), 0, None)
                if v is not None:
                    sources.append(v)
                    heapq.heappush(heap, (h, 0, v))
        done_at: int | None = None
        finals: list[int] = []
        expanded_at: dict[int, int] = {}
        while heap:
            f, neg_g, v = heapq.heappop(heap)
            d = -neg_g
            if d != self.g[v] or expanded_at.get(v, -1) == d:
                continue
            if done_at is not None and f > done_at:
                break
            region, q = self.key[v]
            group = self.groups[self._group(self.key[v])]
            if self._dominated(self.key[v], d, group):
                self.pruned += 1
                continue
            expanded_at[v] = d
            self.expanded += 1
            if self.expanded % 64 == 0:
                self._check_time()
            if self.complete(q):
                found = self._continuation(self.key[v])
                if found is not None:
                    done_at = d
                    finals.append(v)
                    self._per_final[v] = found
                continue
            for target, duration, ticks, letter in self.moves[region]:
                nd = d + ticks
                if done_at is not None and nd > done_at:
                    continue
                for q2, _sets in net.step(q, letter, duration):
                    self.edges += 1
                    h = bounds.remaining(target, q2)
                    if h is None:
                        continue
                    w = self._reach((target, q2), nd, v)
                    if w is not None:
                        heapq.heappush(heap, (nd + h, -nd, w))
        if done_at is None:
            return None
        return self._lasso(sources, finals, done_at)

    # ------------------------------------------------------------ the answer
    def _continuation(self, k: Key) -> Found | None:
        """The best continuation from a complete node, or ``None`` when it has none (is not
        live). The pruned search (:mod:`planner.search.cycles`) finds one in every case met in
        the tests; if it finds none, an exact depth-first search decides, and a live node
        gets the unpruned search."""
        post = self.post
        assert post is not None
        if self._cont is None:
            lb = least_cycle(self.wts, self._mask)
            self._cont = Continuation(
                post, self._post_expand, self.network,
                lambda w: self._group(post.key[w][:2]), self._to_region, lb,
                self._check_time, self._from_region, self.recurrent,
                recurrent_tour(self.wts, self.recurrent, self.keep), self._detour)
        s = self._post_node(k)
        found = self._cont.best(s)
        if found is None and self.is_live(k):
            found = self._cont.best(s, prune=False)
            assert found is not None
        return found

    def _lasso(self, sources: list[int], finals: list[int], done_at: int) -> SearchResult:
        post = self.post
        assert post is not None
        per_final = {v: self._per_final[v] for v in finals}
        best = min(found[:2] for found in per_final.values())
        chosen = [v for v, found in per_final.items() if found[:2] == best]
        steps = self._lex_prefix(sources, chosen)

        def continuation(v: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
            _period, _link_cost, link, cycle = per_final[v]
            return (tuple(post.region(w) for w in link[1:]),
                    tuple(post.region(w) for w in cycle[1:]))

        last = min(steps[-1], key=lambda v: (continuation(v), v))
        path = self._back_path(steps, last)
        link_regions, cycle_regions = continuation(last)
        regions = tuple(self.key[v][0] for v in path) + link_regions
        return SearchResult(regions, cycle_regions, done_at, best[1], best[0])

    def _to_region(self, home: int) -> Distances:
        """Least WTS time (ticks) from every kept region to ``home`` (cached)."""
        out = self._dist_to.get(home)
        if out is None:
            out = self._dist_to[home] = Distances(seeded(self.wts, [home], [0], self._mask))
        return out

    def _detour(self, i: int, home: int) -> Distances:
        """Least WTS time (ticks) from every kept region to ``home`` through a member of
        recurrent set ``i``: one multi-source Dijkstra, seeded with each member's time home
        (cached)."""
        key = (i, home)
        out = self._detours.get(key)
        if out is None:
            to_home = self._to_region(home)
            seeds = [(r, to_home[r]) for r in sorted(self.recurrent[i]) if r in to_home]
            out = self._detours[key] = Distances(seeded(
                self.wts, [r for r, _ in seeds], [c for _, c in seeds], self._mask))
        return out

    def _from_region(self, home: int) -> Distances:
        """Least WTS time (ticks) from ``home`` to every kept region (cached)."""
        out = self._dist_from.get(home)
        if out is None:
            out = self._dist_from[home] = Distances(
                seeded(self.wts, [home], [0], self._mask, from_seeds=True))
        return out

    def _lex_prefix(self, sources: list[int], finals: list[int]) -> list[list[int]]:
        """The cheapest paths to ``finals`` whose region sequence is the smallest step by
        step: per step, the nodes (network states) that sequence can be in. The walk
        runs over sets of nodes, so the sequence does not depend on how nodes are
        numbered."""
        marked: set[int] = set()
        todo = list(finals)
        while todo:
            w = todo.pop()
            if w in marked:
                continue
            marked.add(w)
            todo.extend(self.pred[w])
        children: dict[int, list[int]] = {}
        scale, wts = self.tick_scale, self.wts
        for w in marked:
            rw = self.key[w][0]
            for u in self.pred[w]:
                ru = self.key[u][0]
                if u in marked and self.g[u] + int(wts.duration(ru, rw) * scale) == self.g[w]:
                    children.setdefault(u, []).append(w)
        end = set(finals)
        frontier = [s for s in sources if s in marked]
        steps: list[list[int]] = []
        while True:
            r = min(self.key[v][0] for v in frontier)
            frontier = sorted({v for v in frontier if self.key[v][0] == r})
            steps.append(frontier)
            if end.intersection(frontier):
                steps[-1] = [v for v in frontier if v in end]
                return steps
            frontier = [w for v in frontier for w in children.get(v, ())]

    def _back_path(self, steps: list[list[int]], last: int) -> list[int]:
        """A node path through ``steps`` ending at ``last`` (any: the regions are fixed)."""
        path = [last]
        for nodes in reversed(steps[:-1]):
            path.append(next(u for u in nodes if u in self.pred[path[-1]]))
        path.reverse()
        return path


def completion_search(
    wts: WTS, network: Network, keep: frozenset[int], budget: ProductBudget,
    recurrent: list[frozenset[int]] | None = None,
) -> tuple[SearchResult | None, CompletionSearch]:
    """Run the goal-directed search (see the module doc); the result and the search state
    (for its statistics)."""
    scale = wts.tick_scale
    started = time.monotonic()

    def check_time() -> None:
        if time.monotonic() - started > budget.max_seconds:
            raise BudgetExceededError(
                f"the search's bounds took more than {budget.max_seconds:g} s to compute",
                budget="max_seconds", limit=budget.max_seconds)

    bounds = Bounds(network, wts, keep, scale, check_time)
    search = CompletionSearch(
        wts, network, Completion(network), bounds, keep, budget, scale, recurrent or [],
        started=started,
    )
    return search.run(), search

