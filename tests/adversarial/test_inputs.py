"""Hostile inputs against a live server: each answers a 4xx naming the problem, and /healthz
keeps answering while the request is in flight.

The cases are those of the "no request can stall the service" issue: numbers that would
become huge fractions, number literals over Python's 4,300-digit limit, lone surrogates,
huge offsets, deep JSON, made-up methods and paths on /metrics, HEAD, previews without a
cost bound, degenerate time lattices, costly submissions. Loopback only; every request has
a timeout and every loop a bound.
"""

from __future__ import annotations

import json
import select
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.adversarial._live import Outcome, replay, request, server

PAPER_WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
            "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}}
PAPER_PLAN = {"workspace": PAPER_WS, "transitions": {"duration": "5"},
              "initial": {"position": ["1.6", "2", "0.44"]},
              "formula": "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"}
NINES = "9" * 5000


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """One server, one planning slot that nobody waits for (a busy slot answers 503 at once)."""
    with server(tmp_path_factory.mktemp("inputs"), planning_workers=1,
                planning_wait_s=0) as base:
        yield base


def _problem(out: Outcome, status: int, kind: str) -> dict[str, Any]:
    assert out.status == status, (out.status, out.body[:500])
    assert out.headers["content-type"].startswith("application/problem+json")
    body = out.problem
    assert body["type"] == f"urn:mitl-planner:problem:{kind}", body
    assert not out.stalled, f"/healthz took {max(out.health):.1f} s while the request ran"
    return body


def _first_error(body: dict[str, Any]) -> dict[str, Any]:
    error: dict[str, Any] = body["errors"][0]
    return error


# ---------------------------------------------------------------- numbers checked on their text

def test_a_tiny_time_is_refused_on_its_text(url: str) -> None:
    body = {"formula": "F p", "word": [{"labels": [], "time": 0},
                                       {"labels": ["p"], "time": "1e-15000000"}]}
    p = _problem(replay(url, "POST", "/v1/verify", body), 422, "validation")
    err = _first_error(p)
    assert err["pointer"] == "/word/1/time" and err["loc"] == ["body", "word", "1", "time"]
    assert err["type"] == "number_too_long" and err["bound"] == "max_number_exponent"
    assert "exponent" in p["detail"] and "limit of 50" in p["detail"]


def test_a_huge_l0_in_a_simulation_is_refused_on_its_text(url: str) -> None:
    plan = {**PAPER_PLAN, "workspace": {**PAPER_WS, "l0": "1e20000000"}}
    p = _problem(replay(url, "POST", "/v1/simulations", {"plan": plan}), 422, "validation")
    assert _first_error(p)["pointer"] == "/plan/workspace/l0"
    assert p["limit"] == 50


@pytest.mark.parametrize("path,body", [
    ("/v1/formulas/parse", {"formula": f"F[0,{NINES}] p"}),
    ("/v1/automata", {"formula": f"F[0,{NINES}] p"}),
    ("/v1/plans", {**PAPER_PLAN, "formula": f"F[0,{NINES}] green"}),
    ("/v1/verify", {"formula": f"F[0,{NINES}] p", "word": [{"labels": ["p"], "time": "0"}]}),
])
def test_formula_numbers_over_4300_digits(url: str, path: str, body: dict[str, Any]) -> None:
    p = _problem(replay(url, "POST", path, body), 422, "formula-number-too-long")
    assert p["line"] == 1 and p["column"] == 5
    assert "5000 digits, over the limit of 50" in p["detail"]


def test_json_numbers_with_many_digits(url: str) -> None:
    over_python = b'{"formula":"F p","word":[{"labels":[],"time":1' + b"0" * 5000 + b"}]}"
    p = _problem(replay(url, "POST", "/v1/verify", raw=over_python), 422, "validation")
    assert "4300 digits" in p["detail"]
    within_python = {"formula": "F p", "word": [{"labels": [], "time": 10**4000}]}
    p = _problem(replay(url, "POST", "/v1/verify", within_python), 422, "validation")
    assert _first_error(p)["pointer"] == "/word/0/time"
    assert _first_error(p)["bound"] == "max_number_digits"


# ---------------------------------------------------------------- no 500 for any input

def test_a_lone_surrogate_is_a_422(url: str) -> None:
    p = _problem(replay(url, "POST", "/v1/formulas/parse", raw=b'{"formula":"\\ud800"}'),
                 422, "validation")
    assert "surrogate" in p["detail"]
    pair = replay(url, "POST", "/v1/formulas/parse", raw=b'{"formula":"\\ud83d\\ude00"}')
    assert pair.status == 422 and pair.problem["type"].endswith("formula-syntax")


def test_a_huge_offset_is_a_422(url: str) -> None:
    p = _problem(replay(url, "GET", "/v1/jobs?offset=9223372036854775808"), 422, "validation")
    assert _first_error(p)["loc"] == ["query", "offset"]


def test_deeply_nested_json_says_so(url: str) -> None:
    raw = b"[" * 100_000 + b"]" * 100_000
    p = _problem(replay(url, "POST", "/v1/formulas/parse", raw=raw), 422, "validation")
    assert "nests too deeply" in p["detail"]


def test_head_on_get_routes(url: str) -> None:
    for path in ("/healthz", "/v1/examples/paper", "/metrics"):
        head = request(url, "HEAD", path)
        get = request(url, "GET", path)
        assert head.status == get.status == 200, (path, head.status)
        assert head.body == b""
        assert head.headers["content-type"] == get.headers["content-type"]
    head = request(url, "HEAD", "/v1/examples/paper")
    assert int(head.headers["content-length"]) == len(request(url, "GET",
                                                              "/v1/examples/paper").body)


def test_metrics_labels_are_a_fixed_set(url: str) -> None:
    for i in range(40):
        request(url, f"BREW{i}", "/healthz")
        request(url, "GET", f"/made-up/{i}")
    text = request(url, "GET", "/metrics").body.decode()
    assert "BREW" not in text and "/made-up" not in text
    assert 'method="OTHER",route="/healthz",status="405"} 40.0' in text
    assert 'method="GET",route="unmatched",status="404"} 40.0' in text


# ---------------------------------------------------------------- previews and plans: bounded

def test_a_preview_picture_of_a_big_grid_is_refused(url: str) -> None:
    body = {"workspace": {"cells": [100, 100], "l_hat": "1", "l0": "1"}, "picture": "png"}
    p = _problem(replay(url, "POST", "/v1/workspaces/preview", body), 422, "budget-exceeded")
    assert p["budget"] == "max_preview_picture_cells"


def test_preview_label_boxes_count_against_a_budget(url: str) -> None:
    box = {"name": "a", "lower": [0, 0], "upper": [400, 400]}
    body = {"workspace": {"cells": [100, 100], "l_hat": "1", "l0": "1",
                          "label_boxes": [box] * 1000}, "picture": "none"}
    p = _problem(replay(url, "POST", "/v1/workspaces/preview", body, timeout=20),
                 422, "budget-exceeded")
    assert p["budget"] == "max_label_cells"


def _raw_post(url: str, path: str, body: dict[str, Any]) -> socket.socket:
    host, port = url.removeprefix("http://").split(":")
    data = json.dumps(body).encode()
    s = socket.create_connection((host, int(port)), timeout=10)
    s.sendall(f"POST {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
              f"Content-Length: {len(data)}\r\n\r\n".encode() + data)
    return s


def test_a_preview_runs_in_the_planning_pool_and_stops_when_the_client_leaves(url: str) -> None:
    big = {"workspace": {"cells": [316, 316], "l_hat": "1", "l0": "1"}, "picture": "none"}
    client = _raw_post(url, "/v1/workspaces/preview", big)
    try:
        deadline = time.monotonic() + 30
        busy = None
        while time.monotonic() < deadline:  # the preview holds the one planning slot
            if select.select([client], [], [], 0)[0]:
                # the preview was answered already (a probe held the slot when it came, so it
                # was refused): send it again; the two requests race, the test must not
                client.close()
                client = _raw_post(url, "/v1/workspaces/preview", big)
                time.sleep(0.2)
                continue
            busy = replay(url, "POST", "/v1/plans", PAPER_PLAN, timeout=20)
            if busy.status == 503:
                break
            time.sleep(0.2)
        assert busy is not None and busy.status == 503, "the preview did not take a slot"
        assert not busy.stalled
    finally:
        client.close()
    deadline = time.monotonic() + 30
    while True:  # the client left: its worker is stopped and the slot comes back
        after = replay(url, "POST", "/v1/plans", PAPER_PLAN, timeout=30)
        if after.status == 200 or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert after.status == 200, (after.status, after.body[:300])
    assert after.problem["status"] == "feasible"


@pytest.mark.parametrize("changes", [
    {"transitions": {"duration": "0.000001"}},
    {"formula": "F[0,999999999999999] green"},
])
def test_a_degenerate_lattice_is_refused_before_planning(url: str,
                                                         changes: dict[str, Any]) -> None:
    out = replay(url, "POST", "/v1/plans", {**PAPER_PLAN, **changes}, timeout=20)
    p = _problem(out, 422, "budget-exceeded")
    assert p["budget"] == "max_lattice_ticks" and p["limit"] == 10_000


def test_a_simulation_submission_does_not_build_a_huge_workspace(url: str) -> None:
    box = {"name": "obs", "lower": [0, 0], "upper": [10, 10]}
    plan = {**PAPER_PLAN, "initial": {"region": 1},
            "workspace": {"cells": [316, 316], "l_hat": "1.5", "l0": "0.5",
                          "label_boxes": [box] * 1000}}
    out = replay(url, "POST", "/v1/simulations", {"plan": plan}, timeout=10)
    assert out.status == 202, (out.status, out.body[:300])
    assert not out.stalled


def test_building_a_workspace_counts_against_the_plan_budget(
        tmp_path_factory: pytest.TempPathFactory) -> None:
    # The arrays build 316 x 316 cells in tens of milliseconds: a budget of 2 ms is gone
    # before the search starts, on any machine.
    with server(tmp_path_factory.mktemp("budget"), plan_time_budget_s=0.002) as base:
        plan = {"workspace": {"cells": [316, 316], "l_hat": "1", "l0": "1"},
                "transitions": {"duration": "1"}, "formula": "F[0,10] true"}
        p = _problem(replay(base, "POST", "/v1/plans", plan, timeout=60), 422,
                     "budget-exceeded")
        assert p["budget"] == "max_seconds" and "building the workspace" in p["detail"]


def test_the_server_still_plans_after_all_this(url: str, tmp_path: Path) -> None:
    out = replay(url, "POST", "/v1/plans", PAPER_PLAN, timeout=60)
    assert out.status == 200 and out.problem["status"] == "feasible"
