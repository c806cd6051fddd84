"""Bodies that are not UTF-8 (a lone surrogate sent as raw bytes, ``ED A0 80``, instead of
the ``\\ud800`` escape) answer 422 naming the byte on every route that takes a body, never a
500 (issue 20, case 4: the error answer could not be rendered). Loopback only."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.adversarial._live import replay, request, server

RAW_SURROGATE = bytes([0xED, 0xA0, 0x80])


@pytest.fixture(scope="module")
def url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    with server(tmp_path_factory.mktemp("bytes"), planning_workers=1) as base:
        yield base


@pytest.mark.parametrize("path,prefix", [
    ("/v1/formulas/parse", b'{"formula": "F '),
    ("/v1/verify", b'{"word": [{"labels": [], "time": 0}], "formula": "F '),
    ("/v1/automata", b'{"formula": "F '),
    ("/v1/plans", b'{"formula": "F '),
    ("/v1/simulations", b'{"plan": {"formula": "F '),
    ("/v1/workspaces/preview", b'{"workspace": {"cells": [2, 2], "l_hat": "'),
])
def test_a_raw_lone_surrogate_is_a_422(url: str, path: str, prefix: str) -> None:
    raw = prefix + RAW_SURROGATE + b'"}' + (b"}" if prefix.count(b"{") > 1 else b"")
    out = replay(url, "POST", path, raw=raw)
    assert out.status == 422, (out.status, out.body[:300])
    p = out.problem
    assert p["type"] == "urn:mitl-planner:problem:validation"
    assert f"offset {len(prefix)} is not UTF-8" in p["detail"]
    assert not out.stalled


def test_a_raw_lone_surrogate_in_a_query_or_path_is_not_a_500(url: str) -> None:
    for path in ("/v1/jobs?status=%ED%A0%80", "/v1/jobs/%ED%A0%80", "/v1/jobs/%ED%A0%80/result",
                 "/v1/examples/%ED%A0%80"):
        out = request(url, "GET", path)
        assert out.status is not None and 400 <= out.status < 500, (path, out.status)
