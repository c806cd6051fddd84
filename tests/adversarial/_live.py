"""Helpers of the hostile-input tests: a live server, and a request replayed against it while
``/healthz`` is probed.

Everything talks to 127.0.0.1 only; every request has a timeout, every loop a bound.
"""

from __future__ import annotations

import http.client
import json
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tests.contract.live import live_server

HEALTH_BOUND_S = 2.0
"""A /healthz slower than this means the server was stalled (generous: a loaded 2-core CI
machine answers it in milliseconds; a stalled one did not answer for 17 s)."""


@contextmanager
def server(data_dir: Path, ready: bool = True, **settings: Any) -> Iterator[str]:
    """A live server with these settings (``MITL_<NAME>``) and no job workers; with
    ``ready=False`` it is handed over once alive (``/healthz``), not ready."""
    env = {"MITL_JOB_WORKERS": "0", **{f"MITL_{k.upper()}": str(v) for k, v in settings.items()}}
    with live_server(data_dir, ready=ready, **env) as url:
        yield url


@dataclass
class Outcome:
    """What a replayed request got, and how /healthz fared while it was in flight."""

    status: int | None  # None: no answer within the timeout
    headers: dict[str, str]
    body: bytes
    health: list[float] = field(default_factory=list)  # latency of each probe (inf: none)

    @property
    def problem(self) -> dict[str, Any]:
        data: dict[str, Any] = json.loads(self.body)
        return data

    @property
    def stalled(self) -> bool:
        """Whether some /healthz probe took longer than :data:`HEALTH_BOUND_S`."""
        return any(t > HEALTH_BOUND_S for t in self.health)


def _split(url: str) -> tuple[str, int]:
    host, port = url.removeprefix("http://").split(":")
    return host, int(port)


def request(url: str, method: str, path: str, body: bytes | None = None,
            headers: dict[str, str] | None = None, timeout: float = 30.0) -> Outcome:
    """One request; ``status`` is ``None`` when no answer came within ``timeout``."""
    host, port = _split(url)
    conn = http.client.HTTPConnection(host, port, timeout=timeout)
    hdrs = {"Content-Type": "application/json", **(headers or {})}
    try:
        conn.request(method, path, body=body, headers=hdrs)
        r = conn.getresponse()
        return Outcome(r.status, {k.lower(): v for k, v in r.getheaders()}, r.read())
    except (TimeoutError, OSError):
        return Outcome(None, {}, b"")
    finally:
        conn.close()


def health_latency(url: str) -> float:
    """Seconds /healthz took to answer 200 (``inf`` when it did not within the bound)."""
    started = time.monotonic()
    out = request(url, "GET", "/healthz", timeout=HEALTH_BOUND_S + 1)
    return time.monotonic() - started if out.status == 200 else float("inf")


def replay(url: str, method: str, path: str, body: Any = None, *, raw: bytes | None = None,
           headers: dict[str, str] | None = None, timeout: float = 30.0,
           probes: int = 3) -> Outcome:
    """Send a request (``body`` as JSON, or ``raw`` bytes) and probe /healthz while it is in
    flight: every 0.2 s until it is answered (at least ``probes`` times, at most 100)."""
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    result: list[Outcome] = []
    worker = threading.Thread(
        target=lambda: result.append(request(url, method, path, data, headers, timeout)),
        daemon=True)
    worker.start()
    health: list[float] = []
    time.sleep(0.05)
    while len(health) < 100 and (worker.is_alive() or len(health) < probes):
        health.append(health_latency(url))
        time.sleep(0.2)
    worker.join(timeout + 5)
    out = result[0] if result else Outcome(None, {}, b"")
    out.health = health
    return out
