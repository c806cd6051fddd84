"""``/v1/simulations``: submit a simulation job (plan, then execute the run)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.api.routes.jobs import IdempotencyKey, JobsDep, submit
from app.api.routes.plans import limits_of
from app.models.jobs import JobOut
from app.models.simulations import SimulationRequest

router = APIRouter(prefix="/v1", tags=["simulations"], dependencies=[ApiKeyDep])


def _check(body: SimulationRequest, limit: float, limits: dict[str, Any]) -> None:
    """Refuse now what would certainly fail: bad formula or workspace, a run too long."""
    from app.jobs.simulation import _timed_run, run_duration, too_long
    from app.services.convert import initial_region, workspace_from
    from grammar import parse

    if body.plan is not None:
        parse(body.plan.formula, max_length=limits["max_formula_length"],
              max_depth=limits["max_formula_depth"])
        plan = body.plan.model_dump()
        ws = workspace_from(plan["workspace"], limits["max_grid_cells"],
                            (plan.get("initial") or {}).get("position"))
        initial_region(ws, plan.get("initial"))
        return
    assert body.run is not None and body.workspace is not None
    run = body.run.model_dump()
    reason = too_long(run_duration(run, body.cycles), body.cycles, limit)
    if reason is not None:
        raise ProblemError(422, "simulation-too-long", reason, limit=limit)
    position = body.initial.position if body.initial is not None else None
    ws = workspace_from(body.workspace.model_dump(), limits["max_grid_cells"], position)
    _timed_run(ws, run)
    if body.formula is not None:
        parse(body.formula, max_length=limits["max_formula_length"],
              max_depth=limits["max_formula_depth"])


@router.post(
    "/simulations",
    operation_id="createSimulation",
    summary="Simulate a task or a run",
    status_code=202,
    response_model=JobOut,
    responses={202: {"description": "Accepted: the job is stored; follow it at Location.",
                     "headers": {"Location": {"schema": {"type": "string"},
                                              "description": "The job's URL."}}},
               **problem_responses(401, 409, 413, 422, 429, 503)},
)
def create_simulation(
    body: SimulationRequest, settings: SettingsDep, jobs: JobsDep, response: Response,
    idempotency_key: IdempotencyKey = None,
) -> JobOut:
    """Submit a simulation: plan the task (or take the given run), then execute it as a job."""
    cap = settings.max_simulation_seconds
    if body.max_duration_s is not None and body.max_duration_s > cap:
        raise ProblemError(
            422, "simulation-too-long",
            f"max_duration_s: {body.max_duration_s:g} s is over the server's limit of {cap:g} s "
            "of simulated time", limit=cap)
    limit = cap if body.max_duration_s is None else body.max_duration_s
    limits = {**limits_of(settings), "max_simulation_seconds": limit}
    _check(body, limit, limits)
    request = body.model_dump(mode="json")
    return submit(jobs, response, "simulation", {"request": request, "limits": limits},
                  idempotency_key, fingerprint=request)
