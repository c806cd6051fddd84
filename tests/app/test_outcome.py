"""Simulation outcomes that cannot be misread.

A job's ``status`` says whether it ran; its ``outcome`` says what the execution found:
``satisfied``, ``violated`` (the first failed verdict, its time and cause), ``undetermined``
(the numerics cannot decide) or ``not-run``, with the convergence check's ``numerics``, in
``GET /v1/jobs/{id}``, in the stream's final event and in the CLI's exit status. Also:
obstacles from the formula's invariants, the margin warnings and the input bounds as a
verdict, the plots' progress, SVGs only on request, samples only on request.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import pytest

from app.cli import main
from app.jobs.simulation import simulate
from app.models.simulations import SimulationRequest
from grammar import parse
from planner.search import obstacles_of
from tests.app.conftest import job_app, wait_job

WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
      "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["hazard"]}}
LIMITS = {"max_formula_length": 10_000, "max_formula_depth": 200, "max_grid_cells": 100,
          "plan_max_states": 1000, "plan_time_budget_s": 10.0, "max_simulation_seconds": 100.0}


def body(dt: float = 5.0, target: int = 8, formula: str | None = "G !hazard",
         **settings: Any) -> dict[str, Any]:
    """Region 1 -> ``target`` in ``dt`` s and back (one cycle)."""
    out: dict[str, Any] = {
        "run": {"prefix": [{"region": 1, "time": 0}],
                "cycle": [{"region": target, "time": dt}], "period": 2 * dt},
        "workspace": WS, "initial": {"position": ["1.6", "2", "0.44"]},
        "settings": {"sample_rate": 10, "plots": False, **settings},
    }
    if formula is not None:
        out["formula"] = formula
    return out


def run(request: dict[str, Any]) -> tuple[dict[str, Any], dict[str, bytes], list[float]]:
    seen: list[float] = []
    valid = SimulationRequest.model_validate(request).model_dump()
    out, plots = simulate({"request": valid, "limits": LIMITS}, seen.append)
    return out, plots, seen


def verdict(out: dict[str, Any], name: str) -> dict[str, Any]:
    found: dict[str, Any] = next(v for v in out["execution"]["summary"]["verdicts"]
                                 if v["name"] == name)
    return found


@pytest.mark.parametrize(("formula", "expected"), [
    ("G[0,inf) !obs & F[0,50] (green & F[0,20] blue)", {"obs"}),
    ("G !hazard", {"hazard"}),
    ("G (!p & !q) & G (r -> F[0,5] s)", {"p", "q"}),
    ("!F p & G !q", {"p", "q"}),  # !F p is G !p
    ("G (!p | q)", set()),
    ("F G !p", set()),
    ("G[0,10] !p", set()),  # bounded: not an invariant of the whole run
    ("F[0,5] green", set()),
])
def test_obstacles_of_the_formula(formula: str, expected: set[str]) -> None:
    assert obstacles_of(parse(formula)) == expected


def test_obstacles_come_from_the_invariants_unless_overridden() -> None:
    # the run enters region 8: a hazard for "G !hazard", harmless when overridden
    out, _, _ = run(_with_labels({"8": ["hazard"]}, body(formula="G !hazard")))
    assert out["execution"]["settings"]["obstacles"] == ["hazard"]
    obstacles = verdict(out, "obstacles")
    assert not obstacles["holds"] and obstacles["margin"] < 0
    assert out["outcome"]["verdict"] == "violated"
    assert out["outcome"]["failed_verdict"] == "obstacles"
    assert "cells [8, 10] never touched" in out["outcome"]["cause"]
    assert 0 < out["outcome"]["time"] <= 10
    # the default without a formula is 'obs'; settings.obstacles overrides the formula
    out, _, _ = run(_with_labels({"8": ["hazard"]}, body(formula=None)))
    assert out["execution"]["settings"]["obstacles"] == ["obs"]
    assert out["outcome"]["verdict"] == "satisfied"
    out, _, _ = run(_with_labels({"8": ["hazard"]}, body(obstacles=[])))
    assert verdict(out, "obstacles")["detail"] == "no obstacle cells"
    assert out["outcome"]["failed_verdict"] == "mitl"  # G !hazard is still violated
    # when and where the formula failed (issue 19, case 6): entering region 8 at 5 s
    assert out["outcome"]["time"] == 5.0 and "G !hazard" in out["outcome"]["cause"]
    mitl = out["execution"]["summary"]["mitl"]
    assert (mitl["failed"], mitl["failed_at"], mitl["failed_region"]) == ("G !hazard", 5.0, 8)
    assert "!hazard is false at t = 5 s (region 8)" in out["outcome"]["cause"]


def _with_labels(labels: dict[str, list[str]], request: dict[str, Any]) -> dict[str, Any]:
    return {**request, "workspace": {**WS, "labels": {**WS["labels"], **labels}}}


def test_a_violated_execution_says_so_with_the_first_failed_verdict() -> None:
    """A 1.5 s move over a bound of 100 N: ``input_limits`` fails first (where, when, by how
    much) and its figures are taken there (margin <= 0, ``at`` = the first failure)."""
    out, _, _ = run(body(dt=1.5, max_input_force=100))
    assert out["execution"]["ok"] is False
    outcome = out["outcome"]
    assert outcome["verdict"] == "violated"
    assert outcome["failed_verdict"] == "input_limits"
    assert outcome["numerics"] == "converged"
    assert 0 < outcome["time"] < 1.5
    failed = verdict(out, "input_limits")
    assert failed["status"] == "fails" and failed["first_failure"] == outcome["time"]
    assert failed["margin"] <= 0.0 and failed["at"] == failed["first_failure"]
    assert "agent" in failed["detail"] and "100 N" in failed["detail"]
    assert "times the bound" in failed["detail"]


def test_a_stall_is_undetermined_never_violated() -> None:
    """The same move without a bound: following p_d needs |xi_s| closer to 1 than a double
    resolves, the solver stalls with the error inside the boundary band. That was a
    "genuine" funnel exit (issue 27); it is numerical, the outcome undetermined, with the
    fix."""
    out, _, _ = run(body(dt=1.5))
    outcome = out["outcome"]
    assert outcome["verdict"] == "undetermined" and outcome["failed_verdict"] is None
    assert outcome["cause"].startswith("numerical:") and "g_s" in outcome["advice"]
    failure = out["execution"]["failure"]
    assert failure["cause"] == "numerical" and outcome["time"] == failure["time"]
    assert verdict(out, "completed")["status"] == "undetermined"
    for name in ("funnel_s", "funnel_v"):
        assert verdict(out, name)["status"] != "fails"
    assert out["execution"]["summary"]["peaks_until"] == failure["time"]


def test_warnings_name_the_fix_and_max_input_force_is_a_verdict() -> None:
    out, _, _ = run(body())
    assert out["outcome"]["verdict"] == "satisfied"
    assert out["outcome"]["numerics"] == "converged"
    notes = out["warnings"]
    assert notes == out["execution"]["summary"]["warnings"]
    margin = [w for w in notes if w.startswith("funnel_s")]
    assert len(margin) == 1 and "below 0.001" in margin[0]
    assert verdict(out, "funnel_s")["margin"] < 1e-3
    assert not [w for w in notes if w.startswith("peak input")]
    for w in notes:
        assert "feedforward" in w and "g_s" in w and "slower transitions" in w
    names = [v["name"] for v in out["execution"]["summary"]["verdicts"]]
    assert "input_limits" not in names  # the paper states no bound: none by default
    # the run's peak force is over 100 N: a bound of 100 N makes it a violation
    peak = max(p["force_norm"] for p in out["execution"]["summary"]["peak_inputs"])
    assert peak > 100.0
    out, _, _ = run(body(max_input_force=100))
    assert out["outcome"]["verdict"] == "violated"
    assert out["outcome"]["failed_verdict"] == "input_limits"
    out, _, _ = run(body(limits={"force": 1e6, "torque": [1e6, 1e6, 1e6]}))
    assert out["outcome"]["verdict"] == "satisfied" and verdict(out, "input_limits")["holds"]
    out, _, _ = run(body(options={"feedforward": True}))
    assert out["warnings"] == []
    assert verdict(out, "funnel_s")["margin"] > 1e-3


def test_plots_report_progress_svg_on_request_samples_on_request() -> None:
    out, plots, seen = run(body(plots=True))
    assert sorted(plots) == ["funnels.png", "inputs.png", "tracking.png", "tube.png",
                             "workspace.png"]
    assert out["execution"]["samples"] is None
    # the simulation fills 0..0.8, then each rendered plot moves the progress on
    after = [f for f in seen if f > 0.8]
    assert after == pytest.approx([0.8 + 0.2 * k / 5 for k in range(1, 6)])
    assert all(b >= a for a, b in itertools.pairwise(seen))
    out, plots, seen = run(body(plots=True, plot_formats=["png", "svg"],
                                include_samples=True))
    assert len(plots) == 11 and b"<svg" in plots["tube.svg"]
    assert plots["samples.ndjson"].count(b"\n") == len(out["execution"]["samples"]["t"])
    assert len([f for f in seen if f > 0.8]) == 10
    assert out["execution"]["samples"]["t"][0] == 0.0


def test_outcome_in_the_job_the_list_and_the_final_event(tmp_path: Path) -> None:
    with job_app(tmp_path, job_workers=1) as c:
        bad = c.post("/v1/simulations", json=body(dt=1.5, max_input_force=100)).json()
        with c.stream("GET", f"/v1/jobs/{bad['id']}/events") as events:
            text = events.read().decode()
        last = [b for b in text.split("\n\n") if b][-1]
        assert last.startswith("event: end")
        final = json.loads(last.split("data: ", 1)[1])
        assert final["status"] == "succeeded"  # it ran...
        assert final["outcome"]["verdict"] == "violated"  # ...and the execution failed
        job = wait_job(c, bad["id"])
        assert job["outcome"] == final["outcome"]
        assert job["outcome"]["failed_verdict"] == "input_limits"
        assert job["outcome"]["numerics"] == "converged"
        listed = c.get("/v1/jobs").json()["items"]
        assert next(j for j in listed if j["id"] == bad["id"])["outcome"] == job["outcome"]
        # a job that never executed: the task is infeasible (green needs 25 s)
        task = {"plan": {"workspace": {**WS, "labels": {"14": ["green"]}},
                         "initial": {"position": ["1.6", "2", "0.44"]},
                         "formula": "F[0,5] green"},
                "settings": {"plots": False}}
        r = c.post("/v1/simulations", json=task)
        assert r.status_code == 202, r.text
        assert r.json()["outcome"] is None  # queued: no outcome yet
        failed = wait_job(c, r.json()["id"], timeout=60)
        assert failed["status"] == "failed"
        assert failed["outcome"]["verdict"] == "not-run"
        assert "infeasible" in failed["outcome"]["cause"]


def test_cli_exit_status_follows_the_outcome(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    good, bad, stall = tmp_path / "good.json", tmp_path / "bad.json", tmp_path / "stall.json"
    good.write_text(json.dumps(body(options={"feedforward": True})))
    bad.write_text(json.dumps(body(dt=1.5, max_input_force=100)))
    stall.write_text(json.dumps(body(dt=1.5, numerics="fast")))
    assert main(["simulate", str(good)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["outcome"]["verdict"] == "satisfied"
    assert report["numerics"]["status"] == "converged"
    assert main(["simulate", str(bad)]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["outcome"]["verdict"] == "violated"
    assert report["outcome"]["failed_verdict"] == "input_limits"
    assert main(["simulate", str(stall)]) == 4
    report = json.loads(capsys.readouterr().out)
    assert report["outcome"]["verdict"] == "undetermined"
    assert report["numerics"]["status"] == "unchecked"


def test_doctests() -> None:
    import doctest

    import planner.search.objectives

    found = doctest.testmod(planner.search.objectives)  # obstacles_of's examples
    assert found.failed == 0 and found.attempted >= 2
