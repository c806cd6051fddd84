"""A plan's result as wire data: the ``PlanResponse`` body of a :class:`PlanResult`.

Used by :func:`app.services.convert.run_plan` for the plan itself and by
:mod:`app.services.diagnosis` for the plans of a diagnosis (the waiting and relaxed tasks).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from grammar import Formula
from grammar.ast import format_number
from grammar.printers import to_ascii
from planner import PlanResult, TimedRun, Visit
from planner.search import obstacles_of

__all__ = ["plan_to_dict", "run_to_dict"]


def _visit(v: Visit) -> dict[str, Any]:
    return {
        "region": v.region, "time": float(v.time), "time_exact": format_number(v.time),
        "labels": sorted(v.labels), "center": [float(c) for c in v.center],
    }


def run_to_dict(run: TimedRun) -> dict[str, Any]:
    """A timed run as wire data."""
    return {
        "prefix": [_visit(v) for v in run.prefix],
        "cycle": [_visit(v) for v in run.cycle],
        "period": float(run.period),
        "period_exact": format_number(run.period),
    }


def plan_to_dict(result: PlanResult, formula: Formula, initial: int) -> dict[str, Any]:
    """A :class:`PlanResult` as a ``PlanResponse`` body."""
    s = result.statistics
    out: dict[str, Any] = {
        "status": result.status,
        "formula": to_ascii(formula),
        "initial_region": initial,
        "shape": result.shape,
        "statistics": {
            "components": s.components, "clocks": s.clocks, "acceptance_sets": s.acceptance_sets,
            "network_states": s.network_states, "product_states": s.product_states,
            "product_edges": s.product_edges, "seconds": s.seconds,
        },
        "warnings": list(result.warnings),
        "explanation": result.explanation,
        "obstacles": sorted(obstacles_of(formula)),
    }
    if result.run is not None and result.objective is not None:
        o = result.objective
        description = (
            "completion time (s): the earliest time at which the run's prefix satisfies the "
            "task (all but the invariants) whatever follows, then the shortest cycle"
            if o.kind == "completion"
            else f"prefix cost + {format_number(o.alpha or Fraction(0))} x cycle cost (s)"
        )
        out["run"] = run_to_dict(result.run)
        out["objective"] = {
            "kind": o.kind, "value": float(o.value), "value_exact": format_number(o.value),
            "description": description,
            "prefix_cost": float(o.prefix_cost), "cycle_cost": float(o.cycle_cost),
            "alpha": None if o.alpha is None else float(o.alpha),
            "completion_time": None if o.completion_time is None else float(o.completion_time),
        }
        out["certificate"] = {
            "verdict": "satisfied",
            "checked_by": "the exact pointwise evaluator on the run's lasso word",
        }
    return out
