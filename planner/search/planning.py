"""The planner's main answer: a timed run of the WTS that satisfies an MITL task, or why none.

:func:`plan` translates the formula into its component network, explores the
product with the WTS exactly on the time lattice, extracts the optimal lasso
for the chosen objective, and certifies it with the exact evaluator: a run the
evaluator rejects is never returned.

Objectives:

* ``"completion"`` (the default for the deadline shape, see
  :mod:`planner.search.objectives`): the earliest completion time (the first time the
  run's prefix is informative for the task), then the shortest cycle, then the
  shortest way from completion to the cycle; found by the goal-directed search of
  :mod:`planner.search.goal`, or, with ``search="exhaustive"``, by exploring the whole
  product first (the reference; same answer);
* ``"weighted"`` (the default otherwise): ``prefix cost + α · cycle cost``, over the
  whole explored product.

>>> from grammar import parse
>>> from planner.search.workspace import Workspace
>>> from planner.search.wts import build_wts
>>> ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5",
...                labels={5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}})
>>> result = plan(build_wts(ws, 5), parse("G !obs & F[0,50] (green & F[0,20] blue)"))
>>> result.status, result.objective.kind, str(result.objective.value)
('feasible', 'completion', '40')
>>> [v.region for v in result.run.prefix], [v.region for v in result.run.cycle]
([1, 8, 9, 16, 15, 14, 11, 12, 5], [4, 5])
"""

from __future__ import annotations

import gc
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from grammar.ast import Formula
from planner.automata.network import Budget, Network, translate
from planner.errors import BudgetExceededError, PlannerError
from planner.logic.semantics import holds
from planner.search.bounds import recurrent_tour
from planner.search.free_reference import free_split_exhaustive
from planner.search.free_split import Split, weighted_search
from planner.search.goal import SearchResult, completion_search
from planner.search.lasso import Lasso, best_alpha_lasso, best_completion_lasso
from planner.search.objectives import (
    Completion,
    deadline_shape,
    keeping_regions,
    lattice_warnings,
    recurrent_regions,
)
from planner.search.product import ProductBudget, ProductGraph, explore
from planner.search.run import TimedRun, Visit
from planner.search.wts import WTS

__all__ = ["Objective", "PlanOptions", "PlanResult", "PlanStatistics", "plan"]

ObjectiveKind = Literal["completion", "weighted"]


@dataclass(frozen=True, slots=True)
class PlanOptions:
    """How to plan: the objective, its weight α, the budgets, and the search.

    ``search="goal"`` (default) finds the completion objective by the goal-directed
    search of :mod:`planner.search.goal`; ``"exhaustive"`` explores the whole product
    first (the reference it is tested against; same objective, slower). The weighted
    objective has its own goal-directed search (:mod:`planner.search.weighted`), with the
    same reference.

    ``split`` (weighted objective only): ``"free"`` (default) minimises over every accepting
    lasso of the product with the cycle entered at any of its states, the minimum over
    runs; ``"accepting"`` starts the cycle at a product state entered by an accepting edge,
    as P_MAS_TG and LOMAP do (kept for comparison; its value depends on the automaton).
    """

    objective: Literal["auto", "completion", "weighted"] = "auto"
    search: Literal["goal", "exhaustive"] = "goal"
    alpha: Fraction = Fraction(1)
    split: Split = "free"
    max_states: int = 2_000_000
    max_seconds: float = 60.0
    max_components: int = 1_000
    max_clocks: int = 256

    def __post_init__(self) -> None:
        if Fraction(self.alpha) < 0:
            raise PlannerError(f"alpha must be >= 0 (the weight of the cycle), not {self.alpha}")


@dataclass(frozen=True, slots=True)
class Objective:
    """The objective that was minimised and its value.

    ``value`` is the completion time (s) for ``"completion"`` and
    ``prefix_cost + alpha * cycle_cost`` for ``"weighted"``.
    """

    kind: ObjectiveKind
    value: Fraction
    prefix_cost: Fraction
    cycle_cost: Fraction
    alpha: Fraction | None = None
    completion_time: Fraction | None = None


@dataclass(frozen=True, slots=True)
class PlanStatistics:
    """Sizes and times of one planning call."""

    components: int
    clocks: int
    acceptance_sets: int
    network_states: int
    product_states: int
    product_edges: int
    seconds: float


@dataclass(frozen=True, slots=True)
class PlanResult:
    """A feasible plan (``run``, ``objective``, certified) or an infeasible answer."""

    status: Literal["feasible", "infeasible"]
    run: TimedRun | None
    objective: Objective | None
    statistics: PlanStatistics
    warnings: tuple[str, ...] = ()
    explanation: str | None = None
    certified: bool = False
    shape: str = field(default="general")


def _visits(wts: WTS, regions: tuple[int, ...], start: Fraction) -> list[Visit]:
    out = []
    t = start
    prev: int | None = None
    for region in regions:
        if prev is not None:
            t += wts.duration(prev, region)
        center = wts.center(region)
        out.append(Visit(region, t, wts.labels(region), center))
        prev = region
    return out


def _run(wts: WTS, prefix_regions: tuple[int, ...], cycle_regions: tuple[int, ...],
         period: Fraction) -> TimedRun:
    prefix = _visits(wts, prefix_regions, Fraction(0))
    chain = _visits(wts, (prefix_regions[-1], *cycle_regions), prefix[-1].time)
    return TimedRun(tuple(prefix), tuple(chain[1:]), period)


def _from_graph(g: ProductGraph, lasso: Lasso) -> tuple[tuple[int, ...], tuple[int, ...]]:
    return tuple(g.region(v) for v in lasso.prefix), tuple(g.region(v) for v in lasso.cycle)


@dataclass(frozen=True, slots=True)
class _Found:
    """A lasso as regions, with its exact costs (s)."""

    prefix: tuple[int, ...]
    cycle: tuple[int, ...]
    prefix_cost: Fraction
    cycle_cost: Fraction
    completion: Fraction | None


def _goal(wts: WTS, network: Network, formula: Formula, budget: ProductBudget) -> tuple[
    _Found | None, int, int
]:
    """The goal-directed completion search: the lasso (or None), nodes stored, edges."""
    found, search = completion_search(wts, network, keeping_regions(formula, wts), budget,
                                      recurrent_regions(formula, wts))
    nodes, edges = search.stored(), search.edges
    if found is None:
        return None, nodes, edges
    return _found_from_search(found, search.tick_scale), nodes, edges


def _weighted(wts: WTS, network: Network, formula: Formula, alpha: Fraction,
              budget: ProductBudget, split: Split,
              exhaustive: bool = False) -> tuple[_Found | None, int, int]:
    """The weighted search (goal-directed, or the free split's exhaustive reference): the
    lasso (or None), nodes stored, edges."""
    if exhaustive:
        found, search = free_split_exhaustive(wts, network, formula, alpha, budget)
    else:
        found, search = weighted_search(wts, network, formula, alpha, budget, split)
    nodes, edges = len(search.key), search.edges
    if found is None:
        return None, nodes, edges
    scale = wts.tick_scale
    return _Found(found.prefix, found.cycle, Fraction(found.prefix_ticks, scale),
                  Fraction(found.cycle_ticks, scale), None), nodes, edges


def _fall_back(wts: WTS, network: Network, formula: Formula, options: PlanOptions,
               started: float, nodes: int, edges: int, warnings: list[str],
               ) -> tuple[_Found | None, int, int, ObjectiveKind]:
    """No run completes the task, yet some run may satisfy it forever after: the weighted
    objective over runs (the free split) on the same network; the lasso, the nodes and edges
    so far, the objective's kind, and a warning when a plan is found."""
    budget = ProductBudget(options.max_states,
                           max(options.max_seconds - (time.monotonic() - started), 0.001))
    found, more_nodes, more_edges = _weighted(wts, network, formula, Fraction(options.alpha),
                                              budget, "free", options.search == "exhaustive")
    if found is None:
        return None, nodes + more_nodes, edges + more_edges, "completion"
    warnings.append("no run completes the task in finite time (it keeps an obligation open "
                    "forever); the plan minimises prefix + alpha x cycle instead")
    return found, nodes + more_nodes, edges + more_edges, "weighted"


def _found_from_search(r: SearchResult, scale: int) -> _Found:
    return _Found(r.prefix, r.cycle, Fraction(r.completion_ticks + r.link_ticks, scale),
                  Fraction(r.period_ticks, scale), Fraction(r.completion_ticks, scale))


_gc_lock = threading.Lock()
_gc_depth = 0
_gc_was_enabled = False


@contextmanager
def _collector_paused() -> Iterator[None]:
    """Pause Python's cyclic garbage collector for the duration of a plan.

    The searches allocate hundreds of thousands of small tuples (nodes, states, edges) that
    form no reference cycles: reference counting frees them, and the cyclic collector only
    scans them again and again as they survive (W1 N=120: 2.7 s with it, 1.6 s without,
    ``bench/plan.py``). Plans running at once in threads share one pause: the collector is
    enabled again, if it was on, when the last of them ends. Memory stays bounded by the
    plan's budgets either way.
    """
    global _gc_depth, _gc_was_enabled
    with _gc_lock:
        if _gc_depth == 0:
            _gc_was_enabled = gc.isenabled()
            gc.disable()
        _gc_depth += 1
    try:
        yield
    finally:
        with _gc_lock:
            _gc_depth -= 1
            if _gc_depth == 0 and _gc_was_enabled:
                gc.enable()


def plan(wts: WTS, formula: Formula, options: PlanOptions | None = None) -> PlanResult:
    """Plan ``formula`` on ``wts``; see the module docstring.

    Raises :class:`~planner.errors.BudgetExceededError` when a budget runs out
    (the message names it), never hangs.
    """
    with _collector_paused():
        return _plan(wts, formula, options)


def _plan(wts: WTS, formula: Formula, options: PlanOptions | None) -> PlanResult:
    options = options or PlanOptions()
    started = time.monotonic()
    shape = deadline_shape(formula)
    kind: ObjectiveKind
    if options.objective == "auto":
        kind = "completion" if shape else "weighted"
    else:
        kind = options.objective
    warnings = lattice_warnings(formula, wts.time_step(), wts.workspace.propositions())
    if kind == "completion" and not shape:
        raise PlannerError(
            "objective 'completion' needs the deadline shape: every eventuality bounded or "
            "outside every G; use the objective 'weighted' for this formula"
        )
    network = translate(formula, budget=Budget(
        max_components=options.max_components, max_clocks=options.max_clocks,
        max_states=options.max_states,
    ), separate_invariants=kind == "completion", time_denominator=wts.tick_scale)
    remaining = options.max_seconds - (time.monotonic() - started)
    if remaining <= 0:
        raise BudgetExceededError("no time left for the product search",
                                  budget="max_seconds", limit=options.max_seconds)
    budget = ProductBudget(options.max_states, remaining)
    found: _Found | None = None
    nodes = edges = 0
    exhausted = True
    if kind == "completion" and options.search == "goal":
        found, nodes, edges = _goal(wts, network, formula, budget)
        exhausted = False
    elif kind == "weighted" and (options.search == "goal" or options.split == "free"):
        exhaustive = options.search == "exhaustive"
        found, nodes, edges = _weighted(wts, network, formula, Fraction(options.alpha), budget,
                                        options.split, exhaustive)
        exhausted = exhaustive
    weighted_done = kind == "weighted" and options.split == "free"
    fallback = options.objective == "auto" and Completion(network).can_stay_open()
    if found is None and kind == "completion" and fallback and options.search == "goal" and (
            options.split == "free"):
        found, nodes, edges, kind = _fall_back(wts, network, formula, options, started,
                                               nodes, edges, warnings)
        weighted_done = True
    if found is None and not weighted_done and (
            options.search == "exhaustive" or (kind == "completion" and fallback)):
        remaining = options.max_seconds - (time.monotonic() - started)
        g = explore(wts, network, ProductBudget(options.max_states, max(remaining, 0.001)))
        nodes, edges, exhausted = nodes + g.num_nodes, edges + g.num_edges, True
        lasso: Lasso | None = None
        if kind == "completion":
            if options.search == "exhaustive":
                lasso = best_completion_lasso(g, Completion(network))
            if lasso is None and fallback and options.split == "free":
                found, nodes, edges, kind = _fall_back(wts, network, formula, options, started,
                                                       nodes, edges, warnings)
            elif lasso is None and fallback:
                # No run completes the task, yet some run may satisfy it forever after.
                lasso = best_alpha_lasso(g, Fraction(options.alpha))
                if lasso is not None:
                    kind = "weighted"
                    warnings.append("no run completes the task in finite time (it keeps an "
                                    "obligation open forever); the plan minimises prefix + "
                                    "alpha x cycle instead")
        else:
            floor = recurrent_tour(wts, recurrent_regions(formula, wts),
                                   keeping_regions(formula, wts))
            lasso = best_alpha_lasso(g, Fraction(options.alpha), floor)
        if lasso is not None:
            pre, cyc = _from_graph(g, lasso)
            found = _Found(pre, cyc, lasso.prefix_cost, lasso.cycle_cost, lasso.completion)
    stats = PlanStatistics(
        components=network.num_components,
        clocks=sum(c.nslots for c in network.components),
        acceptance_sets=network.num_acceptance_sets,
        network_states=network.states_explored,
        product_states=nodes,
        product_edges=edges,
        seconds=time.monotonic() - started,
    )
    shape_name = "deadline" if shape else "general"
    if found is None:
        why = ("every other state was covered by one reached earlier or could no longer "
               "meet a deadline" if kind == "completion" else
               "from every other state the bounds show no accepting cycle can be reached")
        how = (f"all {nodes} reachable product states were explored ({edges} transitions)"
               if exhausted else
               f"the goal-directed search explored {nodes} product states ({edges} "
               f"transitions; {why})")
        return PlanResult(
            "infeasible", None, None, stats, tuple(warnings),
            explanation=(
                f"no run of the WTS satisfies the formula: {how} and none lies on "
                "an accepting cycle" + (
                    " that can be reached after the task is complete" if kind == "completion"
                    else ""
                )
            ),
            shape=shape_name,
        )
    run = _run(wts, found.prefix, found.cycle, found.cycle_cost)
    if not holds(formula, run.word()):
        raise PlannerError("internal error: the planned run fails the exact evaluator")
    if kind == "completion" and found.completion is not None:
        objective = Objective("completion", found.completion, found.prefix_cost,
                              found.cycle_cost, completion_time=found.completion)
    else:
        alpha = Fraction(options.alpha)
        objective = Objective("weighted", found.prefix_cost + alpha * found.cycle_cost,
                              found.prefix_cost, found.cycle_cost, alpha=alpha)
    return PlanResult("feasible", run, objective, stats, tuple(warnings), certified=True,
                      shape=shape_name)
