"""MITL → component network (on the fly) and → explicit TBA (on demand).

:func:`translate` rewrites a formula (:func:`~planner.automata.rewriting.rewrite`: NNF;
bilateral until/release reduced to unilateral pieces,
``φ U_⟨a,b⟩ ψ ≡ F_⟨a,b⟩ ψ ∧ φ U_⟨a,∞) ψ`` and
``φ R_⟨a,b⟩ ψ ≡ G_⟨a,b⟩ ψ ∨ φ R_⟨a,∞) ψ``), hash-conses the subformulas into a
DAG, scales every constant to an integer and builds one component
(:mod:`planner.automata.components`) per temporal subformula. The result is a
:class:`Network`, searchable on the fly:

* ``network.initial()`` → the initial states (one), before the first letter;
* ``network.step(state, letter, delay)`` → the successors, a tuple of
  ``(next_state, acceptance_sets_hit)``; the first letter is read at time 0
  with ``delay == 0``, every later delay is > 0.

States are hashable :class:`NetState` values holding the component modes and
exact clock ages (in units of ``1/network.scale``; an age past the largest
constant its component compares with is capped to that constant + 1; idle
clocks are ``None``; group components are rotated to a canonical ring
position); treat them as opaque and use :meth:`Network.describe` to print one.
Iteration order is deterministic and ``step`` is memoised on (state after the
delay, letter restricted to ``network.props``). A successor is left out when
another successor of the same step hits at least its acceptance sets and has a
state that simulates it (component-wise: idle covers pending, an older or
younger age covers the other as the operator allows, fewer obligations cover
more); this preserves the accepted language.
A run is accepting iff every acceptance set (``range(network.num_acceptance_sets)``,
one per unbounded eventuality, named in ``network.acceptance_names``) is hit
infinitely often.

With fixed durations on a time lattice the ages take finitely many values, so a
product search (network × WTS) is exact and finite (design note, section 5).
``F_⟨a,b⟩`` (0 < a < b < ∞) is the deterministic lattice component by default;
``translate(f, dense=True)`` uses the nondeterministic dense-time groups instead
(fewer states when a/g is large, more when b/(b−a) is large).

:func:`~planner.automata.components_product.to_tba` builds the explicit
:class:`~planner.automata.tba.TBA`, the product of the components as timed automata
(``F_⟨a,b⟩`` in its dense-time form).

>>> from grammar import parse
>>> from planner.automata.components_product import to_tba
>>> net = translate(parse("G (p -> F[0,2] q)"))
>>> [s0] = net.initial()
>>> [(s1, acc)] = net.step(s0, frozenset({"p"}), Fraction(0))
>>> [t for t, _ in net.step(s1, frozenset(), Fraction(3))]
[]
>>> [net.describe(t) for t, _ in net.step(s1, frozenset({"q"}), Fraction(2))]
['G (!p | F[0,2] q): pending()']
>>> a = to_tba(net)
>>> a.num_clocks, a.num_acceptance_sets
(1, 0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import NamedTuple

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from planner.automata.components import Age, Bounds, Component, LocalState
from planner.automata.components_groups import FGroups, FLattice, GWindows
from planner.automata.components_single import NextComp, ReleaseComp, UntilOldest, UntilYoungest
from planner.automata.components_skeleton import Skeletons
from planner.automata.rewriting import (
    collect_constants,
    collect_props,
    rewrite,
    subformula_name,
    top_conjuncts,
)
from planner.errors import BudgetExceededError, WordError

__all__ = ["Budget", "NetState", "Network", "Successor", "translate"]

_EMPTY: frozenset[str] = frozenset()


@dataclass(frozen=True, slots=True)
class Budget:
    """Limits of the translation; exceeding one raises :class:`BudgetExceededError`.

    ``max_states`` bounds the distinct network states stepped (memo entries);
    ``max_dnf_terms`` the size of a trigger-choice DNF.
    """

    max_components: int = 1_000
    max_clocks: int = 256
    max_locations: int = 100_000
    max_edges: int = 1_000_000
    max_states: int = 2_000_000
    max_dnf_terms: int = 4096


class NetState(NamedTuple):
    """A network state: whether the first letter was read, and each component's state."""

    started: bool
    parts: tuple[LocalState, ...]


Successor = tuple[NetState, frozenset[int]]
"""A successor state and the acceptance sets hit by the step."""


# ------------------------------------------------------------------ the network


class Network:
    """The component network of a formula, searchable on the fly (see the module doc).

    Attributes: ``formula`` (as given), ``rewritten`` (after :func:`rewrite`),
    ``props`` (its atomic propositions, sorted), ``scale`` (time unit of the
    internal integer constants is ``1/scale``), ``components`` (concrete, in
    processing order: parents before children) and ``symbolic`` (the same with
    ``F_⟨a,b⟩`` in dense form), ``acceptance_names``.
    """

    def __init__(
        self, formula: Formula, *, dense: bool = False, budget: Budget = Budget(),
        separate_invariants: bool = False, time_denominator: int = 1,
    ) -> None:
        self.formula = formula
        self.budget = budget
        self.rewritten = rewrite(formula)
        props: set[str] = set()
        collect_props(self.rewritten, props)
        self.props: tuple[str, ...] = tuple(sorted(props))
        self._propset = frozenset(props)
        consts: set[Fraction] = set()
        collect_constants(self.rewritten, consts)
        self.scale = math.lcm(time_denominator, *(c.denominator for c in consts))
        self.skeletons = Skeletons(budget.max_dnf_terms)
        self._comp_of: dict[tuple[bool, Formula], int] = {}
        comps: list[Component] = []
        self._build_list = comps
        self._dense = dense
        self._in_invariant = False
        scopes: list[bool] = []
        self._scopes = scopes
        if separate_invariants:
            # The top-level invariants get components of their own, never shared with the
            # rest of the task, so that "the rest is discharged" is a property of a state.
            root = self.skeletons.const(True)
            for conjunct in top_conjuncts(self.rewritten):
                self._in_invariant = isinstance(conjunct, Always) and conjunct.interval.is_full
                root = self.skeletons.conj(root, self._skel(conjunct))
            self._in_invariant = False
            self.root = root
        else:
            self.root = self._skel(self.rewritten)
        # Children are built before their parents: reverse creation order is topological.
        self.components: tuple[Component, ...] = tuple(reversed(comps))
        self.symbolic: tuple[Component, ...] = tuple(
            c.symbolic if isinstance(c, FLattice) else c for c in self.components
        )
        index = {id(c): k for k, c in enumerate(self.components)}
        self._trig_to_pos = {cid: index[id(comps[cid])] for cid in range(len(comps))}
        inv = [False] * len(comps)
        for cid, in_inv in enumerate(scopes):
            inv[self._trig_to_pos[cid]] = in_inv
        self.in_invariant: tuple[bool, ...] = tuple(inv)
        """Per component position: built for a top-level invariant ``G χ`` (only with
        ``separate_invariants``; otherwise all ``False``)."""
        self.skeletons.renumber(self._trig_to_pos)
        names: list[str] = []
        for c in self.components:
            if isinstance(c, UntilYoungest):
                c.acceptance = len(names)
                names.append(c.name)
        for c, s in zip(self.components, self.symbolic, strict=True):
            s.acceptance = c.acceptance
        self.acceptance_names: tuple[str, ...] = tuple(names)
        self.num_acceptance_sets = len(names)
        clocks = sum(c.nslots for c in self.components)
        if clocks > budget.max_clocks:
            raise BudgetExceededError(
                f"{clocks} clocks exceed the budget of {budget.max_clocks}",
                budget="max_clocks", limit=budget.max_clocks,
            )
        self._advanced: dict[tuple[tuple[LocalState, ...], Fraction | int], tuple[LocalState, ...]]
        self._advanced = {}
        self._memo: dict[tuple[bool, tuple[LocalState, ...], frozenset[str]], tuple[Successor, ...]]
        self._memo = {}

    # ---- building
    def _bounds(self, iv: Interval) -> Bounds:
        s = self.scale
        hi = None if iv.hi is None else int(iv.hi * s)
        return Bounds(int(iv.lo * s), hi, iv.lo_closed, iv.hi_closed)

    def _skel(self, f: Formula) -> int:
        sk = self.skeletons
        match f:
            case BoolConst(v):
                return sk.const(v)
            case Prop(name):
                return sk.lit(name, True)
            case Not(Prop(name)):
                return sk.lit(name, False)
            case And(a, b):
                return sk.conj(self._skel(a), self._skel(b))
            case Or(a, b):
                return sk.disj(self._skel(a), self._skel(b))
        return sk.trig(self._component(f))

    def _component(self, f: Formula) -> int:
        cid = self._comp_of.get((self._in_invariant, f))
        if cid is not None:
            return cid
        name = subformula_name(f)
        comp: Component
        match f:
            case Next(i, a) | WeakNext(i, a):
                comp = NextComp(name, self._bounds(i), self._skel(a), isinstance(f, WeakNext))
            case Eventually(i, a):
                b, arg = self._bounds(i), self._skel(a)
                if b.hi is None:
                    comp = UntilYoungest(name, b, self.skeletons.const(True), arg)
                elif b.lo == 0:
                    comp = UntilOldest(name, b, self.skeletons.const(True), arg)
                else:
                    comp = FGroups(name, b, arg) if self._dense else FLattice(name, b, arg)
            case Always(i, a):
                b, arg = self._bounds(i), self._skel(a)
                if b.lo > 0 and b.hi is not None:
                    comp = GWindows(name, b, arg)
                else:
                    comp = ReleaseComp(name, b, self.skeletons.const(False), arg)
            case Until(i, a, c):
                b, left, right = self._bounds(i), self._skel(a), self._skel(c)
                cls = UntilYoungest if b.hi is None else UntilOldest
                comp = cls(name, b, left, right)
            case Release(i, a, c):
                comp = ReleaseComp(name, self._bounds(i), self._skel(a), self._skel(c))
            case _:  # pragma: no cover
                raise TypeError(f"unexpected subformula {f!r}")
        if len(self._build_list) >= self.budget.max_components:
            raise BudgetExceededError(
                f"more than {self.budget.max_components} temporal subformulas",
                budget="max_components", limit=self.budget.max_components,
            )
        cid = len(self._build_list)
        self._build_list.append(comp)
        self._scopes.append(self._in_invariant)
        self._comp_of[(self._in_invariant, f)] = cid
        return cid

    # ---- facts
    @property
    def num_components(self) -> int:
        """The number of temporal subformulas (components)."""
        return len(self.components)

    @property
    def states_explored(self) -> int:
        """The number of distinct (state, letter) pairs stepped so far."""
        return len(self._memo)

    def max_constant(self) -> Fraction:
        """The largest constant of the formula, in its own time unit."""
        return Fraction(max((c.max_const for c in self.components), default=0), self.scale)

    # ---- on-the-fly interface
    def initial(self) -> tuple[NetState, ...]:
        """The initial states (one): nothing pending, the first letter not read yet."""
        return (NetState(False, tuple(c.initial() for c in self.components)),)

    def step(self, state: NetState, letter: frozenset[str], delay: Fraction | int) -> tuple[
        Successor, ...
    ]:
        """The successors of ``state`` reading ``letter`` after ``delay``.

        ``delay`` must be 0 for the first letter and > 0 afterwards. Returns a
        deterministic tuple of distinct ``(next_state, acceptance_sets_hit)``;
        a successor is left out when another one covers its state and hits at
        least its acceptance sets (see the module doc).
        """
        if not state.started:
            if delay != 0:
                raise WordError(f"the first letter is read at time 0, not after delay {delay}")
            parts = state.parts
        else:
            advanced = self._advanced.get((state.parts, delay))
            if advanced is None:
                if delay <= 0:
                    raise WordError(f"delay {delay} must be positive: times strictly increase")
                d = Fraction(delay) * self.scale
                dd: Age = d.numerator if d.denominator == 1 else d
                advanced = tuple(
                    c.advance(p, dd) for c, p in zip(self.components, state.parts, strict=True)
                )
                if len(self._advanced) < self.budget.max_states:
                    self._advanced[(state.parts, delay)] = advanced
            parts = advanced
        if not isinstance(letter, frozenset):
            letter = frozenset(letter)
        letter = letter & self._propset if letter else _EMPTY
        key = (state.started, parts, letter)
        out = self._memo.get(key)
        if out is None:
            if len(self._memo) >= self.budget.max_states:
                raise BudgetExceededError(
                    f"more than {self.budget.max_states} network states explored",
                    budget="max_states", limit=self.budget.max_states,
                )
            out = self._expand(state.started, parts, letter)
            self._memo[key] = out
        return out

    def _expand(
        self, started: bool, parts: tuple[LocalState, ...], letter: frozenset[str]
    ) -> tuple[Successor, ...]:
        sk = self.skeletons
        roots = sk.letter_dnf((self.root,), letter) if not started else (frozenset(),)
        partial: dict[tuple[frozenset[int], tuple[LocalState, ...], frozenset[int]], None]
        partial = {(t, (), frozenset()): None for t in roots}
        for pos, comp in enumerate(self.components):
            nxt: dict[tuple[frozenset[int], tuple[LocalState, ...], frozenset[int]], None] = {}
            acc_k = comp.acceptance
            for trig, done, acc in partial:
                for alt in comp.alternatives(parts[pos], pos in trig):
                    acc2 = acc | {acc_k} if alt.accepting and acc_k is not None else acc
                    for d in sk.letter_dnf(alt.req, letter):
                        nxt[((trig | d) - {pos}, (*done, alt.state), acc2)] = None
            if len(nxt) > self.budget.max_states:
                raise BudgetExceededError(
                    f"more than {self.budget.max_states} partial successors in one step",
                    budget="max_states", limit=self.budget.max_states,
                )
            partial = nxt
            if not partial:
                return ()
        # Distinct (state, acceptance) pairs; drop a pair when another one has a state
        # that covers it (component-wise simulation) and at least its acceptance sets.
        pairs = list(dict.fromkeys((done, acc) for _trig, done, acc in partial))
        if len(pairs) > 1:
            pairs = [
                (s, a) for s, a in pairs
                if not any(b >= a and (t, b) != (s, a) and (t == s or self._covers(t, s))
                           for t, b in pairs)
            ]
        return tuple((NetState(True, s), a) for s, a in pairs)

    def _covers(self, a: tuple[LocalState, ...], b: tuple[LocalState, ...]) -> bool:
        return all(c.covers(x, y) for c, x, y in zip(self.components, a, b, strict=True))

    def describe(self, state: NetState) -> str:
        """A readable rendering of a state, e.g. ``F[0,2] q: pending(x=1)``."""
        if not state.started:
            return "init"
        bits = []
        for c, (mode, ages) in zip(self.components, state.parts, strict=True):
            if isinstance(c, FLattice):
                if mode is not None or ages:
                    bits.append(f"{c.name}: A={mode} W={list(ages)}")
                continue
            if mode == c.initial_mode():
                continue
            vals = ",".join(str(Fraction(a, 1) / self.scale) for a in ages if a is not None)
            bits.append(f"{c.name}: {c.mode_name(mode)}({vals})")
        return "; ".join(bits) or "idle"


def translate(
    f: Formula, *, dense: bool = False, budget: Budget = Budget(),
    separate_invariants: bool = False, time_denominator: int = 1,
) -> Network:
    """The component network of ``f``; ``dense=True`` uses the dense ``F_⟨a,b⟩`` groups.

    ``separate_invariants=True`` gives the top-level conjuncts ``G χ`` components of
    their own (not shared with the rest of the formula), marked in
    :attr:`Network.in_invariant`: the planner's completion time needs that split.
    ``time_denominator`` is folded into the time unit (``1/scale`` s): with the WTS's
    tick scale, every delay and clock age is a whole number of units (fast, exact ints).
    """
    return Network(f, dense=dense, budget=budget, separate_invariants=separate_invariants,
                   time_denominator=time_denominator)
