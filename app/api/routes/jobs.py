"""``/v1/jobs``: follow, cancel and delete jobs; read their results, plots and progress events."""

from __future__ import annotations

import json
from collections.abc import AsyncIterator, Iterator
from contextlib import contextmanager
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Header, Path, Query, Request, Response
from fastapi.responses import StreamingResponse
from pydantic import AfterValidator

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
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
        raise ValueError(f"{name!r} is not a picture of the robots (scene_0 ... scene_11, "
                         "animation)")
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
           idempotency_key: str | None, fingerprint: Any = None) -> JobOut:
    """Submit a job and answer 202 with it (``Location`` set; ``Idempotent-Replayed`` on a
    repeat)."""
    try:
        json.dumps(inputs, allow_nan=False)
    except ValueError:
        raise ProblemError(422, "validation", "body: NaN and infinite numbers cannot be stored "
                           "(they are not JSON)") from None
    with job_problems():
        job, created = jobs.submit(kind, inputs, idempotency_key=idempotency_key,
                                   fingerprint=fingerprint)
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
               **problem_responses(401, 404, 409, 422, 503)},
)
def get_job_result(job_id: str, jobs: JobsDep) -> Any:
    """The result of a job that succeeded (409 while it runs, or when it failed).

    Served as stored, never decoded by the server. Samples larger than
    ``max_inline_sample_values`` are not in it (``execution.samples`` is null and a warning
    says so): read them from ``GET /v1/jobs/{job_id}/samples``.
    """
    with job_problems():
        text = jobs.result_text(job_id)
    return Response(text, media_type="application/json")


@router.get(
    "/jobs/{job_id}/samples", operation_id="getJobSamples", response_class=Response,
    summary="Get a simulation's samples (NDJSON)",
    responses={200: {"description": "One JSON object per line and per sample, with the "
                     "columns of the result's execution.samples (t, p_O, eta_O, p_d, eta_d, "
                     "e_s, rho_s, xi_s, e_v, rho_v, xi_v, u, region, transition) as that "
                     "row's values.",
                     "content": {"application/x-ndjson": {"schema": {"type": "string"}}}},
               **problem_responses(401, 404, 422, 503)},
)
def get_job_samples(job_id: str, jobs: JobsDep) -> Response:
    """The sampled traces of a simulation run with ``include_samples`` (404 without)."""
    with job_problems():
        data = jobs.artifact(job_id, "samples.ndjson")
    return Response(data, media_type=MEDIA_TYPES["ndjson"])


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


def _sse(event: str, data: Any) -> bytes:
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n".encode()


class _StreamSlots:
    """How many event streams this app has open, against the cap ``max_event_streams``."""

    def __init__(self) -> None:
        self.open = 0

    def take(self, cap: int) -> None:
        if self.open >= cap:
            raise ProblemError(429, "too-many-streams",
                               f"{cap} event streams are open already (the server's limit); "
                               "retry later, or poll GET /v1/jobs/{id}",
                               headers={"Retry-After": "5"}, limit=cap)
        self.open += 1

    def give(self) -> None:
        self.open -= 1


class _CountedStream(StreamingResponse):
    """A stream that gives its slot back however it ends (done, client gone, error)."""

    def __init__(self, slots: _StreamSlots, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._slots: _StreamSlots | None = slots

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self.release()

    def release(self) -> None:
        if self._slots is not None:
            self._slots.give()
            self._slots = None


@router.get(
    "/jobs/{job_id}/events", operation_id="streamJobEvents",
    summary="Follow a job's progress (server-sent events)",
    response_class=StreamingResponse,
    responses={200: {"description": "Server-sent events: 'job' (the whole job, when its "
                     "status changes), 'progress' ({id, status, progress} when only the "
                     "progress moved), then 'end' (the final job); the stream closes when the "
                     "job ends ('error' first if the job store fails).",
                     "content": {"text/event-stream": {"schema": {"type": "string"}}}},
               **problem_responses(401, 404, 422, 429, 503)},
)
async def stream_job_events(job_id: str, jobs: JobsDep, request: Request,
                            settings: SettingsDep) -> StreamingResponse:
    """Follow a job's progress as server-sent events, until it ends (429 beyond the
    server's number of open streams)."""
    import asyncio

    with job_problems():
        await asyncio.to_thread(jobs.get, job_id)
    slots: _StreamSlots | None = getattr(request.app.state, "event_streams", None)
    if slots is None:
        slots = request.app.state.event_streams = _StreamSlots()
    slots.take(settings.max_event_streams)

    async def stream() -> AsyncIterator[bytes]:
        last_status = None
        try:
            async for job in jobs.events(job_id, interval_s=settings.event_poll_s):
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

    try:
        return _CountedStream(slots, stream(), media_type="text/event-stream",
                              headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
    except BaseException:
        slots.give()
        raise


def _plot(jobs: JobBackend, job_id: str, name: str, ext: str) -> Response:
    with job_problems():
        data = jobs.artifact(job_id, f"{name}.{ext}")
    return Response(data, media_type=MEDIA_TYPES[ext])


@router.get(
    "/jobs/{job_id}/plots/{name}.png", operation_id="getJobPlotPng", response_class=Response,
    summary="Get a plot as PNG",
    responses={200: {"description": "The plot as PNG.",
                     "content": {"image/png": {"schema": {"type": "string",
                                                          "format": "binary"}}}},
               **problem_responses(401, 404, 422, 503)},
)
def get_job_plot_png(job_id: str, name: PlotNameParam, jobs: JobsDep) -> Response:
    """A plot of a finished job, as PNG."""
    return _plot(jobs, job_id, name, "png")


@router.get(
    "/jobs/{job_id}/plots/{name}.svg", operation_id="getJobPlotSvg", response_class=Response,
    summary="Get a plot as SVG",
    responses={200: {"description": "The plot as SVG.",
                     "content": {"image/svg+xml": {"schema": {"type": "string"}}}},
               **problem_responses(401, 404, 422, 503)},
)
def get_job_plot_svg(job_id: str, name: PlotNameParam, jobs: JobsDep) -> Response:
    """A plot of a finished job, as SVG."""
    return _plot(jobs, job_id, name, "svg")


@router.get(
    "/jobs/{job_id}/pictures/{name}.png", operation_id="getJobPicturePng",
    response_class=Response, summary="Get a still of the robots as PNG",
    responses={200: {"description": "The scene at one time of a run by robots "
                     "(settings.plant 'mujoco') as PNG.",
                     "content": {"image/png": {"schema": {"type": "string",
                                                          "format": "binary"}}}},
               **problem_responses(401, 404, 422, 503)},
)
def get_job_picture_png(job_id: str, name: PictureNameParam, jobs: JobsDep) -> Response:
    """A still of a finished job's robots, as PNG."""
    return _plot(jobs, job_id, name, "png")


@router.get(
    "/jobs/{job_id}/pictures/{name}.gif", operation_id="getJobPictureGif",
    response_class=Response, summary="Get the animation of the robots as GIF",
    responses={200: {"description": "The animation of a run by robots (settings.plant "
                     "'mujoco') as an animated GIF.",
                     "content": {"image/gif": {"schema": {"type": "string",
                                                          "format": "binary"}}}},
               **problem_responses(401, 404, 422, 503)},
)
def get_job_picture_gif(job_id: str, name: PictureNameParam, jobs: JobsDep) -> Response:
    """The animation of a finished job's robots, as GIF."""
    return _plot(jobs, job_id, name, "gif")


@router.post("/test-jobs", operation_id="createTestJob", status_code=202,
             summary="Submit a test job",
             response_model=JobOut, include_in_schema=False)
def create_test_job(body: TestJobRequest, jobs: JobsDep, settings: SettingsDep,
                    response: Response, idempotency_key: IdempotencyKey = None) -> JobOut:
    """Submit a test job (only when the setting enable_test_jobs is on)."""
    if not settings.enable_test_jobs:
        raise ProblemError(404, "not-found", "Not Found")
    return submit(jobs, response, "test", body.model_dump(), idempotency_key)
