"""``/v1/verify``: the verdict of a formula on a timed word."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.exceptions import RequestValidationError

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, body_error, problem_responses
from app.api.routes.plans import limits_of, pooled
from app.models.plans import VerifyRequest, VerifyResponse
from app.services.formula_answer import (
    BACKSTOP_MARGIN_S,
    BodyInvalid,
    BodyUnreadable,
    verify_raw,
    within,
)

router = APIRouter(prefix="/v1", tags=["verify"], dependencies=[ApiKeyDep])

RAW_BODIES = (VerifyRequest,)
"""Bodies read raw by their route (and validated in a worker): the OpenAPI document adds
their schemas (:func:`app.main._problems_in_openapi`)."""


@router.post(
    "/verify",
    operation_id="verifyWord",
    summary="Check a timed word against a formula",
    response_model=VerifyResponse,
    responses=problem_responses(401, 413, 422, 503),
    openapi_extra={"requestBody": {"required": True, "content": {"application/json": {
        "schema": {"$ref": "#/components/schemas/VerifyRequest"}}}}},
)
async def verify(request: Request, settings: SettingsDep) -> Any:
    """Decide whether a timed word (lasso or finite) satisfies a formula.

    Computed in the planning pool (like a plan: fair slots, 503 ``busy`` when none frees),
    body validation included, within ``verify_max_work`` (checked before it runs) and
    ``verify_time_budget_s`` (beyond either: 422 ``budget-exceeded``).
    """
    limits = {**limits_of(settings), "verify_max_work": settings.verify_max_work}
    raw = await request.body()
    try:
        budget = settings.verify_time_budget_s
        return await pooled(request, within, budget, "verify_time_budget_s", verify_raw, raw,
                            limits, backstop_s=budget + BACKSTOP_MARGIN_S)
    except BodyInvalid as exc:
        raise RequestValidationError(exc.errors) from None
    except BodyUnreadable as exc:
        detail = body_error(exc.cause)
        raise ProblemError(422, "validation", detail, errors=[
            {"loc": ["body"], "msg": detail, "type": "json_invalid"}]) from None
