"""A work-conserving fair queue for a fixed number of slots (the planning pool's processes).

* A free slot is taken at once, whoever asks: a lone client may use every slot.
* When every slot is taken, a request waits in its client's own queue (first come, first
  served within a client), up to ``wait_s`` seconds, and at most ``queue`` requests wait in
  all; then, or when the queue is full, :class:`PoolBusy` (the route
  answers 503 ``busy`` with ``Retry-After``).
* A slot that frees goes to the waiting client that holds fewest slots; among equals, to
  the one served least recently (round-robin across clients). So shares bind only while
  others wait: a client that holds both slots gets neither back while another waits.

Clients are keys from :func:`app.core.clients.client_key` (the API key, or the transport
peer; never a header a client can choose). Nothing is ever taken back from a running call:
a call keeps its slot until it ends (its budget bounds that).
"""

from __future__ import annotations

import asyncio
import contextlib
from collections import OrderedDict, deque

__all__ = ["FairQueue", "PoolBusy"]


class PoolBusy(Exception):
    """Every planning slot is taken; retry after ``retry_after`` seconds."""

    def __init__(self, retry_after: int) -> None:
        super().__init__(f"every planning slot is busy; retry after {retry_after} s")
        self.retry_after = retry_after


class FairQueue:
    """``slots`` slots shared by clients, one event loop (see the module's docstring)."""

    def __init__(self, slots: int, wait_s: float, queue: int) -> None:
        self.slots, self.wait_s, self.queue = slots, wait_s, queue
        self.busy = 0
        self._held: dict[str, int] = {}
        self._waiters: OrderedDict[str, deque[asyncio.Future[None]]] = OrderedDict()
        """The waiting requests per client, the clients in round-robin order."""

    def held(self, client: str) -> int:
        """The slots ``client`` holds now."""
        return self._held.get(client, 0)

    @property
    def waiting(self) -> int:
        """Requests waiting for a slot."""
        return sum(len(q) for q in self._waiters.values())

    def _take(self, client: str) -> None:
        self.busy += 1
        self._held[client] = self.held(client) + 1

    def _busy(self) -> PoolBusy:
        return PoolBusy(retry_after=max(1, round(self.wait_s)))

    async def acquire(self, client: str) -> None:
        """Take a slot for ``client``; :class:`PoolBusy` when none comes in time."""
        if self.busy < self.slots and not self._waiters:
            self._take(client)
            return
        if self.wait_s <= 0 or self.waiting >= self.queue:
            raise self._busy()
        granted: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        self._waiters.setdefault(client, deque()).append(granted)
        try:
            await asyncio.wait_for(asyncio.shield(granted), self.wait_s)
        except BaseException as exc:
            if granted.done() and not granted.cancelled():
                self.release(client)  # granted just as the wait ended: give it on
            else:
                granted.cancel()
                self._forget(client, granted)
            if isinstance(exc, TimeoutError):
                raise self._busy() from None
            raise

    def _forget(self, client: str, granted: asyncio.Future[None]) -> None:
        waiting = self._waiters.get(client)
        if waiting is None:
            return
        with contextlib.suppress(ValueError):
            waiting.remove(granted)
        if not waiting:
            del self._waiters[client]

    def release(self, client: str) -> None:
        """Give back a slot of ``client``; the next waiter (see above) gets it."""
        self.busy -= 1
        left = self.held(client) - 1
        if left > 0:
            self._held[client] = left
        else:
            self._held.pop(client, None)
        self._grant()

    def _grant(self) -> None:
        while self.busy < self.slots and self._waiters:
            # fewest slots held first; among equals the first in round-robin order
            chosen = min(self._waiters, key=self.held)
            waiting = self._waiters.pop(chosen)
            granted = waiting.popleft()
            if waiting:
                self._waiters[chosen] = waiting  # to the end of the round
            if granted.done():  # cancelled while it waited
                continue
            self._take(chosen)
            granted.set_result(None)
