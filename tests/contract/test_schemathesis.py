"""Contract tests: schemathesis against a live server, using the committed openapi.yaml.

Checks not_a_server_error, status_code_conformance, content_type_conformance and
response_schema_conformance on generated cases, derandomized (a fixed seed and schemathesis'
deterministic generation: the same cases on every run and machine) and with generous request
timeouts (a slow answer on a loaded machine is not a defect: speed is measured in bench/); the
server-sent event stream is excluded. The server runs no job worker: the cases check the
answers, not the simulations the submitted jobs would run.

The operations are split into :data:`GROUPS`, one schemathesis run each, so that pytest-xdist
spreads them over its workers and no one run sets the suite's wall time. Generation is per
operation, so a group's cases are those the whole-spec run generates for its operations.
:func:`test_the_groups_cover_every_operation_once` keeps the split honest as routes are added,
and each group must generate at least its committed count of cases (:data:`GROUPS`; 1,000 or
more in all), so a filter that silently matches nothing fails.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from tests.contract.live import ROOT

CHECKS = ("not_a_server_error,status_code_conformance,content_type_conformance,"
          "response_schema_conformance")
EXCLUDED = r"/events$"
METHODS = ("get", "put", "post", "delete", "patch", "head", "options")
# name -> (a regex over the paths, the fewest cases it must generate: what it generated when
# the split was made, 2,704 in all with schemathesis 4.32.5, less a fifth for small changes in
# its coverage phase).
GROUPS: dict[str, tuple[str, int]] = {
    "plans": (r"^/v1/plans$", 300),
    "automata": (r"^/v1/automata$", 60),
    "simulations": (r"^/v1/simulations$", 1000),
    "verify": (r"^/v1/verify$", 100),
    "parse-and-preview": (r"^/v1/(formulas/parse|workspaces/preview)$", 240),
    "service-and-jobs": (r"^/(healthz|readyz|metrics|v1/examples/paper|v1/jobs"
                         r"(/\{job_id\}(/(result|samples|cancel))?)?)$", 250),
    "artifacts": (r"^/v1/jobs/\{job_id\}/(plots|pictures)/", 170),
}


def _operations() -> list[str]:
    spec = yaml.safe_load((ROOT / "openapi.yaml").read_text(encoding="utf-8"))
    return [f"{method.upper()} {path}" for path, item in spec["paths"].items()
            for method in item if method in METHODS and not re.search(EXCLUDED, path)]


def test_the_groups_cover_every_operation_once() -> None:
    owners = {op: [name for name, (regex, _) in GROUPS.items()
                   if re.search(regex, op.split(" ", 1)[1])] for op in _operations()}
    assert {op: names for op, names in owners.items() if len(names) != 1} == {}
    assert sum(least for _, least in GROUPS.values()) >= 1000


@pytest.mark.parametrize("group", sorted(GROUPS))
def test_schemathesis_against_the_committed_spec(
        group: str, tmp_path: Path, live_servers: Callable[..., str]) -> None:
    regex, least = GROUPS[group]
    report = tmp_path / "schemathesis.json"
    st = Path(sys.executable).with_name("schemathesis")
    # No job workers: the simulations it submits stay queued (every answer about them is
    # the same: 202, the job, its queued state), instead of running in the background while
    # the cases are checked. One such server per xdist worker, shared by its groups.
    url = live_servers(MITL_JOB_WORKERS="0")
    out = subprocess.run(
        [str(st), "run", str(ROOT / "openapi.yaml"), "--url", url, "--checks", CHECKS,
         "--max-examples", "30", "--seed", "2017", "--generation-deterministic",
         "--phases", "examples,coverage,fuzzing", "--include-path-regex", regex,
         "--exclude-path-regex", EXCLUDED, "--no-color", "--workers", "1",
         "--request-timeout", "120", "--report", "json", "--report-json-path", str(report)],
        capture_output=True, text=True, timeout=900, check=False, cwd=tmp_path,
    )
    summary = json.loads(report.read_text())
    generated = summary["test_cases"]["generated"]
    print(f"schemathesis {group}: {generated} cases, exit {out.returncode}")
    assert out.returncode == 0, out.stdout[-6000:]
    assert generated >= least, (group, generated)
