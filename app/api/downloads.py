"""Downloads of results and artifacts: streamed from the store in pieces, a bounded number
at once.

A download is opened in a thread (:meth:`app.jobs.base.JobBackend.download`), then sent in
pieces of ``download_chunk_bytes``, each read in a thread when the previous one was handed to
the connection (uvicorn's flow control waits for a slow reader, so nothing piles up). So a
download holds about one piece in memory, and at most ``max_downloads`` stream at once
(beyond: 503 ``busy``), ``max_downloads_per_client`` per client (beyond: 429
``too-many-downloads``; clients are keyed by :func:`app.core.clients.client_key`), both with
``Retry-After``. The server's memory for downloads is bounded by
``max_downloads x download_chunk_bytes`` plus the connections' send buffers, whatever the
clients do.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import Any

from fastapi import Request
from fastapi.responses import StreamingResponse

from app.api.problems import ProblemError
from app.core.clients import client_key
from app.core.config import get_settings
from app.jobs.base import Download, JobBackend

__all__ = ["DownloadSlots", "download"]

RETRY_S = 2
"""The Retry-After of a download refused for want of a slot."""


class DownloadSlots:
    """Downloads streaming now, overall and per client (one event loop)."""

    def __init__(self, total: int, per_client: int) -> None:
        self.total, self.per_client = total, per_client
        self.open = 0
        self._held: dict[str, int] = {}

    def take(self, client: str) -> None:
        mine = self._held.get(client, 0)
        if mine >= self.per_client:
            raise ProblemError(
                429, "too-many-downloads",
                f"this client has {mine} downloads streaming already (max_downloads_per_client)"
                f"; retry after {RETRY_S} s", headers={"Retry-After": str(RETRY_S)},
                limit=self.per_client)
        if self.open >= self.total:
            raise ProblemError(
                503, "busy", f"{self.open} downloads are streaming already (max_downloads); "
                f"retry after {RETRY_S} s", headers={"Retry-After": str(RETRY_S)})
        self.open += 1
        self._held[client] = mine + 1

    def give(self, client: str) -> None:
        self.open -= 1
        left = self._held.get(client, 1) - 1
        if left > 0:
            self._held[client] = left
        else:
            self._held.pop(client, None)


class _Streamed(StreamingResponse):
    """A download sent in pieces; it gives its slot back and closes the store's handle
    however it ends (sent, client gone, error)."""

    def __init__(self, slots: DownloadSlots, client: str, opened: Download, piece: int,
                 media_type: str, headers: dict[str, str]) -> None:
        self._slots: DownloadSlots | None = slots
        self._client, self._opened, self._piece = client, opened, piece
        super().__init__(self._pieces(), media_type=media_type,
                         headers={**headers, "Content-Length": str(opened.size)})

    async def _pieces(self) -> AsyncIterator[bytes]:
        offset = 0
        while offset < self._opened.size:
            data = await asyncio.to_thread(self._opened.read, offset, self._piece)
            if not data:
                raise RuntimeError(f"the stored value ended at {offset} of "
                                   f"{self._opened.size} bytes")
            offset += len(data)
            yield data

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self._release()

    def _release(self) -> None:
        if self._slots is not None:
            self._slots.give(self._client)
            self._slots = None
            self._opened.close()


async def download(request: Request, jobs: JobBackend, job_id: str, name: str | None,
                   media_type: str, headers: dict[str, str] | None = None) -> StreamingResponse:
    """The result (``name`` None) or artifact ``name`` of a job, streamed (see above); the
    job system's errors are raised as they are (the route turns them into problems)."""
    settings = get_settings()
    slots: DownloadSlots | None = getattr(request.app.state, "downloads", None)
    if slots is None:
        slots = request.app.state.downloads = DownloadSlots(
            settings.max_downloads, settings.max_downloads_per_client)
    client = client_key(request.scope, settings.api_key, settings.trusted_proxies)
    slots.take(client)
    try:
        opened = await asyncio.to_thread(jobs.download, job_id, name)
    except BaseException:
        slots.give(client)
        raise
    return _Streamed(slots, client, opened, settings.download_chunk_bytes, media_type,
                     headers or {})
