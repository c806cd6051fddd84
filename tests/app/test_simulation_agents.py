"""``POST /v1/simulations`` with any number of agents (1 to 16): grasps, masses, load shares.

Defaults: no ``agents`` is the paper's three with its shares 0.5 / 0.35 / 0.15; agents given
without shares share the load equally. Shares are in [0, 1] and sum to 1 within 1e-9, and a
bad body is a 422 naming the field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from app.jobs.simulation import _system, simulate
from app.models.simulations import SimulationRequest
from tests.app.conftest import job_app, wait_job

WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
      "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}}
SHORT_RUN: dict[str, Any] = {
    "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 8, "time": 5}],
            "period": 10},
    "workspace": WS, "initial": {"position": ["1.6", "2", "0.44"]}, "formula": "G !obs",
    "settings": {"sample_rate": 10, "plots": False},
}
LIMITS = {"max_formula_length": 10_000, "max_formula_depth": 200, "max_grid_cells": 100,
          "plan_max_states": 1000, "plan_time_budget_s": 10.0, "max_simulation_seconds": 100.0}
TWO = [{"grasp": {"offset": [-0.2, 0, 0]}, "load_share": 0.6},
       {"grasp": {"offset": [0.2, 0, 0], "orientation": [0, 0, math.pi]}, "load_share": 0.4}]
SIX = [{"grasp": {"offset": [x, 0, 0], "orientation": [0, 0, yaw]}}
       for x, yaw in ((-0.2, 0.0), (-0.12, -1.2), (-0.04, 0.4), (0.04, 2.0), (0.12, -2.6),
                      (0.2, math.pi))]


def body_with(**settings: Any) -> dict[str, Any]:
    return {**SHORT_RUN, "settings": {**SHORT_RUN["settings"], **settings}}


def settings_of(**settings: Any) -> dict[str, Any]:
    return SimulationRequest.model_validate(body_with(**settings)).model_dump()["settings"]


def test_the_paper_three_unless_agents_are_given() -> None:
    paper = _system(settings_of())
    assert paper.load_shares == (0.5, 0.35, 0.15)
    # agents given without shares: equal shares, the paper's grasps for agents 1 to 3
    three = _system(settings_of(agents=[{}, {}, {}]))
    assert three.load_shares == pytest.approx((1 / 3,) * 3)
    assert three.grasps == paper.grasps
    two = _system(settings_of(agents=TWO))
    assert two.load_shares == (0.6, 0.4)
    assert two.grasps[1].offset == (0.2, 0.0, 0.0)
    assert two.grasps[1].angle_offset == (0.0, 0.0, math.pi)
    assert two.agents[0].disturbance == paper.agents[0].disturbance
    six = _system(settings_of(agents=SIX))
    assert len(six.agents) == 6 and six.load_shares == pytest.approx((1 / 6,) * 6)
    assert six.agents[5].translational_mass == paper.agents[2].translational_mass
    heavy = _system(settings_of(agents=[{"translational_mass": [9, 9, 3], "gravity_mass": 3,
                                         "load_share": 1}]))
    assert heavy.agents[0].translational_mass == (9.0, 9.0, 3.0)
    assert heavy.load_shares == (1.0,)
    # decimals whose float sum is not exactly 1 are accepted (tolerance 1e-9)
    assert _system(settings_of(agents=[{"load_share": 0.1}, {"load_share": 0.2},
                                       {"load_share": 0.7}])).load_shares == (0.1, 0.2, 0.7)


BAD: list[tuple[Any, str]] = [
    ([{"load_share": 0.5}, {"load_share": 0.4}], "sum to 0.9"),
    ([{"load_share": 0.5}, {"load_share": 0.5000001}], "sum to 1.0000001"),
    ([{"load_share": 1.5}, {"load_share": -0.5}], "agents.0.load_share"),
    ([{"load_share": 1.0}, {}], "agents[1].load_share"),
    ([{}, {}, {}, {}], "agents[3].grasp"),
    ([], "agents"),
    ([{"grasp": {"offset": [0, 0, 0]}}] * 17, "agents"),
    ([{"translational_mass": [1, 0, 1]}], "translational_mass"),
    ([{"grasp": {"offset": [0, 0]}}], "agents.0.grasp.offset"),
]


@pytest.mark.parametrize(("agents", "named"), BAD)
def test_bad_agents_are_a_422_naming_the_field(tmp_path: Path, agents: Any, named: str) -> None:
    with job_app(tmp_path, job_workers=0) as c:
        r = c.post("/v1/simulations", json=body_with(agents=agents))
        assert r.status_code == 422, r.text
        body = r.json()
        assert body["type"] == "urn:mitl-planner:problem:validation"
        assert named in body["detail"], body["detail"]
        assert "settings" in body["detail"]


def test_wrench_limits_need_one_per_agent(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=0) as c:
        r = c.post("/v1/simulations", json=body_with(
            agents=TWO, options={"wrench_limits": [{"force": 50}] * 3}))
        assert r.status_code == 422
        assert "3 limits for 2 agents" in r.json()["detail"]
        ok = c.post("/v1/simulations", json=body_with(
            agents=TWO, options={"wrench_limits": [{"force": 500}] * 2}))
        assert ok.status_code == 202, ok.text


def test_a_two_agent_simulation_job(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=1) as c:
        r = c.post("/v1/simulations", json=body_with(agents=TWO))
        assert r.status_code == 202, r.text
        done = wait_job(c, r.json()["id"], timeout=120)
        assert done["status"] == "succeeded", done
        assert done["outcome"]["verdict"] == "satisfied"
        result = c.get(f"/v1/jobs/{done['id']}/result").json()
        summary = result["execution"]["summary"]
        assert all(v["holds"] for v in summary["verdicts"])
        assert result["execution"]["settings"]["load_shares"] == [0.6, 0.4]
        assert result["execution"]["settings"]["system"]["agents"] == 2
        (ratio,) = summary["force_ratios"]
        assert ratio["expected"] == pytest.approx(0.4 / 0.6)
        assert ratio["max_deviation"] < 1e-12
        assert len(summary["peak_inputs"]) == 2


def test_a_six_agent_simulation_in_process() -> None:
    out, plots = simulate({"request": SimulationRequest.model_validate(body_with(
        agents=SIX)).model_dump(), "limits": LIMITS}, lambda fraction: None)
    assert out["outcome"]["verdict"] == "satisfied", out["outcome"]
    summary = out["execution"]["summary"]
    assert len(summary["peak_inputs"]) == 6
    assert [r["expected"] for r in summary["force_ratios"]] == pytest.approx([1.0] * 5)
    assert max(r["max_deviation"] for r in summary["force_ratios"]) < 1e-12
    assert plots == {}


def test_what_the_simulation_cannot_build_is_a_422_up_front(tmp_path: Path) -> None:
    ws = '{"cells": [4, 4], "l_hat": "1.5", "l0": "0.5"}'
    raw = ('{"run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 8, "time": 5}],'
           f' "period": 10}}, "workspace": {ws}, "settings": {{"agents": '
           '[{"grasp": {"offset": [1e400, 0, 0]}}]}}')
    with job_app(tmp_path, job_workers=0) as c:
        r = c.post("/v1/simulations", content=raw, headers={"content-type": "application/json"})
        assert r.status_code == 422, r.text
        assert r.json()["detail"] == ("settings: agents[0].grasp.offset: must be finite, got "
                                      "[inf, 0.0, 0.0]")
        r = c.post("/v1/simulations", json=body_with(object={"mass": 1, "inertia": [1, 1, 5]}))
        assert r.status_code == 422
        assert "object.inertia: violates the triangle inequality" in r.json()["detail"]
        r = c.post("/v1/simulations", json=body_with(
            agents=[{"grasp": {"offset": [0, 0, 0], "orientation": [0, 1.3, 0]}}]))
        assert r.status_code == 422
        assert "|pitch| = 1.3 rad is over 1.2 rad" in r.json()["detail"]
        assert c.get("/v1/jobs").json()["total"] == 0  # nothing was stored
