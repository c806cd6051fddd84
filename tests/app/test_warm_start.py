"""The server warms up before ``/readyz`` says ready: each planning worker has parsed and
planned a task, the server has sent itself one ``POST /v1/plans``, and the job workers have
preloaded; so the first request finds everything a later one does (checked on the workers'
state, not with a clock)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.core.config import get_settings
from app.main import create_app
from app.services.planning import WARM_UP_PLAN, warm_up


def probe() -> dict[str, Any]:
    """What a planning worker holds (runs in the worker)."""
    from grammar import parser

    return {"parser_built": parser._parser.cache_info().currsize == 1,
            "planner": "planner.search.planning" in sys.modules,
            "service": "app.services.convert" in sys.modules}


def _ready(client: TestClient, bound_s: float = 120.0) -> list[str]:
    """Poll /readyz until 200; the problem types seen before."""
    seen: list[str] = []
    end = time.monotonic() + bound_s
    while time.monotonic() < end:
        r = client.get("/readyz")
        if r.status_code == 200:
            return seen
        assert r.status_code == 503 and r.headers["retry-after"] == "1", r.text
        seen.append(r.json()["type"].rpartition(":")[2])
        time.sleep(0.05)
    raise AssertionError(f"not ready within {bound_s} s: {seen[-3:]}")


def _plans_counted() -> float:
    from app.core.metrics import REGISTRY

    labels = {"method": "POST", "route": "/v1/plans", "status": "200"}
    return REGISTRY.get_sample_value("mitl_http_requests_total", labels) or 0.0


def test_the_warm_up_task_is_feasible() -> None:
    assert warm_up() == "feasible"
    assert WARM_UP_PLAN["options"]["diagnose"] is True


def test_ready_means_warm(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MITL_PLANNING_WARM_UP", "1")
    monkeypatch.setenv("MITL_PLANNING_WORKERS", "2")
    monkeypatch.setenv("MITL_DATA_DIR", str(tmp_path))
    get_settings.cache_clear()
    before = _plans_counted()
    try:
        with TestClient(create_app()) as client:
            seen = _ready(client)
            assert set(seen) <= {"warming-up"}
            app: Any = client.app
            pool = app.state.planning_pool
            assert pool.ready and app.state.warm_up.result() == 200
            executors = list(pool._executors)
            assert all(e is not None for e in executors)
            for executor in executors:  # every worker, not only the one a call would pick
                assert executor.submit(probe).result(timeout=60) == {
                    "parser_built": True, "planner": True, "service": True}
            assert all(f.result() == "feasible" for f in pool._warming)
            assert _plans_counted() == before  # the warm-up request is not in the metrics
            r = client.post("/v1/plans", json=WARM_UP_PLAN)
            assert r.status_code == 200 and r.json()["status"] == "feasible"
            assert list(pool._executors) == executors  # served by a warmed worker
            assert _plans_counted() == before + 1
    finally:
        get_settings.cache_clear()


def test_without_warm_up_nothing_starts_early(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MITL_PLANNING_WARM_UP", "0")
    monkeypatch.setenv("MITL_DATA_DIR", str(tmp_path))
    get_settings.cache_clear()
    try:
        with TestClient(create_app()) as client:
            assert client.get("/readyz").status_code == 200
            app: Any = client.app
            assert app.state.warm_up is None
            assert all(e is None for e in app.state.planning_pool._executors)
    finally:
        get_settings.cache_clear()


def test_job_workers_are_ready_once_preloaded(tmp_path: Path) -> None:
    from tests.app.conftest import job_app

    with job_app(tmp_path / "data", job_workers=1, job_preload=1) as client:
        backend: Any = client.app.state.jobs  # type: ignore[attr-defined]
        seen = _ready(client)
        assert set(seen) <= {"warming-up"}
        assert backend.workers_ready and backend._supervisor._warmed[0].is_set()
    with job_app(tmp_path / "data2", job_workers=1) as client:  # no preload: nothing to wait for
        assert client.get("/readyz").status_code == 200
