"""HTTP benchmark: POST /v1/plans (the paper's example) and a trivial route, 16 clients.

Starts ``uvicorn app.main:app`` on a free loopback port (or uses ``--url``), then
sends a fixed number of requests per route from 16 concurrent clients (threads
with keep-alive connections) and reports requests per second and p50/p99
latency; the ratio of the plan route's throughput to the trivial route's is the
cost of planning over the HTTP stack alone. Repeats R times and reports medians.

Then ``/healthz`` is probed 100 times, one at a time, while 64 clients keep posting the
paper's plan (the goal: p50 under 100 ms).

Run: ``python bench/api.py [--requests N] [--clients C] [--repeats R]``; writes
``bench/results/api.json``.
"""

from __future__ import annotations

import argparse
import http.client
import json
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.models.plans import PAPER_PLAN_REQUEST  # noqa: E402
from bench.record import environment  # noqa: E402
from tests.contract.live import live_server  # noqa: E402


def load(url: str, method: str, path: str, body: bytes | None, total: int,
         clients: int) -> dict[str, float]:
    """Send ``total`` requests from ``clients`` threads; latency percentiles and rate."""
    target = urlparse(url)
    latencies: list[float] = []
    errors = [0]
    lock = threading.Lock()
    counter = iter(range(total))

    def worker() -> None:
        conn = http.client.HTTPConnection(target.hostname or "127.0.0.1", target.port, timeout=120)
        headers = {"content-type": "application/json"} if body is not None else {}
        while True:
            with lock:
                if next(counter, None) is None:
                    break
            t0 = time.perf_counter()
            conn.request(method, path, body=body, headers=headers)
            resp = conn.getresponse()
            resp.read()
            dt = time.perf_counter() - t0
            with lock:
                latencies.append(dt)
                if resp.status != 200:
                    errors[0] += 1
        conn.close()

    started = time.perf_counter()
    threads = [threading.Thread(target=worker) for _ in range(clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - started
    latencies.sort()
    return {
        "requests": len(latencies), "errors": errors[0], "seconds": elapsed,
        "rps": len(latencies) / elapsed,
        "p50_ms": 1e3 * latencies[len(latencies) // 2],
        "p99_ms": 1e3 * latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))],
    }


def health_under_plans(url: str, plans: int, probes: int) -> dict[str, float]:
    """/healthz latency (``probes`` requests, one at a time, a new connection each) while
    ``plans`` clients keep posting the paper's plan (each on its own connection)."""
    target = urlparse(url)
    host, port = target.hostname or "127.0.0.1", target.port
    body = json.dumps(PAPER_PLAN_REQUEST).encode()
    stop = threading.Event()
    statuses: dict[int, int] = {}
    lock = threading.Lock()

    def planner() -> None:
        conn = http.client.HTTPConnection(host, port, timeout=120)
        while not stop.is_set():
            try:
                conn.request("POST", "/v1/plans", body=body,
                             headers={"content-type": "application/json"})
                resp = conn.getresponse()
                resp.read()
                status = resp.status
            except OSError:
                conn.close()
                conn = http.client.HTTPConnection(host, port, timeout=120)
                status = 0
            with lock:
                statuses[status] = statuses.get(status, 0) + 1
        conn.close()

    threads = [threading.Thread(target=planner, daemon=True) for _ in range(plans)]
    for t in threads:
        t.start()
    time.sleep(1.0)  # every planner has a request in flight
    latencies = []
    for _ in range(probes):
        t0 = time.perf_counter()
        conn = http.client.HTTPConnection(host, port, timeout=60)
        conn.request("GET", "/healthz")
        resp = conn.getresponse()
        resp.read()
        conn.close()
        latencies.append(time.perf_counter() - t0)
        time.sleep(0.02)
    stop.set()
    for t in threads:
        t.join(130)
    latencies.sort()
    return {"plans": plans, "probes": probes,
            "p50_ms": 1e3 * latencies[len(latencies) // 2],
            "p99_ms": 1e3 * latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))],
            "plans_200": statuses.get(200, 0), "plans_503": statuses.get(503, 0),
            "plans_other": sum(v for k, v in statuses.items() if k not in (200, 503))}


def run(url: str, total: int, clients: int, repeats: int) -> dict[str, Any]:
    plan_body = json.dumps(PAPER_PLAN_REQUEST).encode()
    routes = {
        "GET /healthz": ("GET", "/healthz", None),
        "POST /v1/plans (paper)": ("POST", "/v1/plans", plan_body),
    }
    for method, path, body in routes.values():  # warm up: the pool's processes start lazily
        load(url, method, path, body, clients, clients)
    out: dict[str, Any] = {}
    for name, (method, path, body) in routes.items():
        runs = [load(url, method, path, body, total, clients) for _ in range(repeats)]
        out[name] = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    print(f"{clients} clients, {total} requests per route, median of {repeats}")
    print(f"{'route':<26} {'req/s':>8} {'p50 ms':>8} {'p99 ms':>8} {'errors':>7}")
    for name, r in out.items():
        print(f"{name:<26} {r['rps']:>8.1f} {r['p50_ms']:>8.2f} {r['p99_ms']:>8.2f} "
              f"{r['errors']:>7.0f}")
    trivial, planning = out["GET /healthz"]["rps"], out["POST /v1/plans (paper)"]["rps"]
    print(f"throughput ratio trivial / plan: {trivial / planning:.1f}")
    out["ratio_trivial_over_plan"] = trivial / planning
    loaded = [health_under_plans(url, 64, 100) for _ in range(repeats)]
    row = {k: statistics.median(r[k] for r in loaded) for k in loaded[0]}
    out["GET /healthz with 64 concurrent plans"] = row
    print(f"GET /healthz with 64 concurrent plans: p50 {row['p50_ms']:.1f} ms, p99 "
          f"{row['p99_ms']:.1f} ms (goal: p50 under 100 ms); plans answered 200 "
          f"{row['plans_200']:.0f}, 503 {row['plans_503']:.0f}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", help="an already running server (default: start one)")
    ap.add_argument("--requests", type=int, default=400)
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if args.url:
        result = run(args.url, args.requests, args.clients, args.repeats)
    else:
        with tempfile.TemporaryDirectory() as tmp, live_server(
            Path(tmp), MITL_JOB_WORKERS="0"
        ) as url:
            result = run(url, args.requests, args.clients, args.repeats)
    path = ROOT / "bench" / "results" / "api.json"
    path.write_text(json.dumps({"benchmark": "api", **environment(),
                                "clients": args.clients, "requests": args.requests,
                                **result}, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
