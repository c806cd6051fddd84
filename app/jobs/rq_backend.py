"""The distributed backend: RQ on Redis, with RQ's JSON serializer.

``rq`` and ``redis`` are imported lazily (they are the optional extra ``distributed``), so
the embedded backend never needs them. Workers are ``python -m app worker`` with
``MITL_QUEUE_BACKEND=rq`` on any machine that reaches the Redis server
(:mod:`app.jobs.rq_workers`); they fork a work horse per job (RQ's model), which runs
:func:`perform`.

Mapping onto RQ: the job's id is the RQ job id (UUID4); ``kind`` and ``inputs`` are the
call's arguments; progress, attempts and times live in the job's ``meta`` (written by the
work horse); the result is the call's return value ``{"ok", "result" | "error",
"artifacts"}``, kept ``retention_s`` (``result_ttl``/``failure_ttl``); artifacts are Redis
strings ``mitl:artifact:<id>:<name>`` with the same expiry. A runner's exception is returned
as ``{"ok": false, "error": ...}`` (a failure, not retried); a work horse that dies is
retried by RQ while attempts last (``Retry``), and so is the job of a worker that died
entirely, once its heartbeat runs out (within 90 s); the time limit is RQ's ``job_timeout`` (the
reason is ``"timeout"``); cancelling a running job sends RQ's stop command. Idempotency keys
are ``mitl:idempotency:<key>`` → ``{"id", "hash"}`` (``SET NX``), and ``mitl:jobs`` (a sorted
set by creation time) indexes the jobs for listing.
"""

from __future__ import annotations

import contextlib
import functools
import json
import time
import uuid
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

from app.jobs.base import (
    BackendUnavailable,
    BytesDownload,
    Download,
    IdempotencyConflict,
    Job,
    JobBackend,
    JobNotFound,
    JobStateError,
    QueueFull,
    Status,
    body_hash,
    no_result,
)

if TYPE_CHECKING:  # pragma: no cover
    from redis import Redis
    from rq.job import Job as RqJob

INDEX = "mitl:jobs"
_ART = "mitl:artifact:{}:{}"
_IDEM = "mitl:idempotency:{}"
_CANCEL = "mitl:cancel:{}"

_STATUS: dict[str, Status] = {
    "created": "queued", "queued": "queued", "deferred": "queued", "scheduled": "queued",
    "rate_limited": "queued", "ready_to_enqueue": "queued", "started": "running",
    "finished": "succeeded", "failed": "failed", "stopped": "cancelled",
    "canceled": "cancelled",
}


def _connection_errors() -> tuple[type[BaseException], ...]:
    import redis

    return (redis.exceptions.ConnectionError, redis.exceptions.TimeoutError)


_F = TypeVar("_F", bound=Callable[..., Any])


def _guarded(fn: _F) -> _F:
    """Redis connection errors anywhere in ``fn`` become :class:`BackendUnavailable`."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except _connection_errors() as exc:
            raise BackendUnavailable(f"Redis is unreachable: {exc}") from None

    return wrapper  # type: ignore[return-value]


class _RedisDownload(Download):
    """A Redis string read in pieces; a piece that is missing (the key expired or was
    deleted meanwhile) ends the download with :class:`JobNotFound`."""

    def __init__(self, backend: RqJobs, key: str, size: int) -> None:
        self.backend, self.key, self.size = backend, key, size

    def read(self, offset: int, n: int) -> bytes:
        data = bytes(self.backend._call(self.backend.redis.getrange, self.key, offset,
                                        offset + n - 1))
        if not data and offset < self.size:
            raise JobNotFound(f"{self.key} went away while it was read")
        return data


class RqJobs(JobBackend):
    """Jobs on an RQ queue."""

    name = "rq"

    def __init__(
        self, redis_url: str, *, queue: str = "mitl-jobs", queue_bound: int = 1000,
        max_attempts: int = 3, time_limit_s: float = 1800.0, retention_s: float = 7 * 86400.0,
    ) -> None:
        from redis import Redis
        from rq import Queue
        from rq.serializers import JSONSerializer

        self.redis: Redis = Redis.from_url(redis_url, socket_connect_timeout=5,
                                           socket_timeout=30)
        self.queue = Queue(queue, connection=self.redis, serializer=JSONSerializer)
        self.queue_bound, self.max_attempts = queue_bound, max_attempts
        self.time_limit_s, self.retention_s = time_limit_s, retention_s
        self._maintained = 0.0

    def _maintain(self) -> None:
        """Every 15 s at most: let RQ requeue (while retries last) or fail the jobs of workers
        that died without a trace (their heartbeat in the started registry ran out, at most
        90 s after the last one), instead of waiting for a worker's 10-minute maintenance."""
        now = time.monotonic()
        if now - self._maintained < 15.0:
            return
        self._maintained = now
        with contextlib.suppress(Exception):  # best effort; the workers do it too
            self.queue.started_job_registry.cleanup()

    def _call(self, fn: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except _connection_errors() as exc:
            raise BackendUnavailable(f"Redis is unreachable: {exc}") from None

    def _fetch(self, job_id: str) -> RqJob:
        from rq.exceptions import NoSuchJobError
        from rq.job import Job as RqJob

        try:
            uuid.UUID(job_id)
            job: RqJob = self._call(RqJob.fetch, job_id, connection=self.redis,
                                    serializer=self.queue.serializer)
            return job
        except (NoSuchJobError, ValueError):
            raise JobNotFound(f"no job {job_id}") from None

    def _job(self, rq: RqJob) -> Job:
        meta = rq.meta or {}
        raw = rq.get_status(refresh=False)
        rq_status = str(getattr(raw, "value", raw))
        status: Status = _STATUS.get(rq_status, "queued")
        error = None
        artifacts: list[str] = []
        outcome: Any = None
        if status == "succeeded":
            value = rq.return_value()
            if isinstance(value, dict) and not value.get("ok", False):
                status, error = "failed", str(value.get("error"))
            elif isinstance(value, dict):
                artifacts = list(value.get("artifacts") or [])
                outcome = value.get("outcome")
        elif status == "failed":
            error = meta.get("memory_error") or _failure_text(rq.exc_info or "")
        most = int(meta.get("max_attempts", self.max_attempts))
        retried = 0 if rq.retries_left is None else max(0, most - 1 - rq.retries_left)
        args = rq.args or ("?", {})
        ended = rq.ended_at.timestamp() if rq.ended_at else None
        created = rq.created_at.timestamp() if rq.created_at else meta.get("created_at", 0.0)
        return Job(
            id=rq.id, kind=str(args[0]), status=status,
            progress=1.0 if status == "succeeded" else float(meta.get("progress", 0.0)),
            attempts=retried + (1 if status != "queued" and rq.started_at is not None else 0),
            max_attempts=most,
            inputs=dict(args[1]) if len(args) > 1 else {}, created_at=float(created),
            updated_at=float(meta.get("updated_at", created)),
            started_at=meta.get("started_at"), finished_at=ended if status != "queued" and
            status != "running" else None,
            expires_at=None if ended is None else ended + self.retention_s,
            error=error,
            cancel_requested=bool(self._call(self.redis.exists, _CANCEL.format(rq.id))),
            idempotency_key=meta.get("idempotency_key"), worker=rq.worker_name,
            artifacts=artifacts, outcome=outcome if isinstance(outcome, dict) else None,
        )

    @_guarded
    def submit(
        self, kind: str, inputs: dict[str, Any], *, idempotency_key: str | None = None,
        fingerprint: Any = None, time_limit_s: float | None = None, client: str | None = None,
    ) -> tuple[Job, bool]:
        """See :meth:`JobBackend.submit`; ``client`` is kept in the job's ``meta`` only: RQ's
        workers take the queue in order (no per-client share on this backend)."""
        from rq import Retry

        digest = body_hash(kind, inputs if fingerprint is None else fingerprint)
        job_id = str(uuid.uuid4())
        if idempotency_key is not None:
            key = _IDEM.format(idempotency_key)
            # The key outlives its job by little: the job's retention after its last attempt.
            ttl = int(self.retention_s + self.max_attempts * (time_limit_s or self.time_limit_s)
                      + 86400)
            while True:
                value = json.dumps({"id": job_id, "hash": digest, "at": time.time()})
                if self._call(self.redis.set, key, value, nx=True, ex=ttl):
                    break
                raw = self._call(self.redis.get, key)
                if raw is None:
                    continue
                held = json.loads(raw)
                if held["hash"] != digest:
                    raise IdempotencyConflict(idempotency_key, held["id"])
                try:
                    return self.get(held["id"]), False
                except JobNotFound:
                    if time.time() - float(held.get("at", 0)) < 10:
                        time.sleep(0.05)  # another request is creating that job right now
                        continue
                    # the job expired or was deleted: the key is free again
                    with self.redis.pipeline() as pipe:
                        try:
                            pipe.watch(key)  # type: ignore[no-untyped-call]
                            if pipe.get(key) == raw:
                                pipe.multi()
                                pipe.delete(key)
                                pipe.execute()
                        except Exception as exc:  # WatchError: someone else took it; retry
                            if isinstance(exc, _connection_errors()):
                                raise BackendUnavailable(f"Redis is unreachable: {exc}") from None
        if self._call(lambda: self.queue.count) >= self.queue_bound:
            if idempotency_key is not None:
                self._call(self.redis.delete, _IDEM.format(idempotency_key))
            raise QueueFull(self.queue_bound, retry_after=5)
        now = time.time()
        limit = time_limit_s or self.time_limit_s
        meta = {"progress": 0.0, "max_attempts": self.max_attempts,
                "created_at": now, "updated_at": now, "idempotency_key": idempotency_key,
                "client": client}
        self._call(self.redis.zadd, INDEX, {job_id: now})
        rq = self._call(
            self.queue.enqueue_call, "app.jobs.rq_backend.perform",
            args=[kind, inputs, {"retention_s": self.retention_s}], job_id=job_id,
            timeout=max(1, round(limit)), result_ttl=int(self.retention_s),
            failure_ttl=int(self.retention_s), meta=meta,
            retry=Retry(max=self.max_attempts - 1) if self.max_attempts > 1 else None,
        )
        return self._job(rq), True

    @_guarded
    def get(self, job_id: str) -> Job:
        self._maintain()
        return self._job(self._fetch(job_id))

    @_guarded
    def list(self, *, status: str | None = None, limit: int = 50,
             offset: int = 0) -> tuple[list[Job], int]:
        from rq.job import Job as RqJob

        self._maintain()
        ids = [i.decode() for i in self._call(self.redis.zrevrange, INDEX, 0, -1)]
        if status is None:
            page = ids[offset: offset + limit]
            found = self._call(RqJob.fetch_many, page, connection=self.redis,
                               serializer=self.queue.serializer)
            gone = [i for i, j in zip(page, found, strict=True) if j is None]
            if gone:
                self._call(self.redis.zrem, INDEX, *gone)
            jobs = [self._job(j) for j in found if j is not None]
            return jobs, len(ids) - len(gone)
        everything = self._call(RqJob.fetch_many, ids, connection=self.redis,
                                serializer=self.queue.serializer)
        matching = [job for job in (self._job(j) for j in everything if j is not None)
                    if job.status == status]
        return matching[offset: offset + limit], len(matching)

    @_guarded
    def cancel(self, job_id: str) -> Job:
        from rq.command import send_stop_job_command
        from rq.exceptions import InvalidJobOperation

        rq = self._fetch(job_id)
        job = self._job(rq)
        if job.status in ("succeeded", "failed"):
            raise JobStateError(job, f"job {job_id} has {job.status} already")
        if job.status == "cancelled":
            return job
        self._call(self.redis.set, _CANCEL.format(job_id), b"1", ex=int(self.retention_s))
        if job.status == "queued":
            with contextlib.suppress(InvalidJobOperation):
                self._call(rq.cancel)
        else:
            with contextlib.suppress(InvalidJobOperation):
                self._call(send_stop_job_command, self.redis, job_id,
                           serializer=self.queue.serializer)
        self.changed(job_id)
        return self.get(job_id)

    @_guarded
    def delete(self, job_id: str) -> None:
        rq = self._fetch(job_id)
        job = self._job(rq)
        if job.status == "running":
            raise JobStateError(job, f"job {job_id} is running: cancel it first")
        self._call(rq.delete)
        keys = [_ART.format(job_id, name) for name in job.artifacts] + [_CANCEL.format(job_id)]
        if job.idempotency_key:
            keys.append(_IDEM.format(job.idempotency_key))
        self._call(self.redis.delete, *keys)
        self._call(self.redis.zrem, INDEX, job_id)
        self.changed(job_id)

    @_guarded
    def result(self, job_id: str) -> Any:
        rq = self._fetch(job_id)
        job = self._job(rq)
        if job.status != "succeeded":
            raise JobStateError(job, no_result(job))
        value = rq.return_value()
        return value["result"] if isinstance(value, dict) else value

    @_guarded
    def artifact(self, job_id: str, name: str) -> bytes:
        self._fetch(job_id)
        data = self._call(self.redis.get, _ART.format(job_id, name))
        if data is None:
            raise JobNotFound(f"job {job_id} has no artifact {name!r}")
        return bytes(data)

    @_guarded
    def download(self, job_id: str, name: str | None = None) -> Download:
        """An artifact read from Redis in pieces (``GETRANGE``); the result is RQ's return
        value (pickled as a whole by RQ), so it is read whole, as JSON."""
        if name is None:
            return BytesDownload(self.result_text(job_id).encode())
        self._fetch(job_id)
        key = _ART.format(job_id, name)
        size = int(self._call(self.redis.strlen, key))
        if size == 0 and not self._call(self.redis.exists, key):
            raise JobNotFound(f"job {job_id} has no artifact {name!r}")
        return _RedisDownload(self, key, size)

    def check(self) -> None:
        """Readiness: Redis answers and takes a write."""
        import redis

        errors: tuple[type[BaseException], ...] = (*_connection_errors(),
                                                    redis.exceptions.ResponseError)
        try:
            self.redis.set("mitl:ready", str(time.time()), ex=60)
        except errors as exc:
            raise BackendUnavailable(f"Redis is unreachable or refuses writes: {exc}") from None

    @_guarded
    def waiting(self) -> int:
        """Jobs queued now."""
        return int(self._call(lambda: self.queue.count))

    def close(self) -> None:
        self.redis.close()


def _failure_text(exc_info: str) -> str:
    """The reason of an RQ failure: ``"timeout"``, or the last line of the traceback."""
    if "JobTimeoutException" in exc_info:
        return "timeout"
    lines = [line for line in exc_info.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "the job failed"


def perform(kind: str, inputs: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """The work horse's side: run the job, report progress in ``meta``, store artifacts."""
    from rq import get_current_job
    from rq.timeouts import JobTimeoutException

    from app.core.config import get_settings
    from app.jobs.memory import RssWatch, memory_reason
    from app.jobs.runners import failure_reason, run_job

    cap_mb = get_settings().job_memory_mb  # the work horse is this job's own process
    rq = get_current_job()
    assert rq is not None
    conn = rq.connection
    now = time.time()
    rq.meta.update(progress=0.0, started_at=now, updated_at=now)
    rq.save_meta()  # type: ignore[no-untyped-call]
    last = [0.0]

    def progress(fraction: float) -> None:
        t = time.monotonic()
        if t - last[0] >= 0.1 or fraction >= 1.0:
            last[0] = t
            rq.meta.update(progress=min(1.0, max(0.0, float(fraction))), updated_at=time.time())
            rq.save_meta()  # type: ignore[no-untyped-call]

    def over_cap(reason: str) -> None:
        # the watch's last resort: the horse ends with EXIT_MEMORY, and the worker
        # (MemoryAwareWorker) fails the job with this reason instead of retrying it
        rq.meta.update(memory_error=reason, updated_at=time.time())
        rq.save_meta()  # type: ignore[no-untyped-call]

    watch = RssWatch(cap_mb, over_cap)
    try:
        with watch:
            result, artifacts = run_job(kind, inputs, progress)
        if watch.tripped is not None:
            raise MemoryError
    except JobTimeoutException:
        return {"ok": False, "error": "timeout"}
    except MemoryError:
        return {"ok": False, "error": watch.tripped or memory_reason(cap_mb)}
    except Exception as exc:
        return {"ok": False, "error": watch.tripped or failure_reason(exc)}
    ttl = int(options.get("retention_s", 7 * 86400))
    for name, data in artifacts.items():
        conn.set(_ART.format(rq.id, name), data, ex=ttl)
    rq.meta.update(progress=1.0, updated_at=time.time())
    rq.save_meta()  # type: ignore[no-untyped-call]
    outcome = result.get("outcome") if isinstance(result, dict) else None
    return {"ok": True, "result": result, "artifacts": sorted(artifacts), "outcome": outcome}
