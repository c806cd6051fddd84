"""The model of the components of the MITL → TBA translation, one per temporal subformula.

Every temporal subformula ``ψ`` (after the rewriting of :mod:`planner.automata.rewriting`)
gets a trigger proposition ``t_ψ`` and a component that enforces only
"``t_ψ`` at position ``j`` ⇒ ``ψ`` holds at ``j``" (design note, section 4).
Operands are *skeletons*: propositional formulas over the atomic propositions
and the triggers of the children, named here by integer skeleton ids.

A component is described symbolically, as a small timed automaton: discrete
*modes*, local clock *slots*, and for each mode and trigger bit a tuple of
:class:`SymAlt` alternatives (a clock guard, the operand skeletons required to
hold now, the target mode, the slots reset, and whether the step is accepting
for the component's Büchi set). Per event the alternatives already combine the
note's four phases: the delay has elapsed, pending obligations are checked, a
new trigger is registered, and (for R) φ releases.

The *concrete* view, used by the on-the-fly network, evaluates those guards on
exact clock ages: a local state is ``(mode, ages)`` with ``ages[k]`` the age of
slot ``k`` (``None`` when the slot is idle), capped at the largest constant the
slot is compared with plus one. Every clock check happens at an event strictly
after the event that reset the clock, so an age there is always ``> 0``: a
lower bound ``0`` (open or closed) is never tested.

This module holds what every component shares: the base class :class:`Component`
(both views), its alternatives and the scaled interval :class:`Bounds`. The
components themselves: ``X``/``WX``, ``U`` and ``R``, one request clock each, are in
:mod:`planner.automata.components_single`; ``G_⟨a,b⟩`` and ``F_⟨a,b⟩`` with
``0 < a < b < ∞``, with groups of requests, in :mod:`planner.automata.components_groups`.
There :class:`FLattice` is concrete only (the deterministic ``F_⟨a,b⟩`` with waiting
ages); its symbolic counterpart, for the explicit TBA, is :class:`FGroups`.

All constants here are integers (the translation scales the formula's
constants); ages are ``int`` or :class:`~fractions.Fraction`.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from fractions import Fraction
from typing import NamedTuple

__all__ = [
    "Age",
    "Bounds",
    "Component",
    "ConcreteAlt",
    "GuardAtom",
    "LocalState",
    "SymAlt",
]

Age = int | Fraction
"""A clock age in scaled time units."""

GuardAtom = tuple[int, str, int]
"""``(slot, op, constant)``: the local clock constraint ``slot op constant``."""

LocalState = tuple[Hashable, tuple[Age | None, ...]]
"""A component's concrete state: its mode and the age of each slot (``None`` = idle)."""


class SymAlt(NamedTuple):
    """One symbolic alternative of a component step."""

    guard: tuple[GuardAtom, ...]
    req: tuple[int, ...]
    target: Hashable
    resets: tuple[int, ...]
    accepting: bool


class ConcreteAlt(NamedTuple):
    """One concrete alternative: required operand skeletons, next local state, accepting."""

    req: tuple[int, ...]
    state: LocalState
    accepting: bool


@dataclass(frozen=True, slots=True)
class Bounds:
    """A scaled interval with integer bounds (``hi is None`` = unbounded).

    >>> b = Bounds(2, 5, False, True)
    >>> b.not_below(0), b.below(0), b.not_above(0), b.above(0)
    ([(0, '>', 2)], [(0, '<=', 2)], [(0, '<=', 5)], [(0, '>', 5)])
    >>> Bounds(0, None, True, False).below(0) is None
    True
    """

    lo: int
    hi: int | None
    lo_closed: bool
    hi_closed: bool

    @property
    def contains_zero(self) -> bool:
        """Whether delay 0 is in the interval."""
        return self.lo == 0 and self.lo_closed

    def constants(self) -> tuple[int, ...]:
        """The finite bounds."""
        return (self.lo,) if self.hi is None else (self.lo, self.hi)

    # Guards on an age that is known to be > 0; ``None`` = unsatisfiable.
    def not_below(self, slot: int) -> list[GuardAtom]:
        """Age not before the interval (always true for a lower bound 0)."""
        if self.lo == 0:
            return []
        return [(slot, ">=" if self.lo_closed else ">", self.lo)]

    def below(self, slot: int) -> list[GuardAtom] | None:
        """Age before the interval (never, for a lower bound 0)."""
        if self.lo == 0:
            return None
        return [(slot, "<" if self.lo_closed else "<=", self.lo)]

    def not_above(self, slot: int) -> list[GuardAtom]:
        """Age not past the interval."""
        if self.hi is None:
            return []
        return [(slot, "<=" if self.hi_closed else "<", self.hi)]

    def above(self, slot: int) -> list[GuardAtom] | None:
        """Age past the interval (never, when unbounded)."""
        if self.hi is None:
            return None
        return [(slot, ">" if self.hi_closed else ">=", self.hi)]

    def is_below(self, t: Age) -> bool:
        """Concrete: ``t`` before the interval."""
        return t < self.lo or (t == self.lo and not self.lo_closed)

    def is_above(self, t: Age) -> bool:
        """Concrete: ``t`` past the interval."""
        if self.hi is None:
            return False
        return t > self.hi or (t == self.hi and not self.hi_closed)

    def text(self) -> str:
        """ASCII, e.g. ``[2,5)``."""
        hi = "inf)" if self.hi is None else f"{self.hi}{']' if self.hi_closed else ')'}"
        return f"{'[' if self.lo_closed else '('}{self.lo},{hi}"


def _holds(age: Age, op: str, c: int) -> bool:
    if op == "<":
        return age < c
    if op == "<=":
        return age <= c
    if op == ">":
        return age > c
    return age >= c


class Component:
    """Base class: a symbolic component and its derived concrete semantics.

    Subclasses define :meth:`initial_mode`, :meth:`active_slots`,
    :meth:`_alternatives` and :meth:`mode_name`; ``max_const`` is the largest
    constant any slot is compared with.
    """

    kind = "?"

    def __init__(self, name: str, nslots: int, max_const: int) -> None:
        self.name = name
        self.nslots = nslots
        self.max_const = max_const
        self.cap: int = max_const + 1
        self.acceptance: int | None = None
        self._sym: dict[tuple[Hashable, bool], tuple[SymAlt, ...]] = {}
        self._conc: dict[tuple[LocalState, bool], tuple[ConcreteAlt, ...]] = {}

    # ---- symbolic view (subclasses)
    def initial_mode(self) -> Hashable:
        """The mode before the first event (nothing pending)."""
        return 0

    def active_slots(self, mode: Hashable) -> tuple[int, ...]:
        """The slots whose clocks are in use in ``mode``."""
        return (0,) if self.nslots and mode == 1 else ()

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        raise NotImplementedError

    def mode_bound(self) -> int:
        """An upper bound on the number of modes."""
        return 2

    def mode_name(self, mode: Hashable) -> str:
        """A readable name of ``mode``."""
        return "idle" if mode == 0 else "pending"

    def sym_alternatives(self, mode: Hashable, triggered: bool) -> tuple[SymAlt, ...]:
        """The alternatives from ``mode`` (memoised)."""
        key = (mode, triggered)
        alts = self._sym.get(key)
        if alts is None:
            alts = tuple(self._alternatives(mode, triggered))
            self._sym[key] = alts
        return alts

    # ---- concrete view
    def initial(self) -> LocalState:
        """The concrete initial state."""
        return (self.initial_mode(), (None,) * self.nslots)

    def advance(self, state: LocalState, delay: Age) -> LocalState:
        """Let ``delay`` elapse: every active age grows; ages past ``max_const`` become
        ``max_const + 1`` (no guard tells them apart)."""
        mode, ages = state
        if not ages or delay == 0:
            return state
        cap, top = self.cap, self.max_const
        new = tuple(None if a is None else (cap if a + delay > top else a + delay) for a in ages)
        return (mode, new)

    def covers(self, a: LocalState, b: LocalState) -> bool:
        """Whether ``a`` simulates ``b``: every continuation ``b`` accepts, ``a`` accepts too.

        Sound but incomplete: equal states, and the idle state covers every state;
        subclasses add orders on clock ages. The network drops dominated successors.
        """
        return a == b or a == self.initial()

    def discharged(self, state: LocalState) -> bool:
        """Whether ``state`` owes nothing more: every continuation without new triggers
        is accepted by this component, whatever its letters and delays.

        The idle state is discharged; subclasses add states whose remaining window
        lies in the past (a bounded ``G`` whose age reached its upper bound). Every
        obligation that needs a witness (``F``, ``U``, ``X``) is discharged only once
        the witness was seen, i.e. when idle. Monotone in :meth:`covers`: a state
        covering a discharged one is discharged.
        """
        return state == self.initial()

    def alternatives(self, state: LocalState, triggered: bool) -> tuple[ConcreteAlt, ...]:
        """The concrete alternatives from ``state`` (ages after the delay), memoised."""
        key = (state, triggered)
        out = self._conc.get(key)
        if out is None:
            out = self._concrete(state, triggered)
            self._conc[key] = out
        return out

    def _concrete(self, state: LocalState, triggered: bool) -> tuple[ConcreteAlt, ...]:
        mode, ages = state
        out: list[ConcreteAlt] = []
        for alt in self.sym_alternatives(mode, triggered):
            ok = True
            for slot, op, c in alt.guard:
                a = ages[slot]
                if a is None:
                    raise AssertionError(f"{self.name}: guard on idle slot {slot}")
                if not _holds(a, op, c):
                    ok = False
                    break
            if not ok:
                continue
            new: list[Age | None] = [None] * self.nslots
            for s in self.active_slots(alt.target):
                if s in alt.resets:
                    new[s] = 0
                else:
                    if ages[s] is None:
                        raise AssertionError(f"{self.name}: slot {s} activated without reset")
                    new[s] = ages[s]
            out.append(ConcreteAlt(alt.req, (alt.target, tuple(new)), alt.accepting))
        return tuple(out)


def _alt(
    guard: list[GuardAtom], req: tuple[int, ...], target: Hashable,
    resets: tuple[int, ...] = (), accepting: bool = False,
) -> SymAlt:
    return SymAlt(tuple(guard), tuple(sorted(set(req))), target, resets, accepting)
