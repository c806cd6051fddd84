"""Büchi emptiness of a TBA over zones: does it accept some timed word?

:func:`check` explores the zone graph of a :class:`~planner.automata.tba.TBA` in the
semantics of :mod:`planner.automata.tba` (the first letter read at time 0, later delays
positive, invariants after each delay) and looks for a reachable strongly
connected set of zone-graph nodes whose internal edges meet every acceptance set:
an accepting cycle. Zones are difference-bound matrices over the integer
constants of ``tba.scaled(tba.time_scale())``, kept canonical and abstracted by
the classical extrapolation ``Extra_M`` with each clock's largest constant, which
makes the graph finite and keeps it exact for Büchi acceptance (every accepting
cycle of the abstract zone graph is the trace of an infinite accepting run, and
conversely: Tripakis 2009, Li 2009 for diagonal-free automata).

* ``non_zeno=True`` (the default) decides whether a *timed word* is accepted: the
  run must let time diverge, which is checked on
  :func:`~planner.automata.formats.zeno.with_time_progress` of the TBA (one more clock and
  acceptance set; a TBA that has them already is taken as it is).
* ``non_zeno=False`` is the plain check that ``tck-liveness`` performs: an
  accepting cycle, Zeno or not. It is what the TChecker export needs to be right
  for: on the non-Zeno export (the default) both checks agree.

A zone-graph node is ``(location, zone)``; a positive delay before every letter
but the first is a constraint on an extra clock reset on every edge. The
exploration is bounded by ``max_nodes`` (:class:`~planner.errors.BudgetExceededError`).

>>> from fractions import Fraction
>>> from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
>>> t = ClockConstraint("t", "<=", Fraction(50))
>>> zeno = TBA((Location(0, "l0"),), (0,), ("t",), ("p",),
...            (Edge(0, 0, LetterGuard.cube([], ["p"]), (t,), (), frozenset({0})),), 1)
>>> check(zeno, non_zeno=False).empty, check(zeno).empty
(False, True)
"""

from __future__ import annotations

from dataclasses import dataclass

from planner.automata.formats.zeno import with_time_progress
from planner.automata.tba import TBA, ClockConstraint
from planner.errors import BudgetExceededError

__all__ = ["Emptiness", "check", "is_empty"]

_INF = 1 << 60
"""The bound "no constraint" (encodings below are far smaller)."""
_LE0 = 1  # (0, <=)
_LT0 = 0  # (0, <)


def _bound(c: int, strict: bool) -> int:
    """The encoding of ``x - y < c`` (``strict``) or ``x - y <= c``: ordered by tightness."""
    return 2 * c + (0 if strict else 1)


def _add(a: int, b: int) -> int:
    if a >= _INF or b >= _INF:
        return _INF
    return (((a >> 1) + (b >> 1)) << 1) | (a & b & 1)


class _Zones:
    """Difference-bound matrices over ``dim`` clocks (index 0 is the constant 0)."""

    def __init__(self, dim: int, maxima: list[int]) -> None:
        self.dim = dim
        self.maxima = maxima  # M[0] = 0

    def zero(self) -> list[int]:
        return [_LE0] * (self.dim * self.dim)

    def empty(self, z: list[int]) -> bool:
        n = self.dim
        return any(z[i * n + i] < _LE0 for i in range(n))

    def tighten(self, z: list[int], i: int, j: int, b: int) -> bool:
        """``x_i - x_j`` bounded by ``b``, closed again; ``False`` when the zone empties."""
        n = self.dim
        if b >= z[i * n + j]:
            return True
        if _add(b, z[j * n + i]) < _LE0:
            return False
        z[i * n + j] = b
        for k in range(n):
            ki = z[k * n + i]
            if ki >= _INF:
                continue
            kib = _add(ki, b)
            for m in range(n):
                v = _add(kib, z[j * n + m])
                if v < z[k * n + m]:
                    z[k * n + m] = v
        return True

    def constrain(self, z: list[int], c: ClockConstraint, index: dict[str, int]) -> bool:
        x = index[c.clock]
        k = int(c.bound)
        if c.op in ("<", "<="):
            return self.tighten(z, x, 0, _bound(k, c.op == "<"))
        return self.tighten(z, 0, x, _bound(-k, c.op == ">"))

    def reset(self, z: list[int], x: int) -> None:
        n = self.dim
        for j in range(n):
            z[x * n + j] = z[j]  # row 0
            z[j * n + x] = z[j * n]  # column 0
        z[x * n + x] = _LE0

    def up(self, z: list[int]) -> None:
        n = self.dim
        for i in range(1, n):
            z[i * n] = _INF

    def close(self, z: list[int]) -> None:
        n = self.dim
        for k in range(n):
            for i in range(n):
                ik = z[i * n + k]
                if ik >= _INF:
                    continue
                for j in range(n):
                    v = _add(ik, z[k * n + j])
                    if v < z[i * n + j]:
                        z[i * n + j] = v

    def extrapolate(self, z: list[int]) -> None:
        """``Extra_M``: forget bounds above each clock's largest constant; then close."""
        n, m = self.dim, self.maxima
        changed = False
        for i in range(n):
            for j in range(n):
                if i == j:
                    continue
                v = z[i * n + j]
                if v < _INF and i != 0 and v > _bound(m[i], False):
                    z[i * n + j] = _INF
                    changed = True
                elif v < _bound(-m[j], True):
                    z[i * n + j] = _bound(-m[j], True)
                    changed = True
        if changed:
            self.close(z)


@dataclass(frozen=True, slots=True)
class Emptiness:
    """The verdict: ``empty``, the size of the zone graph explored, and, when not empty,
    the locations of an accepting strongly connected set (``cycle``), by name."""

    empty: bool
    nodes: int
    edges: int
    non_zeno: bool
    cycle: tuple[str, ...] = ()


def check(tba: TBA, *, non_zeno: bool = True, max_nodes: int = 200_000) -> Emptiness:
    """Whether ``tba`` accepts nothing (see the module docstring)."""
    a = with_time_progress(tba) if non_zeno else tba
    a = a.scaled(a.time_scale())
    clocks = {c: i + 1 for i, c in enumerate(a.clocks)}
    delay = len(clocks) + 1
    consts = a.max_constants()
    maxima = [0] + [int(consts[c]) for c in a.clocks] + [0]
    zones = _Zones(delay + 1, maxima)
    nodes: dict[tuple[int, tuple[int, ...]], int] = {}
    locs: list[int] = []
    zs: list[tuple[int, ...]] = []
    succ: list[list[tuple[int, frozenset[int]]]] = []
    todo: list[int] = []

    def node(loc: int, z: list[int]) -> int:
        key = (loc, tuple(z))
        found = nodes.get(key)
        if found is None:
            if len(nodes) >= max_nodes:
                raise BudgetExceededError(
                    f"the zone graph has more than {max_nodes} nodes", budget="max_nodes",
                    limit=max_nodes)
            found = nodes[key] = len(locs)
            locs.append(loc)
            zs.append(key[1])
            succ.append([])
            todo.append(found)
        return found

    def step(loc: int, z: list[int], first: bool) -> list[tuple[int, list[int], frozenset[int]]]:
        out = []
        for e in a.out_edges(loc):
            if e.guard.is_false:
                continue
            w = list(z)
            if first:  # the first letter, at time 0: the source's invariant holds now
                ok = all(zones.constrain(w, c, clocks) for c in a.locations[loc].invariant)
            else:  # a positive delay since the last letter
                ok = zones.tighten(w, 0, delay, _bound(0, True))
            if not (ok and all(zones.constrain(w, c, clocks) for c in e.clock_guard)):
                continue
            for r in e.resets:
                zones.reset(w, clocks[r])
            zones.reset(w, delay)
            inv = a.locations[e.target].invariant
            if not all(zones.constrain(w, c, clocks) for c in inv):
                continue
            zones.up(w)
            if not all(zones.constrain(w, c, clocks) for c in inv):
                continue
            zones.extrapolate(w)
            out.append((e.target, w, e.acceptance))
        return out

    for i in dict.fromkeys(a.initial):
        for target, w, _acc in step(i, zones.zero(), True):
            node(target, w)
    n_edges = 0
    while todo:
        v = todo.pop()
        for target, w, acc in step(locs[v], list(zs[v]), False):
            succ[v].append((node(target, w), acc))
            n_edges += 1
    cycle = _accepting_scc(succ, a.num_acceptance_sets)
    names = tuple(dict.fromkeys(a.locations[locs[v]].name for v in cycle))
    return Emptiness(not cycle, len(locs), n_edges, non_zeno, names)


def _accepting_scc(succ: list[list[tuple[int, frozenset[int]]]], n_sets: int) -> list[int]:
    """The nodes of a strongly connected set whose internal edges meet every set, or []."""
    n = len(succ)
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    stack: list[int] = []
    counter = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, 0)]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        while work:
            v, i = work[-1]
            if i < len(succ[v]):
                work[-1] = (v, i + 1)
                u = succ[v][i][0]
                if index[u] < 0:
                    index[u] = low[u] = counter
                    counter += 1
                    stack.append(u)
                    on_stack[u] = True
                    work.append((u, 0))
                elif on_stack[u]:
                    low[v] = min(low[v], index[u])
                continue
            work.pop()
            if work:
                p = work[-1][0]
                low[p] = min(low[p], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp.append(w)
                    if w == v:
                        break
                members = set(comp)
                seen: set[int] = set()
                internal = False
                for x in comp:
                    for u, acc in succ[x]:
                        if u in members:
                            internal = True
                            seen |= acc
                if internal and len(seen) >= n_sets and seen >= set(range(n_sets)):
                    return sorted(comp)
    return []


def is_empty(tba: TBA, *, non_zeno: bool = True) -> bool:
    """Whether ``tba`` accepts no timed word (``non_zeno``) or has no accepting run at all."""
    return check(tba, non_zeno=non_zeno).empty

