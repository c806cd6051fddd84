"""The planner: MITL tasks over a partitioned workspace, answered with certified timed runs.

Three layers, imported one way only (a lower one never imports a higher one):

* :mod:`planner.logic`: exact numbers, timed words and the exact and finite semantics;
* :mod:`planner.automata`: the timed Büchi automata, the translation of MITL into a
  component network, membership, emptiness and the exchange formats;
* :mod:`planner.search`: the workspace and its WTS, the product search, the objectives,
  :func:`plan` and the diagnosis of infeasible tasks.

:mod:`planner.errors` holds the one exception root, :class:`PlannerError`, shared by all
three. The names below are the entry points the service, the simulation, the benchmarks and
the tests use; everything else is imported from its subpackage or module.

>>> from grammar import parse
>>> ws = Workspace(cells=(3, 1), l_hat="1.5", l0="0.5", labels={3: {"goal"}})
>>> result = plan(build_wts(ws, 1), parse("F[0,10] goal"))
>>> result.status, holds(parse("F[0,10] goal"), result.run.word())
('feasible', True)
"""

from __future__ import annotations

from planner.automata import TBA, Budget, export, read, to_tba, translate
from planner.errors import (
    AutomatonFormatError,
    BudgetExceededError,
    FormatNotSupportedError,
    InitialPoseError,
    PlannerError,
    TBAFormatError,
    WordError,
    WorkspaceError,
)
from planner.logic import (
    FiniteEvaluator,
    FiniteWord,
    LassoEvaluator,
    LassoWord,
    NumberBounds,
    NumberBoundsError,
    Verdict,
    check_number,
    evaluate_finite,
    exact,
    holds,
)
from planner.search import (
    WTS,
    Box,
    Diagnosis,
    PlanOptions,
    PlanResult,
    TimedRun,
    Visit,
    Workspace,
    build_wts,
    diagnose,
    plan,
)

__all__ = [
    "TBA",
    "WTS",
    "AutomatonFormatError",
    "Box",
    "Budget",
    "BudgetExceededError",
    "Diagnosis",
    "FiniteEvaluator",
    "FiniteWord",
    "FormatNotSupportedError",
    "InitialPoseError",
    "LassoEvaluator",
    "LassoWord",
    "NumberBounds",
    "NumberBoundsError",
    "PlanOptions",
    "PlanResult",
    "PlannerError",
    "TBAFormatError",
    "TimedRun",
    "Verdict",
    "Visit",
    "WordError",
    "Workspace",
    "WorkspaceError",
    "build_wts",
    "check_number",
    "diagnose",
    "evaluate_finite",
    "exact",
    "export",
    "holds",
    "plan",
    "read",
    "to_tba",
    "translate",
]
