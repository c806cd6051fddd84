"""The planning pool: plans run in worker processes, off the event loop, a bounded number at once.

A request that finds every slot busy waits up to ``wait_s`` seconds for one
(at most ``queue`` requests wait); then, or when too many already wait, the
caller gets :class:`PoolBusy` (the route answers 503 with ``Retry-After``).
Each plan's time budget is enforced inside the search; the pool adds a
backstop: a plan that overruns it by a margin gets its worker processes
replaced and a ``budget-exceeded`` answer.

The workers are started with the ``spawn`` context (:func:`new_executor`): they inherit
neither the listening socket nor uvicorn's signal handlers, answer SIGTERM, and die with
the server (:func:`app.core.children.die_with_parent`), even after a ``kill -9``.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from app.core.children import die_with_parent
from planner.errors import BudgetExceededError

__all__ = ["PlanningPool", "PoolBusy"]


class PoolBusy(Exception):
    """Every planning slot is taken; retry after ``retry_after`` seconds."""

    def __init__(self, retry_after: int) -> None:
        super().__init__(f"every planning slot is busy; retry after {retry_after} s")
        self.retry_after = retry_after


def new_executor(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers are spawned (not forked) and die with this process."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=die_with_parent, initargs=(os.getpid(),))


class PlanningPool:
    """A process pool with ``slots`` concurrent calls and a backstop timeout."""

    def __init__(
        self, slots: int, backstop_s: float, wait_s: float = 5.0, queue: int = 32
    ) -> None:
        self.slots = slots
        self.queue = queue
        self.backstop_s = backstop_s
        self.wait_s = wait_s
        self._lock = threading.Lock()
        self._busy = 0
        self._waiting = 0
        self._free: asyncio.Semaphore | None = None
        self._executor: ProcessPoolExecutor | None = None

    def _pool(self) -> ProcessPoolExecutor:
        with self._lock:
            if self._executor is None:
                self._executor = new_executor(self.slots)
            return self._executor

    def _reset(self, broken: ProcessPoolExecutor | None = None) -> None:
        """Replace the workers (only if ``broken`` is still the current executor)."""
        with self._lock:
            if broken is not None and self._executor is not broken:
                return
            executor, self._executor = self._executor, None
        if executor is not None:
            for proc in list(getattr(executor, "_processes", {}).values()):
                proc.kill()
            executor.shutdown(wait=False, cancel_futures=True)

    @property
    def busy(self) -> int:
        """Calls in flight."""
        return self._busy

    async def _acquire(self) -> None:
        if self._free is None:
            self._free = asyncio.Semaphore(self.slots)
        if self._free.locked() and (self.wait_s <= 0 or self._waiting >= self.queue):
            raise PoolBusy(retry_after=max(1, round(self.wait_s)))
        self._waiting += 1
        try:
            await asyncio.wait_for(self._free.acquire(), self.wait_s if self.wait_s > 0 else None)
        except TimeoutError:
            raise PoolBusy(retry_after=max(1, round(self.wait_s))) from None
        finally:
            self._waiting -= 1

    async def run(self, fn: Callable[..., Any], *args: Any) -> Any:
        """Run ``fn(*args)`` in a worker process; raise :class:`PoolBusy` when full.

        The slot is given back when the worker is done with the call, not when the caller
        stops waiting (a client that disconnects does not free a slot still computing).
        """
        await self._acquire()
        free = self._free
        assert free is not None
        loop = asyncio.get_running_loop()
        with self._lock:
            self._busy += 1
        executor = self._pool()

        def release(_: object = None) -> None:
            with self._lock:
                self._busy -= 1
            loop.call_soon_threadsafe(free.release)

        try:
            future: Future[Any] = executor.submit(fn, *args)
        except BrokenProcessPool:
            release()
            self._reset(executor)
            raise PoolBusy(retry_after=1) from None
        future.add_done_callback(release)
        try:
            return await asyncio.wait_for(asyncio.shield(asyncio.wrap_future(future)),
                                          self.backstop_s)
        except TimeoutError:
            self._reset(executor)
            raise BudgetExceededError(
                f"planning overran its time budget (backstop {self.backstop_s:g} s)",
                budget="max_seconds", limit=self.backstop_s,
            ) from None
        except BrokenProcessPool:
            # Another call's overrun restarted the workers: this one may be retried.
            self._reset(executor)
            raise PoolBusy(retry_after=1) from None

    def close(self) -> None:
        """Stop the worker processes."""
        self._reset()
