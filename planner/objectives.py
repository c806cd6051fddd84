"""What "done" means for a task: invariants, deadlines, and the completion time.

A formula has the *deadline shape* when each of its eventualities (``F``, ``U``)
is bounded or occurs outside every ``G``/``R``: it is invariants plus tasks
that end (the paper's ``G !obs & F[0,50] (green & F[0,20] blue)``). Its
*invariants* are the top-level conjuncts ``G χ`` (interval ``[0,∞)``).

A run's *completion time* is the earliest time ``T`` after which only the
invariants remain to be kept: the run's prefix up to ``T`` guarantees the
formula for every continuation of the WTS that keeps the invariants (and at
least one such continuation exists). On a product node this is checked by
:class:`CompletionCheck`: every component outside the invariants is idle, or,
when the invariants are propositional (so "keeping them" means staying in the
regions that satisfy them), every such continuation leads the network to a
state where they are idle without ever running out of successors.

>>> from grammar import parse
>>> deadline_shape(parse("G !obs & F[0,50] (green & F[0,20] blue)"))
True
>>> [deadline_shape(parse(f)) for f in ("G F a", "G F[0,5] a", "F G a", "G !o & F[0,9] a")]
[False, True, False, True]
>>> [to_ascii(i) for i in invariants(parse("G !o & G (a -> F[0,3] b) & F c"))]
['!o', '!a | F[0,3] b']
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction

import networkx as nx

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
    children,
)
from grammar.facts import propositions
from grammar.normal_forms import nnf
from grammar.printers import to_ascii
from planner.translate import NetState, Network
from planner.wts import WTS

__all__ = ["CompletionCheck", "deadline_shape", "invariants", "lattice_warnings"]


def deadline_shape(f: Formula) -> bool:
    """Whether every eventuality of ``f`` (in NNF) is bounded or outside every G/R, and every
    unbounded G is a top-level invariant (``F G a`` can never be complete)."""
    for c in _conjuncts(nnf(f)):
        if isinstance(c, Always) and c.interval.is_full:
            if not _shape(c.arg, under_g=True):
                return False
        elif not _shape(c, under_g=False):
            return False
    return True


def _shape(f: Formula, under_g: bool) -> bool:
    if isinstance(f, (Eventually, Until)) and under_g and not f.interval.bounded:
        return False
    if isinstance(f, Always) and not f.interval.bounded:
        return False
    inner_g = under_g or isinstance(f, (Always, Release))
    if isinstance(f, Release):
        return _shape(f.left, under_g) and _shape(f.right, inner_g)
    return all(_shape(c, inner_g) for c in children(f))


def _conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, And):
        return _conjuncts(f.left) + _conjuncts(f.right)
    return [f]


def invariants(f: Formula) -> list[Formula]:
    """The bodies ``χ`` of the top-level conjuncts ``G χ`` of ``f`` (in NNF)."""
    return [c.arg for c in _conjuncts(nnf(f)) if isinstance(c, Always) and c.interval.is_full]


def _propositional(f: Formula) -> bool:
    if isinstance(f, (BoolConst, Prop)):
        return True
    if isinstance(f, (Not, And, Or)):
        return all(_propositional(c) for c in children(f))
    return False


def _eval(f: Formula, letter: frozenset[str]) -> bool:
    if isinstance(f, BoolConst):
        return f.value
    if isinstance(f, Prop):
        return f.name in letter
    if isinstance(f, Not):
        return not _eval(f.arg, letter)
    if isinstance(f, And):
        return _eval(f.left, letter) and _eval(f.right, letter)
    assert isinstance(f, Or)
    return _eval(f.left, letter) or _eval(f.right, letter)


def _subformulas(f: Formula, out: set[Formula]) -> None:
    if f in out:
        return
    out.add(f)
    for c in children(f):
        _subformulas(c, out)


class CompletionCheck:
    """Decides whether a product node ``(region, state)`` has completed the task."""

    def __init__(self, network: Network, wts: WTS, max_lookahead: int = 20_000) -> None:
        self.network, self.wts = network, wts
        rewritten = network.rewritten
        inv_roots: list[Always] = [c for c in _conjuncts(rewritten)
                                   if isinstance(c, Always) and c.interval.is_full]
        inside: set[Formula] = set()
        for root in inv_roots:
            _subformulas(root, inside)
        outside: set[Formula] = set()
        for conjunct in _conjuncts(rewritten):
            if conjunct not in inv_roots:
                _subformulas(conjunct, outside)
        positions = _component_positions(network)
        self.outside = tuple(sorted(
            pos for f, pos in positions.items() if f in outside or f not in inside
        ))
        self._idle = tuple(network.components[p].initial() for p in self.outside)
        bodies = [c.arg for c in inv_roots]
        self.propositional = all(_propositional(b) for b in bodies)
        self.keeps = {
            r: all(_eval(b, wts.labels(r)) for b in bodies) for r in wts.graph.nodes
        } if self.propositional else {}
        self.viable = self._viable() if self.propositional else set()
        self._known: dict[_Look, bool] = {}
        self.max_lookahead = max_lookahead

    def _viable(self) -> set[int]:
        """Regions keeping the invariants from which an infinite such path exists."""
        sub = nx.DiGraph(self.wts.graph.subgraph([r for r, ok in self.keeps.items() if ok]))
        alive: set[int] = set()
        for scc in nx.strongly_connected_components(sub):
            if len(scc) > 1 or any(sub.has_edge(r, r) for r in scc):
                alive |= scc
        todo = list(alive)
        while todo:  # everything that reaches a cycle, in one backward sweep
            r = todo.pop()
            for p in sub.predecessors(r):
                if p not in alive:
                    alive.add(p)
                    todo.append(p)
        return alive

    def idle(self, q: NetState) -> bool:
        """Whether every component outside the invariants is idle in ``q``."""
        return q.started and all(q.parts[p] == i for p, i in zip(self.outside, self._idle,
                                                                strict=True))

    def __call__(self, region: int, states: frozenset[NetState]) -> bool:
        """Whether a prefix ending in ``region`` whose word reaches ``states`` is complete."""
        if any(self.idle(q) for q in states):
            return True
        if not self.propositional:
            return False
        return self._guaranteed((region, states))

    def _children(self, node: _Look) -> list[_Look] | None:
        # ``None``: some continuation leaves the network without a run.
        """The continuations of ``node`` still to decide; ``None`` if one has no run."""
        r, states = node
        out: list[_Look] = []
        for r2, d in self.wts.successors(r):
            if r2 not in self.viable:
                continue
            letter = self.wts.labels(r2)
            nxt = frozenset(q2 for s in states for q2, _ in self.network.step(s, letter, d))
            if not nxt:
                return None
            if not any(self.idle(s) for s in nxt):
                out.append((r2, nxt))
        return out

    def _guaranteed(self, start: _Look) -> bool:
        """Whether every invariant-keeping continuation from ``start`` reaches idle states.

        The least fixpoint over the graph of (region, set of network states) met by
        reading all continuations at once: a node is good when each of its
        continuations either leaves the network no run (then it is bad), reaches
        an idle state, or reaches a good node. Cycles that never reach idle are
        not good. Results are kept across calls.
        """
        known = self._known
        if start in known:
            return known[start]
        children: dict[_Look, list[_Look]] = {}
        parent: dict[_Look, _Look | None] = {start: None}
        todo = [start]
        while todo:
            node = todo.pop()
            if node in children:
                continue
            kids = self._children(node)
            if kids is None or any(known.get(k) is False for k in kids):
                # Some continuation has no run: this node and every node on the way
                # to it are not guaranteed.
                back: _Look | None = node
                while back is not None:
                    known[back] = False
                    back = parent[back]
                return False
            if len(children) >= self.max_lookahead:
                known[start] = False  # too many continuations to decide: not guaranteed
                return False
            children[node] = kids
            for k in kids:
                if k not in children and k not in known:
                    parent.setdefault(k, node)
                    todo.append(k)
        waiting: dict[_Look, int] = {}
        parents: dict[_Look, list[_Look]] = {}
        ready: list[_Look] = []
        for node, kids in children.items():
            assert kids is not None
            open_kids = [k for k in kids if not known.get(k, False)]
            if any(k in known and not known[k] for k in kids):
                continue
            waiting[node] = len(open_kids)
            for k in open_kids:
                parents.setdefault(k, []).append(node)
            if not open_kids:
                ready.append(node)
        good: set[_Look] = set()
        while ready:
            node = ready.pop()
            good.add(node)
            for p in parents.get(node, ()):
                if p in waiting:
                    waiting[p] -= 1
                    if waiting[p] == 0:
                        ready.append(p)
        for node in children:
            known[node] = node in good
        return known[start]


_Look = tuple[int, frozenset[NetState]]


def _component_positions(network: Network) -> dict[Formula, int]:
    """Each temporal subformula of the rewritten formula and its component's position."""
    return {f: network._trig_to_pos[cid] for f, cid in network._comp_of.items()}


def lattice_warnings(f: Formula, step: Fraction, labelled: Iterable[str]) -> list[str]:
    """Warnings about ``f`` on a WTS whose times are multiples of ``step``.

    * a proposition that labels no region (a typo must not pass as "infeasible");
    * an interval that contains no multiple of ``step``: no delay the WTS can
      produce falls in it, so a plan needing it cannot exist on this lattice,
      though one might in dense time.
    """
    out = []
    missing = sorted(propositions(f) - set(labelled))
    for name in missing:
        out.append(f"proposition {name!r} labels no region of the workspace")
    seen: set[tuple[str, str]] = set()
    todo = [f]
    while todo:
        g = todo.pop()
        todo.extend(children(g))
        if not isinstance(g, (Next, WeakNext, Eventually, Always, Until, Release)):
            continue
        i = g.interval
        k = i.lo // step
        candidates = [k * step, (k + 1) * step]
        if isinstance(g, (Next, WeakNext)):
            candidates = [c for c in candidates if c > 0] or [step]
        if not any(i.contains(c) for c in candidates):
            key = (type(g).__name__, i.ascii())
            if key not in seen:
                seen.add(key)
                out.append(
                    f"interval {i.ascii()} of '{to_ascii(g)}' contains no multiple of the "
                    f"time step {step} s: no run of this WTS has a delay in it; a plan "
                    "needing one cannot exist here, though it might in dense time"
                )
    return out
