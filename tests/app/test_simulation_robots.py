"""``POST /v1/simulations`` with ``settings.plant: "mujoco"``: the robots' verdicts, joints,
stills and animation through the API (a 0.3 s run)."""

from __future__ import annotations

from pathlib import Path

from sim.figures import render
from tests.app.conftest import job_app, wait_job

BODY = {
    "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": 0.3}],
            "period": 0.6},
    "workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                  "labels": {"6": ["obs"], "10": ["obs"]}},
    "initial": {"position": [1.6, 2.0, 0.44]},
    "formula": "G[0,inf) !obs", "cycles": 1,
    "settings": {"sample_rate": 10, "plant": "mujoco", "robots": "paper",
                 "options": {"feedforward": True}},
}


def test_a_mujoco_simulation_job_returns_joints_verdicts_and_pictures(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=1) as c:
        bad = c.post("/v1/simulations", json={**BODY, "settings": {"robots": "puma"}})
        assert bad.status_code == 422
        r = c.post("/v1/simulations", json=BODY)
        assert r.status_code == 202, r.text
        done = wait_job(c, r.json()["id"], timeout=180)
        assert done["status"] == "succeeded", done
        # checked by default (issue 27): the same engine settings with the timestep halved;
        # "not converged" makes the outcome undetermined
        assert done["outcome"]["verdict"] in ("satisfied", "violated", "undetermined")
        assert done["outcome"]["numerics"] in ("converged", "not converged")
        result = c.get(f"/v1/jobs/{done['id']}/result").json()
        execution = result["execution"]
        check = execution["summary"]["numerics"]
        dt = float(check["run"]["label"].split()[1])
        assert check["refined"]["label"] == f"dt {dt / 2:g} s"
        assert execution["settings"]["plant"] == "mujoco"
        assert execution["robots"]["model"] == "paper"
        assert len(execution["robots"]["q"]) == 3
        assert execution["summary"]["joint_space"]["verdicts"]
        links = done["links"]["pictures"]
        assert not any("scene_" in p for p in done["links"]["plots"])
        if render.available() is None:
            webp = next(p for p in links if p.endswith("/animation.webp"))
            got = c.get(webp)
            assert got.status_code == 200 and got.headers["content-type"] == "image/webp"
            assert got.content[8:12] == b"WEBP"
            assert any(p.endswith("/scene_00.png") for p in links)
            for name in ("top", "grasps", "scene_00"):
                assert c.get(f"/v1/jobs/{done['id']}/pictures/{name}.png").status_code == 200


def test_the_welds_time_constant_is_a_wire_setting_checked_against_the_timestep() -> None:
    """settings.weld_timeconst is the physical weld (the domain's default); a timestep above
    half of it is refused at the wire, naming both (MuJoCo would clamp the weld to two steps)."""
    import pytest
    from pydantic import ValidationError

    from app.models.simulations import SimulationSettingsIn
    from sim.model.robots import WELD_TIMECONST
    from sim.plants.mujoco_plant import EngineSettings

    default = SimulationSettingsIn()
    assert default.weld_timeconst == WELD_TIMECONST == EngineSettings().weld_timeconst
    assert default.timestep == EngineSettings().timestep
    with pytest.raises(ValidationError, match=r"timestep 0.001 s .*weld_timeconst 0.001 s"):
        SimulationSettingsIn(plant="mujoco", timestep=0.001)
    SimulationSettingsIn(plant="mujoco", timestep=0.001, weld_timeconst=0.002)
    SimulationSettingsIn(plant="lumped", timestep=0.001)  # the engine's settings are unused
    with pytest.raises(ValidationError, match="weld_timeconst"):
        SimulationSettingsIn(plant="mujoco", weld_timeconst=0.0)
