"""The FastAPI application: ``uvicorn app.main:app`` serves it."""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app import __version__
from app.api import problems
from app.api.routes import (
    automata,
    docs,
    examples,
    formulas,
    health,
    jobs,
    plans,
    simulations,
    ui,
    verify,
    workspaces,
)
from app.core.asgi import HeadAsGet, SafeContent, lone_surrogate, not_utf8
from app.core.config import get_settings
from app.core.metrics import MetricsMiddleware
from app.core.warm_up import warm_request
from app.jobs import start_jobs
from app.services.planning import PlanningPool

DESCRIPTION = """\
Plan and simulate cooperative manipulation tasks written in Metric Interval Temporal Logic.

Units: lengths in metres, angles in radians (roll-pitch-yaw, ZYX), times in seconds.
Errors are RFC 9457 problem details (`application/problem+json`) with a stable `type`.
"""


class BodyLimit:
    """Answer 413 (as a problem) to a request whose body is larger than ``limit`` bytes, and
    408 (closing the connection) to one whose body does not arrive within ``timeout_s``."""

    def __init__(self, app: ASGIApp, limit: int, timeout_s: float | None = None) -> None:
        self.app, self.limit, self.timeout_s = app, limit, timeout_s

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        declared = headers.get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.limit:
            await self._refuse(scope, receive, send)
            return
        seen = 0
        chunks: list[bytes] = []
        more = True
        deadline = None if self.timeout_s is None else time.monotonic() + self.timeout_s
        while more:
            try:
                message = await asyncio.wait_for(
                    receive(), None if deadline is None else max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                response = problems.problem_response(
                    None, 408, "request-timeout",
                    f"the request body did not arrive within {self.timeout_s:g} s",
                    headers={"Connection": "close"})
                await response(scope, receive, send)
                return
            if message["type"] != "http.request":
                return  # the client went away before the body was complete: nothing to answer
            body = message.get("body", b"")
            seen += len(body)
            if seen > self.limit:
                await self._refuse(scope, receive, send)
                return
            chunks.append(body)
            more = message.get("more_body", False)
        data = b"".join(chunks)
        bad = not_utf8(data)
        if bad is not None:
            await problems.problem_response(
                None, 422, "validation",
                f"body: the byte at offset {bad} is not UTF-8 text (a raw lone surrogate, or "
                "another encoding); send the body as UTF-8",
                errors=[{"loc": ["body"], "msg": "not UTF-8", "type": "json_invalid"}],
            )(scope, receive, send)
            return
        at = lone_surrogate(data)
        if at is not None:
            await problems.problem_response(
                None, 422, "validation",
                f"body: the string escape at byte {at} is a lone surrogate (half of a UTF-16 "
                "pair), which is not Unicode text",
                errors=[{"loc": ["body"], "msg": "lone surrogate", "type": "json_invalid"}],
            )(scope, receive, send)
            return
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": data, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, scope: Scope, receive: Receive, send: Send) -> None:
        response = problems.problem_response(
            None, 413, "payload-too-large",
            f"the request body is over the limit of {self.limit} bytes",
        )
        await response(scope, receive, send)


def _summaries_from_docstrings(app: FastAPI) -> None:
    """Each operation's summary is the first line of its route's docstring."""
    from fastapi.routing import APIRoute

    for route in app.routes:
        if isinstance(route, APIRoute) and route.summary is None and route.description:
            route.summary = route.description.strip().splitlines()[0].rstrip(".")


def _problems_in_openapi(app: FastAPI) -> None:
    """Document every 422 as the problem it is, not FastAPI's default validation schema, and
    the API key's two schemes (``securitySchemes``)."""
    from typing import Any

    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        doc = build()
        problem = {"$ref": "#/components/schemas/Problem"}
        for item in doc.get("paths", {}).values():
            for op in item.values():
                r422 = op.get("responses", {}).get("422")
                if r422 is not None:
                    r422["description"] = "Malformed request"
                    r422["content"] = {problems.PROBLEM_JSON: {"schema": problem}}
        schemas = doc.get("components", {}).get("schemas", {})
        for name in ("HTTPValidationError", "ValidationError"):
            schemas.pop(name, None)
        if "Problem" not in schemas:
            schemas["Problem"] = problems.Problem.model_json_schema()
        from app.api.routes.verify import RAW_BODIES

        for model in RAW_BODIES:  # bodies validated in a worker, not by FastAPI
            schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
            for prop in schema.get("properties", {}).values():  # as FastAPI writes them
                if "default" in prop and prop["default"] is None:
                    del prop["default"]
            for name, sub in schema.pop("$defs", {}).items():
                schemas.setdefault(name, sub)
            schemas.setdefault(model.__name__, schema)
        doc.setdefault("components", {})["schemas"] = dict(sorted(schemas.items()))
        # The API key (when the server sets MITL_API_KEY): either scheme, on every /v1 route;
        # the empty requirement says a server without a key needs none. Swagger UI shows its
        # Authorize button for these.
        doc.setdefault("components", {})["securitySchemes"] = {
            "bearer": {"type": "http", "scheme": "bearer",
                       "description": "Authorization: Bearer <MITL_API_KEY>"},
            "apiKey": {"type": "apiKey", "in": "header", "name": "X-API-Key",
                       "description": "X-API-Key: <MITL_API_KEY>"},
        }
        for path, item in doc.get("paths", {}).items():
            if path.startswith("/v1/"):
                for op in item.values():
                    op["security"] = [{"bearer": []}, {"apiKey": []}, {}]
        app.openapi_schema = doc
        return doc

    app.openapi = openapi  # type: ignore[method-assign]


def create_app() -> FastAPI:
    """Build the application with the current settings."""
    settings = get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        app.state.planning_pool = PlanningPool(
            settings.planning_workers, settings.plan_time_budget_s + 30.0,
            wait_s=settings.planning_wait_s, queue=settings.planning_queue,
            warm=settings.planning_warm_up,
        )
        app.state.planning_pool.start()
        app.state.jobs = start_jobs(settings)
        app.state.warm_up = None
        if settings.planning_warm_up:  # /readyz waits for it (app.core.warm_up)
            app.state.warm_up = asyncio.create_task(warm_request(app, settings.api_key))
        try:
            yield
        finally:
            if app.state.warm_up is not None:
                app.state.warm_up.cancel()
            app.state.planning_pool.close()
            app.state.jobs.close()

    app = FastAPI(
        lifespan=lifespan,
        title="mitl-planner",
        version=__version__,
        description=DESCRIPTION,
        docs_url=None,  # served offline by app.api.routes.docs
        redoc_url=None,
        openapi_tags=[
            {"name": "formulas", "description": "Parse MITL formulas."},
            {"name": "workspaces", "description": "Preview partitioned workspaces."},
            {"name": "automata", "description": "Timed Büchi automata of formulas, exported."},
            {"name": "plans", "description": "Plan timed runs that satisfy MITL tasks."},
            {"name": "verify", "description": "Check timed words against formulas."},
            {"name": "simulations", "description": "Simulate timed runs, as jobs."},
            {"name": "jobs", "description": "Follow, cancel and delete jobs; results, plots."},
            {"name": "examples", "description": "The paper's scenario as request bodies."},
            {"name": "health", "description": "Liveness, readiness, metrics."},
        ],
    )
    problems.install(app)
    app.include_router(health.router)
    app.include_router(formulas.router)
    app.include_router(automata.router)
    app.include_router(workspaces.router)
    app.include_router(plans.router)
    app.include_router(verify.router)
    app.include_router(examples.router)
    app.include_router(simulations.router)
    app.include_router(jobs.router)
    ui.install(app)
    docs.install(app)
    _summaries_from_docstrings(app)
    _problems_in_openapi(app)

    app.add_middleware(MetricsMiddleware)
    app.add_middleware(BodyLimit, limit=settings.max_body_bytes,
                       timeout_s=settings.body_timeout_s)
    app.add_middleware(SafeContent)
    app.add_middleware(HeadAsGet)
    return app


app = create_app()
