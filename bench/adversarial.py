"""Hostile-input benchmark: /healthz latency while each attack of :data:`ATTACKS` runs.

Starts ``uvicorn app.main:app`` on a free loopback port (or uses ``--url``); for each attack,
``--clients`` threads send it over and over for ``--seconds`` seconds while one more thread
probes ``GET /healthz`` every 50 ms; reports the median and p99 of the probes, the slowest
one, and the attack's own answers (status codes, median and p99 latency). A baseline with no
attack comes first. Loopback only; every request has a timeout, every run a duration.

The attacks are a data table: add a row (name, method, path, and a JSON ``body`` or ``raw``
bytes) to measure another.

Run: ``python bench/adversarial.py [--seconds S] [--clients C] [--only NAME ...]``; writes
``bench/results/adversarial.json``.
"""

from __future__ import annotations

import argparse
import http.client
import json
import platform
import statistics
import sys
import tempfile
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.models.plans import PAPER_PLAN_REQUEST  # noqa: E402
from tests.contract.live import live_server  # noqa: E402

PAPER: dict[str, Any] = PAPER_PLAN_REQUEST
NINES = "9" * 5000
BIG_BOXES = [{"name": "a", "lower": [0, 0], "upper": [400, 400]}] * 1000

ATTACKS: list[dict[str, Any]] = [
    {"name": "verify: time 1e-15000000", "method": "POST", "path": "/v1/verify",
     "body": {"formula": "F p", "word": [{"labels": [], "time": 0},
                                         {"labels": ["p"], "time": "1e-15000000"}]}},
    {"name": "simulation: l0 1e20000000", "method": "POST", "path": "/v1/simulations",
     "body": {"plan": {**PAPER, "workspace": {**PAPER["workspace"], "l0": "1e20000000"}}}},
    {"name": "parse: F[0,<5000 nines>] p", "method": "POST", "path": "/v1/formulas/parse",
     "body": {"formula": f"F[0,{NINES}] p"}},
    {"name": "plans: F[0,<5000 nines>] green", "method": "POST", "path": "/v1/plans",
     "body": {**PAPER, "formula": f"F[0,{NINES}] green"}},
    {"name": "verify: JSON number of 5000 digits", "method": "POST", "path": "/v1/verify",
     "raw": b'{"formula":"F p","word":[{"labels":[],"time":1' + b"0" * 5000 + b"}]}"},
    {"name": "parse: lone surrogate", "method": "POST", "path": "/v1/formulas/parse",
     "raw": b'{"formula":"\\ud800"}'},
    {"name": "jobs: offset 2^63", "method": "GET", "path": "/v1/jobs?offset=9223372036854775808"},
    {"name": "parse: JSON nested 100k deep", "method": "POST", "path": "/v1/formulas/parse",
     "raw": b"[" * 100_000 + b"]" * 100_000},
    {"name": "made-up method", "method": "BREW", "path": "/healthz"},
    {"name": "preview: [100,100] png", "method": "POST", "path": "/v1/workspaces/preview",
     "body": {"workspace": {"cells": [100, 100], "l_hat": "1", "l0": "1"}, "picture": "png"}},
    {"name": "preview: 1000 boxes on [100,100]", "method": "POST",
     "path": "/v1/workspaces/preview",
     "body": {"workspace": {"cells": [100, 100], "l_hat": "1", "l0": "1",
                            "label_boxes": BIG_BOXES}, "picture": "none"}},
    {"name": "preview: [316,316] no picture", "method": "POST", "path": "/v1/workspaces/preview",
     "body": {"workspace": {"cells": [316, 316], "l_hat": "1", "l0": "1"}, "picture": "none"}},
    {"name": "plans: duration 0.000001", "method": "POST", "path": "/v1/plans",
     "body": {**PAPER, "transitions": {"duration": "0.000001"}}},
    {"name": "plans: F[0,999999999999999] green", "method": "POST", "path": "/v1/plans",
     "body": {**PAPER, "formula": "F[0,999999999999999] green"}},
    {"name": "simulation: plan on [316,316] + 1000 boxes", "method": "POST",
     "path": "/v1/simulations",
     "body": {"plan": {**PAPER, "initial": {"region": 1},
                       "workspace": {"cells": [316, 316], "l_hat": "1.5", "l0": "0.5",
                                     "label_boxes": [{"name": "obs", "lower": [0, 0],
                                                      "upper": [10, 10]}] * 1000}}}},
    {"name": "simulation: the paper's (submission)", "method": "POST", "path": "/v1/simulations",
     "body": {"plan": PAPER}},
    # issue 20 (round 3)
    {"name": "automata: 8 response terms, dot", "method": "POST", "path": "/v1/automata",
     "body": {"formula": " & ".join(f"G (p{i} -> F[0,{i + 2}] q{i})" for i in range(8)),
              "format": "dot"}},
    {"name": "automata: 12 F[0,k] p_k, uppaal", "method": "POST", "path": "/v1/automata",
     "body": {"formula": " & ".join(f"F[0,{k + 1}] p{k}" for k in range(12)),
              "format": "uppaal"}},
    {"name": "simulation: 16 agents, 1000 Hz, samples", "method": "POST",
     "path": "/v1/simulations",
     "body": {"plan": PAPER, "settings": {
         "sample_rate": 1000, "include_samples": True,
         "agents": [{"grasp": {"offset": [round(-0.2 + 0.4 * k / 15, 4), 0, 0]}}
                    for k in range(16)]}}},
    {"name": "simulation: cycles 100000", "method": "POST", "path": "/v1/simulations",
     "body": {"plan": PAPER, "cycles": 100_000}},
    {"name": "plans: raw lone surrogate bytes", "method": "POST", "path": "/v1/plans",
     "raw": b'{"formula": "F \xed\xa0\x80"}'},
    {"name": "automata: raw lone surrogate bytes", "method": "POST", "path": "/v1/automata",
     "raw": b'{"formula": "F \xed\xa0\x80"}'},
    {"name": "plans: l0 0.0", "method": "POST", "path": "/v1/plans",
     "body": {**PAPER, "workspace": {**PAPER["workspace"], "l0": 0.0}}},
    {"name": "plans: 3 responses F[0,300] on [20,20] (hopeless)", "method": "POST",
     "path": "/v1/plans",
     "body": {"workspace": {"cells": [20, 20], "l_hat": "1", "l0": "1",
                            "labels": {"1": ["p1"], "210": ["p2"], "400": ["p3"]}},
              "transitions": {"duration": "1"}, "initial": {"region": 1},
              "formula": "G (p1 -> F[0,300] p2) & G (p2 -> F[0,300] p3) & "
                         "G (p3 -> F[0,300] p1) & G F p1"}},
]


def _conn(url: str, timeout: float) -> http.client.HTTPConnection:
    target = urlparse(url)
    return http.client.HTTPConnection(target.hostname or "127.0.0.1", target.port,
                                      timeout=timeout)


def _send(url: str, method: str, path: str, data: bytes | None,
          timeout: float) -> tuple[int | None, float]:
    """One request on a fresh connection: its status (None: none in time) and seconds."""
    conn = _conn(url, timeout)
    started = time.perf_counter()
    try:
        conn.request(method, path, body=data, headers={"content-type": "application/json"})
        resp = conn.getresponse()
        resp.read()
        return resp.status, time.perf_counter() - started
    except OSError:
        return None, time.perf_counter() - started
    finally:
        conn.close()


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")


def measure(url: str, attack: dict[str, Any] | None, seconds: float,
            clients: int) -> dict[str, Any]:
    """/healthz latency while ``clients`` threads repeat ``attack`` for ``seconds``."""
    stop = threading.Event()
    statuses: Counter[str] = Counter()
    latencies: list[float] = []
    lock = threading.Lock()
    data: bytes | None = None
    if attack is not None:
        data = attack.get("raw") or (json.dumps(attack["body"]).encode()
                                     if "body" in attack else None)

    def attacker() -> None:
        assert attack is not None
        while not stop.is_set():
            status, took = _send(url, attack["method"], attack["path"], data, 60.0)
            with lock:
                statuses[str(status)] += 1
                latencies.append(took)

    threads = [threading.Thread(target=attacker, daemon=True)
               for _ in range(clients if attack else 0)]
    for t in threads:
        t.start()
    health: list[float] = []
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        status, took = _send(url, "GET", "/healthz", None, 30.0)
        health.append(took if status == 200 else float("inf"))
        time.sleep(0.05)
    stop.set()
    for t in threads:
        t.join(65)
    out: dict[str, Any] = {
        "healthz_probes": len(health),
        "healthz_median_ms": 1e3 * statistics.median(health),
        "healthz_p99_ms": 1e3 * _pct(health, 0.99),
        "healthz_max_ms": 1e3 * max(health),
    }
    if attack is not None:
        out.update({
            "attack_requests": len(latencies), "attack_statuses": dict(statuses),
            "attack_median_ms": 1e3 * statistics.median(latencies) if latencies else None,
            "attack_p99_ms": 1e3 * _pct(latencies, 0.99) if latencies else None,
        })
    return out


def run(url: str, seconds: float, clients: int, only: list[str]) -> dict[str, Any]:
    _send(url, "POST", "/v1/plans", json.dumps(PAPER).encode(), 60.0)  # start the pool
    results: dict[str, Any] = {"baseline (no attack)": measure(url, None, seconds, clients)}
    for attack in ATTACKS:
        if only and not any(o.lower() in attack["name"].lower() for o in only):
            continue
        results[attack["name"]] = measure(url, attack, seconds, clients)
        time.sleep(1.0)  # let a stopped worker come back before the next attack
    print(f"{clients} attacking clients, {seconds:g} s per attack")
    print(f"{'attack':<44} {'health p50':>10} {'p99':>8} {'max':>8}  attack answers")
    for name, r in results.items():
        answers = ", ".join(f"{k}x{v}" for k, v in r.get("attack_statuses", {}).items())
        if r.get("attack_median_ms") is not None:
            answers += f" (median {r['attack_median_ms']:.0f} ms)"
        print(f"{name:<44} {r['healthz_median_ms']:>8.1f}ms {r['healthz_p99_ms']:>6.0f}ms "
              f"{r['healthz_max_ms']:>6.0f}ms  {answers}")
    return results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", help="an already running server (default: start one)")
    ap.add_argument("--seconds", type=float, default=5.0, help="duration of each attack")
    ap.add_argument("--clients", type=int, default=2, help="attacking threads")
    ap.add_argument("--only", nargs="*", default=[], help="attacks whose name contains this")
    args = ap.parse_args()
    if args.url:
        result = run(args.url, args.seconds, args.clients, args.only)
    else:
        with tempfile.TemporaryDirectory() as tmp, live_server(
            Path(tmp), MITL_JOB_WORKERS="0"
        ) as url:
            result = run(url, args.seconds, args.clients, args.only)
    path = ROOT / "bench" / "results" / "adversarial.json"
    path.write_text(json.dumps({"benchmark": "adversarial", "python": platform.python_version(),
                                "seconds": args.seconds, "clients": args.clients,
                                "attacks": result}, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
