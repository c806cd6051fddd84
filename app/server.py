"""The HTTP server's own limits, below the application: header read timeout, connection cap.

uvicorn (h11) waits for a request's headers forever and takes any number of connections, so
a client that opens thousands of connections and sends a byte now and then (slowloris)
holds them all. :class:`GuardedH11Protocol` is uvicorn's h11 protocol with two limits from
the settings:

* ``header_timeout_s``: the request line and headers must arrive within this many seconds
  of the connection opening (or, on a kept-alive connection, of the next request's first
  byte); else the server answers 408 and closes the connection;
* ``max_connections`` and ``max_connections_per_client``: a connection beyond this many
  open ones overall, or from its client address, is put in the *reserved lane*: it is
  answered for ``/healthz`` and ``/readyz`` only (anything else: 503 ``busy`` with
  ``Retry-After``, connection closed), and its headers must arrive within
  :data:`LANE_HEADER_TIMEOUT_S`. At most ``max_connections`` connections are in the lane;
  beyond, a connection is answered 503 and closed at once. So one address cannot fill the
  server, and probes are answered whoever holds the connections.

Idle keep-alive connections are closed after ``keep_alive_s`` (uvicorn's
``timeout_keep_alive``); request bodies have their own deadline (``body_timeout_s``, in
:class:`app.main.BodyLimit`). ``python -m app serve`` uses this protocol; with uvicorn's own
command line, pass ``--http app.server:GuardedH11Protocol``.

uvicorn's ``proxy_headers`` is off (:func:`uvicorn_options`; with uvicorn's command line,
``--no-proxy-headers``): by default uvicorn takes ``X-Forwarded-For`` from loopback peers as
the client's address, so any local client could pick its own. The service reads that header
itself, and only from the proxies of ``trusted_proxies`` (:mod:`app.core.clients`).
"""

from __future__ import annotations

import asyncio
import json
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

from app.core.config import get_settings

__all__ = ["GuardedH11Protocol", "uvicorn_options"]

LANE_HEADER_TIMEOUT_S = 1.0
"""How soon a connection of the reserved lane must send its request line and headers."""
LANE_PATHS = frozenset({"/healthz", "/readyz"})
"""What the reserved lane answers."""

_normal: dict[str, int] = {}
"""Open connections outside the lane, per client address (this process's event loop)."""
_open = {"normal": 0, "lane": 0}


def _raw_problem(status: int, reason: str, kind: str, title: str, detail: str,
                 retry_after: int | None = None) -> bytes:
    """A complete HTTP/1.1 problem response that closes the connection."""
    body = json.dumps({"type": f"urn:mitl-planner:problem:{kind}", "title": title,
                       "status": status, "detail": detail}).encode()
    head = [f"HTTP/1.1 {status} {reason}", "content-type: application/problem+json",
            f"content-length: {len(body)}", "connection: close"]
    if retry_after is not None:
        head.append(f"retry-after: {retry_after}")
    return ("\r\n".join(head) + "\r\n\r\n").encode() + body


class GuardedH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with a header read timeout and a cap on open connections."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        settings = get_settings()
        self.header_timeout_s = settings.header_timeout_s
        self.max_connections = settings.max_connections
        self.per_client = settings.max_connections_per_client
        self._header_timer: asyncio.TimerHandle | None = None
        self._kind: str | None = None  # "normal" or "lane" once counted
        self._client = ""

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        peer = transport.get_extra_info("peername")
        self._client = str(peer[0]) if isinstance(peer, tuple) and peer else ""
        mine = _normal.get(self._client, 0)
        if mine < self.per_client and _open["normal"] < self.max_connections:
            self._kind = "normal"
            _normal[self._client] = mine + 1
        elif _open["lane"] < self.max_connections:
            self._kind = "lane"
            why = (f"this client holds {mine} connections already (the limit per client)"
                   if mine >= self.per_client else
                   f"the server holds {self.max_connections} connections already (its limit)")
            self.app = _lane_only(self.app, why)
            self.header_timeout_s = min(self.header_timeout_s, LANE_HEADER_TIMEOUT_S)
        else:
            transport.write(_raw_problem(
                503, "Service Unavailable", "busy", "Every worker is busy",
                f"the server holds {2 * self.max_connections} connections already (its limit "
                "and its reserved lane)", retry_after=1))
            transport.close()
            return
        _open[self._kind] += 1
        self._arm()

    def _arm(self) -> None:
        if self._header_timer is None:
            self._header_timer = self.loop.call_later(self.header_timeout_s, self._too_slow)

    def _disarm(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def data_received(self, data: bytes) -> None:
        if self.conn.their_state is h11.IDLE:
            self._arm()  # a request begins (the first, or the next on a kept-alive connection)
        super().data_received(data)
        if self.conn.their_state is not h11.IDLE:
            self._disarm()  # its headers are complete

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        if self._kind is not None:
            _open[self._kind] -= 1
            if self._kind == "normal":
                left = _normal.get(self._client, 1) - 1
                if left > 0:
                    _normal[self._client] = left
                else:
                    _normal.pop(self._client, None)
            self._kind = None
        super().connection_lost(exc)

    def _too_slow(self) -> None:
        self._header_timer = None
        if self.transport.is_closing() or self.conn.their_state is not h11.IDLE:
            return
        if self.cycle is not None and not self.cycle.response_complete:
            return  # a response is still being sent (pipelining): not idle
        self.transport.write(_raw_problem(
            408, "Request Timeout", "request-timeout", "The request was too slow",
            f"the request headers did not arrive within {self.header_timeout_s:g} s"))
        self.transport.close()


def _lane_only(app: Any, why: str) -> Any:
    """``app`` for :data:`LANE_PATHS`; 503 ``busy`` (closing the connection) for the rest."""

    async def lane(scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope.get("path") in LANE_PATHS:
            await app(scope, receive, send)
            return
        body = json.dumps({"type": "urn:mitl-planner:problem:busy",
                           "title": "Every worker is busy", "status": 503,
                           "detail": f"{why}; only /healthz and /readyz are answered on it",
                           "instance": scope.get("path")}).encode()
        await send({"type": "http.response.start", "status": 503, "headers": [
            (b"content-type", b"application/problem+json"), (b"retry-after", b"1"),
            (b"connection", b"close"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})

    return lane


def uvicorn_options() -> dict[str, Any]:
    """The uvicorn settings of ``python -m app serve`` (besides host and port)."""
    settings = get_settings()
    return {
        "http": GuardedH11Protocol,
        "timeout_keep_alive": settings.keep_alive_s,
        "limit_concurrency": 2 * settings.max_connections + 10,  # the lane included
        "h11_max_incomplete_event_size": 16 * 1024,  # request line + headers (h11 default)
        # X-Forwarded-For is read by app.core.clients, from trusted_proxies only; uvicorn's
        # own handling trusts loopback (forwarded_allow_ips) and would let a client choose
        # its address.
        "proxy_headers": False,
        "forwarded_allow_ips": "",
    }
