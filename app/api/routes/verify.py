"""``/v1/verify``: the verdict of a formula on a timed word."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import problem_responses
from app.api.routes.plans import limits_of, pooled
from app.models.plans import VerifyRequest, VerifyResponse
from app.services.formula_answer import verify_answer

router = APIRouter(prefix="/v1", tags=["verify"], dependencies=[ApiKeyDep])


@router.post(
    "/verify",
    operation_id="verifyWord",
    summary="Check a timed word against a formula",
    response_model=VerifyResponse,
    responses=problem_responses(401, 413, 422, 503),
)
async def verify(body: VerifyRequest, request: Request, settings: SettingsDep) -> Any:
    """Decide whether a timed word (lasso or finite) satisfies a formula.

    Computed in the planning pool (like a plan: fair slots, 503 ``busy`` when none frees),
    within ``verify_max_work`` (checked before it runs) and ``verify_time_budget_s``
    (beyond either: 422 ``budget-exceeded``).
    """
    limits = {**limits_of(settings), "verify_max_work": settings.verify_max_work}
    return await pooled(request, verify_answer, body.model_dump(), limits,
                        backstop_s=settings.verify_time_budget_s)
