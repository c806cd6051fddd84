"""Users call the service through clients generated from openapi.yaml: generate one and use it.

``openapi-python-client`` generates a client package from the committed spec into a
temporary folder; the paper's example then runs through it against a live server.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.contract.live import ROOT


def _generate(tmp: Path) -> Any:
    tool = Path(sys.executable).with_name("openapi-python-client")
    out = subprocess.run(
        [str(tool), "generate", "--path", str(ROOT / "openapi.yaml"), "--meta", "none",
         "--output-path", str(tmp / "mitl_client")],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    sys.path.insert(0, str(tmp))
    return importlib.import_module("mitl_client")


def test_paper_example_through_the_generated_client(tmp_path: Path,
                                                   live_servers: Callable[..., str]) -> None:
    client_pkg = _generate(tmp_path)
    examples = importlib.import_module("mitl_client.api.examples.paper_example")
    create_plan = importlib.import_module("mitl_client.api.plans.create_plan")
    parse_formula = importlib.import_module("mitl_client.api.formulas.parse_formula")
    models = importlib.import_module("mitl_client.models")
    create_simulation = importlib.import_module("mitl_client.api.simulations.create_simulation")
    get_job = importlib.import_module("mitl_client.api.jobs.get_job")
    get_result = importlib.import_module("mitl_client.api.jobs.get_job_result")
    get_plot = importlib.import_module("mitl_client.api.jobs.get_job_plot_png")
    try:
        url = live_servers()  # shared (tests/conftest.py): the example only adds jobs
        client = client_pkg.Client(base_url=url, raise_on_unexpected_status=True)
        example = examples.sync(client=client)
        assert isinstance(example, models.PaperExample)
        request = models.PlanRequest.from_dict(example.plan.to_dict())
        plan = create_plan.sync(client=client, body=request)
        assert isinstance(plan, models.PlanResponse), plan
        assert plan.status == "feasible"
        assert plan.objective.value == 40
        assert [v.region for v in plan.run.prefix] == [1, 8, 9, 16, 15, 14, 11, 12, 5]
        parsed = parse_formula.sync(
            client=client, body=models.ParseRequest(formula="F[3,3] p")
        )
        assert isinstance(parsed, models.Problem) and parsed.status == 422

        body = models.SimulationRequest.from_dict(example.simulation.to_dict())
        job = create_simulation.sync(client=client, body=body)
        assert isinstance(job, models.JobOut), job
        deadline = time.monotonic() + 300
        while (status := get_job.sync(job.id, client=client).status) not in (
            "succeeded", "failed", "cancelled"
        ):
            assert time.monotonic() < deadline, status
            time.sleep(0.5)
        assert status == "succeeded"
        result = get_result.sync_detailed(job.id, client=client)
        assert result.status_code == 200
        summary = result.parsed.to_dict()["execution"]["summary"]
        assert summary["mitl"]["verdict"] == "satisfied"
        assert all(v["holds"] for v in summary["verdicts"])
        # The generator models no image/png body: read the plot from the raw response.
        raw = client_pkg.Client(base_url=url)
        plot = get_plot.sync_detailed(job.id, "tracking", client=raw)
        assert plot.status_code == 200 and plot.content.startswith(b"\x89PNG")
    finally:
        sys.path.remove(str(tmp_path))
        for name in [m for m in sys.modules if m.startswith("mitl_client")]:
            del sys.modules[name]
