"""The distributed backend: RQ on a private redis-server, workers started with the project's CLI.

Skipped (with the reason) only when the ``redis-server`` binary is missing.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from app.jobs import IdempotencyConflict, JobNotFound, JobStateError, QueueFull
from tests.app.conftest import job_app, settings_env, spawn, stop, wait_job
from tests.app.test_jobs_embedded import SHORT_RUN


def _flush(url: str) -> None:
    import redis

    redis.Redis.from_url(url).flushdb()


@pytest.fixture
def store(redis_url: str) -> Iterator[Any]:
    from app.jobs.rq_backend import RqJobs

    url = redis_url.rsplit("/", 1)[0] + "/1"  # a database of its own: the workers use /0
    _flush(url)
    jobs = RqJobs(url, queue="store-tests", queue_bound=3, max_attempts=2)
    yield jobs
    jobs.close()


@pytest.fixture(scope="module")
def workers(redis_url: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Two RQ workers (``python -m app worker --processes 2``) on the queue ``rq-tests``."""
    env = settings_env(tmp_path_factory.mktemp("rq"), queue_backend="rq", redis_url=redis_url,
                       rq_queue="rq-tests")
    proc = spawn(["-m", "app", "worker", "--processes", "2"], env)
    try:
        yield redis_url
    finally:
        stop(proc)


def _client(tmp_path: Path, url: str, **settings: Any) -> Any:
    return job_app(tmp_path, queue_backend="rq", redis_url=url, rq_queue="rq-tests",
                   job_workers=0, **settings)


def test_store_submit_get_list_idempotency_bound_delete(store: Any) -> None:
    a, created = store.submit("test", {"x": 1}, idempotency_key="k")
    b, again = store.submit("test", {"x": 1}, idempotency_key="k")
    assert created and not again and a.id == b.id
    with pytest.raises(IdempotencyConflict):
        store.submit("test", {"x": 2}, idempotency_key="k")
    job = store.get(a.id)
    assert job.status == "queued" and job.inputs == {"x": 1} and job.kind == "test"
    store.submit("test", {"x": 3})
    store.submit("test", {"x": 4})
    with pytest.raises(QueueFull):
        store.submit("test", {"x": 5})
    page, total = store.list(limit=2)
    assert total == 3 and len(page) == 2 and page[0].inputs == {"x": 4}
    assert store.list(status="queued", offset=2)[1] == 3
    with pytest.raises(JobStateError, match="not there yet"):
        store.result(a.id)
    assert store.cancel(a.id).status == "cancelled"
    store.delete(a.id)
    with pytest.raises(JobNotFound):
        store.get(a.id)
    assert store.submit("test", {"x": 2}, idempotency_key="k")[1]  # the key is free again
    with pytest.raises(JobNotFound):
        store.get("not-a-uuid")


def test_jobs_through_http_with_cli_workers(tmp_path: Path, workers: str) -> None:
    with _client(tmp_path, workers) as c:
        ok = c.post("/v1/test-jobs", json={"seconds": 0.4, "steps": 8, "plots": True,
                                          "echo": "rq"}).json()
        with c.stream("GET", f"/v1/jobs/{ok['id']}/events") as events:
            blocks = [b for b in events.read().decode().split("\n\n") if b]
        assert blocks[-1].startswith("event: end") and '"status":"succeeded"' in blocks[-1]
        done = wait_job(c, ok["id"])
        assert done["status"] == "succeeded" and done["attempts"] == 1 and done["worker"]
        assert c.get(f"/v1/jobs/{ok['id']}/result").json() == {"slept": 0.4, "echo": "rq"}
        png = c.get(f"/v1/jobs/{ok['id']}/plots/test.png")
        assert png.status_code == 200 and png.content.startswith(b"\x89PNG")

        failing = c.post("/v1/test-jobs", json={"fail": "on request"}).json()
        failed = wait_job(c, failing["id"])
        assert failed["status"] == "failed" and failed["error"] == "on request"

        slow = c.post("/v1/test-jobs", json={"seconds": 20, "steps": 200}).json()
        running = wait_job(c, slow["id"], ("running",), progress=0.01)
        assert 0 < running["progress"] < 1
        assert c.post(f"/v1/jobs/{slow['id']}/cancel").status_code == 202
        assert wait_job(c, slow["id"], timeout=10)["status"] == "cancelled"

        body = {**SHORT_RUN, "settings": {"sample_rate": 10, "plots": False}}
        sim = c.post("/v1/simulations", json=body).json()
        result = wait_job(c, sim["id"], timeout=60)
        assert result["status"] == "succeeded", result
        assert result["outcome"]["verdict"] == "satisfied"  # kept next to the status
        execution = c.get(f"/v1/jobs/{sim['id']}/result").json()["execution"]
        assert execution["ok"] and execution["summary"]["mitl"]["verdict"] == "satisfied"

        assert c.delete(f"/v1/jobs/{ok['id']}").status_code == 204
        assert c.get(f"/v1/jobs/{ok['id']}/plots/test.png").status_code == 404


def test_a_job_over_its_time_limit_fails_with_reason_timeout(tmp_path: Path,
                                                            workers: str) -> None:
    with _client(tmp_path, workers, job_time_limit_s=1) as c:
        job = c.post("/v1/test-jobs", json={"seconds": 30, "steps": 30}).json()
        done = wait_job(c, job["id"], timeout=20)
        assert done["status"] == "failed" and done["error"] == "timeout"


def test_200_short_jobs_all_complete(tmp_path: Path, workers: str) -> None:
    with _client(tmp_path, workers, queue_bound=200) as c:
        for k in range(200):
            assert c.post("/v1/test-jobs", json={"echo": str(k), "steps": 1}).status_code == 202
        deadline = time.monotonic() + 60
        while c.get("/v1/jobs", params={"status": "succeeded", "limit": 1}).json()[
                "total"] < 200:
            assert time.monotonic() < deadline
            time.sleep(0.25)


def test_a_killed_work_horse_is_retried_and_the_job_completes(tmp_path: Path,
                                                              redis_url: str) -> None:
    import os
    import signal

    env = settings_env(tmp_path, queue_backend="rq", redis_url=redis_url, rq_queue="horse")
    worker = spawn(["-m", "app", "worker", "--processes", "1"], env)
    try:
        with job_app(tmp_path, queue_backend="rq", redis_url=redis_url, rq_queue="horse",
                     job_workers=0) as c:
            job = c.post("/v1/test-jobs", json={"seconds": 1.5, "steps": 30}).json()
            wait_job(c, job["id"], ("running",), progress=0.1)
            children = Path(f"/proc/{worker.pid}/task/{worker.pid}/children").read_text().split()
            assert children  # the work horse: the worker forks one per job
            for pid in children:
                os.kill(int(pid), signal.SIGKILL)
            done = wait_job(c, job["id"], timeout=30)
            assert done["status"] == "succeeded" and done["attempts"] == 2, done
    finally:
        stop(worker)


def test_redis_down_is_503_with_retry_after(tmp_path: Path) -> None:
    pytest.importorskip("rq", reason="pip install rq redis (the 'test' extra has them)")
    from tests.app.conftest import free_port

    url = f"redis://127.0.0.1:{free_port()}/0"  # nothing listens there
    with job_app(tmp_path, queue_backend="rq", redis_url=url, job_workers=0) as c:
        r = c.post("/v1/test-jobs", json={})
        assert r.status_code == 503, r.text
        assert r.json()["type"] == "urn:mitl-planner:problem:jobs-unavailable"
        assert r.headers["retry-after"] == "5"
        assert c.get("/v1/jobs").status_code == 503


def test_the_memory_cap_is_on_resident_memory_in_the_work_horse(tmp_path: Path,
                                                                 redis_url: str) -> None:
    # issue 31: RLIMIT_AS in the horse; now the horse's RSS watch fails the job (not retried)
    env = settings_env(tmp_path, queue_backend="rq", redis_url=redis_url, rq_queue="memory",
                       job_memory_mb=400)
    worker = spawn(["-m", "app", "worker", "--processes", "1"], env)
    try:
        with job_app(tmp_path, queue_backend="rq", redis_url=redis_url, rq_queue="memory",
                     job_workers=0, job_memory_mb=400) as c:
            big = c.post("/v1/test-jobs", json={"allocate_mb": 1000, "seconds": 5}).json()
            done = wait_job(c, big["id"], timeout=60)
            assert done["status"] == "failed" and done["attempts"] == 1, done
            assert done["error"].startswith("memory:") and "400 MB" in done["error"], done
            spacious = c.post("/v1/test-jobs", json={"reserve_mb": 3000, "seconds": 0.2}).json()
            assert wait_job(c, spacious["id"], timeout=60)["status"] == "succeeded"
    finally:
        stop(worker)
