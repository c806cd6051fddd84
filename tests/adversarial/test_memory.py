"""A job's worker memory is capped (``MITL_JOB_MEMORY_MB``): a job past the cap fails with
the reason ``memory`` and is not requeued (issue 20, case 3: a simulation took a worker past
5.3 GB, and was then requeued to do it again). The test job kind holds ``allocate_mb``;
loopback only; bounded waits."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from typing import Any

import pytest

from tests.adversarial._live import replay, request, server


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with server(tmp_path_factory.mktemp("memory"), job_workers=1, job_memory_mb=200,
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
    assert job["error"].startswith("memory:") and "200 MB" in job["error"], job["error"]
    assert job["attempts"] == 1, job  # not retried


def test_a_job_under_the_cap_runs_and_the_worker_serves_again(url: str) -> None:
    out = replay(url, "POST", "/v1/test-jobs", {"allocate_mb": 50, "seconds": 0.2})
    assert out.status == 202, out.body[:300]
    job = _wait(url, out.problem["id"])
    assert job["status"] == "succeeded", job
