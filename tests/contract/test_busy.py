"""Every planning slot busy: 503 with Retry-After, while /healthz keeps answering."""

from __future__ import annotations

import json
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

from tests.contract.live import live_server, slow_plan


def _post(url: str, body: dict[str, Any]) -> tuple[int, dict[str, str], bytes]:
    req = urllib.request.Request(url, data=json.dumps(body).encode(), method="POST",
                                 headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=300) as r:
            return r.status, {k.lower(): v for k, v in r.headers.items()}, r.read()
    except urllib.error.HTTPError as e:
        return e.code, {k.lower(): v for k, v in e.headers.items()}, e.read()




def test_busy_planner_answers_503_and_health_stays_up(tmp_path: Path) -> None:
    env = {"MITL_PLANNING_WORKERS": "1", "MITL_PLANNING_WAIT_S": "0",
           "MITL_PLANNING_QUEUE": "0", "MITL_JOB_WORKERS": "0"}
    with live_server(tmp_path / "data", **env) as url:
        slow: list[int] = []
        worker = threading.Thread(
            target=lambda: slow.append(_post(url + "/v1/plans", slow_plan())[0])
        )
        worker.start()
        time.sleep(0.5)  # let the slow plan take the only slot first
        seen_busy = False
        deadline = time.monotonic() + 60
        while worker.is_alive() and time.monotonic() < deadline and not seen_busy:
            status, headers, body = _post(url + "/v1/plans", slow_plan(4, responses=1))
            if status == 503:
                seen_busy = True
                problem = json.loads(body)
                assert problem["type"] == "urn:mitl-planner:problem:busy"
                assert int(headers["retry-after"]) >= 1
                with urllib.request.urlopen(url + "/healthz", timeout=5) as r:
                    assert r.status == 200
            time.sleep(0.05)
        worker.join(timeout=300)
    assert seen_busy, "the planner was never busy: the slow plan finished too quickly"
    assert slow == [422]  # it held the slot to the end of its budget, then said so
