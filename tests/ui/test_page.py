"""The page at ``/`` in a real browser (Debian's chromium through Playwright), against a
live uvicorn: the paper's example planned and simulated, parse errors with their caret,
the 401 message, copy as curl, an infeasible task, and the offline API docs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import urllib.request
from typing import Any

import pytest

from tests.ui.conftest import API_KEY

PAPER_RUN = [1, 8, 9, 16, 15, 14, 11, 12, 5]
ENDED = ("succeeded", "failed", "cancelled")
# generous: the machine may be loaded; the test never times the simulation
SIMULATION_WAIT_MS = int(os.environ.get("MITL_TEST_SIM_WAIT_MS", "600000"))


def _visits(page: Any, part: str) -> list[int]:
    nodes = page.query_selector_all(f"#grid .run-visit[data-part={part}]")
    return [int(n.get_attribute("data-region")) for n in nodes]


def _plan_paper(p: Any) -> None:
    p.page.click("#load-paper")
    p.page.wait_for_selector("#grid rect.cell")
    p.page.wait_for_selector("#formula-status.ok")
    p.page.click("#plan-btn")
    p.page.wait_for_selector("#objective")


def test_the_paper_example_planned_and_simulated(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    assert page.title() == "mitl-planner"
    p.shot("01-opened")
    page.click("#load-paper")
    page.wait_for_selector("#grid rect.cell")
    # the workspace to scale: 16 regions, two obstacles, the initial region marked
    assert len(page.query_selector_all("#grid rect.cell")) == 16
    obstacles = page.query_selector_all("#grid rect.cell.obstacle")
    assert sorted(int(o.get_attribute("data-region")) for o in obstacles) == [6, 10]
    assert page.get_attribute("#grid rect.cell.initial", "data-region") == "1"
    page.wait_for_selector("#formula-status.ok")
    assert "propositions: blue, green, obs" in page.inner_text("#formula-status")
    p.shot("02-paper-loaded")

    page.click("#plan-btn")
    page.wait_for_selector("#objective")
    assert _visits(page, "prefix") == PAPER_RUN
    assert _visits(page, "cycle") == [4, 5]
    assert "40 s" in page.inner_text("#objective")
    times = [n.text_content() for n in page.query_selector_all("#grid .run-visit.prefix")]
    assert times[0] == "0 s" and times[5] == "25 s" and times[-1] == "40 s"
    assert page.query_selector("#grid line.run-prefix") is not None
    assert page.query_selector("#grid line.run-cycle") is not None
    assert "feasible" in page.inner_text("#plan-summary")
    p.shot("03-planned")

    # the paper's simulation as the example gives it, plots included
    assert page.is_checked("#sim-plots") and page.input_value("#sim-rate") == "20"
    page.click("#simulate-btn")
    page.wait_for_selector("#progress-box:not([hidden])")
    p.shot("04-simulating")
    try:
        page.wait_for_selector(", ".join(f"#sim-status[data-status={s}]" for s in ENDED),
                               timeout=SIMULATION_WAIT_MS)
    except Exception as exc:
        p.shot("04b-simulation-did-not-end")
        jobs = urllib.request.urlopen(server + "/v1/jobs", timeout=30).read().decode()
        raise AssertionError(f"no end in sight: {p.requests[-5:]}; the server's jobs: {jobs}") \
            from exc
    assert page.get_attribute("#sim-status", "data-status") == "succeeded", (
        page.inner_text("#sim-status"), page.inner_text("#message"), p.requests[-5:])
    page.wait_for_selector("#verdicts")
    rows = page.query_selector_all("#verdicts tbody tr")
    names = [r.query_selector("td").inner_text() for r in rows]
    assert {"funnel_s", "funnel_v", "tube", "containment", "arrival", "obstacles"} <= set(names)
    # the outcome leads, and it is amber: the run holds, but only just (issue 19, case 1)
    assert page.get_attribute("#outcome", "data-state") == "warnings"
    assert "satisfied with warnings" in page.inner_text("#outcome .status-line")
    warnings = [w.inner_text() for w in page.query_selector_all("#sim-warnings li")]
    assert len(warnings) == 2, warnings
    assert warnings[0].startswith("funnel_s:") and "at t = 47.46 s" in warnings[0]
    assert "432.8 N at t = 46.03 s" in warnings[1] and "max_input_force = 100 N" in warnings[1]
    assert all("fix:" in w for w in warnings)
    classes = {r.get_attribute("data-verdict"): r.get_attribute("class") for r in rows}
    assert classes["funnel_s"] == "warned"
    assert all(c == "holds" for n, c in classes.items() if n != "funnel_s"), classes
    assert page.inner_text("#mitl-verdict") == "satisfied"
    assert page.get_attribute("#sim-status", "data-status") == "succeeded"
    assert page.query_selector("#grid polyline.exec-path") is not None
    # the plots arrive (fetched with the page's headers, shown from blobs)
    page.wait_for_function(
        "() => { const imgs = [...document.querySelectorAll('#plots img')];"
        " return imgs.length === 5 && imgs.every(i => i.complete && i.naturalWidth > 0); }")
    assert sorted(i.get_attribute("data-plot") for i in page.query_selector_all("#plots img")) \
        == ["funnels", "inputs", "tracking", "tube", "workspace"]
    # a click opens a plot full size, with its SVG beside it
    page.click("#plots img[data-plot=funnels]")
    page.wait_for_selector("#viewer:not([hidden])")
    page.wait_for_function("() => document.getElementById('viewer-img').naturalWidth > 1000")
    assert page.get_attribute("#viewer-img", "data-plot") == "funnels"
    assert page.get_attribute("#viewer-svg", "download") == "funnels.svg"
    assert page.get_attribute("#viewer-svg", "href").startswith("blob:")
    size = page.evaluate("new Promise((ok, no) => { const i = new Image(); i.onload = () => "
                         "ok([i.naturalWidth, i.naturalHeight]); i.onerror = no; "
                         "i.src = document.getElementById('viewer-svg').href; })")
    assert size[0] > 500 and size[1] > 300, size  # the SVG itself, drawn
    p.shot("05a-plot-full-size")
    page.click("#viewer-close")
    assert page.is_hidden("#viewer")
    # the time slider moves the object and its three grasp points
    assert page.is_visible("#closeup")
    start = page.get_attribute("#grid circle.object", "cx")
    slider = page.query_selector("#time-slider")
    last = int(slider.get_attribute("max"))
    assert last > 100
    slider.fill(str(last // 2))
    assert page.inner_text("#time-label") != "t = 0.00 s"
    assert page.get_attribute("#grid circle.object", "cx") != start
    assert len(page.query_selector_all("#grid circle.grasp")) == 3
    p.shot("05-simulated")
    width = page.query_selector("#play-btn").bounding_box()["width"]
    page.click("#play-btn")
    # Play becomes Pause without moving the slider beside it
    assert page.query_selector("#play-btn").bounding_box()["width"] == width
    page.wait_for_function(
        f"() => Number(document.getElementById('time-slider').value) > {last // 2}")
    page.click("#play-btn")
    assert p.errors == []
    assert p.hosts == set()


def test_an_invalid_formula_shows_its_caret(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    page.click("#load-paper")
    page.wait_for_selector("#formula-status.ok")
    page.fill("#formula", "G[0,inf) !obs & F[0,50] (green & ")
    page.wait_for_selector("#formula-status.error")
    text = page.inner_text("#formula-status")
    assert "Line 1, column 33:" in text
    assert "unexpected end of input" in text
    caret = page.inner_text("#formula-status pre.caret")
    assert caret.splitlines()[1] == " " * 32 + "^"
    # the body follows the formula
    assert json.loads(page.input_value("#body"))["formula"] == "G[0,inf) !obs & F[0,50] (green & "
    p.shot("06-formula-error")
    page.fill("#formula", "G[0,inf) !obs &\n F[5,2] green")
    page.wait_for_selector("#formula-status.error >> text=Line 2, column 3")
    assert "empty interval [5,2]" in page.inner_text("#formula-status")
    # planning it says so in plain words, caret included
    page.click("#plan-btn")
    page.wait_for_selector("#message:not(.info) pre.caret")
    assert "The formula is not valid MITL (line 2, column 3)" in page.inner_text("#message")
    assert "(HTTP 422)" in page.inner_text("#message")
    # issue 31: the words and the status ran together ("needs less.(HTTP 422)")
    assert ". (HTTP 422)" in page.inner_text("#message")
    page.fill("#formula", "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)")
    page.wait_for_selector("#formula-status.ok")


def test_a_missing_key_shows_the_401_message(keyed_server: str, open_page: Any) -> None:
    p = open_page(keyed_server)
    page = p.page
    page.click("#load-paper")
    page.wait_for_selector("#message:not(.info)")
    text = page.inner_text("#message")
    assert "This server needs an API key" in text and "(HTTP 401)" in text
    p.shot("07-missing-key")
    page.fill("#api-key", "wrong")
    page.click("#load-paper")
    page.wait_for_selector("#message:not(.info) >> text=refused the API key")
    page.fill("#api-key", API_KEY)
    page.click("#load-paper")
    page.wait_for_selector("#grid rect.cell")
    assert page.evaluate("sessionStorage.getItem('mitl-planner.api-key')") == API_KEY
    page.click("#plan-btn")
    page.wait_for_selector("#objective")
    assert _visits(page, "prefix") == PAPER_RUN
    # the key survives a reload of the tab, and the page uses it at once
    page.reload()
    assert page.input_value("#api-key") == API_KEY
    page.click("#load-paper")
    page.wait_for_selector("#grid rect.cell")
    p.shot("08-with-key")


@pytest.mark.skipif(shutil.which("curl") is None, reason="curl is not installed")
def test_copy_as_curl_gives_the_exact_request(keyed_server: str, open_page: Any) -> None:
    p = open_page(keyed_server)
    page = p.page
    page.fill("#api-key", API_KEY)
    _plan_paper(p)
    page.click("#curl-plan-btn")
    page.wait_for_selector("#curl-box:not([hidden])")
    command = page.inner_text("#curl-text")
    assert command.startswith("curl -sS") and "-X POST" in command
    assert f"{keyed_server}/v1/plans" in command and f"Bearer {API_KEY}" in command
    out = subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=120,
                         check=True)
    answer = json.loads(out.stdout)
    assert [v["region"] for v in answer["run"]["prefix"]] == PAPER_RUN
    page.click("#curl-sim-btn")
    page.wait_for_function(
        "() => document.getElementById('curl-text').textContent.includes('/v1/simulations')")
    body = page.inner_text("#curl-text").split("--data-binary '", 1)[1].rsplit("'", 1)[0]
    assert json.loads(body)["plan"]["formula"] == "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"


def test_an_infeasible_task_is_explained(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    body = {"workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                          "labels": {"14": ["green"], "6": ["obs"]}},
            "initial": {"region": 1}, "formula": "F[0,10] green & G !obs"}
    page.fill("#body", json.dumps(body))
    page.wait_for_selector("#grid rect.cell")
    page.wait_for_function("() => document.getElementById('formula').value.includes('F[0,10]')")
    page.click("#plan-btn")
    page.wait_for_selector("#diagnosis-cause")
    assert "infeasible" in page.inner_text("#plan-summary")
    assert page.text_content("#explanation").strip()
    p.shot("09-infeasible")
    # a body that is not JSON is said so before anything is sent
    page.fill("#body", "{\"workspace\": ")
    page.wait_for_selector("#body-status.error")
    page.click("#plan-btn")
    assert "not valid JSON" in page.inner_text("#message")
    # a malformed one is answered in plain words
    page.fill("#body", json.dumps({"workspace": {"cells": [4, 4]}, "formula": "F p"}))
    page.wait_for_selector("#body-status.ok")
    page.click("#plan-btn")
    page.wait_for_selector("#message:not(.info) >> text=not what the server expects")
    assert "workspace.l_hat: Field required" in page.inner_text("#message")
    assert p.errors == [] or all("422" in e for e in p.errors), p.errors


def test_the_api_docs_render_offline(server: str, open_page: Any) -> None:
    p = open_page(server, "/docs")
    page = p.page
    page.wait_for_selector(".swagger-ui .opblock-summary-description >> text=Plan a task")
    assert page.is_visible("text=Simulate a task or a run")
    p.shot("10-docs")
    assert p.hosts == set() and p.errors == []
    r = open_page(server, "/redoc")
    r.page.wait_for_selector("h2:has-text('Plan a task')")
    assert r.page.is_visible("h2:has-text('Simulate a task or a run')")
    r.shot("11-redoc")
    assert r.hosts == set() and r.errors == []
