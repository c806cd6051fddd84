"""Big results are refused before they are accepted, and the samples are a resource of their
own (NDJSON), so a result stays small and is served as stored.

Cases of issue 20 (2, and 8's ``cycles: 100000``): 16 agents at 1,000 Hz with the samples
stored a 146 MB result whose every GET stalled the server for 41 s; a plan body with 100,000
cycles was accepted and failed later. Loopback only; bounded waits.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from typing import Any

import pytest

from tests.adversarial._live import replay, request, server
from tests.adversarial.test_inputs import PAPER_PLAN

SIXTEEN = [{"grasp": {"offset": [round(-0.2 + 0.4 * k / 15, 4), 0, 0]}} for k in range(16)]
SMALL_RUN = {"run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": "3"}],
                     "period": "6"},
             "workspace": {"cells": [2, 1], "l_hat": "0.1", "l0": "0.5", "labels": {"2": ["p"]}},
             "cycles": 1,
             "settings": {"sample_rate": 5, "plots": False, "include_samples": True}}


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A server with one job worker that keeps at most 10 sample numbers in a result."""
    with server(tmp_path_factory.mktemp("results"), job_workers=1,
                max_inline_sample_values=10) as base:
        yield base


def _total(url: str) -> int:
    listing = request(url, "GET", "/v1/jobs")
    assert listing.status == 200
    total: int = json.loads(listing.body)["total"]
    return total


def test_samples_too_large_are_refused_before_any_202(url: str) -> None:
    before = _total(url)
    body = {"plan": PAPER_PLAN, "cycles": 1,
            "settings": {"sample_rate": 1000, "include_samples": True, "agents": SIXTEEN,
                         "plots": False}}
    for extra in ({}, {"max_duration_s": 80}):
        out = replay(url, "POST", "/v1/simulations", {**body, **extra}, timeout=30)
        assert out.status == 422, (out.status, out.body[:300])
        p = out.problem
        assert p["type"] == "urn:mitl-planner:problem:result-too-large"
        assert p["bound"] == "max_result_bytes" and p["limit"] == 256 << 20
        assert p["estimate"] > p["limit"] and "16 agents" in p["detail"]
        assert not out.stalled
    assert _total(url) == before  # nothing was stored
    ok = replay(url, "POST", "/v1/simulations", {
        **body, "settings": {**body["settings"], "include_samples": False}}, timeout=30)
    assert ok.status == 202  # without the samples, the same simulation is accepted
    request(url, "POST", f"/v1/jobs/{ok.problem['id']}/cancel")


def test_cycles_over_the_limit_are_refused_at_submission(url: str) -> None:
    out = replay(url, "POST", "/v1/simulations", {"plan": PAPER_PLAN, "cycles": 100_000})
    assert out.status == 422, (out.status, out.body[:300])
    assert out.problem["type"] == "urn:mitl-planner:problem:simulation-too-long"
    assert "99999 x 5 s" in out.problem["detail"]


def _wait(url: str, job_id: str) -> dict[str, Any]:
    for _ in range(600):  # a bound, not a timing assertion: at most 300 s
        job: dict[str, Any] = json.loads(request(url, "GET", f"/v1/jobs/{job_id}").body)
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.5)
    raise AssertionError(f"job {job_id} did not end")


def test_samples_are_a_resource_of_their_own(url: str) -> None:
    out = replay(url, "POST", "/v1/simulations", SMALL_RUN)
    assert out.status == 202, out.body[:300]
    job = _wait(url, out.problem["id"])
    assert job["status"] == "succeeded", job
    assert job["links"]["samples"] == f"/v1/jobs/{job['id']}/samples"
    result = json.loads(request(url, "GET", job["links"]["result"]).body)
    execution = result["execution"]
    assert execution["samples"] is None  # over the 10 numbers kept inline
    assert any("/samples" in w for w in result["warnings"])
    samples = request(url, "GET", job["links"]["samples"])
    assert samples.status == 200
    assert samples.headers["content-type"].startswith("application/x-ndjson")
    rows = [json.loads(line) for line in samples.body.decode().splitlines()]
    assert len(rows) >= 15  # 3 s at 5 Hz, at least
    assert set(rows[0]) == {"t", "p_O", "eta_O", "p_d", "eta_d", "e_s", "rho_s", "xi_s",
                            "e_v", "rho_v", "xi_v", "u", "region", "transition"}
    assert len(rows[0]["u"]) == 3 and len(rows[0]["u"][0]) == 6
    assert [r["t"] for r in rows] == sorted(r["t"] for r in rows)


def test_a_result_is_served_as_stored_never_decoded(tmp_path: Any,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """The route sends the stored text: a result whose decoding would fail (or cost 41 s for
    146 MB) is served byte for byte, and the backend's decoding ``result`` is never called."""
    from tests.app.conftest import job_app

    with job_app(tmp_path, job_workers=0) as client:
        jobs = client.app.state.jobs
        job = client.post("/v1/test-jobs", json={"seconds": 0}).json()
        stored = '{"slept":0.0,"echo":"' + "x" * 100_000 + '"}'
        with jobs._tx() as db:  # as a worker stores it
            db.execute("UPDATE jobs SET status = 'succeeded' WHERE id = ?", (job["id"],))
            db.execute("INSERT INTO results (job_id, result) VALUES (?, ?)", (job["id"], stored))

        def decoded(job_id: str) -> Any:
            raise AssertionError("the server decoded a stored result")

        monkeypatch.setattr(jobs, "result", decoded)
        r = client.get(f"/v1/jobs/{job['id']}/result")
        assert r.status_code == 200 and r.content == stored.encode()
        assert r.headers["content-type"].startswith("application/json")
