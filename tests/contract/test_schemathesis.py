"""Contract tests: schemathesis against a live server, using the committed openapi.yaml.

Checks not_a_server_error, status_code_conformance, content_type_conformance and
response_schema_conformance on at least 1,000 generated cases, derandomized (a fixed seed
and schemathesis' deterministic generation: the same cases on every run and machine) and
with generous request timeouts (a slow answer on a loaded machine is not a defect: speed is
measured in bench/); the server-sent event stream is excluded. The server runs no job worker:
the cases check the answers, not the simulations the submitted jobs would run.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tests.contract.live import ROOT, live_server

CHECKS = ("not_a_server_error,status_code_conformance,content_type_conformance,"
          "response_schema_conformance")


def test_schemathesis_against_the_committed_spec(tmp_path: Path) -> None:
    report = tmp_path / "schemathesis.json"
    st = Path(sys.executable).with_name("schemathesis")
    # No job workers: the simulations it submits stay queued (every answer about them is
    # the same: 202, the job, its queued state), instead of running in the background while
    # the cases are checked.
    with live_server(tmp_path / "data", MITL_JOB_WORKERS="0") as url:
        out = subprocess.run(
            [str(st), "run", str(ROOT / "openapi.yaml"), "--url", url, "--checks", CHECKS,
             "--max-examples", "30", "--seed", "2017", "--generation-deterministic",
             "--phases", "examples,coverage,fuzzing",
             "--exclude-path-regex", "/events$", "--no-color", "--workers", "2",
             "--request-timeout", "120", "--report", "json", "--report-json-path", str(report)],
            capture_output=True, text=True, timeout=1500, check=False, cwd=tmp_path,
        )
    summary = json.loads(report.read_text())
    generated = summary["test_cases"]["generated"]
    print(f"schemathesis: {generated} cases, exit {out.returncode}")
    assert out.returncode == 0, out.stdout[-6000:]
    assert generated >= 1000, generated
