"""Optimal accepting lassos in an explored product graph.

Two objectives:

* :func:`best_alpha_lasso` minimises ``prefix cost + α · cycle cost``, the
  prefix ending at an accepting node and the cycle returning to it (as LTL
  planners over a degeneralised product compute it);
* :func:`best_completion_lasso` minimises the *completion time*: the earliest
  time of a node whose network state is complete and from which an accepting
  cycle is reachable; then the period of the cycle; then the time from that node
  to it. It explores everything: the reference of :mod:`planner.search.goal`.

Ties are broken deterministically: among equally cheap paths, the one whose
sequence of region ids is smallest at the first difference is taken.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Protocol

from planner.automata.network import NetState
from planner.search.product import ProductGraph

__all__ = ["EdgeLists", "Lasso", "best_alpha_lasso", "best_completion_lasso", "live_nodes",
           "scc_ids"]


@dataclass(frozen=True, slots=True)
class Lasso:
    """Product nodes ``prefix`` (from a source to the cycle's node) and ``cycle`` (back to it).

    ``cycle[-1] == prefix[-1]``; ``completion`` is the time of the node that
    satisfied ``done`` (completion objective only).
    """

    prefix: tuple[int, ...]
    cycle: tuple[int, ...]
    prefix_cost: Fraction
    cycle_cost: Fraction
    completion: Fraction | None = None


class EdgeLists(Protocol):
    """A graph given by its edge lists: ``succ[v]`` holds ``(w, cost, tag)``."""

    @property
    def num_nodes(self) -> int:
        """How many nodes."""
        ...

    @property
    def succ(self) -> Sequence[Sequence[tuple[int, int, int]]]:
        """The edges out of each node."""
        ...


def scc_ids(g: EdgeLists) -> tuple[list[int], list[bool]]:
    """Tarjan's strongly connected components, iteratively.

    Returns the component id of each node and, per component, whether it holds
    a cycle (more than one node, or a self-loop). Each frame of the explicit stack
    holds an iterator over its node's edges, so an edge is looked at once.
    """
    n = g.num_nodes
    succ = g.succ
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    comp = [-1] * n
    stack: list[int] = []
    cyclic: list[bool] = []
    counter = 0
    for root in range(n):
        if index[root] != -1:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work: list[tuple[int, Iterator[tuple[int, int, int]]]] = [(root, iter(succ[root]))]
        while work:
            v, edges = work[-1]
            for w, _, _ in edges:
                if index[w] == -1:  # descend; this frame resumes after w
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work.append((w, iter(succ[w])))
                    break
                if on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
            else:  # every edge of v seen
                work.pop()
                if work:
                    u = work[-1][0]
                    if low[v] < low[u]:
                        low[u] = low[v]
                if low[v] == index[v]:
                    c = len(cyclic)
                    size = 0
                    while True:
                        w = stack.pop()
                        on_stack[w] = False
                        comp[w] = c
                        size += 1
                        if w == v:
                            break
                    cyclic.append(size > 1 or any(w == v for w, _, _ in succ[v]))
    return comp, cyclic


def _cycle_nodes(g: ProductGraph) -> tuple[list[int], list[int], list[bool]]:
    comp, cyclic = scc_ids(g)
    heads = [v for v in range(g.num_nodes) if g.accepting(v) and cyclic[comp[v]]]
    return heads, comp, cyclic


def live_nodes(g: ProductGraph, heads: Iterable[int]) -> list[bool]:
    """Nodes from which one of ``heads`` (accepting nodes on cycles) is reachable."""
    pred = g.predecessors()
    live = [False] * g.num_nodes
    todo = list(heads)
    for v in todo:
        live[v] = True
    while todo:
        v = todo.pop()
        for u in pred[v]:
            if not live[u]:
                live[u] = True
                todo.append(u)
    return live


def _order_key(g: ProductGraph, v: int) -> tuple[int, int]:
    return (g.region(v), v)


Cover = Callable[[int, int], bool] | None
"""``cover(w, a)``: node ``w`` simulates node ``a`` (same region, and every continuation
``a`` has, ``w`` has): a path from ``a`` to such a ``w`` repeats forever. ``None``: only
``w == a`` closes a cycle."""


def _dijkstra(
    g: ProductGraph,
    start: int,
    comp: list[int] | None,
    limit: int | None,
    target: int | None,
    cover: Cover = None,
) -> tuple[dict[int, int], dict[int, list[int]], int | None, list[int], int]:
    """Distances from ``start`` (tight predecessors kept), through the nodes of
    ``start``'s component only when ``comp`` (SCC ids) is given; with ``target``, also the
    cheapest return to it (``target == start``: the shortest cycle) and the
    nodes whose edge into it achieves that cost. With ``cover``, a node ``w`` with
    ``cover(w, target)`` counts as a return too (the first cheapest such node is
    returned last; the preds returned are those into it)."""
    dist: dict[int, int] = {start: 0}
    pred: dict[int, list[int]] = {start: []}
    back: int | None = None
    back_pred: list[int] = []
    back_node = start
    heap: list[tuple[int, int]] = [(0, start)]
    settled: set[int] = set()
    bound = math.inf if limit is None else limit  # exact: int/float comparisons are exact
    succ = g.succ
    ids = comp if comp is not None else []
    home = ids[start] if ids else -1
    covering = cover if target is not None else None
    tgt = -1 if target is None else target
    while heap:
        d, v = heapq.heappop(heap)
        if v in settled:
            continue
        if (back is not None and d > back) or d > bound:
            break
        settled.add(v)
        for w, c, _ in succ[v]:
            nd = d + c
            if nd > bound:
                continue
            if w == tgt or (covering is not None and covering(w, tgt)):
                if back is None or nd < back:
                    back, back_pred, back_node = nd, [v], w
                elif nd == back and w == back_node:
                    back_pred.append(v)
                if w == start:
                    continue
            if home >= 0 and ids[w] != home:
                continue
            old = dist.get(w)
            if old is None or nd < old:
                dist[w], pred[w] = nd, [v]
                heapq.heappush(heap, (nd, w))
            elif nd == old:
                pred[w].append(v)
    return dist, pred, back, back_pred, back_node


def _lex_path(
    g: ProductGraph,
    dist: Callable[[int], int | None],
    pred: dict[int, list[int]],
    starts: list[int],
    end_preds: list[int],
    end: int,
    end_cost: int,
) -> list[int]:
    """The lexicographically smallest (by region ids) cheapest path from a start to ``end``.

    ``end_preds`` are the tight predecessors of ``end`` (whose own distance
    entry may be 0 when it is also the start: a cycle).
    """
    on_path: set[int] = set()
    todo = list(end_preds)
    while todo:
        v = todo.pop()
        if v in on_path:
            continue
        on_path.add(v)
        todo.extend(pred.get(v, ()))
    first = min((s for s in starts if s in on_path), key=lambda s: _order_key(g, s))
    path = [first]
    v = first
    while True:
        options: list[tuple[tuple[int, int], int, bool]] = []
        dv = dist(v)
        assert dv is not None
        for w, c, _ in g.succ[v]:
            nd = dv + c
            if w == end and v in end_preds and nd == end_cost:
                options.append(((g.region(w), -1), w, True))
            elif w in on_path and w != end and dist(w) == nd and v in pred.get(w, ()):
                options.append((_order_key(g, w), w, False))
        _, w, closing = min(options)
        path.append(w)
        if closing:
            return path
        v = w


def _prefix_to(g: ProductGraph, v: int, pred_all: list[list[int]]) -> list[int]:
    tight: dict[int, list[int]] = {}

    def tight_preds(w: int) -> list[int]:
        out = tight.get(w)
        if out is None:
            out = []
            for u in pred_all[w]:
                for x, c, _ in g.succ[u]:
                    if x == w and g.dist[u] + c == g.dist[w]:
                        out.append(u)
                        break
            tight[w] = out
        return out

    if g.dist[v] == 0 and v in g.sources:
        return [v]
    # Collect the tight DAG backwards from v, then walk it forwards.
    pred: dict[int, list[int]] = {}
    todo = [v]
    while todo:
        w = todo.pop()
        if w in pred:
            continue
        pred[w] = tight_preds(w)
        todo.extend(pred[w])
    starts = [s for s in g.sources if s in pred]
    return _lex_path(g, g.dist.__getitem__, pred, starts, pred[v], v, g.dist[v])


def _shortest_cycle(
    g: ProductGraph, a: int, comp: list[int] | None, limit: int | None, cover: Cover = None,
) -> tuple[int, list[int]] | None:
    """The cheapest cycle through ``a`` (its cost and nodes), within ``limit``; ``comp``
    (SCC ids) only narrows the search: a cycle through ``a`` stays in its component.
    With ``cover``, the cheapest path back to a node covering ``a`` (its last node is
    that one)."""
    if cover is not None:
        dist, pred, back, back_pred, end = _dijkstra(g, a, None, limit, a, cover)
        if back is None:
            return None
        if end == a:
            return back, _lex_path(g, dist.get, pred, [a], back_pred, a, back)
        dist[end] = back
        pred[end] = back_pred
        return back, _lex_path(g, dist.get, pred, [a], back_pred, end, back)
    dist, pred, back, back_pred, _ = _dijkstra(g, a, comp, limit, a)
    if back is None:
        return None
    return back, _lex_path(g, dist.get, pred, [a], back_pred, a, back)


def _seq(g: ProductGraph, nodes: Iterable[int]) -> tuple[int, ...]:
    return tuple(g.region(v) for v in nodes)


def best_alpha_lasso(g: ProductGraph, alpha: Fraction, cycle_floor: int = 0) -> Lasso | None:
    """The lasso minimising ``prefix + α · cycle`` (``None`` when there is none).

    ``cycle_floor`` is a lower bound (ticks) on every accepting cycle's cost, e.g.
    :func:`planner.search.bounds.recurrent_tour`: heads too far from the start to beat the best
    lasso found even with such a cycle are not searched (the answer is the same)."""
    heads, comp, _ = _cycle_nodes(g)
    if not heads:
        return None
    # A cycle costs at least its cheapest move (of the WTS: no pass over the product's edges).
    gmin = max(g.wts.min_ticks, cycle_floor)
    pred_all = g.predecessors()
    best: tuple[Fraction, int, tuple[int, ...]] | None = None
    best_lasso: Lasso | None = None
    for a in sorted(heads, key=lambda v: (g.dist[v], _order_key(g, v))):
        if best is not None and g.dist[a] + alpha * gmin > best[0]:
            break
        limit = None if best is None or alpha == 0 else math.floor((best[0] - g.dist[a]) / alpha)
        found = _shortest_cycle(g, a, comp, limit)
        if found is None:
            continue
        cost, cycle = found
        total = g.dist[a] + alpha * cost
        if best is not None and (total, g.dist[a]) > best[:2]:
            continue
        prefix = _prefix_to(g, a, pred_all)
        seq = _seq(g, prefix + cycle[1:])
        if best is None or (total, g.dist[a], seq) < best:
            best = (total, g.dist[a], seq)
            best_lasso = Lasso(tuple(prefix), tuple(cycle[1:]), g.seconds_of(g.dist[a]),
                               g.seconds_of(cost))
    return best_lasso


def cycle_lower_bound(moves: Iterable[tuple[int, int, int]]) -> int:
    """A lower bound on the cost of any cycle over ``moves`` ``(source region, target
    region, ticks)``: a cycle has a stay (self-loop) move or at least two moves.

    >>> cycle_lower_bound([(1, 2, 5), (2, 1, 5), (2, 2, 3)]), cycle_lower_bound([])
    (3, 0)
    """
    stays: list[int] = []
    others: list[int] = []
    for a, b, c in moves:
        (stays if a == b else others).append(c)
    return min([*stays, *([2 * min(others)] if others else [])], default=0)


def _best_continuation(
    g: ProductGraph, s: int, comp: list[int] | None, head_set: set[int] | None,
    best: tuple[int, int] | None, cycle_lb: int = 0, cover: Cover = None,
) -> tuple[int, int, list[int], list[int]] | None:
    """From node ``s``: the accepting cycle of least period reachable, then the nearest one.

    Returns (period, link cost, link path from ``s``, cycle path) unless nothing beats
    ``best``. Heads (accepting nodes on cycles, ``head_set``; ``None``: every node is
    accepting and is tried) are taken by increasing distance, then region, then id; the
    walk stops once no later head can win: the best period is down to ``cycle_lb`` (no
    cycle is cheaper) and the heads left are no nearer.
    """
    dist: dict[int, int] = {s: 0}
    pred: dict[int, list[int]] = {s: []}
    heap: list[tuple[int, int, int]] = [(0, g.region(s), s)]
    settled: set[int] = set()
    found_best: tuple[int, int, list[int], list[int]] | None = None
    while heap:
        d, _r, a = heapq.heappop(heap)
        if a in settled:
            continue
        if best is not None and best[0] <= cycle_lb and d >= best[1]:
            break
        settled.add(a)
        for w, c, _ in g.succ[a]:
            nd = d + c
            old = dist.get(w)
            if old is None or nd < old:
                dist[w], pred[w] = nd, [a]
                heapq.heappush(heap, (nd, g.region(w), w))
            elif nd == old:
                pred[w].append(a)
        if head_set is not None and a not in head_set:
            continue
        found = _shortest_cycle(g, a, comp, None if best is None else best[0], cover)
        if found is None:
            continue
        cost, cycle = found
        if best is not None and (cost, d) >= best:
            continue
        link = [s] if a == s else _lex_path(g, dist.get, pred, [s], pred[a], a, d)
        best = (cost, d)
        found_best = (cost, d, link, cycle)
    return found_best


def best_completion_lasso(
    g: ProductGraph, complete: Callable[[NetState], bool],
) -> Lasso | None:
    """The lasso with the earliest completion time, then the shortest period, then the
    nearest cycle, by exhaustive search of the explored product ``g``.

    Completion is a property of one product node (:mod:`planner.search.objectives`):
    ``complete(state)`` says whether a network state has discharged the task. The
    completion time is the least distance of a complete node from which an accepting
    cycle is reachable. This is the reference the goal-directed search
    (:mod:`planner.search.goal`) is tested against.
    """
    heads, comp, _ = _cycle_nodes(g)
    if not heads:
        return None
    live = live_nodes(g, heads)
    # every accepting node may start a cycle back to a node covering it
    head_set = {v for v in range(g.num_nodes) if g.accepting(v)}
    finals = [v for v in range(g.num_nodes)
              if live[v] and g.dist[v] >= 0 and complete(g.key[v][1])]
    if not finals:
        return None
    done_at = min(g.dist[v] for v in finals)
    finals = sorted((v for v in finals if g.dist[v] == done_at),
                    key=lambda v: _order_key(g, v))
    pred_all = g.predecessors()
    best: tuple[int, int] | None = None
    best_lasso: Lasso | None = None
    lb = cycle_lower_bound((g.region(v), g.region(w), c) for v, out in enumerate(g.succ)
                           for w, c, _ in out)
    covers = g.network._covers

    def cover(w: int, a: int) -> bool:
        (rw, qw, _), (ra, qa, _) = g.key[w], g.key[a]
        return rw == ra and g.accepting(w) and (qw == qa or covers(qw.parts, qa.parts))

    for s in finals:
        found = _best_continuation(g, s, comp, head_set, best, lb, cover=cover)
        if found is None:
            continue
        period, link_cost, link, cycle = found
        best = (period, link_cost)
        prefix = _prefix_to(g, s, pred_all)
        best_lasso = Lasso(tuple(prefix + link[1:]), tuple(cycle[1:]),
                           g.seconds_of(done_at + link_cost), g.seconds_of(period),
                           completion=g.seconds_of(done_at))
    return best_lasso


