"""POST /v1/workspaces/preview, the paper example's bodies, and the command line."""

from __future__ import annotations

import base64
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from app.bodies import PAPER_PLAN_REQUEST
from app.cli import main
from app.core.config import get_settings
from app.main import create_app

ROOT = Path(__file__).resolve().parents[2]
WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
      "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}}


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    get_settings.cache_clear()
    with TestClient(create_app()) as c:
        yield c


def test_preview_regions_labels_and_adjacency(client: TestClient) -> None:
    body = client.post("/v1/workspaces/preview", json={"workspace": WS, "picture": "none"}).json()
    assert body["planar"] and body["side"] == 4 and len(body["regions"]) == 16
    r1, r14 = body["regions"][0], body["regions"][13]
    assert r1["id"] == 1 and r1["center"] == [2, 2, 2] and r1["neighbours"] == [2, 8]
    assert r14["labels"] == ["green"] and r14["index"] == [2, 3]
    assert body["propositions"] == ["blue", "green", "obs"] and body["picture"] is None


@pytest.mark.parametrize(("fmt", "magic"), [("png", b"\x89PNG"), ("svg", b"<?xml")])
def test_preview_picture(client: TestClient, fmt: str, magic: bytes) -> None:
    body = client.post("/v1/workspaces/preview", json={"workspace": WS, "picture": fmt}).json()
    data = body["picture"].encode() if fmt == "svg" else base64.b64decode(body["picture"])
    assert data.startswith(magic) and len(data) > 5_000
    assert body["picture_media_type"] == ("image/png" if fmt == "png" else "image/svg+xml")


def test_preview_labels_by_box_and_point(client: TestClient) -> None:
    ws = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
          "label_boxes": [{"name": "obs", "lower": [8, 4], "upper": [12, 12]}],
          "label_points": [{"name": "goal", "point": ["13", "13"]}]}
    regions = client.post("/v1/workspaces/preview",
                          json={"workspace": ws, "picture": "none"}).json()["regions"]
    assert {r["id"] for r in regions if "obs" in r["labels"]} == {6, 11}
    assert [r["id"] for r in regions if "goal" in r["labels"]] == [13]


def test_preview_of_a_huge_grid_is_refused(client: TestClient) -> None:
    r = client.post("/v1/workspaces/preview",
                    json={"workspace": {**WS, "cells": [10_000, 1_000]}, "picture": "none"})
    assert r.status_code == 422 and "10000000 cells" in r.json()["detail"]


def test_paper_example_has_plan_and_simulation_bodies(client: TestClient) -> None:
    body = client.get("/v1/examples/paper").json()
    assert body["simulation"]["plan"] == body["plan"]
    assert any("planar" in n.lower() for n in body["notes"])


def test_cli_plan_and_verify(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "paper"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objective"]["value"] == 40
    word = tmp_path / "word.json"
    word.write_text(json.dumps({"formula": "F[0,10] p",
                                "word": [{"labels": [], "time": 0}, {"labels": ["p"], "time": 5}]}))
    assert main(["verify", str(word)]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "satisfied"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"formula": "F[3,3] p", "word": [{"labels": [], "time": 0}]}))
    assert main(["verify", str(bad)]) == 3  # bad input (EXIT_BAD_INPUT)
    assert "punctual" in capsys.readouterr().err


def test_cli_help_shows_examples() -> None:
    out = subprocess.run([sys.executable, "-m", "app", "--help"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout
    for command in ("serve", "plan", "simulate", "verify", "worker", "demo"):
        assert f"python -m app {command}" in out, command


def test_cli_demo_writes_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                               monkeypatch: pytest.MonkeyPatch) -> None:
    """``demo`` plans, simulates and writes the plots and the report. It runs a small task
    here (the paper's takes most of a minute on a loaded machine, and its satisfied outcome
    is checked through the API by tests/contract: the README walkthrough, the generated
    client); the body it runs by default is the paper's, as the test below checks."""
    import app.models.simulations as simulations

    small = {"plan": {"workspace": {"cells": [2, 1], "l_hat": "1.5", "l0": "0.5",
                                    "labels": {"2": ["green"]}},
                      "transitions": {"duration": "10"}, "initial": {"region": 1},
                      "formula": "G !obs & F[0,15] green"},
             "cycles": 1, "settings": {"sample_rate": 5, "seed": 0}}
    monkeypatch.setattr(simulations, "PAPER_SIMULATION_REQUEST", small)
    assert main(["demo", "--out", str(tmp_path)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["mitl"] == "satisfied" and all(report["verdicts"].values())
    assert report["outcome"]["verdict"] == "satisfied"
    for name in ("workspace", "tracking", "tube", "inputs", "funnels"):
        assert (tmp_path / f"{name}.png").read_bytes().startswith(b"\x89PNG")


def test_cli_demo_runs_the_paper_example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    import app.jobs.simulation as simulation
    from app.jobs.runner_types import JobFailed
    from app.models.simulations import PAPER_SIMULATION_REQUEST, SimulationRequest

    seen: list[dict[str, object]] = []

    def fake(inputs: dict[str, object], progress: object) -> None:
        seen.append(inputs)
        raise JobFailed("stopped by the test")

    monkeypatch.setattr(simulation, "simulate", fake)
    assert main(["demo", "--out", str(tmp_path)]) == 4  # EXIT_UNDECIDED: it did not run
    assert seen[0]["request"] == SimulationRequest.model_validate(
        PAPER_SIMULATION_REQUEST).model_dump()
    assert PAPER_SIMULATION_REQUEST["plan"] == PAPER_PLAN_REQUEST
    assert "stopped by the test" in capsys.readouterr().err
