"""``/v1/formulas``: parse a formula."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request, Response

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import problem_responses
from app.api.routes.plans import limits_of, pooled
from app.models.formulas import ParseRequest, ParseResponse
from app.services.formula_answer import BACKSTOP_MARGIN_S, parse_answer, within

router = APIRouter(prefix="/v1/formulas", tags=["formulas"], dependencies=[ApiKeyDep])


@router.post(
    "/parse",
    operation_id="parseFormula",
    summary="Parse a formula",
    response_model=ParseResponse,
    responses=problem_responses(401, 413, 422, 503),
)
async def parse_route(body: ParseRequest, request: Request, settings: SettingsDep) -> Any:
    """Parse an MITL formula: its syntax tree, spellings, negation normal form and facts.

    Computed in the planning pool (like a plan: fair slots, 503 ``busy`` when none frees),
    within ``parse_time_budget_s`` and ``max_parse_answer_bytes`` (beyond: 422
    ``budget-exceeded``).
    """
    limits = {**limits_of(settings), "max_parse_answer_bytes": settings.max_parse_answer_bytes}
    budget = settings.parse_time_budget_s
    answer = await pooled(request, within, budget, "parse_time_budget_s", parse_answer,
                          body.formula, limits, backstop_s=budget + BACKSTOP_MARGIN_S)
    return Response(answer, media_type="application/json")
