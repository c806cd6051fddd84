"""Users call the service through clients generated from openapi.yaml: generate one and use it.

``openapi-python-client`` generates a client package from the committed spec into a
temporary folder; the paper's example then runs through it against a live server.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path
from typing import Any

from tests.contract.live import ROOT, live_server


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


def test_paper_example_through_the_generated_client(tmp_path: Path) -> None:
    client_pkg = _generate(tmp_path)
    examples = importlib.import_module("mitl_client.api.examples.paper_example")
    create_plan = importlib.import_module("mitl_client.api.plans.create_plan")
    parse_formula = importlib.import_module("mitl_client.api.formulas.parse_formula")
    models = importlib.import_module("mitl_client.models")
    try:
        with live_server(tmp_path / "data") as url:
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
    finally:
        sys.path.remove(str(tmp_path))
        for name in [m for m in sys.modules if m.startswith("mitl_client")]:
            del sys.modules[name]
