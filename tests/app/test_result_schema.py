"""The job result's schema (``SimulationResult``) describes what the simulation runner
really returns: a completed run, a run that left its funnel, with and without samples."""

from __future__ import annotations

from typing import Any

import pytest
from pydantic import ValidationError

from app.jobs.simulation import simulate
from app.main import create_app
from app.models.results import SimulationResult

LIMITS = {"max_formula_length": 10_000, "max_formula_depth": 200, "max_grid_cells": 100,
          "plan_max_states": 1000, "plan_time_budget_s": 10.0, "max_simulation_seconds": 100.0}
WORKSPACE = {"cells": [2, 1], "l_hat": "0.1", "l0": "0.5", "labels": {"2": ["p"]}}


def _run(request: dict[str, Any]) -> dict[str, Any]:
    out, artifacts = simulate({"request": request, "limits": LIMITS}, lambda fraction: None)
    assert set(artifacts) <= {"samples.ndjson"}  # the samples as NDJSON, when included
    return out  # type: ignore[no-any-return]


def test_a_completed_run_with_its_plan_fits_the_schema() -> None:
    out = _run({"plan": {"workspace": WORKSPACE, "transitions": {"duration": "3"},
                         "formula": "F[0,5] p", "initial": {"region": 1}},
                "cycles": 1,
                "settings": {"sample_rate": 5, "plots": False, "include_samples": True}})
    result = SimulationResult.model_validate(out)
    assert result.plan is not None and result.plan.status == "feasible"
    assert result.execution.ok and result.execution.failure is None
    assert result.execution.samples is not None
    assert result.execution.transitions[0].from_ == 1
    assert result.execution.summary.mitl.verdict == "satisfied"


def test_a_run_that_stalls_fits_the_schema() -> None:
    out = _run({"run": {"prefix": [{"region": 1, "time": 0}],
                        "cycle": [{"region": 2, "time": "0.05"}], "period": "0.1"},
                "workspace": WORKSPACE, "cycles": 1,
                "settings": {"sample_rate": 5, "plots": False, "include_samples": False}})
    result = SimulationResult.model_validate(out)
    assert result.plan is None and result.execution.samples is None
    failure = result.execution.failure
    # a 0.05 s move: the solver stalls (numerical, whatever the margin: issue 27)
    assert failure is not None and failure.cause == "numerical" and failure.advice
    assert result.execution.summary.failure == failure
    assert result.outcome.verdict == "undetermined"
    check = result.execution.summary.numerics
    assert check is not None and check.status in ("converged", "not converged")
    assert check.refined is not None and check.refined.label == "rtol 1e-07, atol 1e-10"


def test_the_schema_is_strict() -> None:
    out = _run({"run": {"prefix": [{"region": 1, "time": 0}],
                        "cycle": [{"region": 2, "time": "3"}], "period": "6"},
                "workspace": WORKSPACE, "cycles": 1,
                "settings": {"sample_rate": 5, "plots": False, "include_samples": False}})
    out["execution"]["summary"]["unexpected"] = 1
    with pytest.raises(ValidationError, match="unexpected"):
        SimulationResult.model_validate(out)


def test_the_result_route_and_the_plot_names_are_documented() -> None:
    doc = create_app().openapi()
    ok = doc["paths"]["/v1/jobs/{job_id}/result"]["get"]["responses"]["200"]
    assert ok["content"]["application/json"]["schema"] == {
        "$ref": "#/components/schemas/SimulationResult"}
    for ext in ("png", "svg"):
        params = doc["paths"][f"/v1/jobs/{{job_id}}/plots/{{name}}.{ext}"]["get"]["parameters"]
        name = next(p for p in params if p["name"] == "name")
        assert name["schema"]["enum"] == ["workspace", "tracking", "tube", "inputs", "funnels"]


def test_the_plot_name_enum_is_the_list_of_figures_the_simulation_draws() -> None:
    from app.models.jobs import PlotName
    from sim.figures.plots import FIGURES

    assert sorted(p.value for p in PlotName) == sorted(FIGURES)
