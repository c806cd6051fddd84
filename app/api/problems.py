"""RFC 9457 problem details: every error of the API is ``application/problem+json``.

Each kind of error has a stable ``type`` URI (``urn:mitl-planner:problem:<kind>``) that
clients can switch on; ``title`` is fixed per kind, ``detail`` says what happened.
Formula errors also carry ``line``, ``column`` and ``excerpt``.
"""

from __future__ import annotations

import re
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

from grammar import FormulaError
from planner.errors import BudgetExceededError, PlannerError

PROBLEM_JSON = "application/problem+json"
_PREFIX = "urn:mitl-planner:problem:"

TITLES: dict[str, str] = {
    "validation": "The request is malformed",
    "formula-syntax": "The formula does not parse",
    "formula-invalid": "The formula is not valid MITL",
    "formula-too-long": "The formula is too long",
    "formula-too-deep": "The formula nests too deeply",
    "formula-number-too-long": "A number in the formula is too long",
    "workspace-invalid": "The workspace is not valid",
    "initial-pose": "The initial pose is not in its region",
    "word-invalid": "The timed word is not valid",
    "budget-exceeded": "A computation budget was exceeded",
    "automaton-too-large": "The explicit automaton would be over its budget",
    "planner-error": "The planner could not answer",
    "unauthorized": "A valid API key is required",
    "not-found": "No such resource",
    "method-not-allowed": "Method not allowed",
    "payload-too-large": "The request body is too large",
    "busy": "Every worker is busy",
    "client-gone": "The client left before the answer",
    "queue-full": "Too many jobs are waiting",
    "idempotency-conflict": "The Idempotency-Key was used with another body",
    "job-state": "The job is not in a state that allows this",
    "simulation-too-long": "The simulation is too long",
    "result-too-large": "The result would be too large",
    "jobs-unavailable": "The job store is unavailable",
    "warming-up": "The service is warming up",
    "too-many-streams": "Too many event streams are open",
    "too-many-downloads": "Too many downloads are streaming",
    "request-timeout": "The request was too slow",
    "http-error": "HTTP error",
    "internal": "Internal server error",
}


class Problem(BaseModel):
    """An RFC 9457 problem details object."""

    model_config = ConfigDict(extra="allow")

    type: str = Field(..., description="Stable URI of the error kind.")
    title: str = Field(..., description="Short summary of the error kind.")
    status: int = Field(..., description="The HTTP status code.")
    detail: str = Field(..., description="What happened, for this request.")
    instance: str | None = Field(None, description="The request path.")


class ProblemError(Exception):
    """Raised by routes to answer with a problem; ``extra`` members join the body."""

    def __init__(
        self,
        status: int,
        kind: str,
        detail: str,
        headers: dict[str, str] | None = None,
        **extra: Any,
    ) -> None:
        super().__init__(detail)
        self.status, self.kind, self.detail = status, kind, detail
        self.headers = headers or {}
        self.extra = extra


def problem_response(
    request: Request | None,
    status: int,
    kind: str,
    detail: str,
    headers: dict[str, str] | None = None,
    **extra: Any,
) -> JSONResponse:
    """A ``application/problem+json`` response. A server error's detail (5xx) names files by
    their names only: the server's folders (its data directory) are not the client's
    business (:func:`without_folders`)."""
    body: dict[str, Any] = {
        "type": _PREFIX + kind,
        "title": TITLES.get(kind, TITLES["http-error"]),
        "status": status,
        "detail": without_folders(detail) if status >= 500 else detail,
    }
    if request is not None:
        body["instance"] = request.url.path
    body.update({k: v for k, v in extra.items() if v is not None})
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


_ABSOLUTE_PATH = re.compile(r"(?<![\w.~])/(?:[^\s/:;,()'\"]+/)+([^\s/:;,()'\"]*)")


def without_folders(text: str) -> str:
    """``text`` with every absolute path cut to its last part.

    >>> without_folders("the job store /srv/mitl/data/jobs.sqlite3 was deleted")
    'the job store …/jobs.sqlite3 was deleted'
    """
    return _ABSOLUTE_PATH.sub(lambda m: "…/" + m.group(1), text)


def problem_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` entries documenting problem answers for ``statuses``."""
    descriptions = {
        400: "Bad request", 401: "Missing or wrong API key", 404: "Not found",
        409: "Conflict", 413: "Request body too large", 422: "Malformed request",
        429: "Too many requests of this kind (jobs waiting, streams, downloads); retry "
             "after the given delay", 503: "Every worker is busy; retry after the given delay",
        500: "Internal server error",
    }
    return {
        s: {"model": Problem, "description": descriptions.get(s, "Error"),
            "content": {PROBLEM_JSON: {"schema": {"$ref": "#/components/schemas/Problem"}}}}
        for s in statuses
    }


def formula_problem(exc: FormulaError, field: str = "formula") -> ProblemError:
    """The problem for a formula that cannot be accepted (always 422)."""
    from grammar.errors import (
        FormulaNumberTooLongError,
        FormulaSyntaxError,
        FormulaTooDeepError,
        FormulaTooLongError,
    )

    kind = "formula-invalid"
    if isinstance(exc, FormulaSyntaxError):
        kind = "formula-syntax"
    elif isinstance(exc, FormulaTooLongError):
        kind = "formula-too-long"
    elif isinstance(exc, FormulaTooDeepError):
        kind = "formula-too-deep"
    elif isinstance(exc, FormulaNumberTooLongError):
        kind = "formula-number-too-long"
    expected = list(getattr(exc, "expected", ()) or ()) or None
    return ProblemError(
        422, kind, f"{field}: {exc.message}", line=exc.line, column=exc.column,
        excerpt=exc.excerpt, expected=expected, field=field,
    )


def _error_entry(e: Any) -> dict[str, Any]:
    """One entry of a validation problem's ``errors``: where (``loc`` and the RFC 6901
    ``pointer`` into the body), what, and for a bound the ``limit``."""
    loc = [str(x) for x in e.get("loc", ())]
    entry: dict[str, Any] = {"loc": loc, "msg": str(e.get("msg", "")),
                             "type": str(e.get("type", ""))}
    if loc and loc[0] == "body":
        entry["pointer"] = "".join(
            "/" + x.replace("~", "~0").replace("/", "~1") for x in loc[1:])
    ctx = e.get("ctx") or {}
    if "limit" in ctx:
        entry["limit"] = ctx["limit"]
        entry["bound"] = ctx.get("bound")
    return entry


def body_error(cause: BaseException | None) -> str:
    """Why the JSON decoder could not read a body (its exception), in the client's terms."""
    if isinstance(cause, RecursionError):
        return "body: the JSON nests too deeply (arrays and objects more than about 900 levels)"
    if isinstance(cause, UnicodeError):
        return "body: malformed JSON (not valid UTF-8 text)"
    if isinstance(cause, ValueError) and "digits" in str(cause):
        return ("body: a JSON number has more than 4300 digits (numbers are also bounded by "
                "max_number_digits)")
    return "body: malformed JSON"


def install(app: FastAPI) -> None:
    """Register the exception handlers that turn every error into a problem."""

    @app.exception_handler(ProblemError)
    async def _problem(request: Request, exc: ProblemError) -> JSONResponse:
        return problem_response(request, exc.status, exc.kind, exc.detail, exc.headers,
                                **exc.extra)

    @app.exception_handler(FormulaError)
    async def _formula(request: Request, exc: FormulaError) -> JSONResponse:
        p = formula_problem(exc)
        return problem_response(request, p.status, p.kind, p.detail, **p.extra)

    @app.exception_handler(BudgetExceededError)
    async def _budget(request: Request, exc: BudgetExceededError) -> JSONResponse:
        return problem_response(request, 422, "budget-exceeded", str(exc), budget=exc.budget,
                                limit=exc.limit)

    @app.exception_handler(PlannerError)
    async def _planner(request: Request, exc: PlannerError) -> JSONResponse:
        from planner.errors import InitialPoseError, WordError, WorkspaceError

        kind = "planner-error"
        if isinstance(exc, InitialPoseError):
            kind = "initial-pose"
        elif isinstance(exc, WorkspaceError):
            kind = "workspace-invalid"
        elif isinstance(exc, WordError):
            kind = "word-invalid"
        return problem_response(request, 422, kind, str(exc))

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = [_error_entry(e) for e in exc.errors()]
        first = errors[0] if errors else {"loc": [], "msg": "invalid request", "type": ""}
        where = ".".join(first["loc"]) or "body"
        detail = f"{where}: {first['msg']}"
        if first["type"] == "json_invalid":
            raw = exc.errors()[0]
            pos = raw.get("ctx", {}).get("error", "")
            detail = f"body: malformed JSON ({pos})" if pos else "body: malformed JSON"
            errors = [{"loc": ["body"], "msg": detail, "type": "json_invalid"}]
        if len(errors) > 1:
            detail += f" (and {len(errors) - 1} more)"
        return problem_response(request, 422, "validation", detail, errors=errors,
                                limit=first.get("limit"))

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        if exc.status_code == 400 and "parsing the body" in str(exc.detail):
            # JSON the decoder could not read: malformed like bad JSON, so 422, saying why.
            detail = body_error(exc.__cause__)
            return problem_response(
                request, 422, "validation", detail,
                errors=[{"loc": ["body"], "msg": detail, "type": "json_invalid"}],
            )
        kind = {401: "unauthorized", 404: "not-found", 405: "method-not-allowed",
                413: "payload-too-large"}.get(exc.status_code, "http-error")
        return problem_response(request, exc.status_code, kind, str(exc.detail),
                                dict(exc.headers or {}))

    @app.exception_handler(Exception)
    async def _internal(request: Request, exc: Exception) -> JSONResponse:
        return problem_response(request, 500, "internal",
                                f"unexpected {type(exc).__name__}; the error was logged")
