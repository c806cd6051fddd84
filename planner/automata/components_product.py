"""The explicit TBA of a component network: the product of its symbolic components.

Locations are the reachable tuples of component modes (plus ``init``, before
the first letter); the clocks are ``x<k>_<slot>`` for the slots of component
``k`` (processing order), except that the components only the initial
constraint triggers (they fire once, at time 0) share one never-reset clock
``t``; constants are in the formula's own time unit (exact Fractions). The
trigger choice is the same top-down DNF expansion as in the network, done
symbolically: each edge carries the conjunction of the literals its trigger
choice needed. Edges that differ only in the letter guard are merged into one
DNF guard; clock guards are reduced to one lower and one upper bound per clock
and dropped when unsatisfiable; clocks that no edge tests are left out (e.g.
the spare group clocks of an ``F_⟨a,b⟩`` that fires once).

>>> from grammar import parse
>>> from planner.automata.network import translate
>>> a = product_tba(translate(parse("p U[0,3] q")))
>>> a.num_locations, a.num_clocks, sorted(str(e.guard) for e in a.out_edges(0))
(3, 1, ['p', 'q'])
"""

from __future__ import annotations

from collections.abc import Hashable
from fractions import Fraction
from typing import TYPE_CHECKING

from planner.automata.components import Component
from planner.automata.tba import TBA, ClockConstraint, Cube, Edge, LetterGuard, Location
from planner.errors import BudgetExceededError

if TYPE_CHECKING:  # pragma: no cover
    from planner.automata.network import Budget, Network

__all__ = ["location_bound", "product_tba", "top_level"]

_Atom = tuple[int, str, int]  # (global clock index, op, scaled integer constant)
_Key = tuple[bool, tuple[Hashable, ...]]


def location_bound(network: Network) -> int:
    """An upper bound on the locations of :func:`product_tba` (before building it)."""
    n = 2
    for c in network.symbolic:
        n *= c.mode_bound()
    return n


def top_level(network: Network) -> frozenset[int]:
    """The components (processing positions) whose trigger occurs in no operand.

    Only the initial constraint can trigger them, so they fire at most once, at time 0.
    """
    sk = network.skeletons
    used: set[int] = set()
    for c in network.symbolic:
        for attr in ("arg", "left", "right"):
            skel = getattr(c, attr, None)
            if isinstance(skel, int):
                for term in sk.sym_dnf((skel,)):
                    used |= term.trig
    return frozenset(range(len(network.symbolic))) - used


def product_tba(network: Network, *, budget: Budget | None = None) -> TBA:
    """The explicit TBA of ``network`` (``F_⟨a,b⟩`` in its dense-time form)."""
    budget = budget or network.budget
    comps = network.symbolic
    # A component triggered only by the initial constraint fires once, at time 0: its
    # clocks are reset only then, so they all equal the global time ``t`` (never reset).
    top = top_level(network)
    slot_map: list[tuple[int, ...]] = []
    clocks: list[str] = []
    shared: int | None = None
    for k, c in enumerate(comps):
        if k in top and c.nslots:
            if shared is None:
                shared = len(clocks)
                clocks.append("t")
            slot_map.append((shared,) * c.nslots)
        else:
            slot_map.append(tuple(range(len(clocks), len(clocks) + c.nslots)))
            clocks += [f"x{k}_{s}" for s in range(c.nslots)]
    if len(clocks) > budget.max_clocks:
        raise BudgetExceededError(
            f"{len(clocks)} clocks exceed the budget of {budget.max_clocks}",
            budget="max_clocks", limit=budget.max_clocks,
        )
    sk = network.skeletons
    init: _Key = (False, tuple(c.initial_mode() for c in comps))
    ids: dict[_Key, int] = {init: 0}
    order = [init]
    EdgeKey = tuple[int, int, tuple[_Atom, ...], tuple[int, ...], frozenset[int]]
    edges: dict[EdgeKey, list[tuple[frozenset[str], frozenset[str]]]] = {}
    Partial = tuple[
        frozenset[int], frozenset[str], frozenset[str], tuple[_Atom, ...], tuple[int, ...],
        tuple[Hashable, ...], frozenset[int],
    ]
    i = 0
    while i < len(order):
        started, modes = order[i]
        roots = sk.sym_dnf((network.root,)) if not started else sk.sym_dnf(())
        partial: dict[Partial, None] = {
            (t.trig, t.pos, t.neg, (), (), (), frozenset()): None for t in roots
        }
        for pos, comp in enumerate(comps):
            nxt: dict[Partial, None] = {}
            smap = slot_map[pos]
            no_resets = pos in top
            acc_k = comp.acceptance
            for trig, ppos, pneg, guard, resets, targets, acc in partial:
                for alt in comp.sym_alternatives(modes[pos], pos in trig):
                    g = guard + tuple((smap[s], op, c) for s, op, c in alt.guard)
                    r = resets if no_resets else resets + tuple(smap[s] for s in alt.resets)
                    a = acc | {acc_k} if alt.accepting and acc_k is not None else acc
                    t2 = (*targets, alt.target)
                    for term in sk.sym_dnf(alt.req):
                        p2, n2 = ppos | term.pos, pneg | term.neg
                        if p2 & n2:
                            continue
                        nxt[((trig | term.trig) - {pos}, p2, n2, g, r, t2, a)] = None
            if len(nxt) > budget.max_edges:
                raise BudgetExceededError(
                    f"more than {budget.max_edges} TBA edges from one location",
                    budget="max_edges", limit=budget.max_edges,
                )
            partial = nxt
        for _trig, ppos, pneg, guard, resets, targets, acc in partial:
            simple = _simplify(guard)
            if simple is None:
                continue
            key: _Key = (True, targets)
            j = ids.get(key)
            if j is None:
                if len(ids) >= budget.max_locations:
                    raise BudgetExceededError(
                        f"more than {budget.max_locations} TBA locations",
                        budget="max_locations", limit=budget.max_locations,
                    )
                j = ids[key] = len(order)
                order.append(key)
            ekey = (i, j, simple, tuple(sorted(set(resets))), acc)
            edges.setdefault(ekey, []).append((ppos, pneg))
            if len(edges) > budget.max_edges:
                raise BudgetExceededError(
                    f"more than {budget.max_edges} TBA edges",
                    budget="max_edges", limit=budget.max_edges,
                )
        i += 1
    scale = network.scale
    constraint_cache: dict[_Atom, ClockConstraint] = {}

    def constraint(atom: _Atom) -> ClockConstraint:
        c = constraint_cache.get(atom)
        if c is None:
            k, op, v = atom
            c = constraint_cache[atom] = ClockConstraint(
                clocks[k], op, Fraction(v, scale)  # type: ignore[arg-type]
            )
        return c

    # A clock that no reachable edge tests is useless: drop it (and its resets).
    used = {k for (_s, _d, guard, _r, _a) in edges for k, _op, _c in guard}
    edge_list = tuple(
        Edge(
            src, dst,
            LetterGuard(tuple(Cube(tuple(p), tuple(n)) for p, n in dict.fromkeys(cubes))),
            tuple(constraint(a) for a in guard),
            tuple(clocks[k] for k in resets if k in used),
            acc,
        )
        for (src, dst, guard, resets, acc), cubes in edges.items()
    )
    locations = tuple(Location(k, _loc_name(comps, key)) for k, key in enumerate(order))
    kept = tuple(c for k, c in enumerate(clocks) if k in used)
    return TBA(locations, (0,), kept, network.props, edge_list,
               network.num_acceptance_sets, network.acceptance_names)


def _loc_name(comps: tuple[Component, ...], key: _Key) -> str:
    started, modes = key
    if not started:
        return "init"
    bits = [f"{k}:{c.mode_name(m)}" for k, (c, m) in enumerate(zip(comps, modes, strict=True))
            if m != c.initial_mode()]
    return " ".join(bits) or "idle"


def _simplify(guard: tuple[_Atom, ...]) -> tuple[_Atom, ...] | None:
    """The tightest equivalent conjunction (one lower, one upper bound per clock), or None."""
    if len(guard) <= 1:
        return guard
    lower: dict[int, tuple[int, bool]] = {}  # clock -> (bound, strict)
    upper: dict[int, tuple[int, bool]] = {}
    for k, op, c in guard:
        strict = op in ("<", ">")
        if op in ("<", "<="):
            old = upper.get(k)
            if old is None or c < old[0] or (c == old[0] and strict):
                upper[k] = (c, strict)
        else:
            old = lower.get(k)
            if old is None or c > old[0] or (c == old[0] and strict):
                lower[k] = (c, strict)
    out: list[_Atom] = []
    for k, (c, strict) in lower.items():
        hi = upper.get(k)
        if hi is not None and (c > hi[0] or (c == hi[0] and (strict or hi[1]))):
            return None
        out.append((k, ">" if strict else ">=", c))
    for k, (c, strict) in upper.items():
        out.append((k, "<" if strict else "<=", c))
    return tuple(sorted(out))


def to_tba(network: Network, *, budget: Budget | None = None) -> TBA:
    """The explicit TBA of ``network``: the product of its symbolic components.

    The same as :func:`product_tba`; ``budget`` defaults to the network's own.
    """
    return product_tba(network, budget=budget)
