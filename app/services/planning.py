"""The planning pool: plans and previews run in worker processes, off the event loop, a bounded
number at once.

A request that finds every slot busy waits up to ``wait_s`` seconds for one
(at most ``queue`` requests wait); then, or when too many already wait, the
caller gets :class:`PoolBusy` (the route answers 503 with ``Retry-After``). The slots are
shared by a work-conserving fair queue (:class:`app.services.fairness.FairQueue`): a lone
client may use every one, and a freed slot goes to the waiting client that holds fewest.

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
import contextlib
import multiprocessing
import os
import threading
import time
from collections.abc import Awaitable, Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from app.core.children import die_with_parent
from app.services.fairness import FairQueue, PoolBusy
from planner.errors import BudgetExceededError

__all__ = ["ClientGone", "PlanningPool", "PoolBusy", "new_executor"]

POLL_S = 0.25
"""How often a call in flight checks whether its client is still there."""


class ClientGone(Exception):
    """The client left while its call was computing; the call was stopped."""


NICE = 5
"""How much lower the planning workers' CPU priority is than the server's: on a machine whose
cores they keep busy (plans, verdicts, parses at their budgets), the event loop still gets
the CPU first, and /healthz answers. On an idle core it costs nothing."""


def _start_worker(parent: int) -> None:
    """A planning worker's initializer: die with ``parent``, yield the CPU to it."""
    die_with_parent(parent)
    with contextlib.suppress(OSError):
        os.nice(NICE)


def new_executor(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers are spawned (not forked), die with this process and run
    at a lower priority (:data:`NICE`)."""
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start_worker, initargs=(os.getpid(),))


WARM_UP_PLAN: dict[str, Any] = {
    "workspace": {"cells": [3, 1], "l_hat": "1.5", "l0": "0.5", "labels": {"3": ["goal"]}},
    "transitions": {"duration": "1", "durations": [], "stay": None},
    "initial": {"region": 1, "position": None},
    "formula": "G !obs & F[0,10] (goal & F[0,5] !goal)",
    "options": {"objective": "auto", "alpha": "1", "max_states": None, "max_seconds": None,
                "diagnose": True},
}
"""The tiny task a planning worker plans when it starts (a PlanRequest body, defaults filled)."""

_WARM_UP_LIMITS = {"max_formula_length": 1_000, "max_formula_depth": 50, "max_grid_cells": 10,
                   "plan_max_states": 10_000, "plan_time_budget_s": 10.0}


def warm_up() -> str:
    """The first call of every planning worker: import the planner, parse a formula (with
    the parse answer's models) and plan a tiny task, so that no request pays those one-time
    costs. Returns the plan's status."""
    from app.services.convert import run_plan
    from app.services.formula_answer import parse_answer

    parse_answer(WARM_UP_PLAN["formula"], {**_WARM_UP_LIMITS, "max_parse_answer_bytes": 1 << 20})
    status: str = run_plan(WARM_UP_PLAN, _WARM_UP_LIMITS)["status"]
    return status


class PlanningPool:
    """``slots`` worker processes, one call each at a time, with a backstop timeout.

    With ``warm`` (the server's setting ``planning_warm_up``), :meth:`start` starts every
    worker at once and has it run :func:`warm_up` first; :attr:`ready` says when all have
    (``/readyz`` answers 503 until then). A worker killed later (overrun, client gone) is
    replaced at once by a new one that warms up before it takes a call.
    """

    def __init__(
        self, slots: int, backstop_s: float, wait_s: float = 5.0, queue: int = 32,
        warm: bool = False,
    ) -> None:
        self.slots = slots
        self.queue = queue
        self.backstop_s = backstop_s
        self.wait_s = wait_s
        self.warm = warm
        self._lock = threading.Lock()
        self._busy = 0
        self.fair = FairQueue(slots, wait_s, queue)
        self._idle = list(range(slots))
        self._executors: list[ProcessPoolExecutor | None] = [None] * slots
        self._warming: list[Future[Any]] = []
        self._ready = not warm
        self._closed = False

    def start(self) -> None:
        """Start (and warm) every worker now, rather than at its first call."""
        if self.warm:
            with self._lock:
                self._warming = []
            for slot in range(self.slots):
                self._executor(slot)

    @property
    def ready(self) -> bool:
        """Whether every worker started by :meth:`start` has warmed up (once true, stays)."""
        if not self._ready:
            with self._lock:
                warming = list(self._warming)
            self._ready = len(warming) == self.slots and all(f.done() for f in warming)
        return self._ready

    def _executor(self, slot: int) -> ProcessPoolExecutor:
        with self._lock:
            executor = self._executors[slot]
            if executor is None:
                executor = self._executors[slot] = new_executor(1)
                if self.warm:
                    # Queued first: a call on this slot runs after it, on a warm process.
                    self._warming.append(executor.submit(warm_up))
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
        if self.warm and not self._closed:
            self._executor(slot)  # its successor warms up while the slot is idle

    @property
    def busy(self) -> int:
        """Calls in flight."""
        return self._busy

    async def run(
        self,
        fn: Callable[..., Any],
        *args: Any,
        gone: Callable[[], Awaitable[bool]] | None = None,
        backstop_s: float | None = None,
        client: str = "",
    ) -> Any:
        """Run ``fn(*args)`` in a worker process for ``client`` (its fairness key); raise
        :class:`PoolBusy` when no slot comes in time.

        The slot is given back when the worker is done with the call, or when its process
        was killed (overrun of ``backstop_s``, default the pool's; or ``gone()`` true).
        """
        await self.fair.acquire(client)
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
            loop.call_soon_threadsafe(self.fair.release, client)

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
        self._closed = True
        for slot, executor in enumerate(list(self._executors)):
            if executor is not None:
                self._kill(slot, executor)
