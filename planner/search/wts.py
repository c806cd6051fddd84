"""The weighted transition system (WTS) of a partitioned workspace.

States are the regions, transitions the face adjacencies, and each transition
carries the duration ``δt`` the controller is given to move the object between
the two regions (uniform, or per edge). Optional "stay" self-loops let the
object wait in a region; they are off by default, as in the paper. Durations are
exact rationals. The graph is a frozen :class:`networkx.DiGraph`:

* node attributes: ``labels`` (frozenset of propositions), ``center`` (3 Fractions);
* edge attribute: ``duration`` (Fraction, > 0).

>>> from planner.search.workspace import Workspace
>>> ws = Workspace(cells=(2, 2), l_hat=Fraction(3, 2), l0=Fraction(1, 2), labels={3: {"goal"}})
>>> t = build_wts(ws, duration="5", initial=[1])
>>> sorted(t.graph.successors(1)), t.graph.edges[1, 2]["duration"], t.time_step()
([2, 4], Fraction(5, 1), Fraction(5, 1))
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property
from typing import TYPE_CHECKING

from grammar.ast import format_number
from planner.errors import WorkspaceError
from planner.logic.numbers import exact
from planner.search.workspace import Workspace

if TYPE_CHECKING:
    import networkx as nx  # imported by build_wts only: the rest reads the graph it built

__all__ = ["WTS", "build_wts", "fraction_gcd"]


def _duration(x: object, what: str) -> Fraction:
    d = exact(x, what, error=WorkspaceError, allow_float=True)
    if d <= 0:
        raise WorkspaceError(f"{what}: a duration must be > 0 s, not {format_number(d)}")
    return d


def fraction_gcd(values: Iterable[Fraction]) -> Fraction:
    """The largest rational ``g`` of which every value is a whole multiple.

    >>> fraction_gcd([Fraction(3, 2), Fraction(5, 2), Fraction(1)])
    Fraction(1, 2)
    """
    vals = list(values)
    if not vals:
        raise ValueError("no values")
    den = math.lcm(*(v.denominator for v in vals))
    return Fraction(math.gcd(*(int(v * den) for v in vals)), den)


@dataclass(frozen=True)
class WTS:
    """A weighted transition system over the regions of a workspace."""

    workspace: Workspace
    graph: nx.DiGraph[int]
    initial: tuple[int, ...]

    def labels(self, region: int) -> frozenset[str]:
        """The propositions true in ``region``."""
        names: frozenset[str] = self.graph.nodes[region]["labels"]
        return names

    def duration(self, source: int, target: int) -> Fraction:
        """The duration of the transition ``source -> target``."""
        d: Fraction = self.graph.edges[source, target]["duration"]
        return d

    def successors(self, region: int) -> list[tuple[int, Fraction]]:
        """``(target, duration)`` for every transition out of ``region``, sorted by target."""
        return sorted(
            (t, data["duration"]) for t, data in self.graph.adj[region].items()
        )

    def durations(self) -> frozenset[Fraction]:
        """Every distinct transition duration."""
        return self._durations

    @cached_property
    def _durations(self) -> frozenset[Fraction]:
        out: set[Fraction] = set()
        for _, _, data in self.graph.edges(data=True):
            out.add(data["duration"])
        return frozenset(out)

    def time_step(self) -> Fraction:
        """``g``, the gcd of the durations: every reachable time is a multiple of it."""
        return fraction_gcd(self.durations())

    @cached_property
    def tick_scale(self) -> int:
        """Ticks per second: the lcm of the durations' denominators, so that every
        duration is a whole number of ticks (the search's integer time)."""
        return math.lcm(*(d.denominator for d in self.durations()))

    @cached_property
    def tick_moves(self) -> dict[int, tuple[tuple[int, Fraction | int, int], ...]]:
        """Per region, ``(target, duration, duration in ticks)`` sorted by target; a whole
        duration is an ``int`` (the same number, and cheaper to hash in the search's memos)."""
        scale = self.tick_scale
        out: dict[int, list[tuple[int, Fraction | int, int]]] = {r: [] for r in self.graph.nodes}
        for a, b, data in self.graph.edges(data=True):
            d: Fraction = data["duration"]
            exact: Fraction | int = d.numerator if d.denominator == 1 else d
            out[a].append((b, exact, d.numerator * (scale // d.denominator)))
        return {r: tuple(sorted(v)) for r, v in out.items()}


def build_wts(
    workspace: Workspace,
    duration: object | None = None,
    *,
    durations: Mapping[tuple[int, int], object] | None = None,
    stay: object | None = None,
    initial: Iterable[int] = (1,),
) -> WTS:
    """The WTS of ``workspace``: one transition per pair of face-adjacent regions.

    ``duration`` is the uniform ``δt``; ``durations`` gives it per edge (a value
    given for ``(a, b)`` also serves ``(b, a)`` unless that one is given too);
    every transition needs one or the other. ``stay`` adds a self-loop of that
    duration to every region. ``initial`` lists the initial regions.
    """
    default = None if duration is None else _duration(duration, "duration")
    per_edge: dict[tuple[int, int], Fraction] = {}
    n = len(workspace.regions)
    for key, value in (durations or {}).items():
        if not (isinstance(key, tuple) and len(key) == 2):
            raise WorkspaceError(f"durations: key {key!r} is not a pair of region ids")
        a, b = key
        for rid in (a, b):
            workspace.region(rid)
        if b not in workspace.neighbours(a):
            raise WorkspaceError(
                f"durations[{a}, {b}]: regions {a} and {b} are not adjacent, so no transition"
            )
        per_edge[(a, b)] = _duration(value, f"durations[{a}, {b}]")
    import networkx as nx

    g: nx.DiGraph[int] = nx.DiGraph()
    for r in workspace.regions:
        g.add_node(r.id, labels=r.labels, center=r.center)
    d: Fraction | None
    for r in workspace.regions:
        for other in workspace.neighbours(r.id):
            d = per_edge.get((r.id, other), per_edge.get((other, r.id), default))
            if d is None:
                raise WorkspaceError(
                    f"durations: no duration for the transition {r.id} -> {other}; "
                    "give one per edge or a uniform duration"
                )
            g.add_edge(r.id, other, duration=d)
    if stay is not None:
        d_stay = _duration(stay, "stay")
        for r in workspace.regions:
            g.add_edge(r.id, r.id, duration=d_stay)
    init = tuple(dict.fromkeys(initial))
    if not init:
        raise WorkspaceError("initial: give at least one initial region")
    for rid in init:
        if not isinstance(rid, int) or not 1 <= rid <= n:
            raise WorkspaceError(f"initial: region {rid!r} is not a region id 1..{n}")
    if g.number_of_edges() == 0:
        raise WorkspaceError("the workspace has a single region and no stay loop: no transition")
    return WTS(workspace, nx.freeze(g), init)
