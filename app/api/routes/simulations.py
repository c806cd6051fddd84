"""``/v1/simulations``: submit a simulation job (plan, then execute the run)."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

from fastapi import APIRouter, Request, Response

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.api.routes.jobs import IdempotencyKey, JobsDep, submit
from app.api.routes.plans import limits_of
from app.models.jobs import JobOut
from app.models.simulations import SimulationRequest
from planner.errors import WorkspaceError

router = APIRouter(prefix="/v1", tags=["simulations"], dependencies=[ApiKeyDep])


QUICK_FORMULA_CHARS = 1_000
"""Formulas up to this length are parsed at submission (a few ms); longer ones by the job."""
QUICK_CELLS = 1_000
"""Workspaces up to this many cells (label boxes included) are built at submission."""
QUICK_VISITS = 1_000
"""Explicit runs up to this many visits are checked against their workspace at submission."""


def _check(body: SimulationRequest, limit: float, limits: dict[str, Any]) -> None:
    """Refuse now what would certainly fail, at a bounded cost (the submission answers
    within milliseconds whatever the body): the lattice, a run too long, the grid's size;
    the object and agents; and, for small inputs (``QUICK_*``), the formula, the workspace
    and the run themselves.
    Larger inputs are checked by the job, which fails naming the problem. No planning here.
    """
    from app.jobs.simulation import _system, _timed_run, run_duration, too_long
    from app.services.convert import check_lattice, initial_region, parse_task, workspace_from
    from sim.errors import ParameterError

    try:  # the object and agents the simulation would build (no integration: fast)
        _system(body.settings.model_dump())
    except ParameterError as exc:
        raise ProblemError(422, "validation", f"settings: {exc}") from None

    def quick(ws: dict[str, Any]) -> bool:
        cells: int = math.prod(ws["cells"])
        if cells > limits["max_grid_cells"]:
            raise WorkspaceError(f"workspace.cells: the grid has {cells} cells, over the limit "
                                 f"of {limits['max_grid_cells']}")
        return cells * (1 + len(ws.get("label_boxes") or ())) <= QUICK_CELLS

    if body.plan is not None:
        plan = body.plan.model_dump()
        _check_cycles(plan.get("transitions") or {}, body.cycles, limit)
        _check_samples(body, limit, 0, limits)
        if len(body.plan.formula) <= QUICK_FORMULA_CHARS:
            formula = parse_task(body.plan.formula, limits)
            check_lattice(formula, plan.get("transitions"), limits["max_lattice_ticks"])
        if quick(plan["workspace"]):
            ws = workspace_from(plan["workspace"], limits["max_grid_cells"],
                                (plan.get("initial") or {}).get("position"),
                                limits["max_label_cells"])
            initial_region(ws, plan.get("initial"))
        return
    assert body.run is not None and body.workspace is not None
    run = body.run.model_dump()
    reason = too_long(run_duration(run, body.cycles), body.cycles, limit)
    if reason is not None:
        raise ProblemError(422, "simulation-too-long", reason, limit=limit)
    _check_engine_steps(body, float(run_duration(run, body.cycles)))
    _check_samples(body, float(run_duration(run, body.cycles)),
                   len(run["prefix"]) + body.cycles * len(run["cycle"]), limits)
    data = body.workspace.model_dump()
    if quick(data) and len(run["prefix"]) + len(run["cycle"]) <= QUICK_VISITS:
        position = body.initial.position if body.initial is not None else None
        ws = workspace_from(data, limits["max_grid_cells"], position, limits["max_label_cells"])
        _timed_run(ws, run)
    if body.formula is not None and len(body.formula) <= QUICK_FORMULA_CHARS:
        parse_task(body.formula, limits)


def _check_engine_steps(body: SimulationRequest, duration_s: float) -> None:
    """A MuJoCo run of ``duration_s`` needs ``duration_s / timestep`` engine steps: over the
    engine's ``max_steps`` it would fail in the job, so it is refused now, naming the field.
    (A task still to plan has no duration yet: the job checks it once planned.)"""
    settings = body.settings
    if settings.plant != "mujoco":
        return
    from sim.plants.mujoco_plant import EngineSettings

    most = EngineSettings().max_steps
    steps = duration_s / settings.timestep
    if steps > most:
        raise ProblemError(
            422, "validation",
            f"settings.timestep: {settings.timestep:g} s makes the run of {duration_s:g} s "
            f"{steps:.0f} engine steps, over the engine's limit of {most}; use a timestep of "
            f"at least {duration_s / most:.3g} s",
            errors=[{"loc": ["body", "settings", "timestep"], "msg": "too many engine steps",
                     "type": "value_error", "pointer": "/settings/timestep"}])


def _check_cycles(transitions: dict[str, Any], cycles: int, limit: float) -> None:
    """A planned run's cycle takes at least its shortest transition: ``cycles`` copies of it
    over the limit of simulated time would fail in the job, so they are refused now."""
    from app.services.convert import number

    given = [transitions.get("duration"), transitions.get("stay"),
             *(d["duration"] for d in transitions.get("durations") or ())]
    try:
        shortest = min(number(d, "transitions.duration") for d in given if d is not None)
    except (ValueError, WorkspaceError):
        return  # no duration, or a bad one: the job names the problem
    if shortest > 0 and (cycles - 1) * shortest > Fraction(limit):
        raise ProblemError(
            422, "simulation-too-long",
            f"cycles: {cycles} copies of the cycle take at least {cycles - 1} x {shortest} s "
            f"(the shortest transition) after the first, over the limit of {limit:g} s of "
            "simulated time", limit=limit)


def _check_samples(body: SimulationRequest, duration_s: float, transitions: int,
                   limits: dict[str, Any]) -> None:
    """Refuse samples whose estimated size (rate x duration x agents x channels) is over
    ``max_result_bytes``; for a task still to plan, ``duration_s`` is its limit."""
    from app.jobs.samples import estimate_bytes

    settings = body.settings
    if not settings.include_samples:
        return
    agents = 3 if settings.agents is None else len(settings.agents)
    size = estimate_bytes(settings.sample_rate, duration_s, agents, transitions)
    bound = limits["max_result_bytes"]
    if size > bound:
        hint = (" (a task still to plan is estimated at its limit of simulated time: set "
                "max_duration_s to bound it)" if body.plan is not None else "")
        raise ProblemError(
            422, "result-too-large",
            f"settings.include_samples: the samples would take up to {size} bytes "
            f"({settings.sample_rate:g} Hz x {duration_s:g} s x {agents} agents), over the "
            f"limit of {bound} bytes{hint}; lower sample_rate or leave the samples out",
            estimate=size, limit=bound, bound="max_result_bytes")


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
    http: Request, idempotency_key: IdempotencyKey = None,
) -> JobOut:
    """Submit a simulation: plan the task (or take the given run), then execute it as a job.

    The submission validates and stores (in milliseconds, whatever the load); the planning
    and the checks that cost more than that happen in the job.
    """
    cap = settings.max_simulation_seconds
    if body.max_duration_s is not None and body.max_duration_s > cap:
        raise ProblemError(
            422, "simulation-too-long",
            f"max_duration_s: {body.max_duration_s:g} s is over the server's limit of {cap:g} s "
            "of simulated time", limit=cap)
    limit = cap if body.max_duration_s is None else body.max_duration_s
    limits = {**limits_of(settings), "max_simulation_seconds": limit,
              "max_result_bytes": settings.max_result_bytes,
              "max_inline_sample_values": settings.max_inline_sample_values}
    _check(body, limit, limits)
    request = body.model_dump(mode="json")
    return submit(jobs, response, "simulation", {"request": request, "limits": limits},
                  idempotency_key, fingerprint=request, request=http)
