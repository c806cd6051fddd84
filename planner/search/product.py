"""The product of a WTS and a formula's component network, explored on the fly.

A product node is ``(region, network state, level)``. The *level* degeneralises
the network's generalized Büchi acceptance exactly: it is the set (a bit mask)
of acceptance sets met since the last accepting edge; an edge whose sets
complete the mask is *accepting*, and its target gets the level ``ALL`` ("just
accepted"). So a cycle through a node of level ``ALL`` always contains an
accepting edge, and every accepting cycle of the network product has a copy
of the same cost here (with a counter instead of a set, cycles that meet the
sets out of order would cost up to k times more).

Time is exact on the lattice of the WTS durations (design note, section 5): a
node's distance is the time at which the run reaches it, kept as a whole number
of *ticks* of ``1 / tick_scale`` seconds (the lcm of the durations'
denominators), so the search does integer arithmetic only. :func:`explore` runs
Dijkstra from the initial nodes over the whole reachable product, within a
budget of nodes and seconds, and keeps the explicit graph for the lasso search.

>>> from grammar import parse
>>> from planner.automata.network import translate
>>> from planner.search.workspace import Workspace
>>> from planner.search.wts import build_wts
>>> ws = Workspace(cells=(3, 1), l_hat=1, l0=1, labels={3: {"goal"}})
>>> g = explore(build_wts(ws, 2), translate(parse("F goal")))
>>> g.num_nodes > 0, g.seconds_of(min(g.dist[v] for v in g.nodes_at_region(3)))
(True, Fraction(4, 1))
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction

from planner.automata.network import NetState, Network
from planner.errors import BudgetExceededError
from planner.search.wts import WTS

__all__ = ["Moves", "ProductBudget", "ProductGraph", "explore"]


@dataclass(frozen=True, slots=True)
class ProductBudget:
    """Limits of one product exploration: nodes stored and wall-clock seconds."""

    max_nodes: int = 2_000_000
    max_seconds: float = 60.0


@dataclass
class ProductGraph:
    """The explored product: nodes, their exact distances, and the explicit edges.

    ``key[v] = (region, state, level)``; ``succ[v]`` lists ``(w, ticks,
    accepting)`` in a deterministic order; ``dist[v]`` is the earliest time (in
    ticks) at which some run reaches ``v``; ``sources`` are the initial nodes.
    """

    wts: WTS
    network: Network
    all_sets: int
    tick_scale: int
    key: list[tuple[int, NetState, int]] = field(default_factory=list)
    index: dict[tuple[int, NetState, int], int] = field(default_factory=dict)
    succ: list[list[tuple[int, int, bool]]] = field(default_factory=list)
    dist: list[int] = field(default_factory=list)
    sources: list[int] = field(default_factory=list)
    seconds: float = 0.0

    def seconds_of(self, ticks: int) -> Fraction:
        """A tick count as exact seconds."""
        return Fraction(ticks, self.tick_scale)

    @property
    def num_nodes(self) -> int:
        """Nodes stored."""
        return len(self.key)

    @property
    def num_edges(self) -> int:
        """Edges stored."""
        return sum(len(s) for s in self.succ)

    def region(self, v: int) -> int:
        """The region of node ``v``."""
        return self.key[v][0]

    def accepting(self, v: int) -> bool:
        """Whether ``v`` was entered by an accepting edge (its level is ``ALL``)."""
        return self.key[v][2] == self.all_sets

    def nodes_at_region(self, region: int) -> Iterator[int]:
        """The nodes whose region is ``region``."""
        return (v for v, k in enumerate(self.key) if k[0] == region)

    def predecessors(self) -> list[list[int]]:
        """For each node, the nodes with an edge into it (built on demand)."""
        pred: list[list[int]] = [[] for _ in self.key]
        for v, out in enumerate(self.succ):
            for w, _, _ in out:
                pred[w].append(v)
        return pred

    def _node(self, k: tuple[int, NetState, int], budget: ProductBudget) -> int:
        v = self.index.get(k)
        if v is None:
            if len(self.key) >= budget.max_nodes:
                raise BudgetExceededError(
                    f"the product search stored {budget.max_nodes} states without finishing",
                    budget="max_states", limit=budget.max_nodes,
                )
            v = len(self.key)
            self.index[k] = v
            self.key.append(k)
            self.succ.append([])
            self.dist.append(_UNREACHED)
        return v

    def level_after(self, level: int, sets: frozenset[int]) -> tuple[int, bool]:
        """The level after an edge meeting ``sets``, and whether the edge is accepting."""
        base = 0 if level == self.all_sets else level
        for k in sets:
            base |= 1 << k
        return base, base == self.all_sets


_UNREACHED = -1  # dist of a node not reached yet (times are exact Python ints: no overflow)


class Moves(dict[int, list[tuple[int, Fraction | int, int, frozenset[str]]]]):
    """Per region, ``(target, duration, ticks, target's label)`` for the moves into ``keep``
    (``None``: every move), built the first time a region is read."""

    def __init__(self, wts: WTS, keep: frozenset[int] | None) -> None:
        super().__init__()
        self.wts, self.keep = wts, keep

    def __missing__(self, region: int) -> list[tuple[int, Fraction | int, int, frozenset[str]]]:
        wts, keep = self.wts, self.keep
        out = [(t, d, ticks, wts.labels(t)) for t, d, ticks in wts.moves(region)
               if keep is None or t in keep]
        self[region] = out
        return out


def _number(q: NetState, number: dict[int, int], keep: list[NetState]) -> int:
    n = number.get(id(q))
    if n is None:
        n = number[id(q)] = len(keep)
        keep.append(q)
    return n


def explore(wts: WTS, network: Network, budget: ProductBudget | None = None) -> ProductGraph:
    """Explore the whole reachable product of ``wts`` and ``network`` with Dijkstra.

    Raises :class:`~planner.errors.BudgetExceededError` when the nodes or the
    seconds of ``budget`` run out.
    """
    budget = budget or ProductBudget()
    started = time.monotonic()
    scale = wts.tick_scale
    g = ProductGraph(wts, network, (1 << network.num_acceptance_sets) - 1, scale)
    moves = Moves(wts, None)
    heap: list[tuple[int, int]] = []
    [q0] = network.initial()
    for r0 in wts.initial:
        for q, sets in network.step(q0, wts.labels(r0), Fraction(0)):
            level, _ = g.level_after(0, sets)
            v = g._node((r0, q, level), budget)
            if g.dist[v] != 0:
                g.dist[v] = 0
                g.sources.append(v)
                heapq.heappush(heap, (0, v))
    # A node is pushed only when its distance strictly drops (the sources once, at 0), so
    # the entry popped at a node's final distance is its only one: no settled set needed.
    pops = 0
    dist = g.dist
    levels: dict[tuple[int, frozenset[int]], tuple[int, bool]] = {}
    # Network states are compared by value in the network's memos and in g.index; here they
    # are numbered once (by identity: the network's memo keeps each one alive), so the hot
    # loop hashes small int tuples: the successors of (state, move) are computed once for
    # all levels, and a node is looked up by (region, state number, level).
    number: dict[int, int] = {}
    keep: list[NetState] = []
    succ_of: dict[tuple[int, int, int], tuple[tuple[int, NetState, frozenset[int]], ...]] = {}
    nodes: dict[tuple[int, int, int], int] = {}
    for v, (r, q, lv) in enumerate(g.key):
        nodes[(r, _number(q, number, keep), lv)] = v
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        pops += 1
        if pops % 512 == 0 and time.monotonic() - started > budget.max_seconds:
            raise BudgetExceededError(
                f"the product search took more than {budget.max_seconds:g} s "
                f"({len(g.key)} states stored)",
                budget="max_seconds", limit=budget.max_seconds,
            )
        region, q, level = g.key[v]
        qn = number[id(q)]
        out = g.succ[v]
        for i, (target, duration, ticks, letter) in enumerate(moves[region]):
            nd = d + ticks
            found = succ_of.get((qn, region, i))
            if found is None:
                found = succ_of[(qn, region, i)] = tuple(
                    (_number(q2, number, keep), q2, sets)
                    for q2, sets in network.step(q, letter, duration))
            for q2n, q2, sets in found:
                after = levels.get((level, sets))
                if after is None:
                    after = levels[(level, sets)] = g.level_after(level, sets)
                k = (target, q2n, after[0])
                w = nodes.get(k)
                if w is None:
                    w = nodes[k] = g._node((target, q2, after[0]), budget)
                out.append((w, ticks, after[1]))
                old = dist[w]
                if old == _UNREACHED or nd < old:
                    dist[w] = nd
                    heapq.heappush(heap, (nd, w))
    g.seconds = time.monotonic() - started
    return g
