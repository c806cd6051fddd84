"""POST /v1/automata: the non-Zeno form by default, the plain automaton on request."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app.core.config import get_settings
from app.main import create_app
from planner.automata.emptiness import check
from planner.automata.formats.tchecker import from_tchecker


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    get_settings.cache_clear()
    with TestClient(create_app()) as c:
        yield c


def _export(client: TestClient, **body: object) -> dict[str, object]:
    r = client.post("/v1/automata", json={"formula": "F[0,50] p & G !p", **body})
    assert r.status_code == 200, r.text
    out: dict[str, object] = r.json()
    return out


def test_tchecker_is_non_zeno_by_default(client: TestClient) -> None:
    default = _export(client, format="tchecker")
    assert default["non_zeno"] is True
    text = str(default["content"])
    assert "# time progress: yes" in text and "clock:1:c___zeno" in text
    assert "tck-liveness -a couvscc -l accepting" in text
    assert check(from_tchecker(text), non_zeno=False).empty  # no accepting cycle at all
    plain = _export(client, format="tchecker", non_zeno=False)
    assert plain["non_zeno"] is False and "# time progress: no" in str(plain["content"])
    assert not check(from_tchecker(str(plain["content"])), non_zeno=False).empty  # Zeno
    assert default["facts"] == plain["facts"]  # the facts describe the formula's automaton


def test_every_format_says_which_it_is(client: TestClient) -> None:
    js = _export(client, format="json")
    assert json.loads(str(js["content"]))["non_zeno"] is True
    assert json.loads(str(_export(client, format="json", non_zeno=False)["content"]))[
        "non_zeno"] is False
    assert "// time progress: yes" in str(_export(client, format="uppaal")["content"])
    assert "// time progress: yes" in str(_export(client, format="dot")["content"])
    hoa = client.post("/v1/automata", json={"formula": "G F p", "format": "hoa"}).json()
    assert hoa["non_zeno"] is False and 'time-progress: "untimed' in hoa["content"]
    bad = client.post("/v1/automata", json={"formula": "G F p", "non_zeno": "yes"})
    assert bad.status_code == 422
