"""Prometheus metrics of the service, in a registry of its own."""

from __future__ import annotations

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
