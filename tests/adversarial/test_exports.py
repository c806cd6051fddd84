"""Automaton exports are bounded like plans: their size is estimated before they are built,
they run in the planning pool under a time budget, and they stop when the client leaves.

Cases of issue 20 (1): eight conjoined response terms exported as dot got no answer in 120 s
(the server reached 5.5 GB); twelve conjoined ``F[0,k] p_k`` in uppaal format took 115 s.
Loopback only; every request has a timeout, every loop a bound.
"""

from __future__ import annotations

import json
import select
import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest

from tests.adversarial._live import Outcome, replay, server
from tests.adversarial.test_inputs import PAPER_PLAN

RESPONSES_8 = " & ".join(f"G (p{i} -> F[0,{i + 2}] q{i})" for i in range(8))
RESPONSES_7 = " & ".join(f"G (p{i} -> F[0,{i + 2}] q{i})" for i in range(7))
RESPONSES_6 = " & ".join(f"G (p{i} -> F[0,{i + 2}] q{i})" for i in range(6))
EVENTUALLY_12 = " & ".join(f"F[0,{k + 1}] p{k}" for k in range(12))


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Exports get 10 s here, and up to 100,000 estimated locations."""
    with server(tmp_path_factory.mktemp("exports"), planning_workers=1, planning_wait_s=0,
                automaton_time_budget_s=10, max_tba_locations=100_000) as base:
        for _ in range(10):  # the first call also starts the worker
            if replay(base, "POST", "/v1/automata", {"formula": "F p"}).status == 200:
                break
        yield base


@pytest.fixture(scope="module")
def patient(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A server whose exports have all the time they want (600 s)."""
    with server(tmp_path_factory.mktemp("patient"), planning_workers=1, planning_wait_s=0,
                automaton_time_budget_s=600) as base:
        yield base


def _problem(out: Outcome, status: int, kind: str) -> dict[str, Any]:
    assert out.status == status, (out.status, out.body[:500])
    body: dict[str, Any] = out.problem
    assert body["type"] == f"urn:mitl-planner:problem:{kind}", body
    assert not out.stalled, f"/healthz took {max(out.health):.1f} s while the export ran"
    return body


def test_an_automaton_too_large_is_refused_before_it_is_built(url: str) -> None:
    out = replay(url, "POST", "/v1/automata", {"formula": RESPONSES_8, "format": "dot"},
                 timeout=30)
    p = _problem(out, 422, "automaton-too-large")
    assert p["bound"] == "max_tba_locations" and p["limit"] == 100_000
    assert p["estimate"] == 2 ** 17 and "131072 locations" in p["detail"]


def test_an_export_with_too_many_edges_stops_at_the_edge_budget(patient: str) -> None:
    out = replay(patient, "POST", "/v1/automata", {"formula": EVENTUALLY_12, "format": "uppaal"},
                 timeout=60)
    p = _problem(out, 422, "budget-exceeded")
    assert p["budget"] == "max_edges" and p["limit"] == 100_000


def test_an_export_stops_at_its_time_budget(url: str) -> None:
    # Seven response terms pass this server's estimate (32,768 locations at most; 129 in
    # fact) and take minutes to build (six take 36 s): the 10 s budget stops them.
    out = replay(url, "POST", "/v1/automata", {"formula": RESPONSES_7, "format": "dot"},
                 timeout=90)
    p = _problem(out, 422, "budget-exceeded")
    assert p["budget"] == "max_seconds" and p["limit"] == 10
    ok = replay(url, "POST", "/v1/automata", {"formula": "G (p -> F[0,2] q)"}, timeout=60)
    assert ok.status == 200 and ok.problem["facts"]["locations"] == 3


def _raw_post(url: str, path: str, body: dict[str, Any]) -> socket.socket:
    host, port = url.removeprefix("http://").split(":")
    data = json.dumps(body).encode()
    s = socket.create_connection((host, int(port)), timeout=10)
    s.sendall(f"POST {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
              f"Content-Length: {len(data)}\r\n\r\n".encode() + data)
    return s


def test_an_export_holds_a_planning_slot_and_stops_when_the_client_leaves(
        patient: str) -> None:
    base = patient
    body = {"formula": RESPONSES_6, "format": "dot"}
    client = _raw_post(base, "/v1/automata", body)
    try:
        busy = None
        for _ in range(100):  # the export holds the one planning slot
            if select.select([client], [], [], 0)[0]:
                client.close()  # answered already (a probe held the slot): send it again
                client = _raw_post(base, "/v1/automata", body)
                time.sleep(0.2)
                continue
            busy = replay(base, "POST", "/v1/plans", PAPER_PLAN, timeout=20)
            if busy.status == 503:
                break
            time.sleep(0.2)
        assert busy is not None and busy.status == 503, "the export did not take a slot"
        assert not busy.stalled
    finally:
        client.close()
    for _ in range(20):  # the client left: its worker is stopped, the slot comes back at once
        after = replay(base, "POST", "/v1/plans", PAPER_PLAN, timeout=30)
        if after.status == 200:
            break
        time.sleep(0.5)
    assert after.status == 200, (after.status, after.body[:300])
