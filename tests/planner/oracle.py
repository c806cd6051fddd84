"""An exhaustive oracle for the completion time, independent of the automata.

For a formula ``G inv & φ`` with ``inv`` a literal and ``φ`` bounded (its truth
at position 0 is fixed by the positions up to time ``horizon(φ)``), the
completion time is the earliest time ``T`` at which some run's prefix up to
``T`` guarantees the formula for every continuation that keeps the invariant,
at least one such continuation existing. The oracle enumerates every path of
the WTS until its time passes the horizon, judges each full-depth path with
the three-valued finite-word evaluator, and aggregates bottom-up.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import networkx as nx

from grammar.ast import Formula, Interval, children
from planner.semantics import Verdict, evaluate_finite
from planner.words import FiniteWord
from planner.wts import WTS


def horizon(f: Formula) -> Fraction:
    """The time after which positions no longer matter to ``f`` at position 0."""
    own = Fraction(0)
    interval = getattr(f, "interval", None)
    if isinstance(interval, Interval):
        if interval.hi is None:
            raise ValueError("unbounded operator: no horizon")
        own = interval.hi
    return own + max((horizon(c) for c in children(f)), default=Fraction(0))


@dataclass
class _Node:
    region: int
    time: Fraction
    ok: bool = True
    nonempty: bool = False


def completion_time(
    wts: WTS, bounded: Formula, keeps: dict[int, bool]
) -> Fraction | None:
    """The optimal completion time of ``G inv & bounded`` from ``wts.initial[0]``, or None.

    ``keeps[r]`` says whether region ``r`` satisfies the invariant literal.
    """
    start = wts.initial[0]
    sub = wts.graph.subgraph([r for r, ok in keeps.items() if ok])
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
    best: list[Fraction | None] = [None]

    def visit(path: list[int], times: list[Fraction]) -> tuple[bool, bool]:
        """(every viable full-depth extension satisfies, some viable one exists)."""
        if times[-1] > h:
            word = FiniteWord([wts.labels(r) for r in path], times)
            verdict = evaluate_finite(bounded, word)
            assert verdict is not Verdict.UNDETERMINED, (path, times)
            ok, nonempty = verdict is Verdict.SATISFIED, True
        else:
            ok, nonempty = True, False
            for r2, d in wts.successors(path[-1]):
                if r2 not in viable:
                    continue
                c_ok, c_nonempty = visit([*path, r2], [*times, times[-1] + d])
                ok = ok and c_ok
                nonempty = nonempty or c_nonempty
        if ok and nonempty and (best[0] is None or times[-1] < best[0]):
            best[0] = times[-1]
        return ok, nonempty

    visit([start], [Fraction(0)])
    return best[0]
