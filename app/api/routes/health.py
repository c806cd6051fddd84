"""Health, readiness and metrics: open even when an API key is set."""

from __future__ import annotations

from fastapi import APIRouter, Response
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from pydantic import BaseModel

from app import __version__
from app.core.metrics import REGISTRY

router = APIRouter(tags=["health"])


class Health(BaseModel):
    """The service is up."""

    status: str
    version: str


@router.get("/healthz", operation_id="health", summary="Check liveness", response_model=Health)
def healthz() -> Health:
    """Liveness: the process answers."""
    return Health(status="ok", version=__version__)


@router.get("/readyz", operation_id="ready", summary="Check readiness", response_model=Health)
def readyz() -> Health:
    """Readiness: the grammar is loaded and the service takes requests."""
    from grammar import parse

    parse("p")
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
