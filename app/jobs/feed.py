"""Job change notification for event streams: one poll for all the streams of a process.

An event stream used to read (and decode) its whole job four times a second; a thousand
streams made the server do nothing else. Now each process has one :class:`ChangeFeed` per
backend: the streams wait on it, and a single task asks the backend for a cheap *version*
of every watched job (:meth:`~app.jobs.base.JobBackend.versions`: one indexed query on the
embedded store) every ``interval_s`` seconds, and wakes only the streams whose job changed.
A changed job is read once for all its streams (:meth:`ChangeFeed.read`).
Changes made by this process (a cancel, a delete) wake the feed at once
(:meth:`~app.jobs.base.JobBackend.changed`); changes by worker processes or other servers
are seen at the next poll.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from typing import Any, Protocol

__all__ = ["ChangeFeed", "Watched", "feed_of"]

GONE = ("gone",)


class Watched(Protocol):
    """What a feed needs of a backend (every :class:`~app.jobs.base.JobBackend` has it)."""

    def get(self, job_id: str) -> Any:
        """The job; raises when there is none."""

    def versions(self, job_ids: list[str]) -> dict[str, Any]:
        """A token per job that changes when the job does."""

    def add_listener(self, listener: Callable[[str], None]) -> None:
        """Call ``listener(job_id)`` when this process changes a job."""


class ChangeFeed:
    """Wait for a job's version to change; one poller task for every waiting stream."""

    def __init__(self, backend: Watched, interval_s: float = 0.25) -> None:
        self.backend, self.interval_s = backend, interval_s
        self._loop = asyncio.get_running_loop()
        self._versions: dict[str, Any] = {}
        self._waiters: dict[str, set[asyncio.Event]] = {}
        self._jobs: dict[str, tuple[Any, Any]] = {}  # job id -> (version, Job) last read
        self._reading: dict[str, asyncio.Future[Any]] = {}
        self._poke = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        backend.add_listener(self.poke)

    def poke(self, job_id: str | None = None) -> None:
        """Poll now (thread-safe): a job changed in this process."""
        with contextlib.suppress(RuntimeError):  # the loop is closed: nobody waits
            self._loop.call_soon_threadsafe(self._poke.set)

    async def read(self, job_id: str) -> Any:
        """The job, read once per version for all the streams that follow it (concurrent
        reads of one job share one query)."""
        version = self._versions.get(job_id)
        cached = self._jobs.get(job_id)
        if version is not None and cached is not None and cached[0] == version:
            return cached[1]
        pending = self._reading.get(job_id)
        if pending is None:
            pending = asyncio.ensure_future(asyncio.to_thread(self.backend.get, job_id))
            self._reading[job_id] = pending

            def done(future: asyncio.Future[Any], version: Any = version) -> None:
                self._reading.pop(job_id, None)
                if not future.cancelled() and future.exception() is None and version is not None:
                    self._jobs[job_id] = (version, future.result())

            pending.add_done_callback(done)
        return await asyncio.shield(pending)

    async def wait_change(self, job_id: str, seen: Any, timeout_s: float = 15.0) -> Any:
        """The job's version once it differs from ``seen`` (or after ``timeout_s``)."""
        if job_id in self._versions and self._versions[job_id] != seen:
            return self._versions[job_id]
        event = asyncio.Event()
        self._waiters.setdefault(job_id, set()).add(event)
        if self._task is None or self._task.done():
            self._task = asyncio.create_task(self._poll(), name="job-change-feed")
        try:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(event.wait(), timeout_s)
        finally:
            waiting = self._waiters.get(job_id)
            if waiting is not None:
                waiting.discard(event)
                if not waiting:
                    del self._waiters[job_id]
        return self._versions.get(job_id, seen)

    async def _poll(self) -> None:
        while self._waiters:
            ids = list(self._waiters)
            try:
                versions = await asyncio.to_thread(self.backend.versions, ids)
            except Exception:  # the store is unavailable: the streams re-read and see it
                versions = dict.fromkeys(ids, GONE)
            for job_id in ids:
                version = versions.get(job_id, GONE)
                if self._versions.get(job_id, None) != version:
                    self._versions[job_id] = version
                    for event in self._waiters.get(job_id, ()):
                        event.set()
            if len(self._versions) > 2 * len(ids) + 64:  # forget jobs nobody follows now
                self._versions = {k: v for k, v in self._versions.items() if k in self._waiters}
                self._jobs = {k: v for k, v in self._jobs.items() if k in self._waiters}
            self._poke.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._poke.wait(), self.interval_s)


_FEEDS: dict[tuple[int, int], ChangeFeed] = {}


def feed_of(backend: Watched, interval_s: float = 0.25) -> ChangeFeed:
    """The feed of ``backend`` in the running event loop (made on first use)."""
    key = (id(backend), id(asyncio.get_running_loop()))
    feed = _FEEDS.get(key)
    if feed is None or feed.backend is not backend:
        feed = _FEEDS[key] = ChangeFeed(backend, interval_s)
    return feed
