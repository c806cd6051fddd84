"""Jobs as the API reports them, and the body of the (test-only) ``POST /v1/test-jobs``."""

from __future__ import annotations

from datetime import UTC, datetime
from enum import StrEnum
from typing import Any, Literal

from pydantic import ConfigDict, Field

from app.jobs.base import Job
from app.models.base import Out, Strict

JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]


class PlotName(StrEnum):
    """The plots of a simulation job (``.png``; ``.svg`` too when the simulation asked for it
    in ``settings.plot_formats``), as :data:`sim.figures.plots.FIGURES` draws them."""

    workspace = "workspace"
    tracking = "tracking"
    tube = "tube"
    inputs = "inputs"
    funnels = "funnels"


class PictureName(StrEnum):
    """The pictures of a simulation job with ``settings.plant: "mujoco"`` (and ``plots``), as
    :mod:`sim.figures.render` draws them: ``scene_k`` (``.png``: the start, every switch, the end;
    at most 12) and ``animation`` (``.gif``)."""

    scene_0 = "scene_0"
    scene_1 = "scene_1"
    scene_2 = "scene_2"
    scene_3 = "scene_3"
    scene_4 = "scene_4"
    scene_5 = "scene_5"
    scene_6 = "scene_6"
    scene_7 = "scene_7"
    scene_8 = "scene_8"
    scene_9 = "scene_9"
    scene_10 = "scene_10"
    scene_11 = "scene_11"
    animation = "animation"


class JobLinks(Out):
    """Where to follow the job."""

    self: str
    result: str
    events: str
    cancel: str
    plots: list[str] = Field(default_factory=list, description="The job's plots (PNG and SVG).")
    samples: str | None = Field(None, description="The simulation's samples as NDJSON (when "
                                "it was run with include_samples).")
    pictures: list[str] = Field(default_factory=list, description="The robots' pictures "
                                "(settings.plant 'mujoco'): scene_k.png stills and "
                                "animation.gif.")


class JobOutcome(Out):
    """What a simulation job found, next to its status (``succeeded`` only says it ran)."""

    verdict: Literal["satisfied", "violated", "not-run"] = Field(
        ..., description="'satisfied': every verdict held (the MITL one too, when checked); "
        "'violated': one failed (see failed_verdict, time, cause); 'not-run': the job failed "
        "or was cancelled before an execution (see cause).", examples=["violated"])
    failed_verdict: str | None = Field(
        None, description="The first verdict to fail: 'initial', 'funnel_s', 'funnel_v', "
        "'tube', 'containment', 'arrival', 'obstacles', 'wrench_limits', 'completed' or "
        "'mitl'.", examples=["funnel_s"])
    time: float | None = Field(None, description="When it failed (simulated s); none for "
                               "the MITL verdict.", examples=[3.25])
    cause: str | None = Field(None, description="Why, in words.")


class JobSummary(Out):
    """A job: status, progress, attempts, the reason of a failure, times (UTC)."""

    id: str = Field(..., description="UUID4.")
    kind: str = Field(..., description="'simulation'.")
    status: JobStatus
    progress: float = Field(..., ge=0, le=1, description="Fraction of the work done (a "
                            "simulation: its simulated time, then its plots).")
    attempts: int = Field(..., description="Times a worker started the job.")
    max_attempts: int = Field(..., description="Attempts before a job whose worker died fails.")
    error: str | None = Field(None, description="Why the job failed ('timeout', ...); for a "
                              "queued job, why it was requeued.")
    cancel_requested: bool = False
    created_at: datetime
    updated_at: datetime
    started_at: datetime | None = Field(None, description="Start of the latest attempt.")
    finished_at: datetime | None = None
    expires_at: datetime | None = Field(None, description="When the job and its result are "
                                        "deleted (retention).")
    worker: str | None = Field(None, description="The worker running (or that last ran) it.")
    outcome: JobOutcome | None = Field(
        None, description="A simulation's outcome once it ended: satisfied, violated or "
        "not-run (none while it is queued or running, and for other kinds).")
    links: JobLinks


class JobOut(JobSummary):
    """A job with its inputs."""

    inputs: dict[str, Any] = Field(..., description="What was submitted.")


class JobList(Out):
    """A page of jobs, newest first."""

    items: list[JobSummary]
    total: int = Field(..., description="Jobs that match, over all pages.")
    limit: int
    offset: int
    next_offset: int | None = Field(None, description="Offset of the next page, if any.")


class TestJobRequest(Strict):
    """A test job: sleep ``seconds`` in ``steps`` reporting progress, then fail or succeed."""

    model_config = ConfigDict(extra="forbid", strict=True,
                              json_schema_extra={"examples": [{"seconds": 1, "steps": 10}]})

    seconds: float = Field(0.0, ge=0, le=3600)
    steps: int = Field(10, ge=1, le=100_000)
    fail: str | None = Field(None, max_length=1000, description="Fail with this reason.")
    plots: bool = Field(False, description="Produce test.png and test.svg.")
    echo: str | None = Field(None, max_length=10_000)
    allocate_mb: int = Field(0, ge=0, le=100_000, description="Hold this much memory (MB, "
                             "written: resident) while sleeping (tests the memory cap).")
    reserve_mb: int = Field(0, ge=0, le=100_000, description="Reserve this much address "
                            "space (MB, never written: not resident) while sleeping (the cap "
                            "is on resident memory, not on address space).")


def _time(t: float | None) -> datetime | None:
    return None if t is None else datetime.fromtimestamp(t, tz=UTC)


def _is_picture(name: str) -> bool:
    return name.rpartition(".")[0] in PictureName.__members__


def _links(job: Job) -> JobLinks:
    base = f"/v1/jobs/{job.id}"
    return JobLinks(
        self=base, result=f"{base}/result", events=f"{base}/events", cancel=f"{base}/cancel",
        plots=[f"{base}/plots/{name}" for name in job.artifacts
               if name.endswith((".png", ".svg")) and not _is_picture(name)],
        pictures=[f"{base}/pictures/{name}" for name in job.artifacts if _is_picture(name)],
        samples=f"{base}/samples" if "samples.ndjson" in job.artifacts else None,
    )


def _outcome(job: Job) -> JobOutcome | None:
    if job.outcome is not None:
        return JobOutcome(**{k: job.outcome.get(k) for k in JobOutcome.model_fields})
    if job.kind == "simulation" and job.status in ("failed", "cancelled"):
        return JobOutcome(verdict="not-run", cause=job.error or job.status)
    return None


def job_summary(job: Job) -> JobSummary:
    """The wire form of a job, without its inputs."""
    return JobSummary(
        id=job.id, kind=job.kind, status=job.status, progress=job.progress,
        attempts=job.attempts, max_attempts=job.max_attempts, error=job.error,
        cancel_requested=job.cancel_requested, created_at=_time(job.created_at),
        updated_at=_time(job.updated_at),
        started_at=_time(job.started_at), finished_at=_time(job.finished_at),
        expires_at=_time(job.expires_at), worker=job.worker, outcome=_outcome(job),
        links=_links(job),
    )


def job_out(job: Job) -> JobOut:
    """The wire form of a job, with its inputs (a simulation's request, without limits)."""
    inputs = job.inputs.get("request", job.inputs) if job.kind == "simulation" else job.inputs
    return JobOut(**job_summary(job).model_dump(), inputs=inputs)
