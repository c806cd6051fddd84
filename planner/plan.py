"""The planner's main answer: a timed run of the WTS that satisfies an MITL task, or why none.

:func:`plan` translates the formula into its component network, explores the
product with the WTS exactly on the time lattice, extracts the optimal lasso
for the chosen objective, and certifies it with the exact evaluator: a run the
evaluator rejects is never returned.

Objectives:

* ``"completion"`` (the default for the deadline shape, see
  :mod:`planner.objectives`): the earliest completion time, then the shortest
  cycle, then the shortest way from completion to the cycle;
* ``"weighted"`` (the default otherwise): ``prefix cost + α · cycle cost``.

>>> from grammar import parse
>>> from planner.workspace import Workspace
>>> from planner.wts import build_wts
>>> ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5",
...                labels={5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}})
>>> result = plan(build_wts(ws, 5), parse("G !obs & F[0,50] (green & F[0,20] blue)"))
>>> result.status, result.objective.kind, str(result.objective.value)
('feasible', 'completion', '40')
>>> [v.region for v in result.run.prefix], [v.region for v in result.run.cycle]
([1, 8, 9, 16, 15, 14, 11, 12, 5], [4, 5])
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from grammar.ast import Formula
from planner.errors import BudgetExceededError, PlannerError
from planner.lasso import Lasso, best_alpha_lasso, best_completion_lasso
from planner.objectives import CompletionCheck, deadline_shape, lattice_warnings
from planner.product import ProductBudget, ProductGraph, explore
from planner.run import TimedRun, Visit
from planner.semantics import holds
from planner.translate import Budget, translate
from planner.wts import WTS

__all__ = ["Objective", "PlanOptions", "PlanResult", "PlanStatistics", "plan"]

ObjectiveKind = Literal["completion", "weighted"]


@dataclass(frozen=True, slots=True)
class PlanOptions:
    """How to plan: the objective, its weight α, and the budgets."""

    objective: Literal["auto", "completion", "weighted"] = "auto"
    alpha: Fraction = Fraction(1)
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


def _visits(g: ProductGraph, nodes: tuple[int, ...], start: Fraction) -> list[Visit]:
    out = []
    t = start
    prev: int | None = None
    for v in nodes:
        if prev is not None:
            t += g.wts.duration(g.region(prev), g.region(v))
        region = g.region(v)
        center = g.wts.graph.nodes[region]["center"]
        out.append(Visit(region, t, g.wts.labels(region), center))
        prev = v
    return out


def _run(g: ProductGraph, lasso: Lasso) -> TimedRun:
    prefix = _visits(g, lasso.prefix, Fraction(0))
    chain = _visits(g, (lasso.prefix[-1], *lasso.cycle), prefix[-1].time)
    return TimedRun(tuple(prefix), tuple(chain[1:]), lasso.cycle_cost)


def plan(wts: WTS, formula: Formula, options: PlanOptions | None = None) -> PlanResult:
    """Plan ``formula`` on ``wts``; see the module docstring.

    Raises :class:`~planner.errors.BudgetExceededError` when a budget runs out
    (the message names it), never hangs.
    """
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
    ))
    remaining = options.max_seconds - (time.monotonic() - started)
    if remaining <= 0:
        raise BudgetExceededError("no time left for the product search",
                                  budget="max_seconds", limit=options.max_seconds)
    g = explore(wts, network, ProductBudget(options.max_states, remaining))
    lasso: Lasso | None
    if kind == "completion":
        check = CompletionCheck(network, wts)
        lasso = best_completion_lasso(
            g, lambda r, nodes: check(r, frozenset(g.key[v][1] for v in nodes)),
            max_sets=options.max_states,
        )
        if lasso is None and options.objective == "auto":
            # No run completes the task, yet some run may satisfy it forever after.
            lasso = best_alpha_lasso(g, Fraction(options.alpha))
            if lasso is not None:
                kind = "weighted"
                warnings.append("no run completes the task in finite time (it keeps an "
                                "obligation open forever); the plan minimises prefix + "
                                "alpha x cycle instead")
    else:
        lasso = best_alpha_lasso(g, Fraction(options.alpha))
    stats = PlanStatistics(
        components=network.num_components,
        clocks=sum(c.nslots for c in network.components),
        acceptance_sets=network.num_acceptance_sets,
        network_states=network.states_explored,
        product_states=g.num_nodes,
        product_edges=g.num_edges,
        seconds=time.monotonic() - started,
    )
    shape_name = "deadline" if shape else "general"
    if lasso is None:
        return PlanResult(
            "infeasible", None, None, stats, tuple(warnings),
            explanation=(
                f"no run of the WTS satisfies the formula: all {g.num_nodes} reachable "
                f"product states were explored ({g.num_edges} transitions) and none lies on "
                "an accepting cycle" + (
                    " that can be reached after the task is complete" if kind == "completion"
                    else ""
                )
            ),
            shape=shape_name,
        )
    run = _run(g, lasso)
    if not holds(formula, run.word()):
        raise PlannerError("internal error: the planned run fails the exact evaluator")
    if kind == "completion" and lasso.completion is not None:
        objective = Objective("completion", lasso.completion, lasso.prefix_cost,
                              lasso.cycle_cost, completion_time=lasso.completion)
    else:
        alpha = Fraction(options.alpha)
        objective = Objective("weighted", lasso.prefix_cost + alpha * lasso.cycle_cost,
                              lasso.prefix_cost, lasso.cycle_cost, alpha=alpha)
    return PlanResult("feasible", run, objective, stats, tuple(warnings), certified=True,
                      shape=shape_name)
