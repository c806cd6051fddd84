"""Limits an operator expects: slow headers and bodies are cut off, connections and event
streams are capped, and event streams wait for changes instead of polling the whole job.

Loopback only, bounded in count and time; the servers are ``python -m app serve``.
"""

from __future__ import annotations

import asyncio
import http.client
import socket
import time
from pathlib import Path
from typing import Any

from app.jobs.embedded import SqliteJobs
from tests.adversarial._ops_support import (
    Trickle,
    free_port,
    get,
    healthz_ms,
    post,
    running,
    serve,
    wait_for,
)

SLOW = 200  # slowloris connections


def test_slowloris_headers_are_cut_off_and_health_answers(tmp_path: Path) -> None:
    port = free_port()
    server = serve(tmp_path / "data", port, tmp_path / "logs", header_timeout_s=3,
                   job_workers=0)
    with running(port, server), Trickle(port, SLOW, every=0.5, for_s=60) as slow:
        for _ in range(3):  # the server answers while they trickle (not stalled)
            healthz_ms(port, timeout=10)
        wait_for("the server closes every slow connection",
                 lambda: len(slow.closed) == SLOW, timeout=45, every=0.5)
        healthz_ms(port, timeout=10)


def test_slow_bodies_are_cut_off_with_408(tmp_path: Path) -> None:
    port = free_port()
    server = serve(tmp_path / "data", port, tmp_path / "logs", body_timeout_s=3,
                   job_workers=0)
    with running(port, server), Trickle(port, 50, every=0.5, for_s=60, body=True) as slow:
        healthz_ms(port, timeout=10)
        wait_for("the server closes every slow body",
                 lambda: len(slow.closed) == 50, timeout=45, every=0.5)
        healthz_ms(port, timeout=10)


def _answer(sock: socket.socket, path: str) -> bytes:
    sock.sendall(f"GET {path} HTTP/1.1\r\nhost: x\r\n\r\n".encode())
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = sock.recv(4096)
        if not chunk:
            break
        data += chunk
    return data


def test_connections_beyond_the_cap_are_answered_503_and_closed(tmp_path: Path) -> None:
    port = free_port()
    server = serve(tmp_path / "data", port, tmp_path / "logs", max_connections=20,
                   header_timeout_s=60, job_workers=0)
    with running(port, server):
        held = [socket.create_connection(("127.0.0.1", port), timeout=10) for _ in range(20)]
        try:
            time.sleep(0.5)
            # Beyond the cap, the reserved lane: health only, anything else 503 and closed.
            with socket.create_connection(("127.0.0.1", port), timeout=10) as lane:
                assert _answer(lane, "/healthz").startswith(b"HTTP/1.1 200")
            with socket.create_connection(("127.0.0.1", port), timeout=10) as lane:
                answer = _answer(lane, "/v1/examples/paper")
                assert answer.startswith(b"HTTP/1.1 503"), answer
                assert b"retry-after: 1" in answer.lower()
            lanes = [socket.create_connection(("127.0.0.1", port), timeout=10)
                     for _ in range(20)]
            try:  # the lane full too: 503 at once, closed
                time.sleep(0.5)
                extra = socket.create_connection(("127.0.0.1", port), timeout=10)
                with extra:
                    answer = extra.recv(4096)
                    assert answer.startswith(b"HTTP/1.1 503"), answer
                    assert b"retry-after: 1" in answer.lower()
                    assert extra.recv(4096) == b""  # and closed
            finally:
                for s in lanes:
                    s.close()
        finally:
            for s in held:
                s.close()
        wait_for("the server answers again", lambda: healthz_ms(port, timeout=10))


def test_one_client_cannot_fill_the_server_and_health_is_answered(tmp_path: Path) -> None:
    """Issue 20, case 5: 1,000 idle sockets from one address made /healthz answer 503."""
    port = free_port()
    server = serve(tmp_path / "data", port, tmp_path / "logs", max_connections=50,
                   max_connections_per_client=10, header_timeout_s=60, job_workers=0)
    with running(port, server):
        held = [socket.create_connection(("127.0.0.1", port), timeout=10) for _ in range(60)]
        try:
            # 10 are the client's; the rest are in the lane, whose headers are due within 1 s
            # (408, closed): the client holds no more than its share.
            closed: set[int] = set()

            def cut_off() -> bool:
                for k, s in enumerate(held[10:]):
                    if k in closed:
                        continue
                    s.settimeout(0.01)
                    try:
                        while s.recv(4096):
                            pass
                        closed.add(k)  # read to its end: closed by the server
                    except TimeoutError:
                        pass
                    except OSError:
                        closed.add(k)
                return len(closed) == 50

            wait_for("the lane's idle sockets are cut off", cut_off, timeout=30, every=0.5)
            for _ in range(10):
                healthz_ms(port, timeout=10)
            status, _, body = get(port, "/v1/examples/paper")
            assert status == 503 and "limit per client" in body["detail"], (status, body)
        finally:
            for s in held:
                s.close()
        status, _, _ = get(port, "/v1/examples/paper")
        assert status == 200


def _open_stream(port: int, job_id: str) -> tuple[http.client.HTTPConnection, Any]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    conn.request("GET", f"/v1/jobs/{job_id}/events")
    return conn, conn.getresponse()


def test_event_streams_beyond_the_cap_get_429(tmp_path: Path) -> None:
    port = free_port()
    server = serve(tmp_path / "data", port, tmp_path / "logs", max_event_streams=3)
    with running(port, server):
        status, _, job = post(port, "/v1/test-jobs", {"seconds": 30, "steps": 30})
        assert status == 202
        streams = [_open_stream(port, job["id"]) for _ in range(3)]
        try:
            for _, response in streams:
                assert response.status == 200
                assert response.readline().startswith(b"event: ")
            status, headers, problem = get(port, f"/v1/jobs/{job['id']}/events")
            assert status == 429, (status, problem)
            assert problem["type"] == "urn:mitl-planner:problem:too-many-streams"
            assert int(headers["retry-after"]) >= 1
            assert get(port, "/healthz")[0] == 200
            conn, _ = streams.pop()
            conn.close()  # a slot is given back when its client leaves

            def reopened() -> bool:
                conn, response = _open_stream(port, job["id"])
                streams.append((conn, response))
                return bool(response.status == 200)

            wait_for("a stream opens again", reopened, timeout=20, every=0.5)
        finally:
            for conn, _ in streams:
                conn.close()
            post(port, f"/v1/jobs/{job['id']}/cancel", {})


class _Counting(SqliteJobs):
    """A store that counts full job reads."""

    gets = 0

    def get(self, job_id: str) -> Any:
        type(self).gets += 1
        return super().get(job_id)


def test_streams_read_the_job_only_when_it_changes(tmp_path: Path) -> None:
    """50 streams follow a job that does not change for 2 s: the job is read about once per
    stream, not 8 times a second per stream (the old polling); a change wakes them all."""
    store = _Counting(tmp_path / "jobs.sqlite", lease_s=30)
    job, _ = store.submit("test", {"seconds": 1})
    assert store.claim("w:1") is not None
    n = 50

    async def follow(seen: list[int], k: int) -> None:
        async for event in store.events(job.id, interval_s=0.1):
            seen[k] += 1
            if event.done:
                return

    async def main() -> None:
        seen = [0] * n
        tasks = [asyncio.create_task(follow(seen, k)) for k in range(n)]
        await asyncio.sleep(2.0)
        quiet = _Counting.gets
        assert seen == [1] * n
        assert quiet <= 3 * n, f"{quiet} reads of an unchanged job by {n} streams in 2 s"
        await asyncio.to_thread(store.heartbeat, job.id, "w:1", 0.5)
        await asyncio.to_thread(store.finish, job.id, "w:1", {"ok": True}, {})
        await asyncio.wait_for(asyncio.gather(*tasks), 30)
        assert all(count >= 2 for count in seen), seen

    asyncio.run(main())
    store.close()
