"""POST /v1/plans: an infeasible answer carries its diagnosis on the wire.

The diagnosis is computed by planner.search.diagnosis.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.core.config import get_settings
from app.main import create_app
from app.models.plans import PAPER_PLAN_REQUEST


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    get_settings.cache_clear()
    with TestClient(create_app()) as c:
        yield c


def _body(formula: str, **options: Any) -> dict[str, Any]:
    body = copy.deepcopy(PAPER_PLAN_REQUEST)
    body["formula"] = formula
    if options:
        body["options"] = options
    return body


def test_green_at_25_s_relaxation_on_the_wire(client: TestClient) -> None:
    r = client.post("/v1/plans", json=_body("G !obs & F[0,20] green"))
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["status"] == "infeasible" and body["run"] is None
    assert "explored" in body["explanation"]
    assert "green is first reachable at 25 s (region 14)" in body["explanation"]
    # the explanation leads with that, not with the search's internals (issue 19, case 5)
    assert body["explanation"].startswith("'F[0,20] green' is infeasible")
    assert body["explanation"].index("first reachable") < body["explanation"].index("explored")
    d = body["diagnosis"]
    assert d["cause"] == "deadline" and d["invariants"] == ["G !obs"]
    assert d["reach"] == [{"proposition": "green", "time": 25.0, "time_exact": "25",
                           "region": 14, "time_ignoring_invariants": 25.0}]
    assert d["deadlines"][0]["subformula"] == "F[0,20] green"
    factor, increase = d["relaxations"]
    assert (factor["kind"], factor["value_exact"]) == ("factor", "1.25")
    assert (increase["kind"], increase["value_exact"]) == ("increase", "5")
    for rel in (factor, increase):
        assert rel["formula"] == "G !obs & F[0,25] green"
        assert rel["bounds"] == [{"deadline": 0, "bound": 25.0, "bound_exact": "25"}]
        assert rel["objective"]["kind"] == "completion" and rel["objective"]["value"] == 25
        assert rel["run"]["prefix"][-1]["region"] == 14 or rel["run"]["cycle"]
    assert d["search"]["complete"] and 1 <= d["search"]["plan_calls"] <= 40


def test_waiting_on_the_wire(client: TestClient) -> None:
    d = client.post("/v1/plans", json=_body("F G blue")).json()["diagnosis"]
    assert d["cause"] == "waiting" and d["waiting"]["stay_exact"] == "5"
    assert {v["region"] for v in d["waiting"]["run"]["cycle"]} == {5}


def test_diagnosis_can_be_turned_off(client: TestClient) -> None:
    body = client.post("/v1/plans", json=_body("G !obs & F[0,20] green", diagnose=False)).json()
    assert body["status"] == "infeasible" and body["diagnosis"] is None
    assert "first reachable" not in body["explanation"]
    feasible = client.post("/v1/plans", json=PAPER_PLAN_REQUEST).json()
    assert feasible["status"] == "feasible" and feasible["diagnosis"] is None
