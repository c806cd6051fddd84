"""An exhaustive oracle for the completion time, independent of the automata.

For a formula ``G inv & φ`` with ``inv`` a literal and ``φ`` bounded (its truth
at position 0 is fixed by the positions up to time ``horizon(φ)``), the
completion time is the earliest time ``T`` of an event of some run at which the
run's prefix up to ``T`` is informative for ``φ`` (satisfies it whatever timed
continuation follows: the three-valued finite-word evaluator says SATISFIED),
the run keeping the invariant and able to keep it forever. The oracle
enumerates the paths of the WTS and judges every prefix with that evaluator.
"""

from __future__ import annotations

from fractions import Fraction

import networkx as nx

from grammar.ast import Formula, Interval, children
from planner.logic.semantics import Verdict, evaluate_finite
from planner.logic.words import FiniteWord
from planner.search.wts import WTS


def horizon(f: Formula) -> Fraction:
    """The time after which positions no longer matter to ``f`` at position 0."""
    own = Fraction(0)
    interval = getattr(f, "interval", None)
    if isinstance(interval, Interval):
        if interval.hi is None:
            raise ValueError("unbounded operator: no horizon")
        own = interval.hi
    return own + max((horizon(c) for c in children(f)), default=Fraction(0))


def as_networkx(wts: WTS) -> nx.DiGraph[int]:
    """The WTS as a networkx graph (the reference the arrays are tested against): nodes
    with ``labels`` and ``center``, edges with ``duration``."""
    g: nx.DiGraph[int] = nx.DiGraph()
    for r in wts.regions:
        g.add_node(r, labels=wts.labels(r), center=wts.center(r))
    for a, b, d in wts.edges():
        g.add_edge(a, b, duration=d)
    return g


def completion_time(
    wts: WTS, bounded: Formula, keeps: dict[int, bool]
) -> Fraction | None:
    """The optimal completion time of ``G inv & bounded`` from ``wts.initial[0]``, or None.

    ``keeps[r]`` says whether region ``r`` satisfies the invariant literal. The
    completion time of a run is the time of the first event at which its prefix is
    informative for ``bounded``: the three-valued finite-word evaluator (the future
    unknown) says SATISFIED. A run counts when it keeps the invariant and can go on
    keeping it forever. Every path is enumerated, each until it is informative or
    past the horizon (then the verdict is fixed: a prefix not satisfied by then never
    will be).
    """
    start = wts.initial[0]
    sub = as_networkx(wts).subgraph([r for r, ok in keeps.items() if ok])
    cyclic: set[int] = set()
    for scc in nx.strongly_connected_components(sub):
        if len(scc) > 1 or any(sub.has_edge(r, r) for r in scc):
            cyclic |= scc
    viable = set(cyclic)
    for r in cyclic:
        viable |= nx.ancestors(sub, r)
    if start not in viable:
        return None
    h = horizon(bounded)
    best: Fraction | None = None
    todo: list[tuple[list[int], list[Fraction]]] = [([start], [Fraction(0)])]
    while todo:
        path, times = todo.pop()
        if best is not None and times[-1] >= best:
            continue
        word = FiniteWord([wts.labels(r) for r in path], times)
        verdict = evaluate_finite(bounded, word)
        if verdict is Verdict.SATISFIED:
            best = times[-1]
            continue
        if verdict is Verdict.VIOLATED or times[-1] > h:
            continue
        for r2, d in wts.successors(path[-1]):
            if r2 in viable:
                todo.append(([*path, r2], [*times, times[-1] + d]))
    return best
