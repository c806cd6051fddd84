"""The page's and the docs' routes, without a browser: what is served, and that nothing
points to another host."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient

from app.main import create_app


def _client() -> TestClient:
    return TestClient(create_app())


def test_the_page_is_served_at_the_root_and_at_ui() -> None:
    c = _client()
    for path in ("/", "/ui"):
        r = c.get(path)
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
        assert '<script type="module" src="/ui/static/app.js">' in r.text
    for name, media in (("app.js", "javascript"), ("api.js", "javascript"),
                        ("grid.js", "javascript"), ("style.css", "text/css"),
                        ("favicon.svg", "image/svg+xml")):
        r = c.get(f"/ui/static/{name}")
        assert r.status_code == 200 and media in r.headers["content-type"], name
    assert c.get("/ui/static/nope.js").status_code == 404


def test_the_page_loads_nothing_from_another_host() -> None:
    c = _client()
    from app.api.routes.ui import STATIC

    files = sorted(f.name for f in STATIC.iterdir() if f.suffix in (".js", ".css"))
    assert {"app.js", "html.js", "sim_view.js", "style.css"} <= set(files)
    texts = [c.get(p).text for p in ("/", *(f"/ui/static/{f}" for f in files))]
    for text in texts:
        urls = re.findall(r"""(?:src|href)=["'](https?:)?//""", text)
        assert urls == [], urls
        assert "@import" not in text and "cdn" not in text.lower()


def test_the_page_is_open_when_a_key_is_set(monkeypatch: pytest.MonkeyPatch) -> None:
    from app.core.config import get_settings

    monkeypatch.setenv("MITL_API_KEY", "k")
    get_settings.cache_clear()
    try:
        c = _client()
        assert c.get("/").status_code == 200
        assert c.get("/ui/static/app.js").status_code == 200
        assert c.get("/docs").status_code == 200
        assert c.get("/v1/examples/paper").status_code == 401
    finally:
        get_settings.cache_clear()


def test_the_grasp_points_are_the_paper_rods() -> None:
    model = _client().get("/ui/model.json").json()
    assert model["grasps"] == [[-0.2, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 0.0]]
    assert len(model["agents"]) == 3


def test_docs_and_redoc_use_the_packaged_assets() -> None:
    c = _client()
    docs = c.get("/docs").text
    assert "/docs/assets/swagger-ui-bundle.js" in docs and "/docs/assets/swagger-ui.css" in docs
    redoc = c.get("/redoc").text
    assert "/redoc/assets/redoc.standalone.js" in redoc
    for html in (docs, redoc):
        assert re.findall(r"""(?:src|href)=["']https?://""", html) == []
    for path in ("/docs/assets/swagger-ui-bundle.js", "/docs/assets/swagger-ui.css",
                 "/redoc/assets/redoc.standalone.js", "/redoc/logo-mini.svg",
                 "/docs/assets/LICENSE", "/redoc/assets/redoc.standalone.js.LICENSE.txt"):
        r = c.get(path)
        assert r.status_code == 200 and r.content, path
    assert c.get("/openapi.json").json()["paths"]["/v1/plans"]["post"]["summary"] == "Plan a task"


def test_the_page_is_served_with_a_content_security_policy() -> None:
    c = _client()
    for path in ("/", "/ui"):
        csp = c.get(path).headers["content-security-policy"]
        directives = dict(d.strip().split(" ", 1) for d in csp.split(";"))
        assert directives["script-src"] == "'self'" and directives["style-src"] == "'self'"
        assert directives["object-src"] == "'none'" and "unsafe" not in csp
    # the docs start from inline scripts of their own: the page's policy is not theirs
    for path in ("/docs", "/redoc"):
        assert "content-security-policy" not in c.get(path).headers
    # the page's markup has no inline script or style for the policy to refuse
    page = c.get("/").text
    assert "style=" not in page and re.findall(r"<script(?![^>]*\ssrc=)", page) == []


def test_the_page_settings_are_the_wire_settings_with_their_defaults() -> None:
    """Each control of the page's simulation settings (app/ui/static/settings.js) names a
    field of POST /v1/simulations and shows that field's default, so that a default changed
    in the wire model cannot leave the page showing the old one."""
    from pathlib import Path

    from app.models.simulations import SimulationRequest

    text = (Path(__file__).resolve().parents[2] / "app/ui/static/settings.js").read_text()
    entries = re.findall(r'\{ id: "[^"]+", path: "([^"]+)".*?def: ([^,]+),', text, re.S)
    assert len(entries) >= 18
    defaults = SimulationRequest.model_validate({"run": {
        "prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 1, "time": 1}],
        "period": 1}, "workspace": {"cells": [1, 1], "l_hat": "1", "l0": "1"},
        # an optional group's fields have their defaults inside the group
        "settings": {"limits": {}}}).model_dump()
    for path, shown in entries:
        value: object = defaults
        for key in path.split("."):
            assert isinstance(value, dict) and key in value, f"{path}: not a wire field"
            value = value[key]
        word = shown.strip()
        words: dict[str, object] = {"true": True, "false": False, "null": None}
        page = words[word] if word in words else word.strip('"') if word.startswith('"') \
            else float(word)
        assert page == value, f"{path}: the page says {shown.strip()}, the model {value!r}"
