"""The simulation job system: one interface (:class:`~app.jobs.base.JobBackend`), two backends.

* ``embedded`` (default): :mod:`app.jobs.embedded`, a SQLite job table in ``data_dir`` and
  worker processes started by the server (``job_workers``) and by ``python -m app worker``.
* ``rq``: :mod:`app.jobs.rq_backend`, RQ on Redis; workers are ``python -m app worker`` on
  any machine that reaches ``redis_url`` (:mod:`app.jobs.rq_workers`).

Runners (what a job of each ``kind`` does) are in :mod:`app.jobs.runners`.
"""

from __future__ import annotations

import logging
import signal
import threading
from typing import Any

from app.jobs.base import (
    BackendUnavailable,
    IdempotencyConflict,
    Job,
    JobBackend,
    JobError,
    JobNotFound,
    JobStateError,
    QueueFull,
)

__all__ = [
    "BackendUnavailable",
    "IdempotencyConflict",
    "Job",
    "JobBackend",
    "JobError",
    "JobNotFound",
    "JobStateError",
    "QueueFull",
    "open_backend",
    "run_workers",
    "start_jobs",
]


def open_backend(settings: Any) -> JobBackend:
    """The backend the settings choose (its workers not started)."""
    if settings.queue_backend == "rq":
        from app.jobs.rq_backend import RqJobs

        return RqJobs(
            settings.redis_url, queue=settings.rq_queue, queue_bound=settings.queue_bound,
            max_attempts=settings.job_max_attempts, time_limit_s=settings.job_time_limit_s,
            retention_s=settings.retention_s,
        )
    from app.jobs.embedded import SqliteJobs

    return SqliteJobs(
        settings.data_dir / "jobs.sqlite", queue_bound=settings.queue_bound,
        max_attempts=settings.job_max_attempts, time_limit_s=settings.job_time_limit_s,
        retention_s=settings.retention_s, lease_s=settings.job_lease_s,
        min_free_bytes=settings.store_min_free_bytes,
    )


def start_jobs(settings: Any) -> JobBackend:
    """The backend, with the server's own worker pool started (embedded: ``job_workers``
    processes; RQ: none, its workers are ``python -m app worker``)."""
    backend = open_backend(settings)
    if settings.queue_backend == "embedded" and settings.job_workers > 0:
        from app.jobs.embedded import SqliteJobs

        assert isinstance(backend, SqliteJobs)
        backend.per_client = settings.job_per_client or max(1, settings.job_workers - 1)
        backend.start_pool(settings.job_workers, preload=settings.job_preload,
                           memory_mb=settings.job_memory_mb)
    return backend


def run_workers(settings: Any, n: int) -> None:
    """The ``worker`` command: run ``n`` workers for the configured backend until SIGTERM or
    Ctrl-C."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    if settings.queue_backend == "rq":
        from app.jobs.rq_workers import run_workers as rq_workers

        rq_workers(settings.redis_url, settings.rq_queue, n, preload=settings.job_preload)
        return
    from app.jobs.embedded import SqliteJobs
    from app.jobs.workers import Supervisor

    store = open_backend(settings)
    assert isinstance(store, SqliteJobs)
    store.per_client = settings.job_per_client or max(1, n - 1)
    supervisor = Supervisor(store, n, preload=settings.job_preload,
                            memory_mb=settings.job_memory_mb)
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    supervisor.start()
    logging.getLogger("app.jobs").info("%d worker(s) on %s", n, store.path)
    try:
        while not stop.wait(1.0):
            pass
    finally:
        supervisor.stop()
