"""Valid input that answered 500, settings that failed only in the worker, and the small
things a new user trips on (issue 31, the MEDIUM "500s" and the LOW items), against a live
server. Loopback only; every request has a timeout, every loop a bound.
"""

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

from tests.adversarial._live import Outcome, request, server

ROOT = Path(__file__).resolve().parents[2]
PAPER_WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
            "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}}
TWO = {"cells": [2, 1], "l_hat": "1.5", "l0": "0.5", "labels": {"2": ["goal"]}}


def _plan(formula: str, ws: dict[str, Any] = PAPER_WS) -> dict[str, Any]:
    return {"workspace": ws, "transitions": {"duration": "5"},
            "initial": {"position": ["1.6", "2", "0.44"]}, "formula": formula}


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with server(tmp_path_factory.mktemp("words"), job_workers=1, enable_test_jobs=1,
                job_preload=0) as base:
        yield base


def _post(url: str, path: str, body: Any) -> Outcome:
    return request(url, "POST", path, json.dumps(body).encode(), timeout=60)


def _json(out: Outcome) -> Any:
    return json.loads(out.body)


def _wait(url: str, job_id: str) -> dict[str, Any]:
    for _ in range(240):  # a bound, not a timing assertion: at most 120 s
        job: dict[str, Any] = _json(request(url, "GET", f"/v1/jobs/{job_id}"))
        if job["status"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.5)
    raise AssertionError(f"job {job_id} did not end")


# ---------------------------------------------------------------- the 500s on valid input

@pytest.mark.parametrize("bound", ["3", "7"])
def test_the_papers_task_with_a_short_deadline_plans(url: str, bound: str) -> None:
    # a relaxation factor 25/3 made the bound 500/3, which no printer could spell: 500
    out = _post(url, "/v1/plans", _plan(f"G[0,inf) !obs & F[0,{bound}] (green & F[0,20] blue)"))
    assert out.status == 200, out.body[:400]
    body = _json(out)
    assert body["status"] == "infeasible"
    factor = body["diagnosis"]["relaxations"][0]
    assert "/" in factor["formula"] or "/" in factor["value_exact"], factor
    assert ".." not in body["explanation"]  # "help.. no run": the full stop was doubled


def test_a_simulation_of_that_task_fails_as_infeasible_not_with_a_printer_error(
        url: str) -> None:
    out = _post(url, "/v1/simulations", {"plan": _plan(
        "G[0,inf) !obs & F[0,3] (green & F[0,20] blue)"), "settings": {"plots": False}})
    assert out.status == 202, out.body[:400]
    job = _wait(url, _json(out)["id"])
    assert job["status"] == "failed" and "infeasible" in job["error"], job
    assert "500/3" in job["error"] and "ValueError" not in job["error"], job["error"]


@pytest.mark.parametrize("name", ['a"b', "a}b", "a{b", "x$y", "50%", "a#b&c_d", "x^2~y", "p\\q"])
def test_parse_spells_any_name_in_latex(url: str, name: str) -> None:
    quoted = "'" + name.replace("\\", "\\\\") + "'"
    out = _post(url, "/v1/formulas/parse", {"formula": f"F[0,3] {quoted}"})
    assert out.status == 200, out.body[:400]
    latex = _json(out)["text"]["latex"]
    from grammar.printers import LATEX_ESCAPES

    inner = latex[latex.index("``") + 2:latex.rindex('"')]
    for escaped in sorted(LATEX_ESCAPES.values(), key=len, reverse=True):
        inner = inner.replace(escaped, "")
    assert not set(inner) & set("$%#&_{}^~\\\""), latex  # no special character left bare
    # and it reads back: the same AST from the LaTeX
    again = _post(url, "/v1/formulas/parse", {"formula": latex})
    assert again.status == 200 and _json(again)["ast"] == _json(out)["ast"]


def test_every_automaton_format_spells_a_fractional_bound(url: str) -> None:
    for fmt in ("json", "dot", "tchecker", "uppaal"):
        out = _post(url, "/v1/automata", {"formula": "F[0,500/3] p & G[0,7/3) 'x y'",
                                          "format": fmt})
        assert out.status == 200, (fmt, out.body[:300])
    hoa = _post(url, "/v1/automata", {"formula": "F[0,500/3] p", "format": "hoa"})
    assert hoa.status == 422 and "clocks" in _json(hoa)["detail"]  # HOA has no time: refused


def test_a_flat_conjunction_of_219_terms_is_not_too_deep(url: str) -> None:
    out = _post(url, "/v1/formulas/parse",
                {"formula": " & ".join(f"p{k}" for k in range(219))})
    assert out.status == 200, out.body[:300]


def test_the_diagnosis_keeps_a_propositions_name_as_written(url: str) -> None:
    ws = {**PAPER_WS, "labels": {"5": ["b"], "14": ["a"], "6": ["obs"], "10": ["obs"]}}
    out = _post(url, "/v1/plans", _plan("F[0,20] a", ws))
    assert out.status == 200, out.body[:300]
    explanation = _json(out)["explanation"]
    assert explanation.startswith("a is first reachable at 25 s"), explanation  # not "A is"
    assert ".." not in explanation


# ---------------------------------------------------------------- settings refused at the wire

RUN_30 = {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": 30}],
          "period": 60}


@pytest.mark.parametrize(("settings", "field"), [
    ({"plant": "mujoco", "timestep": 1e-5}, "settings.timestep"),
    ({"gains": {"rho_v0_offset": 0.005, "rho_v_inf": 0.01}}, "gains.rho_v0_offset"),
    ({"object": {"mass": 1e-300, "inertia": [0.01, 0.01, 0.02]}}, "settings.object.mass"),
    ({"object": {"mass": 1.0, "inertia": [1e-300, 0.01, 0.01]}}, "object.inertia[0]"),
])
def test_settings_that_would_fail_in_the_worker_are_refused(url: str, settings: dict[str, Any],
                                                            field: str) -> None:
    body = {"run": RUN_30, "workspace": TWO, "settings": {"plots": False, **settings}}
    out = _post(url, "/v1/simulations", body)
    assert out.status == 422, out.body[:400]
    assert field in _json(out)["detail"], _json(out)["detail"]


# ---------------------------------------------------------------- artifacts

@pytest.fixture(scope="module")
def test_job(url: str) -> str:
    out = _post(url, "/v1/test-jobs", {"plots": True, "seconds": 0})
    assert out.status == 202, out.body[:300]
    job_id: str = _json(out)["id"]
    assert _wait(url, job_id)["status"] == "succeeded"
    return job_id


def test_plots_and_pictures_do_not_serve_each_others_files(url: str, test_job: str) -> None:
    assert request(url, "GET", f"/v1/jobs/{test_job}/plots/test.png").status == 200
    assert request(url, "GET", f"/v1/jobs/{test_job}/pictures/test.png").status == 422
    assert request(url, "GET", f"/v1/jobs/{test_job}/plots/scene_00.png").status == 422
    assert request(url, "GET", f"/v1/jobs/{test_job}/plots/animation.svg").status == 422


@pytest.mark.parametrize("path", ["plots/test.svg", "result", ""])
def test_svg_and_json_come_with_csp_and_nosniff(url: str, test_job: str, path: str) -> None:
    out = request(url, "GET", f"/v1/jobs/{test_job}/{path}".rstrip("/"))
    assert out.status == 200
    assert out.headers["x-content-type-options"] == "nosniff"
    csp = out.headers["content-security-policy"]
    assert "default-src 'none'" in csp and "sandbox" in csp and "script" not in csp


def test_openapi_declares_both_api_key_schemes(url: str) -> None:
    doc = _json(request(url, "GET", "/openapi.json"))
    schemes = doc["components"]["securitySchemes"]
    assert schemes["bearer"] == {"type": "http", "scheme": "bearer",
                                 "description": "Authorization: Bearer <MITL_API_KEY>"}
    assert schemes["apiKey"]["in"] == "header" and schemes["apiKey"]["name"] == "X-API-Key"
    assert {"bearer": []} in doc["paths"]["/v1/plans"]["post"]["security"]
    assert "security" not in doc["paths"]["/healthz"]["get"]  # open, as documented


def test_a_503_does_not_reveal_the_data_path(tmp_path: Path) -> None:
    data = tmp_path / "secret-data-folder"
    with server(data, job_workers=0) as base:
        assert request(base, "GET", "/readyz").status == 200
        (data / "jobs.sqlite").unlink()
        out = request(base, "GET", "/readyz")
        assert out.status == 503, out.body[:300]
        detail = _json(out)["detail"]
        assert "jobs.sqlite" in detail and "deleted" in detail, detail
        assert str(tmp_path) not in out.body.decode() and "secret-data-folder" not in detail


def test_an_unknown_mujoco_gl_only_drops_the_pictures() -> None:
    # MUJOCO_GL=bogus made "import mujoco" raise: every MuJoCo job failed; now the physics
    # runs (rendering off) and the pictures say why they are missing
    code = ("from sim.figures import render; print(render.available()); "
            "from sim.model.robots import engine; mj = engine(); "
            "m = mj.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/>"
            "<geom size=\"0.1\"/></body></worldbody></mujoco>'); d = mj.MjData(m); "
            "mj.mj_step(m, d); print('stepped', d.time)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, env={**os.environ, "MUJOCO_GL": "bogus"})
    assert done.returncode == 0, done.stderr[-2000:]
    why, stepped = done.stdout.strip().splitlines()[-2:]
    assert "MUJOCO_GL='bogus' is not a rendering backend" in why
    assert stepped.startswith("stepped 0.")
