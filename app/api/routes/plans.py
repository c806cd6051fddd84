"""``/v1/plans``: plan an MITL task on a partitioned workspace."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fastapi import APIRouter, Request

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.core.clients import client_key
from app.core.config import get_settings
from app.models.plans import PlanRequest, PlanResponse
from app.services.convert import run_plan
from app.services.planning import ClientGone, PlanningPool, PoolBusy

router = APIRouter(prefix="/v1", tags=["plans"], dependencies=[ApiKeyDep])


def limits_of(settings: SettingsDep) -> dict[str, Any]:
    """The limits a worker process needs, as plain data."""
    return {
        "max_formula_length": settings.max_formula_length,
        "max_formula_depth": settings.max_formula_depth,
        "max_grid_cells": settings.max_grid_cells,
        "plan_max_states": settings.plan_max_states,
        "plan_time_budget_s": settings.plan_time_budget_s,
        "max_number_digits": settings.max_number_digits,
        "max_label_cells": settings.max_label_cells,
        "max_lattice_ticks": settings.max_lattice_ticks,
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
    return await pooled(request, run_plan, body.model_dump(), limits_of(settings))


async def pooled(request: Request, fn: Callable[..., Any], *args: Any,
                 backstop_s: float | None = None) -> Any:
    """``fn(*args)`` in the planning pool, stopped if the client leaves; 503 when no slot
    frees in time (the pool's fair queue, keyed by :func:`app.core.clients.client_key`)."""
    pool: PlanningPool = request.app.state.planning_pool
    settings = get_settings()
    client = client_key(request.scope, settings.api_key, settings.trusted_proxies)
    try:
        return await pool.run(fn, *args, gone=request.is_disconnected,
                              backstop_s=backstop_s, client=client)
    except PoolBusy as exc:
        raise ProblemError(
            503, "busy", str(exc), headers={"Retry-After": str(exc.retry_after)}
        ) from None
    except ClientGone as exc:
        raise ProblemError(499, "client-gone", str(exc)) from None
