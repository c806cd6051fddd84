"""Fault tests of the embedded backend, each with its expected outcome.

* the server is killed (SIGKILL) while a job runs, then restarted: the job is requeued and
  completes (or, out of attempts, fails with the reason); no accepted job disappears;
* a worker process is killed mid-job: the job is requeued and completes;
* a job over its time limit: killed, failed with reason "timeout";
* 200 short jobs submitted at once (queue bound 200, 2 workers): all complete.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.app.conftest import free_port, job_app, settings_env, spawn, stop, wait_job


def _serve(data_dir: Path, port: int, **settings: Any) -> Any:
    env = settings_env(data_dir, job_workers=1, **settings)
    proc = spawn(["-m", "uvicorn", "app.main:app", "--host", "127.0.0.1", "--port", str(port),
                  "--log-level", "warning"], env)
    deadline = time.monotonic() + 30
    while True:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            stop(proc)
            logs = "".join(p.read_text() for p in data_dir.glob("*.log"))
            raise AssertionError(f"the server did not start: {logs}")
        time.sleep(0.1)


@pytest.mark.parametrize(("attempts", "outcome"), [(3, "succeeded"), (1, "failed")])
def test_server_killed_while_a_job_runs(tmp_path: Path, attempts: int, outcome: str) -> None:
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    server = _serve(tmp_path, port, job_max_attempts=attempts)
    try:
        with httpx.Client(base_url=base, timeout=10) as c:
            running = c.post("/v1/test-jobs", json={"seconds": 1.5, "steps": 30}).json()
            queued = [c.post("/v1/test-jobs", json={"seconds": 0.05}).json()["id"]
                      for _ in range(3)]
            wait_job(c, running["id"], ("running",), progress=0.05)
        server.send_signal(signal.SIGKILL)
        server.wait(10)
    finally:
        stop(server)
    server = _serve(tmp_path, port, job_max_attempts=attempts)
    try:
        with httpx.Client(base_url=base, timeout=10) as c:
            job = wait_job(c, running["id"], timeout=30)
            assert job["status"] == outcome, job
            if outcome == "succeeded":
                assert job["attempts"] == 2  # requeued once, then completed
            else:
                assert job["attempts"] == 1 and "gave up after 1 attempt" in job["error"]
                assert "died" in job["error"] or "lease" in job["error"]
            for job_id in queued:  # accepted before the crash: none lost
                assert wait_job(c, job_id, timeout=30)["status"] == "succeeded"
            assert c.get("/v1/jobs").json()["total"] == 4
    finally:
        stop(server)


def test_a_worker_killed_mid_job_is_replaced_and_the_job_completes(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=1) as c:
        job = c.post("/v1/test-jobs", json={"seconds": 1.0, "steps": 20}).json()
        running = wait_job(c, job["id"], ("running",), progress=0.1)
        pid = int(running["worker"].rsplit(":", 1)[1])
        os.kill(pid, signal.SIGKILL)
        done = wait_job(c, job["id"], timeout=30)
        assert done["status"] == "succeeded" and done["attempts"] == 2
        assert done["worker"] != running["worker"]  # a new worker process took it


def test_a_job_over_its_time_limit_is_killed_with_reason_timeout(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=1, job_time_limit_s=0.5) as c:
        job = c.post("/v1/test-jobs", json={"seconds": 30, "steps": 3}).json()
        done = wait_job(c, job["id"], timeout=20)  # the job would sleep 30 s
        assert done["status"] == "failed" and done["error"] == "timeout"
        assert done["attempts"] == 1
        after = c.post("/v1/test-jobs", json={}).json()  # the worker was replaced
        assert wait_job(c, after["id"], timeout=20)["status"] == "succeeded"


def test_200_short_jobs_all_complete(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=2, queue_bound=200) as c:
        ids = []
        for k in range(200):
            r = c.post("/v1/test-jobs", json={"echo": str(k), "steps": 1})
            assert r.status_code == 202, r.text
            ids.append(r.json()["id"])
        deadline = time.monotonic() + 60
        while c.get("/v1/jobs", params={"status": "succeeded", "limit": 1}).json()[
                "total"] < 200:
            assert time.monotonic() < deadline, c.get("/v1/jobs?limit=1").json()["total"]
            time.sleep(0.2)
        for k, job_id in enumerate(ids[:5]):
            assert c.get(f"/v1/jobs/{job_id}/result").json()["echo"] == str(k)
        items = c.get("/v1/jobs", params={"limit": 200}).json()["items"]
        assert all(j["attempts"] == 1 for j in items)  # each claimed exactly once
