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

The names are imported on first use (PEP 562): ``import planner`` and ``import
planner.errors`` load no layer; ``from planner import plan`` loads the search and what it needs.

>>> from grammar import parse
>>> from planner import Workspace, build_wts, holds, plan
>>> ws = Workspace(cells=(3, 1), l_hat="1.5", l0="0.5", labels={3: {"goal"}})
>>> result = plan(build_wts(ws, 1), parse("F[0,10] goal"))
>>> result.status, holds(parse("F[0,10] goal"), result.run.word())
('feasible', True)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner.lazy import exports

if TYPE_CHECKING:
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

_EXPORTS: dict[str, str] = {
    "TBA": "planner.automata",
    "Budget": "planner.automata",
    "export": "planner.automata",
    "read": "planner.automata",
    "to_tba": "planner.automata",
    "translate": "planner.automata",
    "AutomatonFormatError": "planner.errors",
    "BudgetExceededError": "planner.errors",
    "FormatNotSupportedError": "planner.errors",
    "InitialPoseError": "planner.errors",
    "PlannerError": "planner.errors",
    "TBAFormatError": "planner.errors",
    "WordError": "planner.errors",
    "WorkspaceError": "planner.errors",
    "FiniteEvaluator": "planner.logic",
    "FiniteWord": "planner.logic",
    "LassoEvaluator": "planner.logic",
    "LassoWord": "planner.logic",
    "NumberBounds": "planner.logic",
    "NumberBoundsError": "planner.logic",
    "Verdict": "planner.logic",
    "check_number": "planner.logic",
    "evaluate_finite": "planner.logic",
    "exact": "planner.logic",
    "holds": "planner.logic",
    "WTS": "planner.search",
    "Box": "planner.search",
    "Diagnosis": "planner.search",
    "PlanOptions": "planner.search",
    "PlanResult": "planner.search",
    "TimedRun": "planner.search",
    "Visit": "planner.search",
    "Workspace": "planner.search",
    "build_wts": "planner.search",
    "diagnose": "planner.search",
    "plan": "planner.search",
}
"""Where each exported name lives: imported on first use (PEP 562), so that importing
one module of the package does not import the others."""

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


__getattr__, __dir__ = exports(__name__, _EXPORTS)
