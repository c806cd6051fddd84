"""``/v1/jobs``: follow, cancel and delete jobs; read their results, plots and progress events."""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import AsyncIterator, Iterator
from contextlib import contextmanager
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Header, Path, Query, Request, Response
from fastapi.responses import StreamingResponse
from pydantic import AfterValidator

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.downloads import download
from app.api.problems import ProblemError, problem_responses
from app.core.clients import client_key
from app.core.config import get_settings
from app.jobs import (
    BackendUnavailable,
    IdempotencyConflict,
    JobBackend,
    JobNotFound,
    JobStateError,
    QueueFull,
)
from app.jobs.base import MEDIA_TYPES
from app.models.jobs import (
    JobList,
    JobOut,
    PictureName,
    PlotName,
    TestJobRequest,
    job_out,
    job_summary,
)
from app.models.results import SimulationResult

router = APIRouter(prefix="/v1", tags=["jobs"], dependencies=[ApiKeyDep])


def jobs_backend(request: Request) -> JobBackend:
    """The job backend the application started (503 when there is none)."""
    backend: JobBackend | None = getattr(request.app.state, "jobs", None)
    if backend is None:
        raise ProblemError(503, "jobs-unavailable", "the job system is not running",
                           headers={"Retry-After": "5"})
    return backend


JobsDep = Annotated[JobBackend, Depends(jobs_backend)]
def _a_plot(name: str) -> str:
    # /plots serves plots (and the test job's), never a picture of /pictures
    if name in PictureName.__members__:
        raise ValueError(f"{name!r} is a picture of the robots, not a plot: read it from "
                         f"/pictures/{name}")
    return name


def _a_picture(name: str) -> str:
    # /pictures serves the pictures of the robots only, never a plot
    if name not in PictureName.__members__:
        raise ValueError(f"{name!r} is not a picture of the robots (scene_00 ... scene_11, "
                         "top, grasps, animation)")
    return name


PlotNameParam = Annotated[
    str, Path(description="The plot.", json_schema_extra={"enum": [p.value for p in PlotName]}),
    AfterValidator(_a_plot)]
PictureNameParam = Annotated[
    str, Path(description="The picture.",
              json_schema_extra={"enum": [p.value for p in PictureName]}),
    AfterValidator(_a_picture)]
IdempotencyKey = Annotated[
    str | None,
    Header(alias="Idempotency-Key", min_length=1, max_length=255,
           description="Repeat a submission safely: the same key with the same body returns "
           "the same job; with another body it is a 409."),
]


@contextmanager
def job_problems() -> Iterator[None]:
    """Turn the job system's errors into problems."""
    try:
        yield
    except JobNotFound as exc:
        raise ProblemError(404, "not-found", str(exc)) from None
    except QueueFull as exc:
        raise ProblemError(429, "queue-full", str(exc),
                           headers={"Retry-After": str(exc.retry_after)}) from None
    except IdempotencyConflict as exc:
        raise ProblemError(409, "idempotency-conflict", str(exc), job_id=exc.job_id) from None
    except JobStateError as exc:
        headers = {} if exc.job.done else {"Retry-After": "2"}
        raise ProblemError(409, "job-state", str(exc), headers=headers,
                           job_status=exc.job.status, job_error=exc.job.error) from None
    except BackendUnavailable as exc:
        raise ProblemError(503, "jobs-unavailable", str(exc),
                           headers={"Retry-After": str(exc.retry_after)}) from None


def submit(jobs: JobBackend, response: Response, kind: str, inputs: dict[str, Any],
           idempotency_key: str | None, fingerprint: Any = None,
           request: Request | None = None) -> JobOut:
    """Submit a job and answer 202 with it (``Location`` set; ``Idempotent-Replayed`` on a
    repeat); the job is ``request``'s client's (:func:`app.core.clients.client_key`)."""
    client = None
    if request is not None:
        settings = get_settings()
        client = client_key(request.scope, settings.api_key, settings.trusted_proxies)
    try:
        json.dumps(inputs, allow_nan=False)
    except ValueError:
        raise ProblemError(422, "validation", "body: NaN and infinite numbers cannot be stored "
                           "(they are not JSON)") from None
    with job_problems():
        job, created = jobs.submit(kind, inputs, idempotency_key=idempotency_key,
                                   fingerprint=fingerprint, client=client)
    response.headers["Location"] = f"/v1/jobs/{job.id}"
    if not created:
        response.headers["Idempotent-Replayed"] = "true"
    return job_out(job)


@router.get("/jobs", operation_id="listJobs", summary="List jobs", response_model=JobList,
            responses=problem_responses(401, 422, 503))
def list_jobs(
    jobs: JobsDep,
    status: Annotated[Literal["queued", "running", "succeeded", "failed", "cancelled"] | None,
                      Query(description="Only jobs with this status.")] = None,
    limit: Annotated[int, Query(ge=1, le=500, description="Page size.")] = 50,
    offset: Annotated[int, Query(ge=0, le=1_000_000_000, description="Jobs to skip.")] = 0,
) -> JobList:
    """List jobs, newest first, a page at a time."""
    with job_problems():
        items, total = jobs.list(status=status, limit=limit, offset=offset)
    more = offset + len(items) < total
    return JobList(items=[job_summary(j) for j in items], total=total, limit=limit,
                   offset=offset, next_offset=offset + len(items) if more else None)


@router.get("/jobs/{job_id}", operation_id="getJob", summary="Get a job", response_model=JobOut,
            responses=problem_responses(401, 404, 422, 503))
def get_job(job_id: str, jobs: JobsDep) -> JobOut:
    """A job: its status, progress, attempts, failure reason and inputs."""
    with job_problems():
        return job_out(jobs.get(job_id))


@router.get(
    "/jobs/{job_id}/result", operation_id="getJobResult", summary="Get a job's result",
    response_model=SimulationResult,
    responses={200: {"description": "The result of the job (a simulation: the plan, when one "
                     "was made, and the execution: verdicts, failure, traces, settings)."},
               **problem_responses(401, 404, 409, 422, 429, 503)},
)
async def get_job_result(job_id: str, jobs: JobsDep, request: Request) -> Any:
    """The result of a job that succeeded (409 while it runs, or when it failed).

    Served as stored, never decoded by the server, streamed from the store in pieces (at
    most ``max_downloads`` downloads at once, ``max_downloads_per_client`` per client:
    beyond, 503 or 429 with ``Retry-After``). Samples larger than
    ``max_inline_sample_values`` are not in it (``execution.samples`` is null and a warning
    says so): read them from ``GET /v1/jobs/{job_id}/samples``.
    """
    with job_problems():
        return await download(request, jobs, job_id, None, "application/json")


@router.get(
    "/jobs/{job_id}/samples", operation_id="getJobSamples", response_class=Response,
    summary="Get a simulation's samples (NDJSON)",
    responses={200: {"description": "One JSON object per line and per sample, with the "
                     "columns of the result's execution.samples (t, p_O, eta_O, p_d, eta_d, "
                     "e_s, rho_s, xi_s, e_v, rho_v, xi_v, u, region, transition) as that "
                     "row's values.",
                     "content": {"application/x-ndjson": {"schema": {"type": "string"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def get_job_samples(job_id: str, jobs: JobsDep, request: Request) -> Response:
    """The sampled traces of a simulation run with ``include_samples`` (404 without),
    streamed from the store in pieces (a download: see ``GET /v1/jobs/{job_id}/result``)."""
    with job_problems():
        return await download(request, jobs, job_id, "samples.ndjson", MEDIA_TYPES["ndjson"])


@router.post(
    "/jobs/{job_id}/cancel", operation_id="cancelJob", response_model=JobOut,
    summary="Cancel a job",
    responses={202: {"model": JobOut, "description": "Cancellation requested: the job is "
                     "running and stops shortly."}, **problem_responses(401, 404, 409, 422, 503)},
)
def cancel_job(job_id: str, jobs: JobsDep, response: Response) -> JobOut:
    """Cancel a job: at once when queued, shortly when running (then 202)."""
    with job_problems():
        job = jobs.cancel(job_id)
    if not job.done:
        response.status_code = 202
    return job_out(job)


@router.delete("/jobs/{job_id}", operation_id="deleteJob", summary="Delete a job", status_code=204,
               response_class=Response, responses=problem_responses(401, 404, 409, 422, 503))
def delete_job(job_id: str, jobs: JobsDep) -> Response:
    """Delete a job, its inputs, result and plots (409 while it runs: cancel it first)."""
    with job_problems():
        jobs.delete(job_id)
    return Response(status_code=204)


def _sse(event: str, data: Any, retry_ms: int | None = None) -> bytes:
    retry = "" if retry_ms is None else f"retry: {retry_ms}\n"
    return (f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n{retry}\n"
            .encode())


class _Ticket:
    """One open event stream of ``client``; :meth:`evict` asks it to end."""

    def __init__(self, slots: _StreamSlots, client: str) -> None:
        self.slots, self.client = slots, client
        self.evicted = asyncio.Event()
        self.released = False

    def evict(self) -> None:
        self.slots.give(self)  # its slot goes to the newcomer at once
        self.evicted.set()


class _StreamSlots:
    """The event streams this app has open, per client, against the cap
    ``max_event_streams``: work-conserving, like the planning slots. A lone client may open
    them all; when they are all open, a client that holds at least two fewer than the client
    holding most takes the slot of that client's newest stream (which ends with an
    ``evicted`` event), so the streams tend to equal shares; else 429."""

    def __init__(self) -> None:
        self.open = 0
        self._held: dict[str, list[_Ticket]] = {}

    def take(self, cap: int, client: str) -> _Ticket:
        if self.open >= cap:
            mine = len(self._held.get(client, ()))
            most = max(self._held.values(), key=len, default=[])
            if len(most) < mine + 2:
                raise ProblemError(
                    429, "too-many-streams",
                    f"{cap} event streams are open already (the server's limit), and this "
                    f"client holds {mine} of them, its share; retry later, or poll "
                    "GET /v1/jobs/{id}", headers={"Retry-After": "5"}, limit=cap)
            most[-1].evict()
        ticket = _Ticket(self, client)
        self._held.setdefault(client, []).append(ticket)
        self.open += 1
        return ticket

    def give(self, ticket: _Ticket) -> None:
        if ticket.released:
            return
        ticket.released = True
        self.open -= 1
        held = self._held.get(ticket.client, [])
        if ticket in held:
            held.remove(ticket)
        if not held:
            self._held.pop(ticket.client, None)


class _CountedStream(StreamingResponse):
    """A stream that gives its slot back however it ends (done, client gone, error)."""

    def __init__(self, ticket: _Ticket, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._ticket = ticket

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self._ticket.slots.give(self._ticket)


async def _until_evicted(jobs: AsyncIterator[Any], ticket: _Ticket) -> AsyncIterator[Any]:
    """The items of ``jobs`` until the stream is evicted (then it just ends)."""
    evicted = asyncio.ensure_future(ticket.evicted.wait())
    following: asyncio.Future[Any] | None = None
    try:
        while True:
            following = asyncio.ensure_future(anext(jobs))
            await asyncio.wait({following, evicted}, return_when=asyncio.FIRST_COMPLETED)
            if not following.done():
                return
            try:
                item = following.result()
            except StopAsyncIteration:
                return
            following = None
            yield item
    finally:  # ended, evicted, or the client left (cancelled): nothing keeps following
        evicted.cancel()
        if following is not None and not following.done():
            following.cancel()
            with contextlib.suppress(asyncio.CancelledError, StopAsyncIteration):
                await following


@router.get(
    "/jobs/{job_id}/events", operation_id="streamJobEvents",
    summary="Follow a job's progress (server-sent events)",
    response_class=StreamingResponse,
    responses={200: {"description": "Server-sent events: 'job' (the whole job, when its "
                     "status changes), 'progress' ({id, status, progress} when only the "
                     "progress moved), then 'end' (the final job); the stream closes when the "
                     "job ends ('error' first if the job store fails; 'evicted' when its "
                     "slot went to a client holding fewer streams).",
                     "content": {"text/event-stream": {"schema": {"type": "string"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def stream_job_events(job_id: str, jobs: JobsDep, request: Request,
                            settings: SettingsDep) -> StreamingResponse:
    """Follow a job's progress as server-sent events, until it ends (429 beyond the
    server's number of open streams)."""
    with job_problems():
        await asyncio.to_thread(jobs.get, job_id)
    slots: _StreamSlots | None = getattr(request.app.state, "event_streams", None)
    if slots is None:
        slots = request.app.state.event_streams = _StreamSlots()
    ticket = slots.take(settings.max_event_streams,
                        client_key(request.scope, settings.api_key, settings.trusted_proxies))

    async def stream() -> AsyncIterator[bytes]:
        last_status = None
        followed = _until_evicted(jobs.events(job_id, interval_s=settings.event_poll_s), ticket)
        try:
            async for job in followed:
                if job.status == last_status and not job.done:
                    # only the progress moved: say that, not the whole job again
                    yield _sse("progress", {"id": job.id, "status": job.status,
                                            "progress": job.progress})
                    continue
                last_status = job.status
                data = job_summary(job).model_dump(mode="json")
                yield _sse("end" if job.done else "job", data)
        except JobNotFound:
            yield _sse("end", {"id": job_id, "status": "deleted"})
        except BackendUnavailable as exc:
            yield _sse("error", {"id": job_id, "detail": str(exc)})
        if ticket.evicted.is_set():
            yield _sse("evicted", {
                "id": job_id, "detail": "the server's event streams are all open, and this "
                "client held more than another; reconnect later, or poll GET /v1/jobs/{id}"},
                retry_ms=5000)

    try:
        return _CountedStream(ticket, stream(), media_type="text/event-stream",
                              headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
    except BaseException:
        slots.give(ticket)
        raise


async def _plot(request: Request, jobs: JobBackend, job_id: str, name: str,
                ext: str) -> Response:
    with job_problems():
        return await download(request, jobs, job_id, f"{name}.{ext}", MEDIA_TYPES[ext])


@router.get(
    "/jobs/{job_id}/plots/{name}.png", operation_id="getJobPlotPng", response_class=Response,
    summary="Get a plot as PNG",
    responses={200: {"description": "The plot as PNG.",
                     "content": {"image/png": {"schema": {"type": "string",
                                                          "format": "binary"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def get_job_plot_png(job_id: str, name: PlotNameParam, jobs: JobsDep,
                           request: Request) -> Response:
    """A plot of a finished job, as PNG."""
    return await _plot(request, jobs, job_id, name, "png")


@router.get(
    "/jobs/{job_id}/plots/{name}.svg", operation_id="getJobPlotSvg", response_class=Response,
    summary="Get a plot as SVG",
    responses={200: {"description": "The plot as SVG.",
                     "content": {"image/svg+xml": {"schema": {"type": "string"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def get_job_plot_svg(job_id: str, name: PlotNameParam, jobs: JobsDep,
                           request: Request) -> Response:
    """A plot of a finished job, as SVG."""
    return await _plot(request, jobs, job_id, name, "svg")


@router.get(
    "/jobs/{job_id}/pictures/{name}.png", operation_id="getJobPicturePng",
    response_class=Response, summary="Get a still of the robots as PNG",
    responses={200: {"description": "The scene at one time of a run by robots "
                     "(settings.plant 'mujoco') as PNG.",
                     "content": {"image/png": {"schema": {"type": "string",
                                                          "format": "binary"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def get_job_picture_png(job_id: str, name: PictureNameParam, jobs: JobsDep,
                              request: Request) -> Response:
    """A still of a finished job's robots, as PNG."""
    return await _plot(request, jobs, job_id, name, "png")


@router.get(
    "/jobs/{job_id}/pictures/{name}.webp", operation_id="getJobPictureWebp",
    response_class=Response, summary="Get the animation of the robots as WebP",
    responses={200: {"description": "The animation of a run by robots (settings.plant "
                     "'mujoco') as an animated WebP (full colour).",
                     "content": {"image/webp": {"schema": {"type": "string",
                                                           "format": "binary"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def get_job_picture_webp(job_id: str, name: PictureNameParam, jobs: JobsDep,
                               request: Request) -> Response:
    """The animation of a finished job's robots, as animated WebP."""
    return await _plot(request, jobs, job_id, name, "webp")


@router.post("/test-jobs", operation_id="createTestJob", status_code=202,
             summary="Submit a test job",
             response_model=JobOut, include_in_schema=False)
def create_test_job(body: TestJobRequest, jobs: JobsDep, settings: SettingsDep,
                    response: Response, request: Request,
                    idempotency_key: IdempotencyKey = None) -> JobOut:
    """Submit a test job (only when the setting enable_test_jobs is on)."""
    if not settings.enable_test_jobs:
        raise ProblemError(404, "not-found", "Not Found")
    return submit(jobs, response, "test", body.model_dump(), idempotency_key, request=request)
