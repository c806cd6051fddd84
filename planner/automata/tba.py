"""The explicit timed Büchi automaton (TBA): the model every export is written from.

A :class:`TBA` has locations (integer ids with readable names), initial
locations, clocks (names), atomic propositions, and edges. An :class:`Edge`
carries

* a letter guard (:class:`LetterGuard`, a DNF of :class:`Cube` literals over the
  atomic propositions, evaluated on a letter ``frozenset[str]``),
* a clock guard (a conjunction of :class:`ClockConstraint` ``x ~ c`` with
  ``~`` in ``<, <=, >, >=`` and an exact :class:`~fractions.Fraction` ``c``),
* the clocks it resets, and
* the transition-based generalized Büchi acceptance sets it belongs to.

Locations may carry an invariant (a conjunction of upper bounds); the MITL
translation never needs one, but the model and the exports support it.

Semantics (pointwise, the one of the MITL translation): a timed word
``(σ0,τ0)(σ1,τ1)…`` with ``τ0 = 0`` is read from an initial location with every
clock at 0. Reading ``(σi,τi)`` first lets the delay ``τi − τ(i−1)`` elapse (0
for the first letter; the source invariant must hold afterwards), then takes an
edge whose letter guard holds on ``σi`` and whose clock guard holds on the
clock values, then resets its clocks to 0 (the target invariant must hold).
A run is accepting iff, for every acceptance set ``k`` in
``range(num_acceptance_sets)``, it takes infinitely many edges whose
``acceptance`` contains ``k``; with no set, every infinite run accepts.

>>> g = LetterGuard.cube(pos=["p"], neg=["q"])
>>> str(g), g.holds(frozenset({"p"})), g.holds(frozenset({"p", "q"}))
('p & !q', True, False)
>>> c = ClockConstraint("x", "<=", Fraction(3))
>>> str(c), c.holds(Fraction(3)), c.holds(Fraction(7, 2))
('x <= 3', True, False)
>>> a = TBA(locations=(Location(0, "l0"),), initial=(0,), clocks=("x",), props=("p",),
...         edges=(Edge(0, 0, LetterGuard.cube(pos=["p"]), (c,), ("x",), frozenset({0})),),
...         num_acceptance_sets=1)
>>> a.num_locations, a.num_edges, a.num_clocks, a.max_constants()
(1, 1, 1, {'x': Fraction(3, 1)})
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import ClassVar, Literal, TypeVar, cast

from grammar.ast import format_number
from planner.errors import TBAFormatError

__all__ = [
    "TBA",
    "ClockConstraint",
    "ComparisonOp",
    "Cube",
    "Edge",
    "LetterGuard",
    "Location",
    "TBAFormatError",
]

_V = TypeVar("_V")

ComparisonOp = Literal["<", "<=", ">", ">="]
"""The comparison of a clock constraint ``x ~ c``."""

_OPS: tuple[str, ...] = ("<", "<=", ">", ">=")


# ------------------------------------------------------------------ clock constraints


@dataclass(frozen=True, slots=True, order=True)
class ClockConstraint:
    """``clock op bound``, e.g. ``x <= 3``, with an exact non-negative bound.

    >>> ClockConstraint("x", ">", Fraction(1, 2)).holds(Fraction(1, 2))
    False
    """

    clock: str
    op: ComparisonOp
    bound: Fraction

    def __post_init__(self) -> None:
        if self.op not in _OPS:
            raise TBAFormatError(f"unknown clock comparison {self.op!r}")
        object.__setattr__(self, "bound", Fraction(self.bound))
        if self.bound < 0:
            raise TBAFormatError(f"negative clock bound in {self}")

    def holds(self, value: Fraction) -> bool:
        """Whether the clock value ``value`` satisfies the constraint."""
        if self.op == "<":
            return value < self.bound
        if self.op == "<=":
            return value <= self.bound
        if self.op == ">":
            return value > self.bound
        return value >= self.bound

    @property
    def is_upper(self) -> bool:
        """True for ``<`` and ``<=`` (an upper bound on the clock)."""
        return self.op in ("<", "<=")

    def scaled(self, factor: int) -> ClockConstraint:
        """The same constraint with the bound multiplied by ``factor``."""
        return ClockConstraint(self.clock, self.op, self.bound * factor)

    def __str__(self) -> str:
        return f"{self.clock} {self.op} {format_number(self.bound)}"


# ------------------------------------------------------------------ letter guards


_PLAIN_GUARD_NAME = re.compile(r'[^\s!&|()"\\]+')


def guard_name(p: str) -> str:
    """``p`` as a guard text spells it: as it is when it is a plain word, else in double
    quotes with ``\\`` and ``"`` escaped (a name with a space, ``&`` or ``)`` reads back).

    >>> guard_name("green"), guard_name("my room"), guard_name("true")
    ('green', '"my room"', '"true"')
    """
    if _PLAIN_GUARD_NAME.fullmatch(p) and p not in ("true", "false"):
        return p
    return '"' + p.replace("\\", "\\\\").replace('"', '\\"') + '"'


@dataclass(frozen=True, slots=True, order=True)
class Cube:
    """A conjunction of literals: every ``pos`` proposition holds, no ``neg`` one does.

    Both are stored as sorted tuples of distinct names; a cube with no literal is
    ``true``. A proposition may not be both positive and negative.

    >>> Cube(("q", "p"), ()).holds(frozenset({"p", "q", "r"}))
    True
    """

    pos: tuple[str, ...] = ()
    neg: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "pos", tuple(sorted(set(self.pos))))
        object.__setattr__(self, "neg", tuple(sorted(set(self.neg))))
        both = set(self.pos) & set(self.neg)
        if both:
            raise TBAFormatError(f"contradictory cube: {sorted(both)} both positive and negative")

    def holds(self, letter: frozenset[str]) -> bool:
        """Whether the letter (the set of propositions that hold) satisfies the cube."""
        return all(p in letter for p in self.pos) and not any(p in letter for p in self.neg)

    def props(self) -> frozenset[str]:
        """The propositions the cube mentions."""
        return frozenset(self.pos) | frozenset(self.neg)

    def conjoin(self, other: Cube) -> Cube | None:
        """The conjunction of two cubes, or ``None`` when it is contradictory."""
        pos = set(self.pos) | set(other.pos)
        neg = set(self.neg) | set(other.neg)
        if pos & neg:
            return None
        return Cube(tuple(pos), tuple(neg))

    def implies(self, other: Cube) -> bool:
        """Whether every letter satisfying ``self`` satisfies ``other``."""
        return set(other.pos) <= set(self.pos) and set(other.neg) <= set(self.neg)

    def __str__(self) -> str:
        lits = [(p, guard_name(p)) for p in self.pos] + [(p, "!" + guard_name(p)) for p in self.neg]
        return " & ".join(text for _, text in sorted(lits)) if lits else "true"


@dataclass(frozen=True, slots=True)
class LetterGuard:
    """A propositional constraint on the letter, in disjunctive normal form.

    ``cubes == ()`` is ``false``; a guard containing the empty cube is ``true``
    (and is stored as exactly that cube). Cubes are kept sorted and without
    duplicates or cubes implied by others, so equal guards compare equal.

    >>> str(LetterGuard((Cube(("p",)), Cube(("p", "q"))))), str(LetterGuard.TRUE)
    ('p', 'true')
    """

    cubes: tuple[Cube, ...] = ()

    TRUE: ClassVar[LetterGuard]
    """The guard that holds on every letter."""
    FALSE: ClassVar[LetterGuard]
    """The guard that holds on no letter."""

    def __post_init__(self) -> None:
        unique = sorted(set(self.cubes))
        kept = [c for c in unique if not any(d != c and c.implies(d) for d in unique)]
        object.__setattr__(self, "cubes", tuple(kept))

    @staticmethod
    def cube(pos: Iterable[str] = (), neg: Iterable[str] = ()) -> LetterGuard:
        """The guard made of one cube."""
        return LetterGuard((Cube(tuple(pos), tuple(neg)),))

    @property
    def is_true(self) -> bool:
        """Whether the guard holds on every letter (syntactically: it has the empty cube)."""
        return self.cubes == (Cube(),)

    @property
    def is_false(self) -> bool:
        """Whether the guard has no cube."""
        return not self.cubes

    def holds(self, letter: frozenset[str]) -> bool:
        """Whether the letter satisfies the guard."""
        return any(c.holds(letter) for c in self.cubes)

    def props(self) -> frozenset[str]:
        """The propositions the guard mentions."""
        out: frozenset[str] = frozenset()
        for c in self.cubes:
            out |= c.props()
        return out

    def disjoin(self, other: LetterGuard) -> LetterGuard:
        """The disjunction of two guards."""
        return LetterGuard(self.cubes + other.cubes)

    def __str__(self) -> str:
        if self.is_false:
            return "false"
        if len(self.cubes) == 1:
            return str(self.cubes[0])
        return " | ".join(
            f"({c})" if len(c.pos) + len(c.neg) > 1 else str(c) for c in self.cubes
        )


LetterGuard.TRUE = LetterGuard((Cube(),))
LetterGuard.FALSE = LetterGuard(())


# ------------------------------------------------------------------ automaton


@dataclass(frozen=True, slots=True)
class Location:
    """A location: an integer ``id``, a readable ``name``, an optional invariant.

    The invariant is a conjunction of upper bounds (``<`` or ``<=``) on clocks.
    """

    id: int
    name: str
    invariant: tuple[ClockConstraint, ...] = ()


@dataclass(frozen=True, slots=True)
class Edge:
    """An edge ``source → target`` reading one letter.

    ``clock_guard`` is a conjunction; ``resets`` a sorted tuple of clock names;
    ``acceptance`` the indices of the acceptance sets the edge belongs to.
    """

    source: int
    target: int
    guard: LetterGuard
    clock_guard: tuple[ClockConstraint, ...] = ()
    resets: tuple[str, ...] = ()
    acceptance: frozenset[int] = frozenset()

    def __post_init__(self) -> None:
        object.__setattr__(self, "resets", tuple(sorted(set(self.resets))))
        object.__setattr__(self, "clock_guard", tuple(sorted(set(self.clock_guard))))
        object.__setattr__(self, "acceptance", frozenset(self.acceptance))

    def enabled(self, letter: frozenset[str], values: Mapping[str, Fraction]) -> bool:
        """Whether the edge can read ``letter`` with the clock ``values`` (after the delay)."""
        return self.guard.holds(letter) and all(
            c.holds(values[c.clock]) for c in self.clock_guard
        )


@dataclass(frozen=True)
class TBA:
    """A timed Büchi automaton with transition-based generalized Büchi acceptance.

    ``locations[i].id == i`` for every ``i``; ``initial`` lists location ids;
    ``acceptance_names`` optionally names the sets (e.g. the eventuality each one
    stands for). See the module docstring for the semantics.
    """

    locations: tuple[Location, ...]
    initial: tuple[int, ...]
    clocks: tuple[str, ...]
    props: tuple[str, ...]
    edges: tuple[Edge, ...]
    num_acceptance_sets: int = 0
    acceptance_names: tuple[str, ...] = ()
    _out: tuple[tuple[Edge, ...], ...] = field(default=(), init=False, repr=False, compare=False)
    _derived: dict[str, object] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        self.validate()
        out: list[list[Edge]] = [[] for _ in self.locations]
        for e in self.edges:
            out[e.source].append(e)
        object.__setattr__(self, "_out", tuple(tuple(es) for es in out))

    def validate(self) -> None:
        """Raise :class:`TBAFormatError` unless ids, clocks, propositions, sets are consistent."""
        for i, loc in enumerate(self.locations):
            if loc.id != i:
                raise TBAFormatError(f"location {loc.name!r} has id {loc.id}, expected {i}")
            for c in loc.invariant:
                if not c.is_upper or c.clock not in self.clocks:
                    raise TBAFormatError(f"bad invariant {c} in {loc.name!r}")
        n = len(self.locations)
        if not self.initial or any(not 0 <= i < n for i in self.initial):
            raise TBAFormatError(f"bad initial locations {self.initial}")
        if len(set(self.clocks)) != len(self.clocks):
            raise TBAFormatError("duplicate clock names")
        clocks, props = set(self.clocks), set(self.props)
        for e in self.edges:
            if not (0 <= e.source < n and 0 <= e.target < n):
                raise TBAFormatError(f"edge {e.source}->{e.target} leaves the locations")
            if not e.guard.props() <= props:
                raise TBAFormatError(f"edge guard {e.guard} uses unknown propositions")
            if any(c.clock not in clocks for c in e.clock_guard) or not set(e.resets) <= clocks:
                raise TBAFormatError(f"edge {e.source}->{e.target} uses unknown clocks")
            if any(not 0 <= k < self.num_acceptance_sets for k in e.acceptance):
                raise TBAFormatError(f"edge {e.source}->{e.target} has a bad acceptance set")
        if self.acceptance_names and len(self.acceptance_names) != self.num_acceptance_sets:
            raise TBAFormatError("acceptance_names must name every acceptance set")

    # ------------------------------------------------------------- facts

    @property
    def num_locations(self) -> int:
        """The number of locations."""
        return len(self.locations)

    @property
    def num_edges(self) -> int:
        """The number of edges."""
        return len(self.edges)

    @property
    def num_clocks(self) -> int:
        """The number of clocks."""
        return len(self.clocks)

    def out_edges(self, location: int) -> tuple[Edge, ...]:
        """The edges leaving ``location``, in the order of :attr:`edges`."""
        return self._out[location]

    def derived(self, key: str, compute: Callable[[], _V]) -> _V:
        """A value derived from this (immutable) automaton, computed once per ``key``.

        For analyses that are costly to repeat (membership tables, liveness).
        """
        if key not in self._derived:
            self._derived[key] = compute()
        return cast(_V, self._derived[key])

    def max_constants(self) -> dict[str, Fraction]:
        """The largest constant each clock is compared with (0 when never compared)."""
        return dict(self.derived("max_constants", self._max_constants))

    def _max_constants(self) -> dict[str, Fraction]:
        best = {c: Fraction(0) for c in self.clocks}
        for e in self.edges:
            for g in e.clock_guard:
                best[g.clock] = max(best[g.clock], g.bound)
        for loc in self.locations:
            for g in loc.invariant:
                best[g.clock] = max(best[g.clock], g.bound)
        return best

    def time_scale(self) -> int:
        """The least positive integer turning every clock constant into an integer."""
        lcm = 1
        for e in self.edges:
            for g in e.clock_guard:
                lcm = math.lcm(lcm, g.bound.denominator)
        for loc in self.locations:
            for g in loc.invariant:
                lcm = math.lcm(lcm, g.bound.denominator)
        return lcm

    def scaled(self, factor: int) -> TBA:
        """The same automaton with every clock constant multiplied by ``factor``.

        It accepts a word iff this one accepts the word with every time divided
        by ``factor``; ``scaled(time_scale())`` has integer constants only.
        """
        if factor <= 0:
            raise TBAFormatError("the scale factor must be positive")
        locs = tuple(
            Location(loc.id, loc.name, tuple(c.scaled(factor) for c in loc.invariant))
            for loc in self.locations
        )
        edges = tuple(
            Edge(
                e.source, e.target, e.guard,
                tuple(c.scaled(factor) for c in e.clock_guard), e.resets, e.acceptance,
            )
            for e in self.edges
        )
        return TBA(locs, self.initial, self.clocks, self.props, edges,
                   self.num_acceptance_sets, self.acceptance_names)

    def summary(self) -> str:
        """A one-line summary of the facts, e.g. for logs."""
        consts = ", ".join(f"{c}:{format_number(v)}" for c, v in self.max_constants().items())
        return (
            f"{self.num_locations} locations, {self.num_edges} edges, {self.num_clocks} clocks"
            f" [{consts}], {self.num_acceptance_sets} acceptance sets"
        )
