"""Issue 31, round 4: downloads streamed, verify and parse budgeted, fairness that cannot be
spoofed and never starves a lone user, for planning slots, event streams and job workers.

The live cases share one server started the way users start it (``python -m app serve``, so
uvicorn's own proxy-header handling is what the command sets), with small caps; everything
talks to 127.0.0.1 (clients told apart by their loopback source address, 127.0.0.1 and
127.0.0.2). Bounded waits throughout; plans that run to their budget use budgets of seconds.
"""

from __future__ import annotations

import hashlib
import http.client
import json
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.adversarial._live import replay
from tests.adversarial._ops_support import serve, stop, wait_for
from tests.adversarial.test_inputs import PAPER_PLAN
from tests.contract.live import free_port, slow_plan

A, B = "127.0.0.1", "127.0.0.2"
SAMPLES_MB = 48


# -- the live server ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    data = tmp_path_factory.mktemp("fair-share")
    port = free_port()
    proc = serve(data / "data", port, data / "logs", planning_workers=2, planning_wait_s=30,
                 job_workers=2, max_event_streams=4, max_downloads=3,
                 max_downloads_per_client=2, download_chunk_bytes=65536,
                 verify_time_budget_s=1, verify_max_work=2_000_000,
                 max_body_bytes=12_000_000, max_parse_answer_bytes=20_000)
    try:
        yield {"port": port, "url": f"http://127.0.0.1:{port}", "pid": proc.pid,
               "store": data / "data" / "jobs.sqlite"}
    finally:
        stop(proc)


def _call(port: int, method: str, path: str, body: Any = None, source: str = A,
          headers: dict[str, str] | None = None, timeout: float = 60) -> tuple[int, Any]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout,
                                      source_address=(source, 0))
    try:
        data = None if body is None else json.dumps(body).encode()
        conn.request(method, path, body=data,
                     headers={"content-type": "application/json", **(headers or {})})
        r = conn.getresponse()
        raw = r.read()
        try:
            return r.status, json.loads(raw)
        except ValueError:
            return r.status, raw
    finally:
        conn.close()


class _Answers:
    """Requests sent in threads; the order in which their answers came."""

    def __init__(self, port: int) -> None:
        self.port, self.order, self.status = port, [], {}
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()

    def send(self, name: str, body: Any, source: str = A,
             headers: dict[str, str] | None = None) -> None:
        def run() -> None:
            status, _ = _call(self.port, "POST", "/v1/plans", body, source, headers, 120)
            with self._lock:
                self.order.append(name)
                self.status[name] = status

        t = threading.Thread(target=run, daemon=True)
        t.start()
        self._threads.append(t)

    def join(self) -> None:
        for t in self._threads:
            t.join(150)


def _ready(port: int) -> None:
    wait_for("the server is ready", lambda: _call(port, "GET", "/readyz")[0] == 200, 60)
    # each planning worker computes once (spawned, imported) before the timing-free orders
    first = _Answers(port)
    first.send("w1", PAPER_PLAN)
    first.send("w2", PAPER_PLAN)
    first.join()
    assert first.status == {"w1": 200, "w2": 200}


def test_a_lone_client_runs_two_plans_at_once_on_two_slots(live: dict[str, Any]) -> None:
    port = live["port"]
    _ready(port)
    answers = _Answers(port)
    answers.send("a1", slow_plan(max_seconds=4))
    answers.send("a2", slow_plan(max_seconds=4))
    time.sleep(0.5)
    # both slots are a's: b waits for one (on main, a's second waited for a's first, and b
    # took the free slot at once)
    answers.send("b", PAPER_PLAN, source=B)
    answers.join()
    assert answers.status == {"a1": 422, "a2": 422, "b": 200}, answers.status
    assert answers.order[0] != "b", answers.order  # b waited: both slots were a's


def test_a_freed_slot_goes_to_the_other_client_whatever_x_forwarded_for_says(
        live: dict[str, Any]) -> None:
    """One client (127.0.0.1) claims three addresses with X-Forwarded-For: it is still one
    client. Its third plan asked first, but the slot that frees goes to 127.0.0.2, which holds
    none (on main the header made three clients, and the third plan went first)."""
    port = live["port"]
    _ready(port)
    answers = _Answers(port)
    answers.send("a1", slow_plan(max_seconds=2), headers={"X-Forwarded-For": "10.0.0.1"})
    answers.send("a2", slow_plan(max_seconds=6), headers={"X-Forwarded-For": "10.0.0.2"})
    time.sleep(1.0)
    answers.send("a3", slow_plan(max_seconds=2), headers={"X-Forwarded-For": "10.0.0.3"})
    time.sleep(0.5)
    answers.send("b", PAPER_PLAN, source=B)
    answers.join()
    assert answers.status == {"a1": 422, "a2": 422, "a3": 422, "b": 200}, answers.status
    assert answers.order.index("a1") < answers.order.index("b") < answers.order.index("a3"), \
        answers.order


def test_verify_runs_under_a_time_and_a_size_budget(live: dict[str, Any]) -> None:
    # 250,000 positions of a size-5 formula (1.25 M steps, under this server's size budget
    # of 2 M; a body of about 10 MB, under its 12 MB limit): the checking alone takes 2 s on an
    # idle core (0.16-0.21 s per 20,000, measured), the body's validation in the worker more,
    # so this server's time budget (1 s) ends it on any machine, loaded or not
    word = [{"labels": ["p"] if i % 2 else ["q"], "time": str(i / 10)} for i in range(250_000)]
    slow = replay(live["url"], "POST", "/v1/verify",
                  {"formula": "G (p -> F[0,5] q)", "word": word}, timeout=60)
    assert slow.status == 422, (slow.status, slow.body[:300])
    assert slow.problem["type"] == "urn:mitl-planner:problem:budget-exceeded"
    assert slow.problem["budget"] == "verify_time_budget_s" and slow.problem["limit"] == 1
    assert not slow.stalled, slow.health
    # size 239: 9,000 positions are 2.15 M steps, over the size budget before any is checked
    big = " & ".join(f"G (p{i} -> F[0,{i + 1}] q)" for i in range(40))
    refused = replay(live["url"], "POST", "/v1/verify", {"formula": big, "word": word[:9000]})
    assert refused.status == 422, (refused.status, refused.body[:300])
    assert refused.problem["budget"] == "verify_max_work"
    # a malformed body is still a validation problem, as FastAPI gave it
    bad = replay(live["url"], "POST", "/v1/verify", {"formula": "F p", "word": []})
    assert bad.status == 422 and bad.problem["type"] == "urn:mitl-planner:problem:validation"
    assert bad.problem["errors"][0]["loc"] == ["body", "word"], bad.problem
    ok = replay(live["url"], "POST", "/v1/verify", {"formula": "F p", "word": [
        {"labels": [], "time": "0"}, {"labels": ["p"], "time": "1"}]})
    assert ok.status == 200 and json.loads(ok.body)["verdict"] == "satisfied"


def test_parse_runs_under_an_answer_size_budget(live: dict[str, Any]) -> None:
    wide = " & ".join(f"p{i}" for i in range(200))  # its answer is about 37 KB
    out = replay(live["url"], "POST", "/v1/formulas/parse", {"formula": wide})
    assert out.status == 422, (out.status, out.body[:300])
    assert out.problem["budget"] == "max_parse_answer_bytes"
    small = replay(live["url"], "POST", "/v1/formulas/parse", {"formula": "F[0,3] p"})
    assert small.status == 200 and json.loads(small.body)["text"]["ascii"] == "F[0,3] p"
    syntax = replay(live["url"], "POST", "/v1/formulas/parse", {"formula": "F[0,3"})
    assert syntax.status == 422
    assert syntax.problem["type"] == "urn:mitl-planner:problem:formula-syntax"


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


def _stored_job(store: Path, samples: bytes) -> str:
    """A succeeded job with ``samples`` as its samples, written into the server's store."""
    job_id = str(uuid.uuid4())
    now = time.time()
    with sqlite3.connect(store, timeout=30) as db:
        db.execute("INSERT INTO jobs (id, kind, inputs, status, progress, max_attempts, "
                   "time_limit_s, body_hash, created_at, updated_at, finished_at) VALUES "
                   "(?, 'test', '{}', 'succeeded', 1, 1, 60, ?, ?, ?, ?)",
                   (job_id, job_id, now, now, now))
        db.execute("INSERT INTO results (job_id, result) VALUES (?, ?)", (job_id, '{"ok":1}'))
        db.execute("INSERT INTO artifacts (job_id, name, data) VALUES (?, 'samples.ndjson', ?)",
                   (job_id, samples))
    return job_id


def _open_get(port: int, path: str, source: str) -> socket.socket:
    """A GET whose answer is not read (a slow reader)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10, source_address=(source, 0))
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode())
    return s


def test_samples_are_streamed_and_downloads_are_capped(live: dict[str, Any]) -> None:
    port, pid = live["port"], live["pid"]
    line = b'{"t":0.123456789,"u":[[1.0,2.0,3.0,4.0,5.0,6.0]]}\n'
    samples = line * (SAMPLES_MB * (1 << 20) // len(line))
    job_id = _stored_job(live["store"], samples)
    path = f"/v1/jobs/{job_id}/samples"
    status, whole = _call(port, "GET", path)  # one whole download: the same bytes
    assert status == 200 and hashlib.sha256(whole).digest() == hashlib.sha256(samples).digest()
    del whole
    before = _rss_mb(pid)
    slow = [_open_get(port, path, A), _open_get(port, path, A), _open_get(port, path, B)]
    try:
        time.sleep(1.5)
        grown = _rss_mb(pid) - before
        # three 48 MB downloads held open by readers that do not read: each holds a piece
        # (64 KB) and a send buffer, not the file (on main: +150 MB each)
        assert grown < 40, f"the server grew by {grown:.0f} MB"
        status, problem = _call(port, "GET", path, source=A)  # its third: over its share
        assert status == 429 and problem["type"].endswith(":too-many-downloads"), problem
        status, problem = _call(port, "GET", path, source=B)  # the server's cap (3)
        assert status == 503 and problem["type"].endswith(":busy"), problem
    finally:
        for s in slow:
            s.close()
    wait_for("the slots are free", lambda: _call(port, "GET", f"/v1/jobs/{job_id}/result")
             == (200, {"ok": 1}), 20)


def _stream(port: int, job_id: str, source: str) -> tuple[socket.socket, bytes]:
    s = socket.create_connection(("127.0.0.1", port), timeout=10, source_address=(source, 0))
    s.sendall(f"GET /v1/jobs/{job_id}/events HTTP/1.1\r\nHost: x\r\n\r\n".encode())
    head = b""
    while b"\r\n\r\n" not in head:
        chunk = s.recv(4096)
        if not chunk:
            break
        head += chunk
    return s, head


def _read_until(s: socket.socket, marker: bytes, timeout: float = 10) -> bytes:
    s.settimeout(timeout)
    got = b""
    try:
        while marker not in got:
            chunk = s.recv(4096)
            if not chunk:
                break
            got += chunk
    except TimeoutError:
        pass
    return got


def test_one_client_cannot_hold_every_event_stream(live: dict[str, Any]) -> None:
    port = live["port"]
    status, job = _call(port, "POST", "/v1/test-jobs", {"seconds": 60, "steps": 60}, source=B)
    assert status == 202, job
    held = []
    try:
        for _ in range(4):  # a lone client may hold all of them
            s, head = _stream(port, job["id"], A)
            held.append(s)
            assert head.startswith(b"HTTP/1.1 200"), head[:200]
        s, b_head = _stream(port, job["id"], B)  # another client: takes the newest one's slot
        held.append(s)
        assert b_head.startswith(b"HTTP/1.1 200"), b_head[:200]
        assert b"event: evicted" in _read_until(held[3], b"event: evicted")
        s, head = _stream(port, job["id"], A)  # a holds 3, b 1: a's share is used up
        held.append(s)
        assert head.startswith(b"HTTP/1.1 429"), head[:200]
        assert b"event: " in b_head.partition(b"\r\n\r\n")[2] + _read_until(
            held[4], b"event: ")  # b's stream is followed
    finally:
        for s in held:
            s.close()
        _call(port, "POST", f"/v1/jobs/{job['id']}/cancel", source=B)


def test_one_client_cannot_fill_every_job_worker(live: dict[str, Any]) -> None:
    port = live["port"]
    long = [_call(port, "POST", "/v1/test-jobs", {"seconds": 60, "steps": 60})[1]
            for _ in range(2)]
    try:
        wait_for("a's first job runs", lambda: _call(
            port, "GET", f"/v1/jobs/{long[0]['id']}")[1]["status"] == "running", 30)
        status, short = _call(port, "POST", "/v1/test-jobs", {"seconds": 0.1, "steps": 1},
                              source=B)
        assert status == 202, short
        done = wait_for("b's short job ends", lambda: (lambda j: j if j["status"] in (
            "succeeded", "failed", "cancelled") else None)(
                _call(port, "GET", f"/v1/jobs/{short['id']}")[1]), 30)
        assert done["status"] == "succeeded", done
        # a's second job waited for a's share, b's did not wait for a's jobs
        assert _call(port, "GET", f"/v1/jobs/{long[1]['id']}")[1]["status"] == "queued"
    finally:
        for job in long:
            _call(port, "POST", f"/v1/jobs/{job['id']}/cancel")
