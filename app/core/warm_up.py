"""The server's warm-up: one ``POST /v1/plans`` through its own stack before it is ready.

The planning workers warm themselves (:func:`app.services.planning.warm_up`); what is left of a
first request's cost is in the server process: Starlette builds its middleware stack, FastAPI
its validators and serialisers, the pool its semaphore, pickle its tables, on first use. So at
start-up the server sends itself the warm-up task as an ASGI request (no socket): middleware,
body limit, validation, the pool, the answer's serialisation. ``/readyz`` answers 503 until it
is done. The request is marked ``mitl.warm_up`` in its scope, and the metrics leave it out.
"""

from __future__ import annotations

import asyncio
import json
import logging
from typing import Any

from app.services.planning import WARM_UP_PLAN

log = logging.getLogger(__name__)

__all__ = ["warm_request"]


async def warm_request(app: Any, api_key: str | None) -> int:
    """Send ``app`` the warm-up plan request; returns the status it answered (200 expected)."""
    body = json.dumps(WARM_UP_PLAN).encode()
    headers = [(b"host", b"warm-up"), (b"content-type", b"application/json"),
               (b"content-length", str(len(body)).encode())]
    if api_key:
        headers.append((b"x-api-key", api_key.encode()))
    scope: dict[str, Any] = {
        "type": "http", "asgi": {"version": "3.0", "spec_version": "2.3"},
        "http_version": "1.1", "method": "POST", "scheme": "http", "path": "/v1/plans",
        "raw_path": b"/v1/plans", "root_path": "", "query_string": b"", "headers": headers,
        "client": ("127.0.0.1", 0), "server": ("127.0.0.1", 0), "state": {},
        "mitl.warm_up": True,
    }
    delivered = False
    status = 0

    async def receive() -> dict[str, Any]:
        nonlocal delivered
        if not delivered:
            delivered = True
            return {"type": "http.request", "body": body, "more_body": False}
        await asyncio.Event().wait()  # the client never leaves (is_disconnected: False)
        raise AssertionError  # pragma: no cover

    async def send(message: dict[str, Any]) -> None:
        nonlocal status
        if message["type"] == "http.response.start":
            status = int(message["status"])

    try:
        await app(scope, receive, send)
    except Exception:  # a warm-up that fails costs only its time; the server still serves
        log.exception("the warm-up request failed")
    if status != 200:
        log.warning("the warm-up request answered %s", status)
    return status
