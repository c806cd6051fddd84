"""What "done" means for a task: invariants, deadlines, and the completion time.

A formula has the *deadline shape* when each of its eventualities (``F``, ``U``)
is bounded or occurs outside every ``G``/``R``: it is invariants plus tasks
that end (the paper's ``G !obs & F[0,50] (green & F[0,20] blue)``). Its
*invariants* are the top-level conjuncts ``G χ`` (interval ``[0,∞)``); the
rest is the *task*.

**Completion time.** A run's completion time is the earliest time ``t`` of one of
its events at which the run's prefix up to ``t`` is *informative* for the task:
the prefix satisfies the task whatever comes after it, for every timed
continuation (not only those of the WTS), because every witness the task needs
has been seen and every window a bounded ``G`` watches lies in the past. (This
is the informative-prefix notion of Kupferman and Vardi: the three-valued
evaluation of the task on the prefix, with the future unknown, is true. So a
task that is true for a reason no witness shows, ``F[0,9] a | G[0,9] !a``, is not
complete before ``a`` is seen or 9 s have passed.) The invariants must then be
kept forever, which the plan's cycle does.

On the product this is a property of one node, so no look-ahead over
continuations is needed: with the invariants given components of their own
(:func:`~planner.automata.network.translate` with ``separate_invariants=True``), a node
is complete when every component of the task is discharged in its network state
(:meth:`~planner.automata.components.Component.discharged`): idle, or a bounded ``G``
whose window has closed. :class:`Completion` checks that.

Examples, with 5 s moves from region 1 to region 2 (labelled ``b`` or ``c``):
``G !o & X[0,10] b`` completes at 5 (when ``b`` is seen, not at 0 while the object
is still at the start); ``G !o & F[0,20] c`` and ``G (a -> F[0,5] b) & F[0,20] c``
both at 5; ``G !o & F[2.5,17.5] F[5,15] b`` when ``b`` is first reached (at 15 on
a path reaching it then); the paper's task at 40 s.

>>> from grammar import parse
>>> deadline_shape(parse("G !obs & F[0,50] (green & F[0,20] blue)"))
True
>>> [deadline_shape(parse(f)) for f in ("G F a", "G F[0,5] a", "F G a", "G !o & F[0,9] a")]
[False, True, False, True]
>>> [to_ascii(i) for i in invariants(parse("G !o & G (a -> F[0,3] b) & F c"))]
['!o', '!a | F[0,3] b']
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from fractions import Fraction

import numpy as np

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Iff,
    Implies,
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
from planner.automata.components_single import ReleaseComp, UntilYoungest
from planner.automata.network import NetState, Network
from planner.search.wts import WTS

__all__ = [
    "Completion", "deadline_shape", "holds_on", "implied_recurrent_regions", "invariants",
    "is_propositional", "keeping", "keeping_regions", "lattice_warnings", "recurrent_regions",
    "triggered_sets",
]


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


def obstacles_of(f: Formula) -> frozenset[str]:
    """The propositions ``f`` forbids everywhere: ``p`` with ``!p`` a conjunct of a top-level
    invariant ``G χ`` (what the simulation's ``obstacles`` verdict checks and the page draws
    as obstacles).

    >>> from grammar import parse
    >>> sorted(obstacles_of(parse("G !hazard & G (!obs & !wall) & F[0,5] goal")))
    ['hazard', 'obs', 'wall']
    >>> sorted(obstacles_of(parse("G (!a | b)")))
    []
    """
    return frozenset(c.arg.name for chi in invariants(f) for c in _conjuncts(chi)
                     if isinstance(c, Not) and isinstance(c.arg, Prop))


def is_propositional(f: Formula) -> bool:
    """Whether ``f`` has no temporal operator (constants, propositions, Boolean connectives).

    >>> from grammar import parse
    >>> is_propositional(parse("a -> !b")), is_propositional(parse("F a"))
    (True, False)
    """
    if isinstance(f, (BoolConst, Prop)):
        return True
    if isinstance(f, (Not, And, Or, Implies, Iff)):
        return all(is_propositional(c) for c in children(f))
    return False


def holds_on(f: Formula, letter: frozenset[str]) -> bool:
    """The truth of a propositional ``f`` on one letter (the propositions true there)."""
    if isinstance(f, BoolConst):
        return f.value
    if isinstance(f, Prop):
        return f.name in letter
    if isinstance(f, Not):
        return not holds_on(f.arg, letter)
    assert isinstance(f, (And, Or, Implies, Iff))
    a, b = holds_on(f.left, letter), holds_on(f.right, letter)
    if isinstance(f, And):
        return a and b
    if isinstance(f, Or):
        return a or b
    if isinstance(f, Implies):
        return (not a) or b
    return a == b


def _regions_where(wts: WTS, ok: Callable[[frozenset[str]], bool]) -> frozenset[int]:
    """The regions whose label satisfies ``ok``: decided once per distinct label, then
    gathered from the workspace's label array."""
    ws = wts.workspace
    good = np.fromiter((ok(letter) for letter in ws.letters), dtype=bool, count=len(ws.letters))
    ids = np.flatnonzero(good[ws.letter_of])
    return frozenset(ids[ids > 0].tolist())


def _holding(psi: Formula) -> Callable[[frozenset[str]], bool]:
    return lambda letter: holds_on(psi, letter)


def _failing(psi: Formula) -> Callable[[frozenset[str]], bool]:
    return lambda letter: not holds_on(psi, letter)


def keeping_regions(f: Formula, wts: WTS) -> frozenset[int]:
    """The regions every run of ``wts`` must stay in: those satisfying each propositional
    invariant ``G χ`` of ``f`` (all regions when it has none).

    >>> from grammar import parse
    >>> from planner.search.workspace import Workspace
    >>> from planner.search.wts import build_wts
    >>> wts = build_wts(Workspace(cells=(3, 1), l_hat=1, l0=1, labels={2: {"o"}}), 1)
    >>> sorted(keeping_regions(parse("G !o & F[0,5] p"), wts))
    [1, 3]
    """
    return keeping(wts, [b for b in invariants(f) if is_propositional(b)])


def keeping(wts: WTS, bodies: Iterable[Formula]) -> frozenset[int]:
    """The regions whose label satisfies every propositional formula of ``bodies``."""
    parts = list(bodies)
    return _regions_where(wts, lambda letter: all(holds_on(b, letter) for b in parts))


def recurrent_regions(f: Formula, wts: WTS) -> list[frozenset[int]]:
    """Sets of regions every accepting run visits infinitely often: for each invariant
    ``G χ`` with a conjunct ``F_I ψ`` or ``φ U_I ψ`` of ``χ`` (``ψ`` propositional), the
    regions where ``ψ`` holds. So every cycle of a plan meets each set.

    >>> from grammar import parse
    >>> from planner.search.workspace import Workspace
    >>> from planner.search.wts import build_wts
    >>> wts = build_wts(Workspace(cells=(3, 1), l_hat=1, l0=1, labels={3: {"a"}}), 1)
    >>> recurrent_regions(parse("G !o & G F[0,5] a"), wts)
    [frozenset({3})]
    """
    out: list[frozenset[int]] = []
    for body in invariants(f):
        for c in _conjuncts(body):
            if isinstance(c, (Eventually, Until)) and is_propositional(
                    psi := c.arg if isinstance(c, Eventually) else c.right):
                out.append(_regions_where(wts, _holding(psi)))
    return out


def implied_recurrent_regions(f: Formula, wts: WTS) -> list[frozenset[int]]:
    """:func:`recurrent_regions`, and the sets responses add to them: for a conjunct
    ``¬φ ∨ F_I ψ`` (``φ → F_I ψ``) of an invariant ``G χ``, ``φ`` and ``ψ`` propositional,
    when every region of a recurrent set satisfies ``φ`` the regions of ``ψ`` are recurrent
    too (``φ`` holds infinitely often, and each time ``ψ`` follows). Iterated to a fixpoint.

    >>> from grammar import parse
    >>> from planner.search.workspace import Workspace
    >>> from planner.search.wts import build_wts
    >>> wts = build_wts(Workspace(cells=(3, 1), l_hat=1, l0=1, labels={1: {"q"}, 3: {"r"}}), 1)
    >>> implied_recurrent_regions(parse("G (q -> F[0,9] r) & G F q"), wts)
    [frozenset({1}), frozenset({3})]
    """
    out = recurrent_regions(f, wts)
    rules: list[tuple[frozenset[int], frozenset[int]]] = []
    for body in invariants(f):
        for c in _conjuncts(body):
            if not isinstance(c, Or):
                continue
            for cond, ev in ((c.left, c.right), (c.right, c.left)):
                if isinstance(ev, (Eventually, Until)) and is_propositional(cond) and \
                        is_propositional(psi := ev.arg if isinstance(ev, Eventually) else ev.right):
                    when = _regions_where(wts, _failing(cond))
                    rules.append((when, _regions_where(wts, _holding(psi))))
    changed = True
    while changed:
        changed = False
        for when, then in rules:
            if then not in out and any(s and s <= when for s in out):
                out.append(then)
                changed = True
    return out


def triggered_sets(network: Network, formula: Formula) -> dict[int, Formula]:
    """The acceptance sets met exactly by the steps where a propositional ``ψ`` holds: those
    of the unbounded untils that are a conjunct of a top-level ``G χ`` (the ``G`` triggers
    them at every step, so they are never idle after a step without ``ψ``)."""
    wanted: dict[str, Formula] = {}
    for body in invariants(formula):
        for c in _conjuncts(body):
            if isinstance(c, (Eventually, Until)) and c.interval.hi is None:
                psi = c.arg if isinstance(c, Eventually) else c.right
                if is_propositional(psi):
                    wanted[to_ascii(c)] = psi
    out: dict[int, Formula] = {}
    for comp in network.components:
        if isinstance(comp, UntilYoungest) and comp.acceptance is not None:
            found = wanted.get(comp.name)
            if found is not None:
                out[comp.acceptance] = found
    return out


class Completion:
    """Decides whether a network state has completed the task (see the module doc).

    The network must be built with ``separate_invariants=True`` so that the
    invariants' components are not shared with the rest of the task.

    >>> from grammar import parse
    >>> from planner.automata.network import translate
    >>> net = translate(parse("G !o & F[0,9] a"), separate_invariants=True)
    >>> done = Completion(net)
    >>> [s0] = net.initial()
    >>> [done(q) for q, _ in net.step(s0, frozenset(), 0)]
    [False]
    >>> [done(q) for q, _ in net.step(s0, frozenset({"a"}), 0)]
    [True]
    """

    def __init__(self, network: Network) -> None:
        self.network = network
        self.outside = tuple(p for p, inv in enumerate(network.in_invariant) if not inv)
        self._components = tuple(network.components[p] for p in self.outside)

    def can_stay_open(self) -> bool:
        """Whether a run can satisfy the task without ever completing it: only an
        unbounded release (``φ R ψ``: ψ kept forever, φ never seen) can; every other
        component of the deadline shape is discharged at a finite time on every
        accepting run. When this is ``False``, no complete node means no plan."""
        return any(isinstance(c, ReleaseComp) and not c.bounded for c in self._components)

    def __call__(self, q: NetState) -> bool:
        """Whether every component outside the invariants is discharged in ``q``."""
        return q.started and all(
            c.discharged(q.parts[p]) for p, c in zip(self.outside, self._components, strict=True)
        )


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
