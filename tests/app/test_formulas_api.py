"""POST /v1/formulas/parse, errors as problem details, limits, health and metrics."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app.core.config import get_settings
from app.main import create_app

PAPER = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"


@pytest.fixture
def client() -> Iterator[TestClient]:
    get_settings.cache_clear()
    with TestClient(create_app()) as c:
        yield c
    get_settings.cache_clear()


def _problem(r: object, status: int, kind: str) -> dict[str, object]:
    assert r.status_code == status, r.text  # type: ignore[attr-defined]
    assert r.headers["content-type"].startswith("application/problem+json")  # type: ignore[attr-defined]
    body: dict[str, object] = r.json()  # type: ignore[attr-defined]
    assert body["type"] == f"urn:mitl-planner:problem:{kind}" and body["status"] == status
    assert body["title"] and body["detail"]
    return body


def test_parse_the_paper_formula(client: TestClient) -> None:
    r = client.post("/v1/formulas/parse", json={"formula": PAPER})
    assert r.status_code == 200
    body = r.json()
    assert body["text"]["ascii"] == "G !obs & F[0,50] (green & F[0,20] blue)"
    assert body["text"]["unicode"] == "□ ¬obs ∧ ◇[0,50] (green ∧ ◇[0,20] blue)"
    assert body["ast"]["op"] == "and" and body["ast"]["left"]["op"] == "always"
    assert body["facts"] == {
        "propositions": ["blue", "green", "obs"], "largest_constant": "50", "size": 9,
        "temporal_depth": 2, "temporal_operators": 3, "untimed": False,
    }


def test_parse_gives_the_nnf(client: TestClient) -> None:
    r = client.post("/v1/formulas/parse", json={"formula": "!(p U[1,2] q)"})
    assert r.json()["nnf"]["ascii"] == "!p R[1,2] !q"
    assert r.json()["nnf_ast"]["op"] == "release"


def test_syntax_error_has_line_column_and_excerpt(client: TestClient) -> None:
    body = _problem(client.post("/v1/formulas/parse", json={"formula": "p & & q"}), 422,
                    "formula-syntax")
    assert (body["line"], body["column"]) == (1, 5)
    assert body["excerpt"] == "p & & q\n    ^"
    assert "a proposition" in body["expected"]  # type: ignore[operator]


def test_punctual_interval(client: TestClient) -> None:
    body = _problem(client.post("/v1/formulas/parse", json={"formula": "F[3,3] p"}), 422,
                    "formula-invalid")
    assert "punctual" in str(body["detail"]) and body["column"] == 2


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"content": b"{bad json", "headers": {"content-type": "application/json"}},
         "malformed JSON"),
        ({"json": {"formula": "p", "extra": 1}}, "body.extra: Extra inputs"),
        ({"json": {"formula": 5}}, "body.formula"),
        ({"json": {}}, "body.formula: Field required"),
        ({"json": [1, 2]}, "body"),
    ],
)
def test_malformed_requests(client: TestClient, kwargs: dict[str, object], words: str) -> None:
    body = _problem(client.post("/v1/formulas/parse", **kwargs), 422, "validation")  # type: ignore[arg-type]
    assert words in str(body["detail"])


def test_body_over_the_limit_is_413(client: TestClient) -> None:
    big = b'{"formula": "' + b"p & " * 500_000 + b'p"}'
    _problem(client.post("/v1/formulas/parse", content=big,
                         headers={"content-type": "application/json"}), 413, "payload-too-large")


def test_formula_over_the_length_limit(client: TestClient) -> None:
    body = _problem(client.post("/v1/formulas/parse", json={"formula": "p & " * 5000 + "p"}),
                    422, "formula-too-long")
    assert "limit of 10000" in str(body["detail"])


def test_api_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MITL_API_KEY", "s3cret")
    get_settings.cache_clear()
    with TestClient(create_app()) as c:
        _problem(c.post("/v1/formulas/parse", json={"formula": "p"}), 401, "unauthorized")
        _problem(c.post("/v1/formulas/parse", json={"formula": "p"},
                        headers={"X-API-Key": "wrong"}), 401, "unauthorized")
        assert c.post("/v1/formulas/parse", json={"formula": "p"},
                      headers={"X-API-Key": "s3cret"}).status_code == 200
        assert c.post("/v1/formulas/parse", json={"formula": "p"},
                      headers={"Authorization": "Bearer s3cret"}).status_code == 200
        assert c.get("/healthz").status_code == 200
    get_settings.cache_clear()


def test_health_ready_metrics_and_404(client: TestClient) -> None:
    assert client.get("/healthz").json()["status"] == "ok"
    assert client.get("/readyz").json()["status"] == "ready"
    client.post("/v1/formulas/parse", json={"formula": "p"})
    text = client.get("/metrics").text
    assert 'mitl_http_requests_total{method="POST",route="/v1/formulas/parse",status="200"}' in text
    _problem(client.get("/v1/nothing"), 404, "not-found")
