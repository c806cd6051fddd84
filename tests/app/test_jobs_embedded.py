"""The embedded job backend: the SQLite store itself, and the job routes with worker processes."""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from app.jobs import IdempotencyConflict, JobNotFound, JobStateError, QueueFull
from app.jobs.embedded import SqliteJobs
from app.jobs.sqlite_leases import HOST
from tests.app.conftest import job_app, wait_job

WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
      "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}}
SHORT_RUN = {
    "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 8, "time": 5}],
            "period": 10},
    "workspace": WS, "initial": {"position": ["1.6", "2", "0.44"]}, "formula": "G !obs",
    "settings": {"sample_rate": 10},
}


def _problem(r: Any, status: int, kind: str) -> dict[str, Any]:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = r.json()
    assert body["type"] == f"urn:mitl-planner:problem:{kind}", body
    return body


@pytest.fixture
def store(tmp_path: Path) -> SqliteJobs:
    return SqliteJobs(tmp_path / "jobs.sqlite", queue_bound=5, max_attempts=2, lease_s=1.0,
                      retention_s=60)


# -- the store --------------------------------------------------------------------------------


def test_wal_and_a_recent_sqlite(store: SqliteJobs) -> None:
    assert tuple(int(x) for x in sqlite3.sqlite_version.split(".")) >= (3, 35)
    (mode,) = store._conn().execute("PRAGMA journal_mode").fetchone()
    assert mode == "wal"


def test_submit_get_list_and_paging(store: SqliteJobs) -> None:
    ids = [store.submit("test", {"n": k})[0].id for k in range(4)]
    job = store.get(ids[0])
    assert job.status == "queued" and job.inputs == {"n": 0} and job.attempts == 0
    page, total = store.list(limit=3)
    assert total == 4 and [j.id for j in page] == ids[::-1][:3]
    rest, _ = store.list(limit=3, offset=3)
    assert [j.id for j in rest] == [ids[0]]
    assert store.list(status="running") == ([], 0)
    with pytest.raises(JobNotFound):
        store.get("nope")


def test_idempotency_same_body_same_job_other_body_conflict(store: SqliteJobs) -> None:
    a, created = store.submit("test", {"x": 1}, idempotency_key="k")
    b, again = store.submit("test", {"x": 1}, idempotency_key="k")
    assert created and not again and a.id == b.id
    with pytest.raises(IdempotencyConflict) as info:
        store.submit("test", {"x": 2}, idempotency_key="k")
    assert info.value.job_id == a.id
    store.delete(a.id)  # a deleted job frees its key
    assert store.submit("test", {"x": 2}, idempotency_key="k")[1]


def test_queue_bound(store: SqliteJobs) -> None:
    for k in range(5):
        store.submit("test", {"n": k})
    with pytest.raises(QueueFull) as info:
        store.submit("test", {"n": 5})
    assert info.value.retry_after > 0
    store.claim("w:1")  # one leaves the queue: room for one more
    store.submit("test", {"n": 5})


def test_claims_are_atomic_across_threads(tmp_path: Path) -> None:
    store = SqliteJobs(tmp_path / "jobs.sqlite", queue_bound=1000)
    ids = {store.submit("test", {"n": k})[0].id for k in range(60)}
    got: list[str] = []
    lock = threading.Lock()

    def worker(name: str) -> None:
        while (claimed := store.claim(name)) is not None:
            with lock:
                got.append(claimed[0])

    threads = [threading.Thread(target=worker, args=(f"w:{k}",)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(got) == sorted(ids)  # every job once, none twice


def test_claim_finish_result_and_artifacts(store: SqliteJobs) -> None:
    job, _ = store.submit("test", {"n": 1})
    with pytest.raises(JobStateError, match="not there yet"):
        store.result(job.id)
    claimed = store.claim("w:1")
    assert claimed == (job.id, "test", {"n": 1})
    assert store.heartbeat(job.id, "w:1", 0.5) == "ok"
    assert store.get(job.id).progress == 0.5
    assert store.heartbeat(job.id, "w:2", 0.7) == "lost"  # not the owner
    with pytest.raises(JobStateError, match="running"):
        store.delete(job.id)
    assert store.finish(job.id, "w:1", {"answer": 42}, {"a.png": b"\x89PNG"})
    done = store.get(job.id)
    assert done.status == "succeeded" and done.progress == 1 and done.artifacts == ["a.png"]
    assert done.expires_at is not None and done.expires_at > time.time()
    assert store.result(job.id) == {"answer": 42}
    assert store.artifact(job.id, "a.png") == b"\x89PNG"
    with pytest.raises(JobNotFound):
        store.artifact(job.id, "b.png")
    store.delete(job.id)
    with pytest.raises(JobNotFound):
        store.result(job.id)


def test_cancel(store: SqliteJobs) -> None:
    queued, _ = store.submit("test", {})
    assert store.cancel(queued.id).status == "cancelled"
    running, _ = store.submit("test", {})
    store.claim("w:1")
    job = store.cancel(running.id)
    assert job.status == "running" and job.cancel_requested
    assert store.heartbeat(running.id, "w:1", 0.1) == "cancel"
    store.end(running.id, "w:1", "cancelled", None)
    done, _ = store.submit("test", {})
    store.claim("w:1")
    store.finish(done.id, "w:1", None, {})
    with pytest.raises(JobStateError, match="succeeded"):
        store.cancel(done.id)


def test_a_lapsed_lease_requeues_then_fails_with_the_reason(store: SqliteJobs) -> None:
    job, _ = store.submit("test", {})
    store.claim("elsewhere:1")
    assert store.recover() == 0  # the lease still runs
    time.sleep(1.1)
    assert store.recover() == 1
    again = store.get(job.id)
    assert again.status == "queued" and again.attempts == 1 and "lease" in (again.error or "")
    store.claim("elsewhere:1")
    time.sleep(1.1)
    store.recover()
    failed = store.get(job.id)
    assert failed.status == "failed" and failed.attempts == 2
    assert "gave up after 2 attempt(s)" in (failed.error or "")


def test_a_dead_process_on_this_host_is_noticed_before_its_lease_ends(tmp_path: Path) -> None:
    import subprocess

    store = SqliteJobs(tmp_path / "jobs.sqlite", lease_s=600)
    proc = subprocess.Popen(["true"])
    proc.wait()
    job, _ = store.submit("test", {})
    store.claim(f"{HOST}:{proc.pid}")
    assert store.recover() == 1
    assert store.get(job.id).status == "queued"


def test_retention_purges_finished_jobs(tmp_path: Path) -> None:
    store = SqliteJobs(tmp_path / "jobs.sqlite", retention_s=0.01)
    job, _ = store.submit("test", {})
    kept, _ = store.submit("test", {})
    store.claim("w:1")
    store.finish(job.id, "w:1", {"r": 1}, {"x.svg": b"<svg/>"})
    time.sleep(0.05)
    with pytest.raises(JobNotFound):  # past its retention: gone, even before the purge
        store.get(job.id)
    assert store.list()[1] == 1
    assert store.purge() == 1
    assert store.get(kept.id).status == "queued"  # only finished jobs expire
    (n,) = store._conn().execute("SELECT count(*) FROM artifacts").fetchone()
    assert n == 0


# -- the routes, with worker processes --------------------------------------------------------


def test_jobs_through_http(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=2) as c:
        r = c.post("/v1/test-jobs", json={"seconds": 1.0, "steps": 10, "plots": True,
                                         "echo": "hi"})
        assert r.status_code == 202, r.text
        job = r.json()
        assert r.headers["location"] == f"/v1/jobs/{job['id']}"
        assert job["status"] == "queued" and job["inputs"]["echo"] == "hi"
        with c.stream("GET", f"/v1/jobs/{job['id']}/events") as events:
            assert events.headers["content-type"].startswith("text/event-stream")
            text = events.read().decode()
        blocks = [b for b in text.split("\n\n") if b]
        assert blocks[-1].startswith("event: end") and '"status":"succeeded"' in blocks[-1]
        assert len(blocks) >= 3  # progress came through on the way
        # progress events carry the progress, not the whole job (issue 19, case 8); a status
        # change still sends the whole job
        names = [b.split("\n", 1)[0] for b in blocks]
        assert "event: progress" in names and names[0] == "event: job"
        for b in blocks:
            data = json.loads(b.split("data: ", 1)[1])
            if b.startswith("event: progress"):
                assert set(data) == {"id", "status", "progress"}
                assert data["status"] == "running" and 0 <= data["progress"] <= 1
            else:
                assert {"id", "links", "status", "attempts"} <= set(data)
        done = wait_job(c, job["id"])
        assert done["status"] == "succeeded" and done["progress"] == 1 and done["attempts"] == 1
        assert c.get(f"/v1/jobs/{job['id']}/result").json() == {"slept": 1.0, "echo": "hi"}
        png = c.get(f"/v1/jobs/{job['id']}/plots/test.png")
        assert png.status_code == 200 and png.headers["content-type"] == "image/png"
        assert png.content.startswith(b"\x89PNG")
        svg = c.get(f"/v1/jobs/{job['id']}/plots/test.svg")
        assert svg.headers["content-type"].startswith("image/svg+xml")
        _problem(c.get(f"/v1/jobs/{job['id']}/plots/nope.png"), 404, "not-found")
        assert done["links"]["plots"] == [f"/v1/jobs/{job['id']}/plots/test.png",
                                          f"/v1/jobs/{job['id']}/plots/test.svg"]

        failing = c.post("/v1/test-jobs", json={"fail": "on request"}).json()
        failed = wait_job(c, failing["id"])
        assert failed["status"] == "failed" and failed["error"] == "on request"
        body = _problem(c.get(f"/v1/jobs/{failing['id']}/result"), 409, "job-state")
        assert body["job_status"] == "failed" and "on request" in body["detail"]

        slow = c.post("/v1/test-jobs", json={"seconds": 20, "steps": 200}).json()
        wait_job(c, slow["id"], ("running",), progress=0.01)
        _problem(c.delete(f"/v1/jobs/{slow['id']}"), 409, "job-state")
        r = c.post(f"/v1/jobs/{slow['id']}/cancel")
        assert r.status_code in (200, 202) and r.json()["cancel_requested"]
        assert wait_job(c, slow["id"], timeout=5)["status"] == "cancelled"
        _problem(c.post(f"/v1/jobs/{job['id']}/cancel"), 409, "job-state")

        listed = c.get("/v1/jobs", params={"limit": 2}).json()
        assert listed["total"] == 3 and len(listed["items"]) == 2 and listed["next_offset"] == 2
        assert [j["status"] for j in c.get("/v1/jobs?status=failed").json()["items"]] == [
            "failed"]
        _problem(c.get("/v1/jobs?status=lost"), 422, "validation")

        assert c.delete(f"/v1/jobs/{job['id']}").status_code == 204
        _problem(c.get(f"/v1/jobs/{job['id']}"), 404, "not-found")
        _problem(c.get(f"/v1/jobs/{job['id']}/result"), 404, "not-found")
        _problem(c.get(f"/v1/jobs/{job['id']}/events"), 404, "not-found")


def test_simulation_job_runs_the_simulation(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=1) as c:
        r = c.post("/v1/simulations", json=SHORT_RUN, headers={"Idempotency-Key": "sim-1"})
        assert r.status_code == 202, r.text
        job = r.json()
        assert job["kind"] == "simulation" and job["inputs"]["cycles"] == 1
        assert "limits" not in job["inputs"]
        again = c.post("/v1/simulations", json=SHORT_RUN, headers={"Idempotency-Key": "sim-1"})
        assert again.status_code == 202 and again.json()["id"] == job["id"]
        assert again.headers["idempotent-replayed"] == "true"
        other = {**SHORT_RUN, "cycles": 2}
        body = _problem(c.post("/v1/simulations", json=other,
                               headers={"Idempotency-Key": "sim-1"}), 409,
                        "idempotency-conflict")
        assert body["job_id"] == job["id"]
        done = wait_job(c, job["id"], timeout=60)
        assert done["status"] == "succeeded", done
        result = c.get(f"/v1/jobs/{job['id']}/result").json()
        assert result["plan"] is None and result["simulated_time"] == 5.0
        execution = result["execution"]
        assert execution["ok"] is True
        assert execution["summary"]["mitl"]["verdict"] == "satisfied"
        assert execution["samples"] is None  # only with settings.include_samples
        assert result["outcome"]["verdict"] == "satisfied"
        assert done["outcome"] == {"verdict": "satisfied", "failed_verdict": None,
                                   "time": None, "cause": None, "numerics": "converged",
                                   "advice": None}
        names = {"workspace", "tracking", "tube", "inputs", "funnels"}
        assert {p.rsplit("/", 1)[1] for p in done["links"]["plots"]} == {
            f"{n}.png" for n in names}  # SVGs only with settings.plot_formats
        png = c.get(f"/v1/jobs/{job['id']}/plots/tracking.png")
        assert png.status_code == 200 and png.content.startswith(b"\x89PNG")
        assert c.get(f"/v1/jobs/{job['id']}/plots/funnels.svg").status_code == 404


def test_simulation_limits_are_refused_with_a_problem(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=0) as c:
        # 10^6 s of simulated time: 100000 cycles of a 10 s period.
        body = _problem(c.post("/v1/simulations", json={**SHORT_RUN, "cycles": 100_000}),
                        422, "simulation-too-long")
        assert "999995 s" in body["detail"] and "3600 s" in body["detail"]
        body = _problem(c.post("/v1/simulations", json={**SHORT_RUN, "max_duration_s": 1e6}),
                        422, "simulation-too-long")
        assert "server's limit" in body["detail"]
        _problem(c.post("/v1/simulations", json={**SHORT_RUN, "max_duration_s": 2}),
                 422, "simulation-too-long")
        _problem(c.post("/v1/simulations", json={"workspace": WS}), 422, "validation")
        _problem(c.post("/v1/simulations", json={**SHORT_RUN, "formula": "F[0,5] (green"}),
                 422, "formula-syntax")
        bad_run = {**SHORT_RUN, "run": {"prefix": [{"region": 99, "time": 0}],
                                        "cycle": [{"region": 8, "time": 5}], "period": 10}}
        _problem(c.post("/v1/simulations", json=bad_run), 422, "workspace-invalid")
        _problem(c.post("/v1/simulations", json={"plan": {"workspace": WS,
                                                          "formula": "F[0,5] (green"}}),
                 422, "formula-syntax")


def test_queue_bound_answers_429_with_retry_after(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=0, queue_bound=2) as c:
        for _ in range(2):
            assert c.post("/v1/test-jobs", json={}).status_code == 202
        r = c.post("/v1/test-jobs", json={})
        _problem(r, 429, "queue-full")
        assert int(r.headers["retry-after"]) > 0


def test_test_jobs_are_refused_unless_enabled(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=0, enable_test_jobs=0) as c:
        _problem(c.post("/v1/test-jobs", json={}), 404, "not-found")
        assert "/v1/test-jobs" not in c.get("/openapi.json").json()["paths"]


def test_api_key_guards_the_job_routes(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=0, api_key="s3cret") as c:
        _problem(c.get("/v1/jobs"), 401, "unauthorized")
        _problem(c.post("/v1/simulations", json=SHORT_RUN), 401, "unauthorized")
        assert c.get("/v1/jobs", headers={"X-API-Key": "s3cret"}).status_code == 200


def test_the_worker_command_adds_capacity_against_the_same_data_dir(tmp_path: Path) -> None:
    from tests.app.conftest import settings_env, spawn, stop

    worker = spawn(["-m", "app", "worker", "--processes", "1"], settings_env(tmp_path))
    try:
        with job_app(tmp_path, job_workers=0) as c:  # the server runs no worker itself
            job = c.post("/v1/test-jobs", json={"seconds": 0.2}).json()
            done = wait_job(c, job["id"], timeout=30)
            assert done["status"] == "succeeded"
            assert done["worker"].rsplit(":", 1)[1] != str(worker.pid)  # one of its children
    finally:
        stop(worker)
    assert worker.returncode == 0


def test_non_finite_numbers_are_a_validation_problem(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=0) as c:
        text = ('{"plan": {"workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5"}, '
                '"formula": "F green", "options": {"alpha": NaN}}}')
        r = c.post("/v1/simulations", content=text,
                   headers={"content-type": "application/json"})
        _problem(r, 422, "validation")
        body = {**SHORT_RUN, "settings": {"gains": {"rho_s_inf": float("inf")}}}
        r = c.post("/v1/simulations", content=json.dumps(body),
                   headers={"content-type": "application/json"})
        _problem(r, 422, "validation")


def test_a_huge_list_offset_is_a_422_not_a_500(tmp_path: Path) -> None:
    # schemathesis found it: an offset past SQLite's 64-bit integers overflowed in the query
    with job_app(tmp_path, job_workers=0) as c:
        body = _problem(c.get("/v1/jobs?offset=92239478244020017236633714688"), 422,
                        "validation")
        assert "offset" in body["detail"]
        assert c.get("/v1/jobs?offset=1000000000").json()["items"] == []
