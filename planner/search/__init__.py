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

from planner.search.diagnosis import (
    Cause,
    ConjunctVerdict,
    Diagnosis,
    ReachTime,
    diagnose,
    reach_times,
)
from planner.search.objectives import invariants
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
    "plan",
    "reach_times",
    "relaxed",
    "relaxed_bounds",
]
