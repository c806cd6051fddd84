"""Planning slots are shared work-conservingly (issue 31): a lone client may use every slot,
and its plans beyond them answer 503 ``busy`` like any full pool; a plan whose client left
gives its slot back at once. (Issue 20, case 6, had a fixed share per client address, one less
than the slots, so a lone user could never run two plans at once; that share is gone: a freed
slot goes to the waiting client that holds fewest, see ``test_fair_share.py``.) Clients are
told apart by their transport address: 127.0.0.1 and 127.0.0.2 (both loopback). Bounded
waits."""

from __future__ import annotations

import http.client
import json
import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest

from tests.adversarial._live import server
from tests.adversarial.test_inputs import PAPER_PLAN
from tests.contract.live import slow_plan

HOPELESS = slow_plan()
"""A plan that runs to its budget (the issue's own case, three responses on a 20x20 grid,
now answers in a tenth of a second)."""


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with server(tmp_path_factory.mktemp("fair"), planning_workers=2, planning_wait_s=0) as base:
        yield base


def _post(url: str, body: dict[str, Any], source: str, timeout: float) -> tuple[int | None,
                                                                                Any]:
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=timeout,
                                      source_address=(source, 0))
    try:
        conn.request("POST", "/v1/plans", body=json.dumps(body),
                     headers={"content-type": "application/json"})
        r = conn.getresponse()
        return r.status, json.loads(r.read())
    except (TimeoutError, OSError):
        return None, None
    finally:
        conn.close()


def _hold(url: str, body: dict[str, Any]) -> socket.socket:
    host, port = url.removeprefix("http://").split(":")
    data = json.dumps(body).encode()
    s = socket.create_connection((host, int(port)), timeout=10, source_address=("127.0.0.1", 0))
    s.sendall(f"POST /v1/plans HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
              f"Content-Length: {len(data)}\r\n\r\n".encode() + data)
    return s


def test_a_lone_client_may_take_every_planning_slot(url: str) -> None:
    assert _post(url, PAPER_PLAN, "127.0.0.1", 60)[0] == 200  # the pool's processes start
    held = [_hold(url, HOPELESS), _hold(url, HOPELESS)]  # both slots, one client
    try:
        third = None
        for _ in range(25):  # until both hold their slot (a bound, not a timing assertion)
            third = _post(url, PAPER_PLAN, "127.0.0.1", 5)
            if third[0] == 503:
                break
            time.sleep(0.2)
        assert third is not None and third[0] == 503, third
        assert third[1]["type"] == "urn:mitl-planner:problem:busy"
        assert "every planning slot is busy" in third[1]["detail"], third[1]
        other = _post(url, PAPER_PLAN, "127.0.0.2", 5)  # nobody waits (wait 0): busy too
        assert other[0] == 503, other
    finally:
        for s in held:
            s.close()
    # the client left: its plans are stopped and the slots are free again
    for _ in range(50):
        other = _post(url, PAPER_PLAN, "127.0.0.2", 60)
        if other[0] == 200:
            break
        time.sleep(0.2)
    assert other[0] == 200 and other[1]["status"] == "feasible", other
