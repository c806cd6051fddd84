"""What the page makes of hostile input, of the task's obstacles and typos, of infeasible tasks
and of a changed input, in Debian's chromium against one live server for the module.

Each test stands for a numbered case of issue 19: hostile label names run no script (7), the
obstacles are what the task forbids (3), a proposition no region carries is warned about (5),
stale views go when the input changes and the 422 banner is brought into view (4), an
infeasible plan disables Simulate and shows its diagnosis as tables, Apply planning the
relaxed formula (5).
"""

from __future__ import annotations

import json
import re
import urllib.request
from typing import Any

HOSTILE = 'var(--a) "x><img src=x onerror=window.__pwned=1>'
SMALL = {"cells": [2, 1], "l_hat": "0.1", "l0": "0.5", "labels": {"2": ["green"]}}


def _load(p: Any, body: dict[str, Any]) -> None:
    page = p.page
    page.fill("#body", json.dumps(body))
    page.wait_for_selector("#grid rect.cell")
    page.wait_for_function("(f) => document.getElementById('formula').value === f",
                           arg=body["formula"])


def _plan(p: Any) -> None:
    p.page.click("#plan-btn")
    p.page.wait_for_selector("#plan-summary .status-line .badge")


def test_hostile_label_names_run_no_script(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    body = {"workspace": {"cells": [3, 3], "l_hat": "1.5", "l0": "0.5",
                          "labels": {"2": [HOSTILE], "9": ["green"], "5": [f"<b>{HOSTILE}"]}},
            "initial": {"region": 1}, "formula": "F[0,60] green"}
    _load(p, body)
    _plan(p)
    page.wait_for_selector("#objective")
    # had a name become markup, its image would have failed to load by now and run its script
    page.wait_for_function("() => [...document.images].every(i => i.complete)")
    page.wait_for_timeout(200)
    assert page.evaluate("window.__pwned") is None
    # no markup came out of the names: no image anywhere, no style attribute in the drawing
    assert page.evaluate("[...document.querySelectorAll('img')].map(i => i.id)") \
        == ["viewer-img"]
    styles = page.evaluate("[...document.querySelectorAll('[style]')]"
                           ".map(n => n.getAttribute('style'))")
    assert all(re.fullmatch(r"background: rgb\(\d+, \d+, \d+\);", s) for s in styles), styles
    legend = page.inner_text("#legend")
    assert HOSTILE in legend and f"<b>{HOSTILE}" in legend
    # the colours are the palette's, whatever the name
    fills = {c.get_attribute("data-region"): c.get_attribute("fill")
             for c in page.query_selector_all("#grid rect.cell")}
    assert fills["2"].startswith("#") and fills["5"].startswith("#") and fills["9"] == "#2ca02c"
    swatches = page.evaluate("[...document.querySelectorAll('#legend .sw-label')]"
                             ".map(s => s.style.background)")
    assert all(s.startswith("rgb(") for s in swatches), swatches
    assert HOSTILE in page.inner_text("#visits")
    p.shot("12-hostile-labels")
    assert p.errors == [], p.errors
    # and were one to slip through, the page's policy would not run it
    with urllib.request.urlopen(server + "/", timeout=30) as r:
        csp = r.headers["Content-Security-Policy"]
    assert "script-src 'self'" in csp and "unsafe-inline" not in csp


def test_obstacles_are_what_the_task_forbids_and_typos_are_warned(server: str,
                                                                   open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    body = {"workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                          "labels": {"6": ["wall"], "7": ["wall"], "10": ["obs"],
                                     "16": ["green"]}},
            "initial": {"region": 1}, "formula": "G !wall & F[0,60] gren"}
    _load(p, body)
    page.wait_for_selector("#formula-status.warn #unknown-props")
    assert "No region carries gren" in page.inner_text("#unknown-props")
    assert "green" in page.inner_text("#unknown-props")
    page.fill("#formula", "G !wall & F[0,60] green")
    page.wait_for_selector("#formula-status.ok")
    assert page.query_selector("#unknown-props") is None
    _plan(p)
    page.wait_for_selector("#objective")
    assert page.inner_text("#plan-obstacles") == "wall"
    obstacles = sorted(int(o.get_attribute("data-region"))
                       for o in page.query_selector_all("#grid rect.cell.obstacle"))
    assert obstacles == [6, 7]  # 'obs' is not forbidden by this task
    assert page.inner_text("#legend-obstacles") == "obstacle (wall)"
    p.shot("13-obstacles-from-the-task")


def test_stale_views_go_when_the_input_changes(server: str, open_page: Any) -> None:
    p = open_page(server, "/")
    page = p.page
    page.set_viewport_size({"width": 1400, "height": 520})
    body = {"workspace": SMALL, "initial": {"region": 1}, "formula": "F[0,10] green",
            "transitions": {"duration": 4}}
    _load(p, body)
    page.uncheck("#sim-plots")
    _plan(p)
    page.click("#curl-plan-btn")
    page.wait_for_selector("#curl-box:not([hidden])")
    page.click("#simulate-btn")
    page.wait_for_selector("#sim-status[data-status=succeeded]", timeout=300_000)
    page.wait_for_selector("#outcome")
    assert page.query_selector("#grid polyline.exec-path") is not None
    # a formula that does not parse: every view of the old task goes
    page.fill("#formula", "F[0,10] green &")
    page.wait_for_selector("#formula-status.error")
    assert page.is_hidden("#plan-summary") and page.is_hidden("#sim-summary")
    assert page.query_selector("#grid line.run-prefix") is None
    assert page.query_selector("#grid polyline.exec-path") is None
    assert page.is_hidden("#progress-box") and page.is_hidden("#curl-box")
    assert page.is_hidden("#player") and page.inner_text("#sim-status") == ""
    # the 422 banner is brought into view, wherever the page was scrolled to
    page.evaluate("window.scrollTo(0, document.body.scrollHeight)")
    page.click("#plan-btn")
    page.wait_for_selector("#message:not(.info) pre.caret")
    box = page.evaluate("(() => { const r = document.getElementById('message')"
                        ".getBoundingClientRect(); return [r.top, r.bottom, innerHeight]; })()")
    assert box[0] >= 0 and box[1] <= box[2], box
    # editing the body clears a plan too
    page.fill("#formula", "F[0,10] green")
    page.wait_for_selector("#formula-status.ok")
    _plan(p)
    assert page.is_visible("#plan-summary")
    page.fill("#body", json.dumps({**body, "formula": "F[0,12] green"}))
    page.wait_for_function("() => document.getElementById('formula').value === 'F[0,12] green'")
    assert page.is_hidden("#plan-summary")
    assert page.query_selector("#grid line.run-prefix") is None
    assert p.errors == [] or all("422" in e for e in p.errors), p.errors


def test_an_infeasible_plan_shows_its_diagnosis_and_applies_a_relaxation(
        server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    body = {"workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                          "labels": {"14": ["green"], "6": ["obs"]}},
            "initial": {"region": 1}, "formula": "F[0,10] green & G !obs"}
    _load(p, body)
    # simulated before planning: the job fails, and its reason is said once, not three times
    page.click("#simulate-btn")
    page.wait_for_selector("#sim-status[data-status=failed]", timeout=300_000)
    page.wait_for_selector("#message:not(.info)")
    reason = page.inner_text("#message")
    assert "the task is infeasible" in reason
    explanation = reason.split("the task is infeasible: ", 1)[1][:60]
    assert page.inner_text("body").count(explanation) == 1
    _plan(p)
    assert "infeasible" in page.inner_text("#plan-summary .status-line")
    assert page.is_disabled("#simulate-btn")
    assert "infeasible" in page.inner_text("#simulate-hint")
    # the useful part first: the cause, each goal's earliest reach, the relaxations
    first = page.query_selector("#plan-summary > :nth-child(3)")
    assert first.get_attribute("id") == "diagnosis-cause"
    reach = page.query_selector_all("#reach tbody tr")
    assert [r.query_selector("td").inner_text() for r in reach] == ["green"]
    assert "25 s" in reach[0].inner_text()
    rows = page.query_selector_all("#relaxations tbody tr")
    assert rows, page.inner_text("#plan-summary")
    relaxed = rows[0].query_selector("button.apply").get_attribute("data-formula")
    assert relaxed != body["formula"] and "green" in relaxed
    # the search's explanation is folded away below
    assert not page.evaluate("document.querySelector('details.explanation-box').open")
    p.shot("14-infeasible-diagnosis")
    rows[0].query_selector("button.apply").click()
    page.wait_for_selector("#objective")
    assert page.input_value("#formula") == relaxed
    assert json.loads(page.input_value("#body"))["formula"] == relaxed
    assert "feasible" in page.inner_text("#plan-summary .status-line")
    assert page.is_enabled("#simulate-btn")
    assert p.errors == [], p.errors


def test_the_printed_run_and_a_3d_workspace_layer_by_layer(server: str,
                                                           open_page: Any) -> None:
    """Issue 19, case 8 and 'more examples': the paper's printed 50 s run beside the optimal
    one, drawn and simulated as given; the body's arrays on one line; a 3-D grid one z layer
    at a time."""
    p = open_page(server)
    page = p.page
    # at 800 px the header keeps to one line
    page.set_viewport_size({"width": 800, "height": 900})
    assert page.evaluate("document.querySelector('header').getBoundingClientRect().height") < 60
    page.set_viewport_size({"width": 1400, "height": 1000})
    page.click("#load-printed")
    page.wait_for_selector("#grid .run-visit")
    prefix = [int(n.get_attribute("data-region"))
              for n in page.query_selector_all("#grid .run-visit[data-part=prefix]")]
    assert prefix == [1, 2, 3, 4, 5, 12, 13, 14, 11, 12, 5]
    assert page.query_selector_all("#grid .run-visit.prefix")[-1].text_content() == "50 s"
    assert '"cells": [4, 4],' in page.input_value("#body")
    page.click("#curl-sim-btn")
    page.wait_for_selector("#curl-box:not([hidden])")
    sent = json.loads(page.inner_text("#curl-text").split("--data-binary '", 1)[1]
                      .rsplit("'", 1)[0])
    assert "plan" not in sent and [v["region"] for v in sent["run"]["prefix"]] == prefix
    assert sent["formula"] == "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"
    # planning it finds the optimal run instead, and the given one is gone
    _plan(p)
    assert "40 s" in page.inner_text("#objective")
    # a 3-D workspace: all layers side by side, or one at a time
    body = {"workspace": {"cells": [2, 2, 3], "l_hat": "0.1", "l0": "0.5",
                          "labels": {"12": ["green"]}},
            "initial": {"region": 1}, "formula": "F[0,60] green"}
    _load(p, body)
    page.wait_for_selector("#layer-box:not([hidden])")
    assert [o.get_attribute("value") for o in page.query_selector_all("#layer option")] \
        == ["all", "0", "1", "2"]
    assert len(page.query_selector_all("#grid rect.cell")) == 12
    _plan(p)
    page.wait_for_selector("#objective")
    page.select_option("#layer", "2")
    cells = sorted(int(c.get_attribute("data-region"))
                   for c in page.query_selector_all("#grid rect.cell"))
    assert cells == [9, 10, 11, 12]
    shown = {int(n.get_attribute("data-region"))
             for n in page.query_selector_all("#grid .run-visit")}
    assert shown and shown <= set(cells)
    assert "z layer 2" in page.text_content("#grid")
    p.shot("15-3d-layer")
    assert p.errors == [], p.errors
