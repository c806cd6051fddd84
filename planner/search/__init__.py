"""The workspace, its weighted transition system, and the search for a timed run over it.

This layer holds the partition of the workspace into regions (:mod:`~planner.search.workspace`)
and its weighted transition system (:mod:`~planner.search.wts`), the timed runs the planner
answers with (:mod:`~planner.search.run`), the product of the WTS with a formula's network
(:mod:`~planner.search.product`), the objectives and their search: the completion time
(:mod:`~planner.search.objectives`), the goal-directed A* with its admissible bounds and cycle
closing (:mod:`~planner.search.goal`, :mod:`~planner.search.bounds`,
:mod:`~planner.search.cycles`) and the exhaustive lasso extraction (:mod:`~planner.search.lasso`),
then the entry point :func:`plan`, which certifies every run with the evaluator of
:mod:`planner.logic`, and the diagnosis of an infeasible task with its minimal relaxations
(:mod:`~planner.search.diagnosis`, :mod:`~planner.search.relax`). It is the top layer: it
imports :mod:`planner.automata`, :mod:`planner.logic`, :mod:`planner.errors` and
:mod:`grammar`, and nothing imports it but :mod:`planner` itself and the packages above (sim,
app). The search machinery (product graph, A*, bounds, cycles, lassos) is imported from its
modules; the names here are what callers of the planner use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner.lazy import exports

if TYPE_CHECKING:
    from planner.search.diagnosis import (
        Cause,
        ConjunctVerdict,
        Diagnosis,
        ReachTime,
        diagnose,
        reach_times,
    )
    from planner.search.objectives import invariants, obstacles_of
    from planner.search.planning import Objective, PlanOptions, PlanResult, PlanStatistics, plan
    from planner.search.relax import (
        Deadline,
        Relaxation,
        RelaxationKind,
        SearchBudget,
        SearchExhausted,
        candidates,
        deadlines,
        minimal_relaxation,
        relaxed,
        relaxed_bounds,
    )
    from planner.search.run import TimedRun, Visit
    from planner.search.workspace import DEFAULT_MAX_REGIONS, Box, Numbering, Region, Workspace
    from planner.search.wts import WTS, build_wts, fraction_gcd

_EXPORTS: dict[str, str] = {
    "Cause": "planner.search.diagnosis",
    "ConjunctVerdict": "planner.search.diagnosis",
    "Diagnosis": "planner.search.diagnosis",
    "ReachTime": "planner.search.diagnosis",
    "diagnose": "planner.search.diagnosis",
    "reach_times": "planner.search.diagnosis",
    "invariants": "planner.search.objectives",
    "obstacles_of": "planner.search.objectives",
    "Objective": "planner.search.planning",
    "PlanOptions": "planner.search.planning",
    "PlanResult": "planner.search.planning",
    "PlanStatistics": "planner.search.planning",
    "plan": "planner.search.planning",
    "Deadline": "planner.search.relax",
    "Relaxation": "planner.search.relax",
    "RelaxationKind": "planner.search.relax",
    "SearchBudget": "planner.search.relax",
    "SearchExhausted": "planner.search.relax",
    "candidates": "planner.search.relax",
    "deadlines": "planner.search.relax",
    "minimal_relaxation": "planner.search.relax",
    "relaxed": "planner.search.relax",
    "relaxed_bounds": "planner.search.relax",
    "TimedRun": "planner.search.run",
    "Visit": "planner.search.run",
    "DEFAULT_MAX_REGIONS": "planner.search.workspace",
    "Box": "planner.search.workspace",
    "Numbering": "planner.search.workspace",
    "Region": "planner.search.workspace",
    "Workspace": "planner.search.workspace",
    "WTS": "planner.search.wts",
    "build_wts": "planner.search.wts",
    "fraction_gcd": "planner.search.wts",
}
"""Where each exported name lives: imported on first use (PEP 562), so that importing
one module of the package does not import the others."""

__all__ = [
    "DEFAULT_MAX_REGIONS",
    "WTS",
    "Box",
    "Cause",
    "ConjunctVerdict",
    "Deadline",
    "Diagnosis",
    "Numbering",
    "Objective",
    "PlanOptions",
    "PlanResult",
    "PlanStatistics",
    "ReachTime",
    "Region",
    "Relaxation",
    "RelaxationKind",
    "SearchBudget",
    "SearchExhausted",
    "TimedRun",
    "Visit",
    "Workspace",
    "build_wts",
    "candidates",
    "deadlines",
    "diagnose",
    "fraction_gcd",
    "invariants",
    "minimal_relaxation",
    "obstacles_of",
    "plan",
    "reach_times",
    "relaxed",
    "relaxed_bounds",
]


__getattr__, __dir__ = exports(__name__, _EXPORTS)
