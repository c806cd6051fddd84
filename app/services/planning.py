"""The planning pool: plans and previews run in worker processes, off the event loop, a bounded
number at once.

A request that finds every slot busy waits up to ``wait_s`` seconds for one
(at most ``queue`` requests wait); then, or when too many already wait, the
caller gets :class:`PoolBusy` (the route answers 503 with ``Retry-After``).

Each slot is a worker process of its own, so one call can be stopped without touching the
others: its process is killed (and a new one started for the next call) when

* it overruns the backstop (its time budget, enforced inside the search, plus a margin):
  the caller gets ``budget-exceeded``;
* the client goes away (``gone`` says so; it is polled a few times a second): the caller
  gets :class:`ClientGone`, and nothing keeps computing for nobody.

The workers are started with the ``spawn`` context (:func:`new_executor`): they inherit
neither the listening socket nor uvicorn's signal handlers, answer SIGTERM, and die with
the server (:func:`app.core.children.die_with_parent`), even after a ``kill -9``.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import threading
import time
from collections.abc import Awaitable, Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from app.core.children import die_with_parent
from planner.errors import BudgetExceededError

__all__ = ["ClientGone", "PlanningPool", "PoolBusy", "new_executor"]

POLL_S = 0.25
"""How often a call in flight checks whether its client is still there."""


class PoolBusy(Exception):
    """Every planning slot is taken; retry after ``retry_after`` seconds."""

    def __init__(self, retry_after: int) -> None:
        super().__init__(f"every planning slot is busy; retry after {retry_after} s")
        self.retry_after = retry_after


class ClientGone(Exception):
    """The client left while its call was computing; the call was stopped."""


def new_executor(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers are spawned (not forked) and die with this process."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=die_with_parent, initargs=(os.getpid(),))


class PlanningPool:
    """``slots`` worker processes, one call each at a time, with a backstop timeout."""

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
        self._idle = list(range(slots))
        self._executors: list[ProcessPoolExecutor | None] = [None] * slots

    def _executor(self, slot: int) -> ProcessPoolExecutor:
        with self._lock:
            executor = self._executors[slot]
            if executor is None:
                executor = self._executors[slot] = new_executor(1)
            return executor

    def _kill(self, slot: int, executor: ProcessPoolExecutor) -> None:
        """Stop the process of ``slot`` (only if ``executor`` is still the one it runs)."""
        with self._lock:
            if self._executors[slot] is not executor:
                return
            self._executors[slot] = None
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

    async def run(
        self,
        fn: Callable[..., Any],
        *args: Any,
        gone: Callable[[], Awaitable[bool]] | None = None,
        backstop_s: float | None = None,
    ) -> Any:
        """Run ``fn(*args)`` in a worker process; raise :class:`PoolBusy` when full.

        The slot is given back when the worker is done with the call, or when its process
        was killed (overrun of ``backstop_s``, default the pool's; or ``gone()`` true).
        """
        await self._acquire()
        free = self._free
        assert free is not None
        loop = asyncio.get_running_loop()
        with self._lock:
            self._busy += 1
            slot = self._idle.pop()
        released = False

        def release(_: object = None) -> None:
            nonlocal released
            with self._lock:
                if released:
                    return
                released = True
                self._busy -= 1
                self._idle.append(slot)
            loop.call_soon_threadsafe(free.release)

        executor = self._executor(slot)
        try:
            future: Future[Any] = executor.submit(fn, *args)
        except BrokenProcessPool:
            self._kill(slot, executor)
            release()
            raise PoolBusy(retry_after=1) from None
        future.add_done_callback(release)
        waiting = asyncio.wrap_future(future)
        limit = self.backstop_s if backstop_s is None else backstop_s
        deadline = time.monotonic() + limit
        try:
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    self._kill(slot, executor)
                    release()
                    raise BudgetExceededError(
                        f"the computation overran its time budget (backstop {limit:g} s)",
                        budget="max_seconds", limit=limit,
                    )
                done, _ = await asyncio.wait({waiting}, timeout=min(POLL_S, left))
                if done:
                    return waiting.result()
                if gone is not None and await gone():
                    self._kill(slot, executor)
                    release()
                    raise ClientGone("the client left; its computation was stopped")
        except BrokenProcessPool:
            # The worker died under this call (killed from outside, out of memory).
            self._kill(slot, executor)
            release()
            raise PoolBusy(retry_after=1) from None
        except asyncio.CancelledError:
            # The request's task was cancelled (the server is stopping, or the client left).
            self._kill(slot, executor)
            release()
            raise

    def close(self) -> None:
        """Stop the worker processes."""
        for slot, executor in enumerate(list(self._executors)):
            if executor is not None:
                self._kill(slot, executor)
