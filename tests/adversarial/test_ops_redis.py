"""Redis killed under the RQ backend: submissions answer 503 while it is down, ``/readyz``
says so, every job answered 202 completes once it is back (it persists with appendfsync
always), and the RQ worker pool still stops on SIGTERM after the restart.

Skipped, with the reason, where ``redis-server`` is not installed (``.ci/run`` installs it).
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from tests.adversarial._ops_support import (
    alive,
    descendants,
    free_port,
    get,
    kill_all,
    post,
    running,
    serve,
    server_env,
    start,
    wait_done,
    wait_for,
)


@contextmanager
def _redis(port: int, where: Path) -> Iterator[subprocess.Popen[bytes]]:
    exe = shutil.which("redis-server")
    if exe is None:
        pytest.skip("redis-server is not installed (apt-get install -y redis-server)")
    pytest.importorskip("rq", reason="pip install rq redis (the 'test' extra has them)")
    where.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(
        [exe, "--port", str(port), "--bind", "127.0.0.1", "--dir", str(where), "--save", "",
         "--appendonly", "yes", "--appendfsync", "always", "--protected-mode", "yes"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        import redis

        conn = redis.Redis(port=port)
        wait_for("redis answers", lambda: conn.ping(), timeout=20)
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)


def _submit(port: int, n: int) -> list[str]:
    ids = []
    for _ in range(n):
        status, _, job = post(port, "/v1/test-jobs", {"seconds": 0.05})
        assert status == 202, (status, job)
        ids.append(job["id"])
    return ids


def test_redis_killed_and_restarted_loses_no_accepted_job_and_workers_stop_on_sigterm(
    tmp_path: Path,
) -> None:
    import redis

    rport, port, logs_dir = free_port(), free_port(), tmp_path / "logs"
    url = f"redis://127.0.0.1:{rport}/0"
    settings = {"queue_backend": "rq", "redis_url": url, "rq_queue": "ops-tests"}
    family: set[int] = set()
    pool = None
    first = _redis(rport, tmp_path / "redis")
    first_proc = first.__enter__()
    try:
        server = serve(tmp_path / "data", port, logs_dir, **settings)
        with running(port, server):
            accepted = _submit(port, 3)  # queued: no worker runs yet
            first_proc.send_signal(signal.SIGKILL)
            first_proc.wait(10)
            for _ in range(3):
                status, headers, body = post(port, "/v1/test-jobs", {"seconds": 0.05})
                assert status == 503, (status, body)
                assert int(headers["retry-after"]) >= 1
            status, _, body = get(port, "/readyz")
            assert status == 503, (status, body)
            with _redis(rport, tmp_path / "redis") as second:
                wait_for("ready again", lambda: get(port, "/readyz")[0] == 200)
                accepted += _submit(port, 2)
                pool = start(["-m", "app", "worker", "--processes", "2"],
                             server_env(tmp_path / "data", **settings), logs_dir)
                for job_id in accepted:  # everything accepted before and after the kill
                    assert wait_done(port, job_id, timeout=60)["status"] == "succeeded"
                family = descendants(pool.pid)
                second.send_signal(signal.SIGKILL)  # now under running workers
                second.wait(10)
                time.sleep(3.0)  # the workers meet the dead Redis
            with _redis(rport, tmp_path / "redis"):
                wait_for("ready again", lambda: get(port, "/readyz")[0] == 200)
                late = _submit(port, 2)
                for job_id in late:
                    assert wait_done(port, job_id, timeout=60)["status"] == "succeeded"
                assert redis.Redis(port=rport).ping()
                family |= descendants(pool.pid)
                pool.send_signal(signal.SIGTERM)
                try:
                    pool.wait(30)
                except subprocess.TimeoutExpired:
                    raise AssertionError("the RQ worker pool ignored SIGTERM after the "
                                         "Redis restart") from None
                left = alive(family)
                deadline = time.monotonic() + 10
                while left and time.monotonic() < deadline:
                    time.sleep(0.2)
                    left = alive(left)
                assert not left, f"worker processes left after SIGTERM: {sorted(left)}"
    finally:
        first.__exit__(None, None, None)
        if pool is not None and pool.poll() is None:
            pool.kill()
            pool.wait(5)
        kill_all(family)
