"""POST /v1/plans, /v1/verify, /v1/automata and GET /v1/examples/paper through HTTP."""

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


def _paper(**changes: Any) -> dict[str, Any]:
    body = copy.deepcopy(PAPER_PLAN_REQUEST)
    for path, value in changes.items():
        *head, last = path.split("__")
        target: Any = body
        for k in head:
            target = target[k]
        target[last] = value
    return body


def _problem(r: Any, status: int, kind: str) -> dict[str, Any]:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = r.json()
    assert body["type"] == f"urn:mitl-planner:problem:{kind}"
    return body


def test_paper_plan(client: TestClient) -> None:
    r = client.post("/v1/plans", json=PAPER_PLAN_REQUEST)
    assert r.status_code == 200
    body = r.json()
    assert body["status"] == "feasible" and body["shape"] == "deadline"
    assert body["objective"]["kind"] == "completion" and body["objective"]["value"] == 40
    assert [v["region"] for v in body["run"]["prefix"]] == [1, 8, 9, 16, 15, 14, 11, 12, 5]
    assert body["run"]["prefix"][0]["center"] == [2.0, 2.0, 0.44]  # planar: height held
    assert body["certificate"]["verdict"] == "satisfied"
    assert body["initial_region"] == 1 and body["warnings"] == []


def test_infeasible_is_200_with_an_explanation(client: TestClient) -> None:
    r = client.post("/v1/plans", json=_paper(formula="G !obs & F[0,20] green"))
    assert r.status_code == 200
    body = r.json()
    assert body["status"] == "infeasible" and body["run"] is None
    assert "explored" in body["explanation"]


def test_typo_in_a_proposition_is_warned(client: TestClient) -> None:
    body = client.post("/v1/plans", json=_paper(formula="F[0,50] gren")).json()
    assert body["status"] == "infeasible"
    assert any("gren" in w for w in body["warnings"])


@pytest.mark.parametrize(
    ("changes", "kind", "words"),
    [
        ({"formula": "F[3,3] green"}, "formula-invalid", "punctual"),
        ({"formula": "F[0,5] (green"}, "formula-syntax", "missing ')'"),
        ({"workspace__cells": [10_000, 1_000]}, "workspace-invalid", "10000000 cells"),
        ({"initial": {"position": ["9", "9", "0.44"]}}, "initial-pose", "Definition 1"),
        ({"transitions": {"duration": "0"}}, "workspace-invalid", "must be > 0"),
        ({"workspace__labels": {"99": ["x"]}}, "workspace-invalid", "region 99"),
        ({"workspace__l0": "abc"}, "workspace-invalid", "not a number"),
        ({"workspace__l_hat": "1e40"}, "workspace-invalid", "too large"),
        ({"options": {"objective": "weighted", "alpha": "1e40"}}, "workspace-invalid",
         "too large"),
        ({"options": {"objective": "weighted", "alpha": "-1"}}, "planner-error", "alpha"),
    ],
)
def test_bad_plans(client: TestClient, changes: dict[str, Any], kind: str, words: str) -> None:
    body = _problem(client.post("/v1/plans", json=_paper(**changes)), 422, kind)
    assert words in body["detail"]


def test_the_papers_3d_reading_is_refused(client: TestClient) -> None:
    body = _paper(workspace__cells=[4, 4, 1])
    problem = _problem(client.post("/v1/plans", json=body), 422, "initial-pose")
    assert "z: -1.56" in problem["detail"]


def test_unknown_field_and_wrong_type(client: TestClient) -> None:
    _problem(client.post("/v1/plans", json=_paper(surprise=1)), 422, "validation")
    _problem(client.post("/v1/plans", json=_paper(workspace__cells="4x4")), 422, "validation")


def test_verify(client: TestClient) -> None:
    lasso = {"formula": "G F green", "word": [{"labels": [], "time": 0}],
             "loop": [{"labels": ["green"], "time": 1}], "period": 2}
    assert client.post("/v1/verify", json=lasso).json()["verdict"] == "satisfied"
    finite = {"formula": "F[0,10] green", "word": [{"labels": [], "time": 0},
                                                   {"labels": [], "time": "10.5"}]}
    assert client.post("/v1/verify", json=finite).json()["verdict"] == "violated"
    bad = {"formula": "F green", "word": [{"labels": [], "time": 1}]}
    _problem(client.post("/v1/verify", json=bad), 422, "word-invalid")
    no_period = {**lasso, "period": None}
    _problem(client.post("/v1/verify", json=no_period), 422, "word-invalid")


@pytest.mark.parametrize("fmt", ["json", "dot", "tchecker", "uppaal"])
def test_automata_formats(client: TestClient, fmt: str) -> None:
    r = client.post("/v1/automata", json={"formula": "G (p -> F[0,2] q)", "format": fmt})
    assert r.status_code == 200
    body = r.json()
    assert body["facts"]["clocks"] == 1 and body["content"]


def test_hoa_only_for_untimed_formulas(client: TestClient) -> None:
    ok = client.post("/v1/automata", json={"formula": "G F p", "format": "hoa"}).json()
    assert ok["content"].startswith("HOA: v1")
    _problem(client.post("/v1/automata", json={"formula": "F[0,2] p", "format": "hoa"}), 422,
             "formula-invalid")


def test_paper_example_bodies_plan(client: TestClient) -> None:
    example = client.get("/v1/examples/paper").json()
    assert client.post("/v1/plans", json=example["plan"]).json()["objective"]["value"] == 40
    # the paper's printed run beside it: a valid simulation body of the run it prints
    from app.models.simulations import SimulationRequest
    from sim.model.paper import PAPER_PLANS

    printed = SimulationRequest.model_validate(example["printed_run"])
    assert printed.run is not None and printed.plan is None
    assert tuple(v.region for v in printed.run.prefix) == PAPER_PLANS["paper"]
    assert printed.run.prefix[-1].time == 50 and printed.formula == example["plan"]["formula"]


def test_the_plan_names_the_labels_its_invariants_forbid(client: TestClient) -> None:
    """The page draws these as obstacles (issue 19, case 3): ``G !wall`` makes walls of the
    wall cells, not of the 'obs' ones; an infeasible answer says so too."""
    body = copy.deepcopy(PAPER_PLAN_REQUEST)
    body["workspace"]["labels"] = {"6": ["wall"], "10": ["obs"], "14": ["green"]}
    body["formula"] = "G !wall & G (!hazard & !lava) & F[0,50] green"
    r = client.post("/v1/plans", json=body)
    assert r.status_code == 200, r.text
    assert r.json()["obstacles"] == ["hazard", "lava", "wall"]
    body["formula"] = "F[0,5] green & G !obs"
    out = client.post("/v1/plans", json=body).json()
    assert out["status"] == "infeasible" and out["obstacles"] == ["obs"]
    body["formula"] = "F[0,50] green & G (!obs | green)"
    assert client.post("/v1/plans", json=body).json()["obstacles"] == []
