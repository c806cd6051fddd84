"""The distributed backend's workers: ``python -m app worker`` with ``MITL_QUEUE_BACKEND=rq``.

:func:`run_workers` runs one RQ worker, or several under :func:`stoppable_pool` (RQ's
worker pool, made to stop on SIGTERM whatever Redis did); each worker forks a work horse per
job, which runs :func:`app.jobs.rq_backend.perform`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from redis import Redis

__all__ = ["STOP_GRACE_S", "run_workers", "stoppable_pool"]

STOP_GRACE_S = 10.0  # how long a worker of the pool may take to stop after SIGTERM


def _child_of(parent: int, target: Any) -> Any:
    """``target`` run in a pool worker that dies with the pool and takes SIGINT/SIGTERM."""

    def run(*args: Any, **kwargs: Any) -> Any:
        import signal

        from app.core.children import set_parent_death_signal, watch_parent

        # Not the pool's handlers (a forked child inherits them): the RQ worker installs its
        # own; until then SIGINT (the pool's stop) and SIGTERM end it.
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        set_parent_death_signal(signal.SIGKILL)
        if os.getppid() != parent:
            os._exit(3)
        watch_parent(parent)
        return target(*args, **kwargs)

    return run


def stoppable_pool(queue: str, conn: Redis, n: int) -> Any:
    """RQ's :class:`~rq.worker_pool.WorkerPool`, made to stop on SIGTERM whatever Redis did.

    RQ's pool respawns dead workers in a loop without looking at a stop request (while Redis
    is down its workers die at once, so the loop is busy), and signals only the workers it
    had when the request came: a worker started just after it ran forever, and the pool
    waited for it forever. Here no worker starts once a stop is requested, every worker is
    signalled once (a second SIGTERM signals them again: RQ's cold shutdown), one that has not
    stopped ``STOP_GRACE_S`` after the request is killed (its work horse goes on), workers that
    keep dying are respawned after a growing delay (up to 30 s), and each worker dies with
    the pool.
    """
    from rq.serializers import JSONSerializer
    from rq.worker_pool import WorkerPool

    from app.jobs.store_health import Backoff

    class Pool(WorkerPool):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self._signalled: set[int] = set()
            self._respawn = Backoff(first_s=1.0, cap_s=30.0)
            self._next_spawn = 0.0
            self._last_death = 0.0
            self._stop_at = 0.0

        def get_worker_process(self, *args: Any, **kwargs: Any) -> Any:
            proc = super().get_worker_process(*args, **kwargs)
            proc._target = _child_of(os.getpid(), proc._target)  # type: ignore[attr-defined]
            return proc

        def request_stop(self, signum: Any = None, frame: Any = None) -> None:
            if self.status == self.Status.STOPPED:
                self._signalled.clear()  # a second request: RQ's cold shutdown
            self.status = self.Status.STOPPED
            self._stop_at = self._stop_at or time.monotonic()
            self.log.info("Received SIGINT/SIGTERM, shutting down...")
            self.stop_workers()

        def stop_workers(self) -> None:
            for data in list(self.worker_dict.values()):
                if data.pid not in self._signalled:
                    self._signalled.add(data.pid)
                    self.stop_worker(data)

        def handle_dead_worker(self, worker_data: Any) -> None:
            self._last_death = time.monotonic()
            super().handle_dead_worker(worker_data)

        def check_workers(self, respawn: bool = True) -> None:
            self.reap_workers()  # type: ignore[no-untyped-call]
            if not respawn or self.status == self.Status.STOPPED:
                return
            now = time.monotonic()
            missing = self.num_workers - len(self.worker_dict)
            if missing <= 0:
                if now - self._last_death > 60.0:
                    self._respawn.reset()
                return
            if now < self._next_spawn:
                return
            for _ in range(missing):
                if self.status == self.Status.STOPPED:
                    return
                self.start_worker(burst=self._burst, _sleep=self._sleep)
            self._next_spawn = now + self._respawn.next()

        def all_workers_have_stopped(self) -> bool:
            self.stop_workers()  # one started while the stop was being requested
            if time.monotonic() - self._stop_at > STOP_GRACE_S:
                # An RQ worker can hang in its teardown after a Redis restart; its work horse
                # (if any) is a process of its own and finishes the job without it.
                for data in list(self.worker_dict.values()):
                    if data.process.is_alive():
                        self.log.warning("worker %s did not stop within %g s: killed",
                                         data.pid, STOP_GRACE_S)
                        with contextlib.suppress(OSError):
                            os.kill(data.pid, 9)
            return bool(super().all_workers_have_stopped())

    return Pool([queue], connection=conn, num_workers=n, serializer=JSONSerializer,
                worker_class=memory_aware_worker())


def memory_aware_worker() -> Any:
    """RQ's :class:`~rq.Worker`, except that a work horse ended by its memory watch
    (exit status :data:`app.jobs.memory.EXIT_MEMORY`, the reason in the job's meta) fails its
    job without a retry: the same inputs would grow past the cap again."""
    from rq import Worker

    from app.jobs.memory import EXIT_MEMORY

    class MemoryAwareWorker(Worker):
        def handle_work_horse_killed(self, job: Any, retpid: Any, ret_val: Any,
                                     rusage: Any) -> None:
            if ret_val is not None and os.WIFEXITED(ret_val) and (
                    os.WEXITSTATUS(ret_val) == EXIT_MEMORY):
                job.retries_left = 0  # this copy decides the retry (handle_job_failure)
            super().handle_work_horse_killed(job, retpid, ret_val, rusage)  # type: ignore[no-untyped-call]

    return MemoryAwareWorker


def run_workers(redis_url: str, queue: str, n: int, *, preload: bool = True) -> None:
    """Run ``n`` RQ workers on ``queue`` until SIGTERM or Ctrl-C (the ``worker`` command).

    With ``preload`` the simulation stack is imported first, so the work horses RQ forks
    for each job inherit it instead of importing it again. Several workers run under
    :func:`stoppable_pool`.
    """
    from redis import Redis
    from rq.serializers import JSONSerializer

    from app.jobs.runners import log_report
    from app.jobs.runners import preload as preload_runners

    if preload:
        preload_runners(log_report(logging.getLogger("app.jobs"), "RQ worker"))

    conn = Redis.from_url(redis_url)
    if n <= 1:
        memory_aware_worker()([queue], connection=conn, serializer=JSONSerializer).work()
    else:
        stoppable_pool(queue, conn, n).start()
