"""Hostile-input benchmark: /healthz latency while each attack of :data:`ATTACKS` runs.

Starts ``uvicorn app.main:app`` on a free loopback port (or uses ``--url``); for each attack,
``--clients`` threads send it over and over for ``--seconds`` seconds while one more thread
probes ``GET /healthz`` every 50 ms; reports the median and p99 of the probes, the slowest
one, and the attack's own answers (status codes, median and p99 latency). A baseline with no
attack comes first. The probes run in a process of their own (the attackers' threads would
otherwise hold the probe's GIL). Loopback only; every request has a timeout, every run a duration.

The attacks are a data table: add a row (name, method, path, and a JSON ``body`` or ``raw``
bytes) to measure another. A row may also set its own ``clients``, ``retry_after`` (its
clients wait the 2 s of Retry-After when refused, rather than ask again at once),
``headers`` (``xff``: a different made-up ``X-Forwarded-For`` per request), a
``bystander`` (another client's request, from 127.0.0.2, sent one after another during the
attack: its answers are reported), or ``hold_streams`` (that many event streams opened from
127.0.0.1 and held, instead of repeated requests). Paths may name ``{samples_job}`` (a job
whose samples, :data:`SAMPLES_MB` MB, are written into the store first; only for a server
the benchmark starts) and ``{follow_job}`` (a queued job). The server's resident memory is
sampled with the probes (``server_rss_max_mb``; for a server the benchmark starts).

Run: ``python bench/adversarial.py [--seconds S] [--clients C] [--only NAME ...]``; writes
``bench/results/adversarial.json``.
"""

from __future__ import annotations

import argparse
import hashlib
import http.client
import json
import multiprocessing
import socket
import sqlite3
import statistics
import sys
import tempfile
import threading
import time
import uuid
from collections import Counter
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.models.plans import PAPER_PLAN_REQUEST  # noqa: E402
from bench.record import environment  # noqa: E402
from tests.contract.live import live_server, slow_plan  # noqa: E402

PAPER: dict[str, Any] = PAPER_PLAN_REQUEST
NINES = "9" * 5000
BIG_BOXES = [{"name": "a", "lower": [0, 0], "upper": [400, 400]}] * 1000
SAMPLES_MB = 152
"""The samples file of the download attack (issue 31: 152 MB, 12 concurrent GETs)."""
LONG_WORD = [{"labels": ["p"] if i % 2 else ["q"], "time": str(i / 10)} for i in range(20_000)]
"""A 730 KB timed word (issue 31: 840 KB verify bodies took 14.5 s of CPU each)."""


def _nested(n: int, tag: str) -> str:
    f = f"{tag}0"
    for i in range(1, n):
        f = f"F[0,{i}] ({tag}{i} & {f})"
    return f


WIDE_FORMULA = " & ".join(_nested(40, f"x{k}_") for k in range(13))
"""A formula of about 9.9 KB whose parse answer is about 330 KB (issue 31's case: 9.9 KB,
254 KB)."""
BYSTANDER_PLAN = {"method": "POST", "path": "/v1/plans", "body": PAPER}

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
    # issue 31 (round 4)
    {"name": "samples: 152 MB, 12 concurrent GETs", "method": "GET",
     "path": "/v1/jobs/{samples_job}/samples", "clients": 12, "retry_after": True},
    {"name": "samples: 152 MB, 12 GETs, Retry-After ignored", "method": "GET",
     "path": "/v1/jobs/{samples_job}/samples", "clients": 12},
    {"name": "verify: 730 KB word, 8 clients", "method": "POST", "path": "/v1/verify",
     "body": {"formula": "G (p -> F[0,5] q)", "word": LONG_WORD}, "clients": 8,
     "bystander": BYSTANDER_PLAN},
    {"name": "parse: 9.9 KB formula, 32 clients", "method": "POST",
     "path": "/v1/formulas/parse", "body": {"formula": WIDE_FORMULA}, "clients": 32},
    {"name": "plans: hopeless, spoofed X-Forwarded-For", "method": "POST",
     "path": "/v1/plans", "body": slow_plan(max_seconds=3), "headers": {"xff": True},
     "bystander": BYSTANDER_PLAN},
    {"name": "events: one client holds 100 streams", "method": "GET",
     "path": "/v1/jobs/{follow_job}/events", "hold_streams": 100,
     "bystander": {"method": "GET", "path": "/v1/jobs/{follow_job}/events", "stream": True}},
]


def _conn(url: str, timeout: float, source: str = "127.0.0.1") -> http.client.HTTPConnection:
    target = urlparse(url)
    return http.client.HTTPConnection(target.hostname or "127.0.0.1", target.port,
                                      timeout=timeout, source_address=(source, 0))


def _send(url: str, method: str, path: str, data: bytes | None, timeout: float,
          source: str = "127.0.0.1", headers: dict[str, str] | None = None,
          head_only: bool = False) -> tuple[int | None, float]:
    """One request on a fresh connection: its status (None: none in time) and seconds
    (``head_only``: the status only, the body is not read: an event stream)."""
    conn = _conn(url, timeout, source)
    started = time.perf_counter()
    try:
        conn.request(method, path, body=data,
                     headers={"content-type": "application/json", **(headers or {})})
        resp = conn.getresponse()
        if not head_only:
            while resp.read(1 << 20):  # a download is read in pieces, as a client would
                pass
        return resp.status, time.perf_counter() - started
    except OSError:
        return None, time.perf_counter() - started
    finally:
        conn.close()


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float("nan")


def _rss_mb(pid: int | None) -> float | None:
    if pid is None:
        return None
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def server_pid(url: str) -> int | None:
    """The pid of the uvicorn serving ``url`` on this machine (its command line names the
    port), or None."""
    port = str(urlparse(url).port)
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            args = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"uvicorn" in b" ".join(args) and port.encode() in args:
            return int(entry.name)
    return None


def _probe(url: str, seconds: float, pid: int | None, out: Any) -> None:
    """Probe /healthz every 50 ms for ``seconds`` (and the server's RSS); put both on
    ``out``."""
    health: list[float] = []
    rss: list[float] = []
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        status, took = _send(url, "GET", "/healthz", None, 30.0)
        health.append(took if status == 200 else float("inf"))
        if (mb := _rss_mb(pid)) is not None:
            rss.append(mb)
        time.sleep(0.05)
    out.put((health, rss))


def _probe_elsewhere(url: str, seconds: float, pid: int | None) -> tuple[list[float],
                                                                        list[float]]:
    """:func:`_probe` in a process of its own: the attackers' threads (reading downloads,
    sending bodies) hold this process's GIL, which must not count as the server's latency."""
    ctx = multiprocessing.get_context("spawn")
    out = ctx.Queue()
    proc = ctx.Process(target=_probe, args=(url, seconds, pid, out), daemon=True)
    proc.start()
    try:
        health, rss = out.get(timeout=seconds + 120)
    finally:
        proc.join(30)
    return health, rss


def _held_streams(url: str, path: str, n: int) -> list[socket.socket]:
    target = urlparse(url)
    held = []
    for _ in range(n):
        s = socket.create_connection((target.hostname or "127.0.0.1", target.port),
                                     timeout=10, source_address=("127.0.0.1", 0))
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: bench\r\n\r\n".encode())
        held.append(s)
    return held


def measure(url: str, attack: dict[str, Any] | None, seconds: float,
            clients: int, pid: int | None = None,
            context: dict[str, str] | None = None) -> dict[str, Any]:
    """/healthz latency while ``clients`` threads repeat ``attack`` for ``seconds``."""
    stop = threading.Event()
    statuses: Counter[str] = Counter()
    latencies: list[float] = []
    by_statuses: Counter[str] = Counter()
    lock = threading.Lock()
    data: bytes | None = None
    path = ""
    if attack is not None:
        clients = attack.get("clients", clients)
        path = attack["path"].format(**(context or {}))
        data = attack.get("raw") or (json.dumps(attack["body"]).encode()
                                     if "body" in attack else None)
    counter = iter(range(1 << 30))

    def attacker() -> None:
        assert attack is not None
        while not stop.is_set():
            headers = {}
            if attack.get("headers", {}).get("xff"):
                k = next(counter)
                headers["X-Forwarded-For"] = f"10.{k // 250 % 250}.{k % 250}.1"
            status, took = _send(url, attack["method"], path, data, 60.0, headers=headers)
            with lock:
                statuses[str(status)] += 1
                latencies.append(took)
            if attack.get("retry_after") and status in (429, 503):
                stop.wait(2.0)  # the Retry-After of a refused download

    def bystander() -> None:
        assert attack is not None
        by = attack["bystander"]
        body = json.dumps(by["body"]).encode() if "body" in by else None
        while not stop.is_set():
            status, _ = _send(url, by["method"], by["path"].format(**(context or {})), body,
                              60.0, source="127.0.0.2", head_only=by.get("stream", False))
            by_statuses[str(status)] += 1
            time.sleep(0.5)

    held: list[socket.socket] = []
    threads = []
    if attack is not None and attack.get("hold_streams"):
        held = _held_streams(url, path, attack["hold_streams"])
    elif attack is not None:
        threads = [threading.Thread(target=attacker, daemon=True) for _ in range(clients)]
    if attack is not None and attack.get("bystander"):
        time.sleep(0.5)  # the attack first
        threads.append(threading.Thread(target=bystander, daemon=True))
    for t in threads:
        t.start()
    health, rss = _probe_elsewhere(url, seconds, pid)
    stop.set()
    for s in held:
        s.close()
    for t in threads:
        t.join(65)
    out: dict[str, Any] = {
        "healthz_probes": len(health),
        "healthz_median_ms": 1e3 * statistics.median(health),
        "healthz_p99_ms": 1e3 * _pct(health, 0.99),
        "healthz_max_ms": 1e3 * max(health),
    }
    if rss:
        out["server_rss_max_mb"] = max(rss)
    if attack is not None and attack.get("bystander"):
        out["bystander_statuses"] = dict(by_statuses)
    if attack is not None and held:
        out["attack_streams_held"] = len(held)
    if attack is not None and not held:
        out.update({
            "attack_clients": clients,
            "attack_requests": len(latencies), "attack_statuses": dict(statuses),
            "attack_median_ms": 1e3 * statistics.median(latencies) if latencies else None,
            "attack_p99_ms": 1e3 * _pct(latencies, 0.99) if latencies else None,
        })
    return out


def _samples_job(store: Path) -> str:
    """A succeeded job with :data:`SAMPLES_MB` MB of samples, written into the store."""
    line = b'{"t":0.123456789,"u":[[1.0,2.0,3.0,4.0,5.0,6.0]]}\n'
    samples = line * (SAMPLES_MB * (1 << 20) // len(line))
    job_id, now = str(uuid.uuid4()), time.time()
    with sqlite3.connect(store, timeout=30) as db:
        db.execute("INSERT INTO jobs (id, kind, inputs, status, progress, max_attempts, "
                   "time_limit_s, body_hash, created_at, updated_at, finished_at) VALUES "
                   "(?, 'test', '{}', 'succeeded', 1, 1, 60, ?, ?, ?, ?)",
                   (job_id, hashlib.sha256(job_id.encode()).hexdigest(), now, now, now))
        db.execute("INSERT INTO artifacts (job_id, name, data) VALUES (?, 'samples.ndjson', ?)",
                   (job_id, samples))
    return job_id


def run(url: str, seconds: float, clients: int, only: list[str],
        data_dir: Path | None = None) -> dict[str, Any]:
    _send(url, "POST", "/v1/plans", json.dumps(PAPER).encode(), 60.0)  # start the pool
    pid = server_pid(url) if data_dir is not None else None
    context = {"follow_job": "none", "samples_job": "none"}
    conn = _conn(url, 30)
    conn.request("POST", "/v1/simulations", body=json.dumps({"plan": PAPER}),
                 headers={"content-type": "application/json"})
    follow = conn.getresponse()
    context["follow_job"] = json.loads(follow.read()).get("id", "none")
    conn.close()
    results: dict[str, Any] = {"baseline (no attack)": measure(url, None, seconds, clients,
                                                               pid)}
    for attack in ATTACKS:
        if only and not any(o.lower() in attack["name"].lower() for o in only):
            continue
        if "{samples_job}" in attack["path"]:
            if data_dir is None:
                continue  # only for a server this benchmark starts
            context["samples_job"] = _samples_job(data_dir / "jobs.sqlite")
        results[attack["name"]] = measure(url, attack, seconds, clients, pid, context)
        time.sleep(1.0)  # let a stopped worker come back before the next attack
    print(f"{clients} attacking clients, {seconds:g} s per attack")
    print(f"{'attack':<44} {'health p50':>10} {'p99':>8} {'max':>8}  attack answers")
    for name, r in results.items():
        answers = ", ".join(f"{k}x{v}" for k, v in r.get("attack_statuses", {}).items())
        if r.get("attack_median_ms") is not None:
            answers += f" (median {r['attack_median_ms']:.0f} ms)"
        if r.get("attack_streams_held"):
            answers += f"{r['attack_streams_held']} streams held"
        if r.get("bystander_statuses"):
            answers += "; 127.0.0.2: " + ", ".join(
                f"{k}x{v}" for k, v in r["bystander_statuses"].items())
        if r.get("server_rss_max_mb") is not None:
            answers += f"; server RSS max {r['server_rss_max_mb']:.0f} MB"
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
    env = environment()  # load_1min: before the run
    if args.url:
        result = run(args.url, args.seconds, args.clients, args.only)
    else:
        with tempfile.TemporaryDirectory() as tmp, live_server(
            Path(tmp), MITL_JOB_WORKERS="0"
        ) as url:
            result = run(url, args.seconds, args.clients, args.only, Path(tmp))
    path = ROOT / "bench" / "results" / "adversarial.json"
    path.write_text(json.dumps({"benchmark": "adversarial", **env,
                                "seconds": args.seconds, "clients": args.clients,
                                "attacks": result}, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
