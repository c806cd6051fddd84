"""Health, readiness and metrics: open even when an API key is set."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from pydantic import BaseModel

from app import __version__
from app.api.problems import ProblemError, problem_responses
from app.core.metrics import REGISTRY
from app.jobs import BackendUnavailable, JobBackend

router = APIRouter(tags=["health"])


class Health(BaseModel):
    """The service is up."""

    status: str
    version: str


@router.get("/healthz", operation_id="health", summary="Check liveness", response_model=Health)
def healthz() -> Health:
    """Liveness: the process answers."""
    return Health(status="ok", version=__version__)


@router.get("/readyz", operation_id="ready", summary="Check readiness", response_model=Health,
            responses=problem_responses(503))
def readyz(request: Request) -> Health:
    """Readiness: the grammar is loaded, the planning workers have warmed up, the job
    store takes a write (the SQLite file is the one opened, its disk has room; or Redis
    answers), and the job workers can run simulations (their compiled core loads or builds):
    503 with Retry-After otherwise."""
    from grammar import parse

    parse("p")
    # The lasting problems first (no job system, a store that takes no write or is corrupt),
    # then the passing one (workers still warming up).
    backend: JobBackend | None = getattr(request.app.state, "jobs", None)
    if backend is None:
        raise ProblemError(503, "jobs-unavailable", "the job system is not running",
                           headers={"Retry-After": "5"})
    try:
        backend.check()
    except BackendUnavailable as exc:
        raise ProblemError(503, "jobs-unavailable", f"not ready: {exc}",
                           headers={"Retry-After": str(exc.retry_after)}) from None
    problem = getattr(backend, "workers_problem", None)
    if problem:  # e.g. the compiled core's cache is unreadable and cannot be removed
        raise ProblemError(503, "jobs-unavailable", f"not ready: {problem}",
                           headers={"Retry-After": "30"})
    pool = getattr(request.app.state, "planning_pool", None)
    warm_up = getattr(request.app.state, "warm_up", None)
    if (pool is not None and not pool.ready) or (warm_up is not None and not warm_up.done()):
        raise ProblemError(503, "warming-up", "the planning workers are warming up",
                           headers={"Retry-After": "1"})
    if not getattr(backend, "workers_ready", True):
        doing = getattr(backend, "workers_warming", None)  # "compiling the simulation core..."
        raise ProblemError(503, "warming-up", "the job workers are warming up"
                           + (f": {doing}" if doing else ""), headers={"Retry-After": "1"})
    return Health(status="ready", version=__version__)


@router.get(
    "/metrics",
    operation_id="metrics",
    summary="Read the metrics",
    response_class=Response,
    responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}},
                     "description": "Prometheus metrics in the text exposition format."}},
)
def metrics() -> Response:
    """Prometheus metrics: requests by route and status, and their latency."""
    return Response(generate_latest(REGISTRY), media_type=CONTENT_TYPE_LATEST)
