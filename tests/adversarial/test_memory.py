"""A job's worker memory is capped (``MITL_JOB_MEMORY_MB``): a job past the cap fails with
the reason ``memory`` and is not requeued (issue 20, case 3: a simulation took a worker past
5.3 GB, and was then requeued to do it again). The cap is on resident memory, not on address
space (issue 31: ``RLIMIT_AS`` at 600 MB failed every simulation at the import of
libllvmlite.so), and a cap below what a worker needs at rest is refused at start. The test
job kind holds ``allocate_mb`` (resident) and ``reserve_mb`` (address space only); loopback
only; bounded waits."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.adversarial._live import replay, request, server

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with server(tmp_path_factory.mktemp("memory"), job_workers=1, job_memory_mb=400,
                enable_test_jobs=1, job_preload=0) as base:
        yield base


def _wait(url: str, job_id: str) -> dict[str, Any]:
    for _ in range(240):  # a bound, not a timing assertion: at most 120 s
        job: dict[str, Any] = json.loads(request(url, "GET", f"/v1/jobs/{job_id}").body)
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.5)
    raise AssertionError(f"job {job_id} did not end")


def test_a_job_over_the_memory_cap_fails_and_is_not_requeued(url: str) -> None:
    out = replay(url, "POST", "/v1/test-jobs", {"allocate_mb": 1000, "seconds": 5})
    assert out.status == 202, out.body[:300]
    job = _wait(url, out.problem["id"])
    assert job["status"] == "failed", job
    assert job["error"].startswith("memory:") and "400 MB" in job["error"], job["error"]
    assert job["attempts"] == 1, job  # not retried


def test_a_job_under_the_cap_runs_and_the_worker_serves_again(url: str) -> None:
    out = replay(url, "POST", "/v1/test-jobs", {"allocate_mb": 50, "seconds": 0.2})
    assert out.status == 202, out.body[:300]
    job = _wait(url, out.problem["id"])
    assert job["status"] == "succeeded", job


def test_address_space_is_not_capped(url: str) -> None:
    # 3 GB reserved, never written: no memory used, so the job runs (RLIMIT_AS refused it)
    out = replay(url, "POST", "/v1/test-jobs", {"reserve_mb": 3000, "seconds": 0.2})
    assert out.status == 202, out.body[:300]
    job = _wait(url, out.problem["id"])
    assert job["status"] == "succeeded", job


def test_a_cap_below_a_worker_at_rest_is_refused_at_start(tmp_path: Path) -> None:
    from app.jobs.memory import MIN_JOB_MEMORY_MB

    env = {**os.environ, "MITL_DATA_DIR": str(tmp_path), "MITL_JOB_MEMORY_MB": "300"}
    done = subprocess.run([sys.executable, "-m", "app", "serve", "--port", "1"], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 3, done.stderr
    assert "MITL_JOB_MEMORY_MB: 300 MB is below what a job worker needs at rest" in done.stderr
    assert f"at least {MIN_JOB_MEMORY_MB}" in done.stderr and "Traceback" not in done.stderr


def test_the_floor_is_above_a_preloaded_worker_at_rest() -> None:
    # the floor is a measurement: a worker with the simulation stack loaded, idle
    from app.jobs.memory import MIN_JOB_MEMORY_MB

    code = ("from app.jobs.runners import preload; preload(); "
            "from app.jobs.memory import rss_bytes; print(rss_bytes() >> 20)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, check=True)
    rest_mb = int(done.stdout.split()[-1])
    print(f"a preloaded worker rests at {rest_mb} MB resident (floor {MIN_JOB_MEMORY_MB} MB)")
    assert 100 < rest_mb < MIN_JOB_MEMORY_MB


def test_the_watch_fails_a_job_in_its_own_process() -> None:
    # the in-process guard alone (no supervisor): the job's thread gets a MemoryError
    from app.jobs.memory import RssWatch, rss_bytes

    base = (rss_bytes() or 0) >> 20
    held = []
    with pytest.raises(MemoryError), RssWatch(base + 100) as watch:
        for _ in range(2000):  # at most 2 GB; the watch stops it near 100 MB more
            block = bytearray(1 << 20)
            block[::4096] = b"\1" * 256
            held.append(block)
            time.sleep(0.002)
    assert watch.tripped is not None and watch.tripped.startswith("memory:")
    assert len(held) < 1000


def test_a_job_deaf_to_its_memory_error_is_ended_without_a_retry(tmp_path: Path) -> None:
    # the last resort: a job that swallows the MemoryError (or sits in compiled code) is still
    # over the cap after the grace: on_hard records the failure, the process exits with 75
    mark = tmp_path / "reason"
    code = f"""
import time
from app.jobs.memory import RssWatch, rss_bytes
held = []
def record(reason):
    open({str(mark)!r}, "w").write(reason)
with RssWatch(((rss_bytes() or 0) >> 20) + 60, record, grace_s=0.5):
    while True:
        try:
            while len(held) < 200:
                block = bytearray(1 << 20); block[::4096] = b"\\1" * 256; held.append(block)
            time.sleep(0.01)
        except MemoryError:
            pass  # deaf
"""
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, timeout=60)
    from app.jobs.memory import EXIT_MEMORY

    assert done.returncode == EXIT_MEMORY
    assert mark.read_text().startswith("memory:")
