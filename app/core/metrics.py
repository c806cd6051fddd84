"""Prometheus metrics of the service, in a registry of its own.

The label set is fixed: a method outside the HTTP methods the API knows is counted as
``OTHER`` and a path that matches no route as ``unmatched`` (routes are their templates,
``/v1/jobs/{job_id}``, never raw paths), so no client can grow the registry.

>>> method_label({"method": "BREW"}), method_label({"method": "get"})
('OTHER', 'GET')
>>> route_label({"path": "/nowhere"})
'unmatched'
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Histogram

REGISTRY = CollectorRegistry()

REQUESTS = Counter(
    "mitl_http_requests_total", "HTTP requests answered.", ["method", "route", "status"],
    registry=REGISTRY,
)
LATENCY = Histogram(
    "mitl_http_request_seconds", "Time to answer an HTTP request.", ["method", "route"],
    registry=REGISTRY,
)

METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})
"""The methods counted under their own name."""


def method_label(scope: Mapping[str, Any]) -> str:
    """The ``method`` label of a request: its method, or ``OTHER`` for an unknown one
    (a HEAD answered as GET keeps ``HEAD``)."""
    method = str(scope.get("mitl.method") or scope.get("method", "")).upper()
    return method if method in METHODS else "OTHER"


def route_label(scope: Mapping[str, Any]) -> str:
    """The ``route`` label: the template of the route that answered, or ``unmatched``."""
    path = getattr(scope.get("route"), "path", None)
    return path if isinstance(path, str) else "unmatched"


class MetricsMiddleware:
    """Count every HTTP request and time it, by method, route template and status.

    Plain ASGI (not Starlette's ``BaseHTTPMiddleware``): the app below sees the server's own
    ``receive``, so a route can tell when its client left.
    """

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope.get("mitl.warm_up"):  # not the server's own
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        status = 500

        async def counting_send(message: Any) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = int(message["status"])
            await send(message)

        try:
            await self.app(scope, receive, counting_send)
        finally:
            method, path = method_label(scope), route_label(scope)
            LATENCY.labels(method, path).observe(time.perf_counter() - started)
            REQUESTS.labels(method, path, str(status)).inc()
