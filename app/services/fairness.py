"""Per-client planning slots: one client address computes at most ``per_client`` calls of the
planning pool at once, so requests that cannot finish (they run to their budget and answer
422) cannot take every slot from everyone else.

A client's call beyond its share waits for one of its own to end (up to ``wait_s``, like a
busy pool), then raises :class:`app.services.planning.PoolBusy`: the route answers 503
``busy`` with ``Retry-After``.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from app.services.planning import PoolBusy

__all__ = ["ClientBusy", "ClientSlots"]


class ClientBusy(PoolBusy):
    """The client already computes its share of the planning slots."""

    def __init__(self, share: int, retry_after: int) -> None:
        super().__init__(retry_after)
        self.args = (f"this client computes {share} plan(s) already, its share of the "
                     f"planning slots (planning_per_client); retry after {retry_after} s",)


class ClientSlots:
    """At most ``per_client`` calls at once per client address (one event loop)."""

    def __init__(self, per_client: int, wait_s: float) -> None:
        self.per_client, self.wait_s = per_client, wait_s
        self._held: dict[str, int] = {}
        self._freed: asyncio.Condition | None = None

    def held(self, client: str) -> int:
        """The calls ``client`` computes now."""
        return self._held.get(client, 0)

    @asynccontextmanager
    async def slot(self, client: str) -> AsyncIterator[None]:
        """Hold one of ``client``'s slots for the block; :class:`PoolBusy` when none frees in
        time."""
        if self._freed is None:
            self._freed = asyncio.Condition()
        freed = self._freed
        retry = max(1, round(self.wait_s))
        if self.held(client) >= self.per_client:
            if self.wait_s <= 0:
                raise ClientBusy(self.per_client, retry)
            async with freed:
                try:
                    await asyncio.wait_for(
                        freed.wait_for(lambda: self.held(client) < self.per_client),
                        self.wait_s)
                except TimeoutError:
                    raise ClientBusy(self.per_client, retry) from None
        self._held[client] = self.held(client) + 1
        try:
            yield
        finally:
            left = self.held(client) - 1
            if left > 0:
                self._held[client] = left
            else:
                self._held.pop(client, None)
            async with freed:
                freed.notify_all()
