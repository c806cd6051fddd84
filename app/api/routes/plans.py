"""``/v1/plans``: plan an MITL task on a partitioned workspace."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.models.plans import PlanRequest, PlanResponse
from app.services.convert import run_plan
from app.services.planning import PlanningPool, PoolBusy

router = APIRouter(prefix="/v1", tags=["plans"], dependencies=[ApiKeyDep])


def limits_of(settings: SettingsDep) -> dict[str, Any]:
    """The limits a worker process needs, as plain data."""
    return {
        "max_formula_length": settings.max_formula_length,
        "max_formula_depth": settings.max_formula_depth,
        "max_grid_cells": settings.max_grid_cells,
        "plan_max_states": settings.plan_max_states,
        "plan_time_budget_s": settings.plan_time_budget_s,
    }


@router.post(
    "/plans",
    operation_id="createPlan",
    summary="Plan a task",
    response_model=PlanResponse,
    responses=problem_responses(401, 413, 422, 503),
)
async def create_plan(body: PlanRequest, request: Request, settings: SettingsDep) -> Any:
    """Plan a timed run that satisfies the MITL task, or explain why none exists."""
    pool: PlanningPool = request.app.state.planning_pool
    try:
        return await pool.run(run_plan, body.model_dump(), limits_of(settings))
    except PoolBusy as exc:
        raise ProblemError(
            503, "busy", str(exc), headers={"Retry-After": str(exc.retry_after)}
        ) from None
