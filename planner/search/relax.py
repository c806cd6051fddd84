"""Minimal relaxations of a task's deadlines: the smallest widening of upper bounds that plans.

A *deadline* is a finite upper bound of an interval whose widening makes the
formula weaker: ``F_I``, ``U_I`` and ``X_I`` under an even number of negations
(positive polarity), ``G_I``, ``R_I`` and ``WX_I`` under an odd number (``!G_I a``
is ``F_I !a``). Under ``<->`` both polarities meet, so nothing there is a
deadline; intervals of ``G``/``R``/``WX`` at positive polarity are not either
(widening them strengthens the formula; their relaxation would be to shrink
them, which is not searched). Every operator is monotone in its operands, so
widening the upper bound of a deadline gives a formula implied by the original:
*feasibility is monotone* in each deadline's bound, which is what makes the
searches below exact.

A relaxed bound is closed (``[lo, b']``, ``b' >= b``): it contains every time
the original interval did, so relaxing an open bound to itself, ``[lo, b)`` to
``[lo, b]``, is already a relaxation.

The WTS only produces times that are multiples of its step ``g``, so a deadline's
truth only changes when its bound crosses a multiple of ``g``: the candidates
are the relaxations that put some bound exactly on the lattice, enumerated in
increasing order, and the first feasible one is found by a galloping search
(1st, 2nd, 4th, 8th, ... candidate) and then bisection over the monotone
predicate "the relaxed task has a plan". Three families are searched:

* ``factor``: every deadline ``b`` becomes ``λ b`` (one λ >= 1 for all);
* ``increase``: every deadline ``b`` becomes ``b + δ`` (one δ >= 0 for all; the
  smallest δ is the least largest per-deadline increase, PyTWTL's measure);
* ``deadline`` ``i`` alone: ``b_i`` becomes ``b'``, the others are kept.

>>> from grammar import parse
>>> from grammar.printers import to_ascii
>>> f = parse("G !obs & F[0,20] green & !G[0,5) !blue")
>>> [(d.operator, str(d.bound), d.closed) for d in deadlines(f)]
[('F', '20', True), ('G', '5', False)]
>>> to_ascii(relaxed(f, {0: Fraction(25), 1: None}))
'G !obs & F[0,25] green & !G !blue'
>>> [str(c) for c in candidates(deadlines(f), Fraction(5), "factor", 3)]
['1', '5/4', '3/2']
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Literal

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Iff,
    Implies,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from grammar.printers import to_ascii
from planner.errors import BudgetExceededError, PlannerError
from planner.search.planning import PlanOptions, PlanResult, plan
from planner.search.wts import WTS

__all__ = [
    "Deadline",
    "Relaxation",
    "RelaxationKind",
    "SearchBudget",
    "SearchExhausted",
    "candidates",
    "deadlines",
    "minimal_relaxation",
    "relaxed",
    "relaxed_bounds",
]

RelaxationKind = Literal["factor", "increase", "deadline"]

_WIDEN_POSITIVE = (Eventually, Until, Next)
_WIDEN_NEGATIVE = (Always, Release, WeakNext)
_Temporal = Next | WeakNext | Eventually | Always | Until | Release


@dataclass(frozen=True, slots=True)
class Deadline:
    """A finite upper bound whose widening weakens the formula (see the module docstring).

    ``index`` is its position in a left-to-right walk of the formula; ``text`` the
    subformula it bounds, in ASCII.
    """

    index: int
    operator: str
    interval: Interval
    text: str

    @property
    def bound(self) -> Fraction:
        """The upper bound (s)."""
        assert self.interval.hi is not None
        return self.interval.hi

    @property
    def closed(self) -> bool:
        """Whether the upper bound is included."""
        return self.interval.hi_closed


_OPERATOR = {Eventually: "F", Always: "G", Until: "U", Release: "R", Next: "X",
             WeakNext: "WX"}


def _walk(f: Formula, polarity: int, visit: Callable[[_Temporal, bool], None]) -> None:
    """Call ``visit(node, is_deadline)`` on every temporal node, left to right (pre-order).

    ``polarity`` is +1, -1, or 0 (both, under ``<->``).
    """
    if isinstance(f, (BoolConst, Prop)):
        return
    if isinstance(f, Not):
        _walk(f.arg, -polarity, visit)
        return
    if isinstance(f, (And, Or)):
        _walk(f.left, polarity, visit)
        _walk(f.right, polarity, visit)
        return
    if isinstance(f, Implies):
        _walk(f.left, -polarity, visit)
        _walk(f.right, polarity, visit)
        return
    if isinstance(f, Iff):
        _walk(f.left, 0, visit)
        _walk(f.right, 0, visit)
        return
    widen = (polarity > 0 and isinstance(f, _WIDEN_POSITIVE)) or (
        polarity < 0 and isinstance(f, _WIDEN_NEGATIVE))
    visit(f, widen and f.interval.hi is not None)
    if isinstance(f, (Until, Release)):
        _walk(f.left, polarity, visit)
        _walk(f.right, polarity, visit)
    else:
        _walk(f.arg, polarity, visit)


def deadlines(f: Formula) -> tuple[Deadline, ...]:
    """The deadlines of ``f``, in the order of a left-to-right walk."""
    out: list[Deadline] = []

    def visit(node: _Temporal, is_deadline: bool) -> None:
        if is_deadline:
            out.append(Deadline(len(out), _OPERATOR[type(node)], node.interval, to_ascii(node)))

    _walk(f, 1, visit)
    return tuple(out)


def relaxed(f: Formula, bounds: Mapping[int, Fraction | None]) -> Formula:
    """``f`` with deadline ``i``'s upper bound set to ``bounds[i]`` (closed; ``None``: removed).

    Deadlines not in ``bounds`` are kept. A new bound must not be below the old one.
    """
    counter = [0]

    def rebuild(g: Formula, polarity: int) -> Formula:
        if isinstance(g, (BoolConst, Prop)):
            return g
        if isinstance(g, Not):
            return Not(rebuild(g.arg, -polarity))
        if isinstance(g, (And, Or)):
            return type(g)(rebuild(g.left, polarity), rebuild(g.right, polarity))
        if isinstance(g, Implies):
            return Implies(rebuild(g.left, -polarity), rebuild(g.right, polarity))
        if isinstance(g, Iff):
            return Iff(rebuild(g.left, 0), rebuild(g.right, 0))
        widen = (polarity > 0 and isinstance(g, _WIDEN_POSITIVE)) or (
            polarity < 0 and isinstance(g, _WIDEN_NEGATIVE))
        interval = g.interval
        if widen and interval.hi is not None:
            i = counter[0]
            counter[0] += 1
            if i in bounds:
                new = bounds[i]
                if new is not None and new < interval.hi:
                    raise PlannerError(f"relaxed bound {new} is below {interval.hi}")
                interval = Interval(interval.lo, new, interval.lo_closed, new is not None)
        if isinstance(g, (Until, Release)):
            left = rebuild(g.left, polarity)
            return type(g)(interval, left, rebuild(g.right, polarity))
        return type(g)(interval, rebuild(g.arg, polarity))

    return rebuild(f, 1)


def _first_multiple(bound: Fraction, closed: bool, step: Fraction) -> int:
    """The least ``k`` with ``k·step`` a time the relaxed (closed) bound adds or keeps.

    A closed bound ``b`` already contains the multiples up to ``b``: the first new one
    is above it; an open one on the lattice gains ``b`` itself by being closed.
    """
    k = bound // step
    if k * step == bound and not closed:
        return int(k)
    return int(k) + 1


def candidates(ds: Sequence[Deadline], step: Fraction, kind: RelaxationKind,
               limit: int, which: int | None = None) -> list[Fraction]:
    """The first ``limit`` candidate values, increasing: factors λ (``"factor"``), increases
    δ (``"increase"``) or new bounds of deadline ``which`` (``"deadline"``), each putting some
    relaxed bound exactly on a multiple of ``step``."""
    chosen = [ds[which]] if kind == "deadline" and which is not None else list(ds)

    def value(d: Deadline, k: int) -> Fraction:
        t = k * step
        if kind == "factor":
            return t / d.bound
        if kind == "increase":
            return t - d.bound
        return t

    heap = [(value(d, _first_multiple(d.bound, d.closed, step)), j,
             _first_multiple(d.bound, d.closed, step)) for j, d in enumerate(chosen)]
    heapq.heapify(heap)
    out: list[Fraction] = []
    while heap and len(out) < limit:
        v, j, k = heapq.heappop(heap)
        if not out or v > out[-1]:
            out.append(v)
        heapq.heappush(heap, (value(chosen[j], k + 1), j, k + 1))
    return out


def relaxed_bounds(ds: Sequence[Deadline], kind: RelaxationKind, value: Fraction,
                   which: int | None = None) -> dict[int, Fraction]:
    """The new upper bound of each relaxed deadline for the candidate ``value``."""
    if kind == "factor":
        return {d.index: d.bound * value for d in ds}
    if kind == "increase":
        return {d.index: d.bound + value for d in ds}
    assert which is not None
    return {which: value}


class SearchExhausted(Exception):
    """The search stopped before deciding: out of plan calls or seconds, or a plan call
    failed (the message says which)."""


@dataclass
class SearchBudget:
    """Caps on the plan calls and the seconds a diagnosis may spend, shared by its searches."""

    max_calls: int
    max_seconds: float
    calls: int = 0
    started: float = 0.0

    def __post_init__(self) -> None:
        self.started = time.monotonic()

    @property
    def seconds(self) -> float:
        """Seconds spent so far."""
        return time.monotonic() - self.started

    def plan(self, wts: WTS, f: Formula, options: PlanOptions) -> PlanResult:
        """One plan call within the caps; :class:`SearchExhausted` when they are reached."""
        remaining = self.max_seconds - self.seconds
        if self.calls >= self.max_calls:
            raise SearchExhausted(f"the cap of {self.max_calls} plan calls was reached")
        if remaining <= 0:
            raise SearchExhausted(f"the cap of {self.max_seconds:g} s was reached")
        self.calls += 1
        try:
            return plan(wts, f, replace(options, max_seconds=remaining))
        except BudgetExceededError as exc:
            raise SearchExhausted(f"a plan call ran out of budget: {exc}") from None
        except PlannerError as exc:
            raise SearchExhausted(f"a plan call failed: {exc}") from None

    def feasible(self, wts: WTS, f: Formula, options: PlanOptions) -> PlanResult | None:
        """The plan of ``f`` when it is feasible, else ``None``."""
        result = self.plan(wts, f, options)
        return result if result.status == "feasible" else None


@dataclass(frozen=True, slots=True)
class Relaxation:
    """The least relaxation of one family that plans, with that plan.

    ``value`` is the factor λ, the increase δ (s) or the new bound (s) of deadline
    ``deadline``; ``bounds`` maps each relaxed deadline's index to its new bound.
    """

    kind: RelaxationKind
    value: Fraction
    bounds: dict[int, Fraction]
    formula: Formula
    result: PlanResult
    deadline: int | None = None


def minimal_relaxation(
    wts: WTS, f: Formula, ds: Sequence[Deadline], kind: RelaxationKind,
    options: PlanOptions, budget: SearchBudget, which: int | None = None,
    max_candidates: int = 1 << 20,
) -> Relaxation | None:
    """The least candidate of ``kind`` whose relaxed task plans (galloping, then bisection).

    ``None`` when none of the first ``max_candidates`` does; raises
    :class:`SearchExhausted` when ``budget`` runs out first. Exact because
    feasibility is monotone in the candidate (see the module docstring).
    """
    step = wts.time_step()
    values: list[Fraction] = []

    def value_at(i: int) -> Fraction | None:
        while len(values) <= i:
            more = candidates(ds, step, kind, min(max_candidates, max(64, 2 * len(values))),
                              which)
            if len(more) <= len(values):
                return None
            values[:] = more
        return values[i]

    found: dict[int, PlanResult] = {}

    def test(i: int) -> bool:
        v = value_at(i)
        assert v is not None
        bounds = relaxed_bounds(ds, kind, v, which)
        result = budget.feasible(wts, relaxed(f, bounds), options)
        if result is not None:
            found[i] = result
        return result is not None

    lo, hi, probe = -1, None, 0  # candidates <= lo are infeasible, hi is feasible
    while hi is None:
        if probe >= max_candidates or value_at(probe) is None:
            return None
        if test(probe):
            hi = probe
        else:
            lo, probe = probe, 2 * probe + 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if test(mid):
            hi = mid
        else:
            lo = mid
    v = values[hi]
    bounds = relaxed_bounds(ds, kind, v, which)
    return Relaxation(kind, v, bounds, relaxed(f, bounds), found[hi],
                      which if kind == "deadline" else None)
