"""Operational attacks: how long ``GET /healthz`` takes while each runs, loopback only.

* ``idle``: nothing else (the floor);
* ``slowloris``: 200 connections that send their headers a byte every 0.5 s;
* ``slow-body``: 50 requests whose body arrives a byte every 0.5 s;
* ``event-streams``: as many open SSE streams as the cap (100) on one running job;
* ``restart``: ``kill -9`` of the server with a plan in flight, then the time until a new
  server on the same port answers, and how many of the old server's processes remain.

Each attack runs on its own ``python -m app serve`` (header and body timeouts 5 s, so the
slow connections are cut during the measurement), samples /healthz every 0.2 s for 8 s and
reports the median, the 95th percentile and the worst latency (ms), and how many of the slow
connections the server closed.

Run: ``python bench/adversarial_ops.py``. Prints a table and writes
``bench/results/adversarial_ops.json``.
"""

from __future__ import annotations

import http.client
import json
import signal
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.record import environment  # noqa: E402
from tests.adversarial._ops_support import (  # noqa: E402
    Trickle,
    alive,
    descendants,
    free_port,
    healthz_ms,
    post,
    running,
    serve,
    stop,
)
from tests.adversarial.test_ops import plan_quietly  # noqa: E402

SAMPLE_S = 8.0


def _sample(port: int) -> dict[str, float]:
    times: list[float] = []
    deadline = time.monotonic() + SAMPLE_S
    while time.monotonic() < deadline:
        times.append(healthz_ms(port, timeout=60))
        time.sleep(0.2)
    times.sort()
    return {"samples": len(times), "median_ms": round(statistics.median(times), 1),
            "p95_ms": round(times[int(0.95 * (len(times) - 1))], 1),
            "max_ms": round(times[-1], 1)}


def _attack(name: str, tmp: Path, run: Any, **settings: Any) -> dict[str, Any]:
    port = free_port()
    server = serve(tmp / name / "data", port, tmp / name / "logs", header_timeout_s=5,
                   body_timeout_s=5, **settings)
    with running(port, server):
        out: dict[str, Any] = {"attack": name, **run(port)}
    return out


def idle(port: int) -> dict[str, Any]:
    return _sample(port)


def slowloris(port: int) -> dict[str, Any]:
    with Trickle(port, 200, every=0.5, for_s=30) as slow:
        out = _sample(port)
        return {**out, "slow_connections": 200, "closed_by_server": len(slow.closed)}


def slow_body(port: int) -> dict[str, Any]:
    with Trickle(port, 50, every=0.5, for_s=30, body=True) as slow:
        out = _sample(port)
        return {**out, "slow_connections": 50, "closed_by_server": len(slow.closed)}


def event_streams(port: int) -> dict[str, Any]:
    _, _, job = post(port, "/v1/test-jobs", {"seconds": 30, "steps": 300})
    conns = []
    try:
        for _ in range(100):
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
            conn.request("GET", f"/v1/jobs/{job['id']}/events")
            conns.append((conn, conn.getresponse()))
        statuses = [r.status for _, r in conns]
        extra = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        extra.request("GET", f"/v1/jobs/{job['id']}/events")
        beyond = extra.getresponse().status
        extra.close()
        return {**_sample(port), "streams": statuses.count(200), "beyond_cap": beyond}
    finally:
        for conn, _ in conns:
            conn.close()


def restart(tmp: Path) -> dict[str, Any]:
    from tests.adversarial.test_ops import wait_for_none

    port = free_port()
    data, logs = tmp / "restart" / "data", tmp / "restart" / "logs"
    server = serve(data, port, logs, planning_workers=2, job_workers=1)
    threading.Thread(target=plan_quietly, args=(port,), daemon=True).start()
    time.sleep(3.0)
    family = descendants(server.pid)
    server.send_signal(signal.SIGKILL)
    server.wait(10)
    killed = time.monotonic()
    again = serve(data, port, logs, planning_workers=2, job_workers=1)
    took = time.monotonic() - killed
    try:
        left = wait_for_none(family, timeout=10)
    finally:
        stop(again)
    return {"attack": "restart", "processes_of_old_server": len(family),
            "left_after_10s": len(alive(left)), "restart_answers_after_s": round(took, 2)}


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="mitl-bench-ops-") as name:
        tmp = Path(name)
        rows = [
            _attack("idle", tmp, idle, job_workers=0),
            _attack("slowloris", tmp, slowloris, job_workers=0),
            _attack("slow-body", tmp, slow_body, job_workers=0),
            _attack("event-streams", tmp, event_streams, job_workers=1),
        ]
        rows.append(restart(tmp))
    print(f"{'attack':<14} {'median ms':>10} {'p95 ms':>8} {'max ms':>8}  notes")
    for r in rows:
        notes = {k: v for k, v in r.items()
                 if k not in ("attack", "median_ms", "p95_ms", "max_ms", "samples")}
        print(f"{r['attack']:<14} {r.get('median_ms', '-'):>10} {r.get('p95_ms', '-'):>8} "
              f"{r.get('max_ms', '-'):>8}  {notes}")
    out = ROOT / "bench" / "results" / "adversarial_ops.json"
    out.write_text(json.dumps({**environment(),
                               "sample_s": SAMPLE_S, "results": rows}, indent=2) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
