"""Planning slots are shared fairly: one client address computes at most its share at once
(``planning_per_client``; by default one less than the slots), so plans that cannot finish
cannot keep everyone else out (issue 20, case 6: two 450-byte plans that end in a 422 after
64 s made the paper's plan answer 503 for 70 s). Clients are told apart by address: the test
speaks from 127.0.0.1 and 127.0.0.2 (both loopback). Bounded waits."""

from __future__ import annotations

import http.client
import json
import socket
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


def test_one_client_cannot_take_every_planning_slot(url: str) -> None:
    assert _post(url, PAPER_PLAN, "127.0.0.1", 60)[0] == 200  # the pool's processes start
    held = _hold(url, HOPELESS)  # a plan that runs to its budget
    try:
        second = None
        for _ in range(5):  # the same client's second hopeless plan: over its share
            second = _post(url, HOPELESS, "127.0.0.1", 5)
            if second[0] == 503:
                break
        assert second is not None and second[0] == 503, second
        assert "its share" in second[1]["detail"], second[1]
        other = _post(url, PAPER_PLAN, "127.0.0.2", 60)  # another client still plans
        assert other[0] == 200 and other[1]["status"] == "feasible", other
    finally:
        held.close()
