"""The job interface shared by both backends: the record, the errors, the backend protocol.

A job has a ``kind`` (a key of :data:`app.jobs.runners.RUNNERS`), JSON ``inputs``, a
``status`` (``queued`` → ``running`` → ``succeeded`` | ``failed`` | ``cancelled``), a
``progress`` in [0, 1], ``attempts``, an ``error`` reason when it failed, a JSON result and
named artifacts (plots) once it succeeded. Nothing here imports FastAPI.
"""

from __future__ import annotations

import builtins
import contextlib
import hashlib
import json
from abc import ABC, abstractmethod
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from typing import Any, Literal

Status = Literal["queued", "running", "succeeded", "failed", "cancelled"]
STATUSES: tuple[Status, ...] = ("queued", "running", "succeeded", "failed", "cancelled")
TERMINAL: frozenset[str] = frozenset({"succeeded", "failed", "cancelled"})

MEDIA_TYPES = {"png": "image/png", "svg": "image/svg+xml", "gif": "image/gif",
               "ndjson": "application/x-ndjson"}


@dataclass
class Job:
    """One job as the API reports it (times are Unix seconds)."""

    id: str
    kind: str
    status: Status
    progress: float
    attempts: int
    max_attempts: int
    inputs: dict[str, Any]
    created_at: float
    updated_at: float
    started_at: float | None = None
    finished_at: float | None = None
    expires_at: float | None = None
    error: str | None = None
    cancel_requested: bool = False
    idempotency_key: str | None = None
    worker: str | None = None
    artifacts: list[str] = field(default_factory=list)
    outcome: dict[str, Any] | None = None
    """What a succeeded job's result says, when its runner gives one (``result["outcome"]``,
    kept next to the status: a simulation's ``satisfied`` or ``violated``)."""

    @property
    def done(self) -> bool:
        """Whether the job reached a final status."""
        return self.status in TERMINAL


class JobError(Exception):
    """Root of the job system's errors."""


class JobNotFound(JobError):
    """No job with this id (never submitted, deleted, or past its retention)."""


class QueueFull(JobError):
    """The queue holds ``bound`` waiting jobs already; retry after ``retry_after`` s."""

    def __init__(self, bound: int, retry_after: int) -> None:
        super().__init__(f"{bound} jobs are waiting already (the queue bound); "
                         f"retry after {retry_after} s")
        self.bound, self.retry_after = bound, retry_after


class IdempotencyConflict(JobError):
    """The idempotency key was used before with a different body."""

    def __init__(self, key: str, job_id: str) -> None:
        super().__init__(f"the Idempotency-Key {key!r} was used for job {job_id} with a "
                         "different body; use a new key for a new job")
        self.key, self.job_id = key, job_id


class JobStateError(JobError):
    """The operation does not apply to the job in its current status."""

    def __init__(self, job: Job, detail: str) -> None:
        super().__init__(detail)
        self.job = job


class BackendUnavailable(JobError):
    """The backend's store cannot be reached or written (Redis is down; the SQLite file was
    deleted, is read-only, or its disk is full): retry after ``retry_after`` seconds."""

    def __init__(self, detail: str, retry_after: int = 5) -> None:
        super().__init__(detail)
        self.retry_after = retry_after


def body_hash(kind: str, inputs: Any) -> str:
    """SHA-256 of the canonical JSON of a submission: what an idempotency key is bound to."""
    text = json.dumps({"kind": kind, "inputs": inputs}, sort_keys=True, separators=(",", ":"),
                      ensure_ascii=False, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def no_result(job: Job) -> str:
    """Why ``job`` has no result to read (it failed, was cancelled, or is not done)."""
    if job.status == "failed":
        return f"job {job.id} failed: {job.error}"
    if job.status == "cancelled":
        return f"job {job.id} was cancelled"
    return f"job {job.id} is {job.status}; its result is not there yet"


def _stream_key(job: Job) -> tuple[Any, ...]:
    """What an event stream reports of a job: a new event when it changes."""
    return (job.status, round(job.progress, 4), job.attempts, job.cancel_requested)


class Download(ABC):
    """An open result or artifact, read in pieces (:meth:`read`) and then closed: a
    download never holds the whole of it in memory (unless the store does,
    :class:`BytesDownload`)."""

    size: int
    """Its length in bytes."""

    @abstractmethod
    def read(self, offset: int, n: int) -> bytes:
        """Up to ``n`` bytes from ``offset`` (fewer only at the end)."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release what the download holds (a connection, a snapshot)."""


class BytesDownload(Download):
    """A download of bytes already in memory."""

    def __init__(self, data: bytes) -> None:
        self.data, self.size = data, len(data)

    def read(self, offset: int, n: int) -> bytes:
        return self.data[offset:offset + n]


class JobBackend(ABC):
    """Submit, inspect, cancel and delete jobs; read their results and artifacts."""

    name: str = "abstract"

    @abstractmethod
    def submit(
        self, kind: str, inputs: dict[str, Any], *, idempotency_key: str | None = None,
        fingerprint: Any = None, time_limit_s: float | None = None, client: str | None = None,
    ) -> tuple[Job, bool]:
        """Store a new queued job (committed when this returns); ``(job, created)``.

        ``client`` is who submits it (:func:`app.core.clients.client_key`): the workers give
        each client a share of themselves (embedded backend).

        With an ``idempotency_key`` already bound to the same body (``fingerprint``, default
        the inputs), the existing job is returned with ``created`` false. Raises
        :class:`QueueFull` and :class:`IdempotencyConflict`.
        """

    @abstractmethod
    def get(self, job_id: str) -> Job:
        """The job; raises :class:`JobNotFound`."""

    @abstractmethod
    def list(self, *, status: str | None = None, limit: int = 50,
             offset: int = 0) -> tuple[list[Job], int]:
        """A page of jobs, newest first, and the total count (of that status)."""

    @abstractmethod
    def cancel(self, job_id: str) -> Job:
        """Cancel a queued job at once, or ask a running one to stop; raises
        :class:`JobStateError` for a job that succeeded or failed."""

    @abstractmethod
    def delete(self, job_id: str) -> None:
        """Forget the job, its result and artifacts; a running job must be cancelled first."""

    @abstractmethod
    def result(self, job_id: str) -> Any:
        """The result of a succeeded job; :class:`JobStateError` otherwise."""

    def result_text(self, job_id: str) -> str:
        """The result of a succeeded job as the JSON text it is stored as (served as is: the
        server never decodes a result); :class:`JobStateError` otherwise."""
        return json.dumps(self.result(job_id), allow_nan=False, separators=(",", ":"))

    @abstractmethod
    def artifact(self, job_id: str, name: str) -> bytes:
        """An artifact's bytes; :class:`JobNotFound` when there is no such artifact."""

    @abstractmethod
    def download(self, job_id: str, name: str | None = None) -> Download:
        """The result (``name`` None; :class:`JobStateError` unless the job succeeded) or
        the artifact ``name`` (:class:`JobNotFound` without it), opened to be read in
        pieces."""

    def progress(self, job_id: str) -> float:
        """The fraction of the job done, in [0, 1]."""
        return self.get(job_id).progress

    def versions(self, job_ids: builtins.list[str]) -> dict[str, Any]:
        """A cheap token per job that changes whenever what an event stream shows changes
        (a missing job has none). This default reads each job; backends do better."""
        out: dict[str, Any] = {}
        for job_id in job_ids:
            with contextlib.suppress(JobNotFound):
                out[job_id] = _stream_key(self.get(job_id))
        return out

    def add_listener(self, listener: Callable[[str], None]) -> None:
        """Call ``listener(job_id)`` when this process changes a job (cancel, delete)."""
        self.__dict__.setdefault("_listeners", []).append(listener)

    def changed(self, job_id: str) -> None:
        """Tell the listeners that this process changed ``job_id``."""
        for listener in self.__dict__.get("_listeners", ()):
            listener(job_id)

    async def events(self, job_id: str, interval_s: float = 0.25) -> AsyncIterator[Job]:
        """The job each time it changes (status or progress), ending with its final state.

        The stream sleeps on the process's :class:`~app.jobs.feed.ChangeFeed` between changes
        and reads the job only when its version moved (or every 15 s), one read shared by
        every stream of the job.
        """
        from app.jobs.feed import feed_of

        feed = feed_of(self, interval_s)
        last: tuple[Any, ...] | None = None
        version: Any = None
        while True:
            job = await feed.read(job_id)
            key = _stream_key(job)
            if key != last:
                last = key
                yield job
            if job.done:
                return
            version = await feed.wait_change(job_id, version)

    def check(self) -> None:
        """Readiness: prove the store takes a write now; raise :class:`BackendUnavailable`."""
        self.waiting()

    @abstractmethod
    def waiting(self) -> int:
        """Jobs queued now."""

    def start(self) -> None:  # noqa: B027 - optional hook
        """Start what the backend runs inside the server process (worker pool), if anything."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Stop the workers started by :meth:`start` and release connections."""
