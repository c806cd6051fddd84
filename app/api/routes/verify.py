"""``/v1/verify``: the verdict of a formula on a timed word."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import problem_responses
from app.api.routes.plans import limits_of
from app.models.plans import VerifyRequest, VerifyResponse
from app.services.convert import verify_word

router = APIRouter(prefix="/v1", tags=["verify"], dependencies=[ApiKeyDep])


@router.post(
    "/verify",
    operation_id="verifyWord",
    summary="Check a timed word against a formula",
    response_model=VerifyResponse,
    responses=problem_responses(401, 413, 422),
)
def verify(body: VerifyRequest, settings: SettingsDep) -> Any:
    """Decide whether a timed word (lasso or finite) satisfies a formula."""
    return verify_word(body.model_dump(), limits_of(settings))
