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
