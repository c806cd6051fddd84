"""Does a TBA, or a component network, accept a lasso timed word?

On a lasso word ``u·v^ω`` the times are given, so every clock value along a run
is concrete. A configuration is ``(p, location, clock values)`` right after
reading stored position ``p`` (the successor position is ``p + 1``, or
``loop_start`` after the last one, with the word's delay). Clock values are
capped: a value past the largest constant ``c`` of its clock becomes ``c + 1``
(values above ``c`` are indistinguishable by every guard), so the
configuration graph is finite; it is an exact quotient of the runs on the word
because the position ``p`` fixes where in the loop the run is. The word is
accepted iff some reachable strongly connected component has an internal edge
in every acceptance set (for no set: any internal edge, i.e. an infinite run).

>>> from grammar import parse
>>> from planner.automata import to_tba, translate
>>> w = LassoWord.from_delays([({"p"}, 1)], [(set(), 1), ({"q"}, 2)])
>>> net = translate(parse("p & G F[1,3] q"))
>>> network_accepts(net, w), accepts(to_tba(net), w)
(True, True)
>>> network_accepts(translate(parse("F[0,2) q")), w)
False
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable
from fractions import Fraction
from typing import NamedTuple, TypeVar, cast

from planner.automata.network import NetState, Network
from planner.automata.tba import TBA, ClockConstraint, LetterGuard
from planner.errors import BudgetExceededError
from planner.logic.words import LassoWord

__all__ = [
    "DEFAULT_MAX_CONFIGS", "accepting_cycle_exists", "accepts", "live_clocks", "network_accepts",
]

DEFAULT_MAX_CONFIGS = 1_000_000
"""Default budget on the configurations explored by one membership check."""

_N = TypeVar("_N", bound=Hashable)


def _next(word: LassoWord, p: int) -> int:
    return p + 1 if p + 1 < len(word) else word.loop_start


def live_clocks(tba: TBA) -> tuple[frozenset[str], ...]:
    """For each location, the clocks whose value may still be tested before a reset.

    A clock is live at ``l`` if some edge from ``l`` (or ``l``'s invariant) tests
    it, or some edge from ``l`` leads, without resetting it, to a location where
    it is live. Dead clocks can be normalised to 0 without changing acceptance.
    """
    live: list[set[str]] = [{c.clock for c in loc.invariant} for loc in tba.locations]
    for e in tba.edges:
        live[e.source].update(c.clock for c in e.clock_guard)
        live[e.source].update(c.clock for c in tba.locations[e.target].invariant)
    changed = True
    while changed:
        changed = False
        for e in tba.edges:
            extra = live[e.target] - set(e.resets) - live[e.source]
            if extra:
                live[e.source] |= extra
                changed = True
    return tuple(frozenset(s) for s in live)


class _Tables:
    """Per-TBA data for membership, computed once (:meth:`TBA.derived`), locations lazily."""

    def __init__(self, tba: TBA) -> None:
        self.tba = tba
        self.index = {c: k for k, c in enumerate(tba.clocks)}
        consts = tba.max_constants()
        self.tops = tuple(consts[c] for c in tba.clocks)
        self.live = tuple(frozenset(self.index[c] for c in s) for s in live_clocks(tba))
        self._locs: dict[int, tuple[tuple[tuple[int, ClockConstraint], ...], tuple[_Out, ...]]] = {}

    def location(
        self, loc: int
    ) -> tuple[tuple[tuple[int, ClockConstraint], ...], tuple[_Out, ...]]:
        """The invariant and compiled out-edges of ``loc``."""
        done = self._locs.get(loc)
        if done is None:
            tba, index, n = self.tba, self.index, len(self.tba.clocks)
            inv = tuple((index[c.clock], c) for c in tba.locations[loc].invariant)
            outs = tuple(
                _Out(
                    e.guard, tuple((index[c.clock], c) for c in e.clock_guard),
                    tuple(
                        None if (tba.clocks[k] in e.resets or k not in self.live[e.target]) else k
                        for k in range(n)
                    ),
                    e.acceptance, e.target,
                )
                for e in tba.out_edges(loc)
            )
            done = self._locs[loc] = (inv, outs)
        return done


def accepts(tba: TBA, word: LassoWord, *, max_configs: int = DEFAULT_MAX_CONFIGS) -> bool:
    """Whether ``tba`` accepts the lasso word (pointwise semantics of :mod:`planner.automata.tba`).

    Clock values are capped and dead clocks (:func:`live_clocks`) set to 0.
    """
    tables = tba.derived("membership", lambda: _Tables(tba))
    tops = tables.tops
    zero = Fraction(0)
    by_letter: dict[tuple[int, int], list[_Out]] = {}

    def read(
        loc: int, vals: tuple[Fraction, ...], p: int, delay: Fraction
    ) -> list[tuple[Hashable, frozenset[int]]]:
        v = tuple(
            x + delay if x + delay <= top else top + 1 for x, top in zip(vals, tops, strict=True)
        )
        inv, all_outs = tables.location(loc)
        if inv and not all(c.holds(v[k]) for k, c in inv):
            return []
        outs = by_letter.get((loc, p))
        if outs is None:
            letter = word.letters[p]
            outs = by_letter[(loc, p)] = [o for o in all_outs if o.guard.holds(letter)]
        res: list[tuple[Hashable, frozenset[int]]] = []
        for o in outs:
            if not all(c.holds(v[k]) for k, c in o.clock_guard):
                continue
            nv = tuple(zero if k is None else v[k] for k in o.keep)
            tinv = tables.location(o.target)[0]
            if not tinv or all(c.holds(nv[k]) for k, c in tinv):
                res.append(((p, o.target, nv), o.acceptance))
        return res

    start = tuple(zero for _ in tba.clocks)
    roots = [node for i in tba.initial for node, _ in read(i, start, 0, zero)]

    def succ(node: Hashable) -> list[tuple[Hashable, frozenset[int]]]:
        p, loc, vals = cast(tuple[int, int, tuple[Fraction, ...]], node)
        return read(loc, vals, _next(word, p), word.delay_after(p))

    return accepting_cycle_exists(roots, succ, tba.num_acceptance_sets, max_configs)


class _Out(NamedTuple):
    guard: LetterGuard
    clock_guard: tuple[tuple[int, ClockConstraint], ...]
    keep: tuple[int | None, ...]  # per clock: the index to copy, or None for 0 (reset/dead)
    acceptance: frozenset[int]
    target: int


def network_accepts(
    network: Network, word: LassoWord, *, max_configs: int = DEFAULT_MAX_CONFIGS
) -> bool:
    """Whether the component network accepts the lasso word ``word``."""
    roots: list[Hashable] = [
        (0, s) for init in network.initial() for s, _ in network.step(init, word.letters[0], 0)
    ]

    def succ(node: Hashable) -> list[tuple[Hashable, frozenset[int]]]:
        p, state = cast(tuple[int, NetState], node)
        q = _next(word, p)
        return [((q, s), a) for s, a in network.step(state, word.letters[q], word.delay_after(p))]

    return accepting_cycle_exists(roots, succ, network.num_acceptance_sets, max_configs)


def accepting_cycle_exists(
    roots: Iterable[_N],
    succ: Callable[[_N], Iterable[tuple[_N, frozenset[int]]]],
    num_sets: int,
    max_configs: int = DEFAULT_MAX_CONFIGS,
) -> bool:
    """Whether a graph given by ``roots`` and ``succ`` has a reachable SCC whose internal
    edges hit every acceptance set in ``range(num_sets)`` (and at least one edge).

    >>> g = {0: [(1, frozenset())], 1: [(2, frozenset({0}))], 2: [(1, frozenset())]}
    >>> succ = g.__getitem__
    >>> accepting_cycle_exists([0], succ, 1), accepting_cycle_exists([0], succ, 2)
    (True, False)
    """
    adj: dict[_N, list[tuple[_N, frozenset[int]]]] = {}
    stack = list(dict.fromkeys(roots))
    for r in stack:
        adj.setdefault(r, [])
    seen = set(stack)
    while stack:
        node = stack.pop()
        outs = list(succ(node))
        adj[node] = outs
        for nxt, _ in outs:
            if nxt not in seen:
                seen.add(nxt)
                if len(seen) > max_configs:
                    raise BudgetExceededError(
                        f"more than {max_configs} configurations in a membership check",
                        budget="max_configs", limit=max_configs,
                    )
                stack.append(nxt)
    comp = _tarjan(adj)
    full = frozenset(range(num_sets))
    hits: dict[int, set[int]] = {}
    for node, outs in adj.items():
        c = comp[node]
        for nxt, acc in outs:
            if comp[nxt] == c:
                h = hits.setdefault(c, set())
                h |= acc
                if h >= full:
                    return True
    return False


def _tarjan(adj: dict[_N, list[tuple[_N, frozenset[int]]]]) -> dict[_N, int]:
    """Iterative Tarjan: the SCC number of every node."""
    index: dict[_N, int] = {}
    low: dict[_N, int] = {}
    comp: dict[_N, int] = {}
    on: set[_N] = set()
    st: list[_N] = []
    counter = 0
    ncomp = 0
    for root in adj:
        if root in index:
            continue
        work: list[tuple[_N, int]] = [(root, 0)]
        index[root] = low[root] = counter
        counter += 1
        st.append(root)
        on.add(root)
        while work:
            node, i = work[-1]
            outs = adj[node]
            if i < len(outs):
                work[-1] = (node, i + 1)
                nxt = outs[i][0]
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    st.append(nxt)
                    on.add(nxt)
                    work.append((nxt, 0))
                elif nxt in on:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                while True:
                    x = st.pop()
                    on.discard(x)
                    comp[x] = ncomp
                    if x == node:
                        break
                ncomp += 1
    return comp
