"""``/v1/automata``: the timed Büchi automaton of a formula, exported.

The export runs in the planning pool (:func:`app.api.routes.plans.pooled`): its size is
estimated before it is built (:mod:`app.services.automaton`), it has a time budget
(``automaton_time_budget_s``), and it is stopped when the client leaves.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.api.routes.plans import limits_of, pooled
from app.models.automata import AutomatonFacts, AutomatonRequest, AutomatonResponse
from app.services.automaton import AutomatonTooLarge, ExportFailed, export_automaton

router = APIRouter(prefix="/v1", tags=["automata"], dependencies=[ApiKeyDep])

MEDIA = {
    "json": "application/json", "dot": "text/vnd.graphviz", "tchecker": "text/plain",
    "hoa": "text/plain", "uppaal": "application/xml",
}


@router.post(
    "/automata",
    operation_id="exportAutomaton",
    summary="Export a formula's timed Büchi automaton",
    response_model=AutomatonResponse,
    responses=problem_responses(401, 413, 422, 503),
)
async def create_export(
    body: AutomatonRequest, request: Request, settings: SettingsDep
) -> AutomatonResponse:
    """Translate a formula to its timed Büchi automaton and export it.

    An automaton whose estimated size is over ``max_tba_locations`` is refused (422
    ``automaton-too-large``) before it is built; an export over ``max_tba_edges`` or
    ``automaton_time_budget_s`` answers 422 ``budget-exceeded``.
    """
    limits: dict[str, Any] = {
        **limits_of(settings), "max_tba_clocks": settings.max_tba_clocks,
        "max_tba_locations": settings.max_tba_locations, "max_tba_edges": settings.max_tba_edges,
    }
    try:
        out = await pooled(request, export_automaton, body.model_dump(), limits,
                           backstop_s=settings.automaton_time_budget_s)
    except AutomatonTooLarge as exc:
        raise ProblemError(422, "automaton-too-large", str(exc), bound=exc.bound,
                           limit=exc.limit, estimate=exc.estimate) from None
    except ExportFailed as exc:
        raise ProblemError(422, "formula-invalid", str(exc)) from None
    return AutomatonResponse(
        **{k: v for k, v in out.items() if k != "facts"}, media_type=MEDIA[out["format"]],
        facts=AutomatonFacts(**out["facts"]),
    )
