"""Why a task is infeasible, and what would make it feasible.

:func:`diagnose` takes an infeasible :class:`~planner.search.planning.PlanResult` and
answers, with more calls of :func:`~planner.search.planning.plan` (capped in number and
seconds by a :class:`~planner.search.relax.SearchBudget`):

* **waiting**: without stay loops, whether the task plans once every region may
  be kept for one time step (``transitions.stay``);
* **conjuncts**: for each top-level conjunct that is not an invariant ``G χ``,
  whether it plans together with the invariants (and, if not, without them);
* **reach**: the earliest time each goal proposition (one occurring positively
  outside the invariants) can be reached from the start, over regions that keep
  the propositional invariants (Dijkstra on the WTS, no plan call);
* **relaxations**: whether the task plans with every deadline removed, and if so
  the least factor, the least common increase and, when there are several
  deadlines, the least new bound of each deadline alone (:mod:`planner.search.relax`),
  each with its plan.

The *cause* is the first that applies of ``completion`` (a run satisfies the
task but none completes it, objective ``completion`` only), ``waiting``,
``deadline`` (the task plans with its deadlines removed), ``invariants`` (the
invariants alone cannot be kept forever), ``conjunct`` (a conjunct fails with
the invariants even without deadlines), ``conflict`` (each conjunct plans with
the invariants, not all together), ``unknown`` (the caps ran out first).

>>> from grammar import parse
>>> from planner.search.planning import plan
>>> from planner.search.workspace import Workspace
>>> from planner.search.wts import build_wts
>>> ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5",
...                labels={5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}})
>>> wts, f = build_wts(ws, 5), parse("G !obs & F[0,20] green")
>>> d = diagnose(wts, f, plan(wts, f))
>>> d.cause, [(r.proposition, str(r.time), r.region) for r in d.reach]
('deadline', [('green', '25', 14)])
>>> [(r.kind, str(r.value), to_ascii(r.formula)) for r in d.relaxations]
[('factor', '5/4', 'G !obs & F[0,25] green'), ('increase', '5', 'G !obs & F[0,25] green')]
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Literal

import numpy as np

from grammar.ast import (
    Always,
    And,
    BoolConst,
    Formula,
    Iff,
    Implies,
    Not,
    Prop,
    children,
    format_number,
)
from grammar.printers import to_ascii
from planner.search.distances import Array, keep_mask, seeded
from planner.search.objectives import is_propositional, keeping
from planner.search.planning import PlanOptions, PlanResult
from planner.search.relax import (
    Deadline,
    Relaxation,
    SearchBudget,
    SearchExhausted,
    deadlines,
    minimal_relaxation,
    relaxed,
)
from planner.search.wts import WTS

__all__ = ["Cause", "ConjunctVerdict", "Diagnosis", "ReachTime", "diagnose", "reach_times"]

Cause = Literal["completion", "waiting", "deadline", "invariants", "conjunct", "conflict",
                "unknown"]

MAX_CONJUNCTS = 8
"""At most this many conjuncts are planned on their own."""


@dataclass(frozen=True, slots=True)
class ReachTime:
    """The earliest time (s) ``proposition`` holds on a path from the start.

    ``time``/``region`` keep the propositional invariants (``None``: no such path);
    ``time_ignoring_invariants`` is the same over every region.
    """

    proposition: str
    time: Fraction | None
    region: int | None
    time_ignoring_invariants: Fraction | None


@dataclass(frozen=True, slots=True)
class ConjunctVerdict:
    """Whether a conjunct plans with the invariants (and, if not, without them)."""

    conjunct: Formula
    with_invariants: bool | None
    alone: bool | None = None


@dataclass(frozen=True, slots=True)
class Diagnosis:
    """The findings of :func:`diagnose`; ``None`` fields were not decided within the caps.

    ``stopped`` says why the search stopped early (empty when ``complete``).
    """

    cause: Cause
    formula: Formula
    invariants: tuple[Formula, ...]
    conjuncts: tuple[ConjunctVerdict, ...]
    reach: tuple[ReachTime, ...]
    deadlines: tuple[Deadline, ...]
    stay: Fraction | None
    waiting: PlanResult | None
    unbounded_feasible: bool | None
    relaxations: tuple[Relaxation, ...]
    alone_useless: tuple[int, ...]
    complete: bool
    stopped: str
    plan_calls: int
    seconds: float
    max_calls: int
    max_seconds: float

    def summary(self) -> str:
        """The findings in a few sentences (the plan answer's ``explanation`` ends with it)."""
        out: list[str] = []
        inv = " & ".join(to_ascii(c) for c in self.invariants)
        if self.cause == "completion":
            out.append("a run satisfies the task, but none completes it in finite time: plan "
                       "with the objective 'auto' or 'weighted'")
        if self.waiting is not None and self.stay is not None:
            out.append(f"the task needs waiting: with stay loops (transitions.stay = "
                       f"{format_number(self.stay)} s) it is feasible")
        for c in self.conjuncts:
            if c.with_invariants is False:
                where = f" while keeping {inv}" if inv else ""
                if c.alone is False:
                    where = ", even without the invariants" if inv else ""
                elif c.alone:
                    where += " (it is feasible without them)"
                out.append(f"'{to_ascii(c.conjunct)}' is infeasible{where}")
        if self.cause == "conflict":
            out.append("each conjunct is feasible with the invariants, but not all together")
        if self.cause == "invariants":
            out.append(f"the invariants {inv} cannot be kept forever from the start")
        for r in self.reach:
            if r.time is None:
                kept = " keeping the invariants" if r.time_ignoring_invariants is not None else ""
                out.append(f"{r.proposition} cannot be reached{kept}")
            else:
                ign = r.time_ignoring_invariants
                extra = (f" ({format_number(ign)} s ignoring the invariants)"
                         if ign is not None and ign != r.time else "")
                out.append(f"{r.proposition} is first reachable at {format_number(r.time)} s "
                           f"(region {r.region}){extra}")
        if self.unbounded_feasible is False and self.deadlines:
            out.append("no relaxation of the deadlines helps: the task is infeasible even "
                       "without them")
        for rel in self.relaxations:
            text = to_ascii(rel.formula)
            if rel.kind == "factor":
                out.append(f"minimal relaxation: every deadline x {format_number(rel.value)}"
                           f" -> {text}")
            elif rel.kind == "increase":
                out.append(f"or every deadline + {format_number(rel.value)} s -> {text}")
            else:
                assert rel.deadline is not None
                d = self.deadlines[rel.deadline]
                out.append(f"or only the bound of '{d.text}' to {format_number(rel.value)} s")
        for i in self.alone_useless:
            out.append(f"relaxing '{self.deadlines[i].text}' alone does not help")
        if not self.complete:
            out.append(f"(diagnosis cut short after {self.plan_calls} plan calls and "
                       f"{self.seconds:.1f} s: {self.stopped})")
        return "; ".join(out) + "." if out else ""


# ------------------------------------------------------------------ formula structure


def _conjuncts(f: Formula) -> list[Formula]:
    if isinstance(f, And):
        return _conjuncts(f.left) + _conjuncts(f.right)
    return [f]


def _is_invariant(f: Formula) -> bool:
    return isinstance(f, Always) and f.interval.is_full


def _conj(parts: Iterable[Formula]) -> Formula:
    items = list(parts)
    if not items:
        return BoolConst(True)
    out = items[0]
    for p in items[1:]:
        out = And(out, p)
    return out


def _positive_props(f: Formula, polarity: int, out: dict[str, None]) -> None:
    if isinstance(f, Prop):
        if polarity >= 0:
            out.setdefault(f.name)
        return
    if isinstance(f, Not):
        _positive_props(f.arg, -polarity, out)
    elif isinstance(f, Implies):
        _positive_props(f.left, -polarity, out)
        _positive_props(f.right, polarity, out)
    elif isinstance(f, Iff):
        _positive_props(f.left, 0, out)
        _positive_props(f.right, 0, out)
    else:
        for c in children(f):
            _positive_props(c, polarity, out)


# ------------------------------------------------------------------ reach times


def _earliest(wts: WTS, allowed: frozenset[int] | None) -> Array:
    """Earliest arrival times (ticks, exact) from the initial regions over the ``allowed``
    regions (``None``: all), by region id: one multi-source C Dijkstra."""
    mask = keep_mask(wts, allowed)
    starts = [r for r in wts.initial if mask is None or mask[r]]
    return seeded(wts, starts, [0] * len(starts), mask, from_seeds=True)


def _first(wts: WTS, dist: Array, name: str) -> tuple[Fraction, int] | None:
    """The earliest time at which a region labelled ``name`` is reached, and the least such
    region; exact (ticks over :attr:`~planner.search.wts.WTS.tick_scale`)."""
    ws = wts.workspace
    has = np.fromiter((name in letter for letter in ws.letters), dtype=bool,
                      count=len(ws.letters))[ws.letter_of]
    has[0] = False
    reached = has & np.isfinite(dist.astype(np.float64))
    if not reached.any():
        return None
    ids = np.flatnonzero(reached)
    times = dist[ids].tolist()
    best = min(times)
    region = int(ids[times.index(best)])
    return Fraction(int(best), wts.tick_scale), region


def reach_times(wts: WTS, f: Formula) -> tuple[ReachTime, ...]:
    """The earliest reach time of each goal proposition of ``f`` (see the module docstring).

    >>> from grammar import parse
    >>> from planner.search.workspace import Workspace
    >>> from planner.search.wts import build_wts
    >>> ws = Workspace(cells=(3, 1), l_hat=1, l0="0.1", labels={2: {"obs"}, 3: {"goal"}})
    >>> [(r.proposition, r.time, r.time_ignoring_invariants)
    ...  for r in reach_times(build_wts(ws, 2), parse("G !obs & F goal"))]
    [('goal', None, Fraction(4, 1))]
    """
    parts = _conjuncts(f)
    bodies = [c.arg for c in parts if isinstance(c, Always) and _is_invariant(c)
              and is_propositional(c.arg)]
    keep = keeping(wts, bodies)
    goals: dict[str, None] = {}
    for c in parts:
        if not _is_invariant(c):
            _positive_props(c, 1, goals)
    kept, anywhere = _earliest(wts, keep), _earliest(wts, None)
    out = []
    for p in goals:
        k, a = _first(wts, kept, p), _first(wts, anywhere, p)
        out.append(ReachTime(p, None if k is None else k[0], None if k is None else k[1],
                             None if a is None else a[0]))
    return tuple(out)


# ------------------------------------------------------------------ the diagnosis


def with_stay(wts: WTS, stay: Fraction) -> WTS:
    """``wts`` with a self-loop of duration ``stay`` on every region."""
    return wts.with_stay(stay)


def _has_stay(wts: WTS) -> bool:
    return wts.has_stay()


def diagnose(
    wts: WTS, formula: Formula, result: PlanResult, options: PlanOptions | None = None,
    *, max_calls: int = 40, max_seconds: float = 30.0,
) -> Diagnosis:
    """Diagnose the infeasible ``result`` of planning ``formula`` on ``wts`` with ``options``.

    Spends at most ``max_calls`` plan calls and about ``max_seconds`` seconds (each
    call gets what is left as its time budget); what is not decided by then stays
    ``None`` and ``complete`` is false.
    """
    if result.status != "infeasible":
        raise ValueError("diagnose() explains infeasible results only")
    options = options or PlanOptions()
    budget = SearchBudget(max_calls, max_seconds)
    # Existence of a run is what is searched (and what is monotone): 'completion' is
    # replaced by 'auto', which falls back to the weighted objective.
    search = replace(options, objective="weighted" if options.objective == "weighted"
                     else "auto")
    parts = _conjuncts(formula)
    invs = tuple(c for c in parts if _is_invariant(c))
    goals = [c for c in parts if not _is_invariant(c)]
    ds = deadlines(formula)
    reach = reach_times(wts, formula)
    step = wts.time_step()
    state: dict[str, object] = {}
    verdicts: list[ConjunctVerdict] = []
    relaxations: list[Relaxation] = []
    hopeless: list[int] = []
    complete, stopped = True, ""
    try:
        if options.objective == "completion":
            state["completion"] = budget.feasible(wts, formula, search) is not None
        if not _has_stay(wts):
            state["waiting"] = budget.feasible(with_stay(wts, step), formula, search)
        if invs:
            state["invariants"] = budget.feasible(wts, _conj(invs), search) is not None
        if invs or len(goals) > 1:
            for c in goals[:MAX_CONJUNCTS]:
                if len(goals) == 1:
                    ok: bool | None = False  # the task itself
                else:
                    ok = budget.feasible(wts, _conj([*invs, c]), search) is not None
                verdicts.append(ConjunctVerdict(c, ok))
            for i, v in enumerate(verdicts):
                if v.with_invariants is False and invs:
                    alone = budget.feasible(wts, v.conjunct, search) is not None
                    verdicts[i] = replace(v, alone=alone)
        if ds:
            unbounded = relaxed(formula, {d.index: None for d in ds})
            state["unbounded"] = budget.feasible(wts, unbounded, search) is not None
            if state["unbounded"]:
                for kind in ("factor", "increase"):
                    rel = minimal_relaxation(wts, formula, ds, kind, search, budget)
                    if rel is not None:
                        relaxations.append(rel)
                if len(ds) > 1:
                    for d in ds:
                        # Relaxing it alone can help only if removing it alone does.
                        without = relaxed(formula, {d.index: None})
                        if budget.feasible(wts, without, search) is None:
                            hopeless.append(d.index)
                            continue
                        rel = minimal_relaxation(wts, formula, ds, "deadline", search, budget,
                                                 which=d.index)
                        if rel is not None:
                            relaxations.append(rel)
    except SearchExhausted as exc:
        complete, stopped = False, str(exc)
    waiting = state.get("waiting")
    assert waiting is None or isinstance(waiting, PlanResult)
    unbounded_ok = state.get("unbounded")
    cause: Cause
    if state.get("completion"):
        cause = "completion"
    elif waiting is not None:
        cause = "waiting"
    elif unbounded_ok:
        cause = "deadline"
    elif state.get("invariants") is False:
        cause = "invariants"
    elif any(v.with_invariants is False for v in verdicts) and (unbounded_ok is False
                                                                  or not ds):
        cause = "conjunct"
    elif verdicts and all(v.with_invariants for v in verdicts) and (unbounded_ok is False
                                                                     or not ds):
        cause = "conflict"
    else:
        cause = "unknown"
    return Diagnosis(
        cause=cause, formula=formula, invariants=invs, conjuncts=tuple(verdicts), reach=reach,
        deadlines=ds,
        stay=step if waiting is not None else None, waiting=waiting,
        unbounded_feasible=unbounded_ok if isinstance(unbounded_ok, bool) else None,
        relaxations=tuple(relaxations), alone_useless=tuple(hopeless), complete=complete,
        stopped=stopped,
        plan_calls=budget.calls,
        seconds=budget.seconds, max_calls=max_calls, max_seconds=max_seconds,
    )
