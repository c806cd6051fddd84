"""The robots as their users see them, in Debian's chromium against a live server (issue 28):
the paper's robots simulated from the page's controls with no JSON edited, their joint-space
verdicts and joint plots, the 3-D replay (WebGL through SwiftShader) played and scrubbed in
step with the slider, the timeline, the joint plots and a cursor line on every time plot, the
pictures; hostile robot, label and region names; a stopped run's transition and rounding."""

from __future__ import annotations

import base64
import io
import json
import re
from typing import Any

import numpy as np
import pytest

from tests.ui.conftest import ARTIFACTS

HOSTILE = 'var(--a) "x><img src=x onerror=window.__pwned=1>'
ENDED = "#sim-status[data-status=succeeded], #sim-status[data-status=failed]"
JOINT_VERDICTS = ["joint_limits", "manipulability", "robot_collisions", "obstacle_collisions",
                  "within_L_hat"]


def _canvas(page: Any, selector: str = "#replay-canvas") -> np.ndarray:
    """The replay's pixels (RGB) as the page drew them."""
    from PIL import Image

    url = page.evaluate(f"document.querySelector('{selector}').toDataURL('image/png')")
    data = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.float64)


def _slide(page: Any, index: int) -> None:
    page.fill("#time-slider", str(index))
    page.dispatch_event("#time-slider", "input")


def _cursors(page: Any) -> dict[str, str | None]:
    return page.evaluate("""() => ({
        replay: document.getElementById('replay-canvas').dataset.t ?? null,
        timeline: document.querySelector('#timeline .cursor')?.dataset.t ?? null,
        joints: document.querySelector('#joint-plots .cursor')?.dataset.t ?? null,
        label: document.getElementById('time-label').textContent })""")


def _simulate(p: Any) -> None:
    page = p.page
    page.click("#simulate-btn")
    page.wait_for_selector(ENDED, timeout=600_000)
    assert page.get_attribute("#sim-status", "data-status") == "succeeded", (
        page.inner_text("#message"), p.requests[-5:])
    page.wait_for_selector("#joint-verdicts")


def test_the_paper_robots_from_the_controls_replayed_in_3d(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    page.click("#load-paper")
    page.wait_for_selector("#grid rect.cell")
    page.wait_for_selector("#formula-status.ok")
    # every setting has its control, its default and a hint; the gains are folded away
    assert page.input_value("#sim-plant") == "lumped"
    assert "default lumped" in page.inner_text("tr[data-setting='settings.plant']")
    assert page.is_hidden("#sim-g_s")
    page.click("button.group-toggle[data-group^='Gains']")
    assert page.input_value("#sim-g_s") == "0.1" and page.input_value("#sim-g_v") == "2.5"
    assert "pose gain" in page.inner_text("#sim-g_s-hint")
    # the robots need MuJoCo and feedforward: two controls, no JSON; robots/timestep apply now
    assert page.get_attribute("tr[data-setting='settings.robots']", "class") == "inactive"
    page.select_option("#sim-plant", "mujoco")
    page.check("#sim-feedforward")
    assert "inactive" not in (page.get_attribute("tr[data-setting='settings.robots']",
                                                 "class") or "")
    sim_body = json.loads(page.input_value("#sim-body"))
    assert sim_body["settings"]["plant"] == "mujoco"
    assert sim_body["settings"]["options"] == {"feedforward": True}
    # a gain typed wrong is refused where it is typed, and kept out of the request
    page.fill("#sim-g_v", "fast")
    assert "a number" in page.inner_text("#sim-g_v-error")
    page.fill("#sim-g_v", "2.5")
    page.wait_for_function("() => document.getElementById('sim-g_v-error').textContent === ''")
    # a short task typed in the formula field (the robots' run stays under a minute)
    page.fill("#formula", "G[0,inf) !obs & F[0,20] blue")
    page.wait_for_selector("#formula-status.ok")
    page.wait_for_timeout(400)
    # the settings go into Copy-as-curl
    page.click("#curl-sim-btn")
    page.wait_for_function(
        "() => document.getElementById('curl-text').textContent.includes('/v1/simulations')")
    body = json.loads(page.inner_text("#curl-text").split("--data-binary '", 1)[1]
                      .rsplit("'", 1)[0])
    assert body["settings"]["plant"] == "mujoco"
    assert body["settings"]["options"]["feedforward"] is True
    assert "g_v" not in body["settings"].get("gains", {})
    assert body["plan"]["formula"] == "G[0,inf) !obs & F[0,20] blue"
    p.shot("20-robot-settings")
    _simulate(p)
    page.wait_for_selector("#outcome")
    assert page.get_attribute("#outcome", "data-state") == "satisfied", \
        page.inner_text("#sim-summary")[:2000]
    # the run's settings stay in view with its answer
    assert "MuJoCo, robots paper" in page.inner_text("#settings-line")
    assert "feedforward on" in page.inner_text("#settings-line")
    page.click("#run-settings-box summary")
    assert "mujoco" in page.inner_text("#run-settings tr[data-setting='settings.plant']")
    # the joint-space verdicts, with margins, and which robot failed first (none)
    rows = page.query_selector_all("#joint-verdicts tbody tr")
    assert [r.get_attribute("data-verdict") for r in rows] == JOINT_VERDICTS
    assert page.get_attribute("#robots-outcome", "data-state") == "satisfied"
    margins = [r.query_selector("td.num").inner_text() for r in rows]
    assert all(re.match(r"^-?\d", m) for m in margins), margins
    # the joint plots: three robots, angles against their ranges and torques
    assert len(page.query_selector_all("#joint-plots .joint-row")) == 3
    assert page.query_selector("#joint-plots polyline[data-joint=q1]") is not None
    assert len(page.query_selector_all("#joint-plots .joint-row[data-robot='1'] line.limit")) == 4
    # the simulated time, rounded (the plan: 20 s to blue, then its 10 s cycle once)
    assert re.match(r"^30 s simulated in", page.inner_text("#sim-times")), \
        page.inner_text("#sim-times")

    # the 3-D replay: drawn, with the workspace's colours and the robots' in it
    page.wait_for_selector("#replay-box[data-ready=true]")
    page.locator("#replay-box").scroll_into_view_if_needed()
    first = _canvas(page)
    assert first.std() > 10
    green = (first[..., 1] > 150) & (first[..., 0] < 120) & (first[..., 2] < 120)
    block = (first[..., 0] > 100) & (first[..., 1] < 70) & (first[..., 2] < 70)
    assert green.mean() > 0.005 and block.mean() > 0.005, (green.mean(), block.mean())
    labels = _canvas(page, "#replay-labels")
    assert labels.std() > 1  # the cells' ids and labels, the trail and the time are drawn
    # scrubbing: the slider moves the replay, the timeline and the joint plots together
    n = int(page.get_attribute("#time-slider", "max"))
    _slide(page, n // 2)
    c = _cursors(page)
    t = float(c["replay"] or "nan")
    assert c["timeline"] == c["joints"] == c["replay"] and f"t = {t:.2f} s" == c["label"], c
    middle = _canvas(page)
    assert np.abs(middle - first).mean() > 0.05  # the robots moved
    # the timeline marks the switches; a click on it moves the slider
    assert len(page.query_selector_all("#timeline .event.switch")) >= 4
    page.click("#timeline svg", position={"x": 20, "y": 20})
    assert int(page.input_value("#time-slider")) < n // 2
    # orbit and zoom
    box = page.locator("#replay-canvas").bounding_box()
    before = _canvas(page)
    page.mouse.move(box["x"] + 300, box["y"] + 200)
    page.mouse.down()
    page.mouse.move(box["x"] + 420, box["y"] + 240, steps=5)
    page.mouse.up()
    orbited = _canvas(page)
    assert np.abs(orbited - before).mean() > 1
    page.mouse.wheel(0, -600)
    page.wait_for_timeout(100)
    assert np.abs(_canvas(page) - orbited).mean() > 1
    page.click("#replay-follow")
    assert page.get_attribute("#replay-follow", "aria-pressed") == "true"
    # play: the slider and the replay run on together
    page.click("#replay-reset")
    _slide(page, 0)
    page.click("#play-btn")
    page.wait_for_function("() => Number(document.getElementById('time-slider').value) > 20")
    page.click("#play-btn")
    c = _cursors(page)
    assert float(c["replay"] or 0) > 0 and c["replay"] == c["timeline"], c
    p.shot("21-robots-replay")
    page.locator("#replay-box").screenshot(path=str(ARTIFACTS / "21b-replay.png"))

    # the pictures: stills that sort, the top view, the close-up, the animation (WebP)
    page.wait_for_selector("img[data-picture='animation.webp']")
    page.wait_for_function("() => [...document.querySelectorAll('img[data-picture]')]"
                           ".every(i => i.complete && i.naturalWidth > 0)", timeout=120_000)
    names = page.evaluate("[...document.querySelectorAll('img[data-picture]')]"
                          ".map(i => i.dataset.picture)")
    assert {"animation.webp", "top.png", "grasps.png", "scene_00.png"} <= set(names), names
    scenes = [x for x in names if x.startswith("scene_")]
    assert scenes == sorted(scenes)
    # every time plot has the same cursor, inside its axes
    page.wait_for_function("() => [...document.querySelectorAll('#plots img[data-plot]')]"
                           ".every(i => i.complete && i.naturalWidth > 0)")
    _slide(page, n // 3)
    lines = page.evaluate("[...document.querySelectorAll('#plots svg.plot-cursors line')]"
                          ".map(l => [l.closest('button').querySelector('img').dataset.plot,"
                          " Number(l.getAttribute('x1')), l.dataset.t])")
    assert {name for name, _, _ in lines} == {"tracking", "tube", "inputs", "funnels"}, lines
    assert all(0 < x < 1000 and t == _cursors(page)["replay"] for _, x, t in lines), lines
    page.locator("#view").screenshot(path=str(ARTIFACTS / "22-robots-view.png"))
    assert p.errors == [], p.errors
    assert p.hosts == set(), p.hosts


def test_hostile_names_and_a_stopped_run(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    body = {"workspace": {"cells": [2, 1], "l_hat": "1.5", "l0": "0.5",
                          "labels": {"2": ["goal", HOSTILE], "1": [f"<b>{HOSTILE}"]}},
            "initial": {"position": [1.6, 2.0, 0.44]}, "formula": "F[0,5] goal",
            "transitions": {"duration": 5}}
    page.fill("#body", json.dumps(body))
    page.wait_for_selector("#grid rect.cell")
    page.wait_for_selector("#formula-status.ok")
    # a hostile robot name pasted into the settings' JSON: shown as text, refused by the server
    page.click("#sim-body-details summary")
    page.fill("#sim-body", json.dumps({"settings": {"plant": "mujoco", "robots": HOSTILE}}))
    page.wait_for_function("(h) => document.getElementById('sim-robots').value === h",
                           arg=HOSTILE)
    page.click("#simulate-btn")
    page.wait_for_selector("#message:not(.info)")
    assert "settings.robots" in page.inner_text("#message")
    assert page.evaluate("window.__pwned") is None
    # the paper's robots without feedforward: they leave the velocity funnel at once (one
    # run: with the paper's gains the exit is not converged in the step, docs/robots.md, so
    # the checked run would be undetermined; this test is about how a stopped run is shown)
    page.select_option("#sim-robots", "paper")
    page.select_option("#sim-numerics", "fast")
    page.uncheck("#sim-plots")
    _simulate(p)
    assert page.get_attribute("#outcome", "data-state") == "violated"
    failure = page.inner_text("#failure")
    assert "transition 1 -> 2" in failure and "transition 0" not in failure, failure
    times = page.inner_text("#sim-times")
    assert re.match(r"^\d+(\.\d{1,4})? s simulated of the 15 s planned", times), times
    summary = re.sub(r"job [0-9a-f-]{36}", "job", page.inner_text("#sim-summary"))
    assert not re.search(r"\d{7,}", summary), summary  # no 1.021499999999943
    page.wait_for_selector("#replay-box[data-ready=true]")
    assert page.query_selector("#timeline .event.stop") is not None
    # the names were drawn as text, on the canvas and in the page: no markup came of them
    page.wait_for_timeout(200)
    assert page.evaluate("window.__pwned") is None
    assert page.evaluate("[...document.querySelectorAll('img')].map(i => i.id)") \
        == ["viewer-img"]
    assert _canvas(page, "#replay-labels").std() > 1
    p.shot("23-hostile-robots")
    assert all("422" in e for e in p.errors), p.errors


@pytest.mark.parametrize("value", ["0.1, 0.2", "1e-9", "-1"])
def test_a_setting_out_of_range_is_refused_at_its_control(server: str, open_page: Any,
                                                          value: str) -> None:
    p = open_page(server)
    page = p.page
    page.click("button.group-toggle[data-group^='Gains']")
    control = "#sim-g_s" if "," in value else "#sim-timestep" if "e" in value else "#sim-seed"
    page.fill(control, value)
    page.wait_for_selector(f"{control}.invalid")
    assert page.inner_text(f"{control}-error")
    assert json.loads(page.input_value("#sim-body")) == {"cycles": 1, "settings": {}}


def test_two_runs_compared_side_by_side(server: str, open_page: Any) -> None:
    p = open_page(server)
    page = p.page
    body = {"workspace": {"cells": [2, 1], "l_hat": "0.1", "l0": "0.5",
                          "labels": {"2": ["green"]}},
            "initial": {"region": 1}, "formula": "F[0,10] green", "transitions": {"duration": 4}}
    page.fill("#body", json.dumps(body))
    page.wait_for_selector("#grid rect.cell")
    page.wait_for_selector("#formula-status.ok")
    page.uncheck("#sim-plots")
    page.click("#simulate-btn")
    page.wait_for_selector(ENDED, timeout=300_000)
    page.wait_for_selector("#keep-btn:not([hidden])")
    page.click("#keep-btn")
    assert "Kept for comparison: lumped plant" in page.inner_text("#kept-note")
    assert page.query_selector("#grid polyline.exec-path.kept") is not None
    # a higher pose gain, the same task
    page.click("button.group-toggle[data-group^='Gains']")
    page.fill("#sim-g_s", "0.5")
    page.click("#simulate-btn")
    page.wait_for_selector("#compare", timeout=300_000)
    heads = [h.inner_text() for h in page.query_selector_all("#compare thead th")]
    assert "the paper's gains" in heads[1] and "g_s = 0.5" in heads[2], heads
    rows = {r.get_attribute("data-verdict") for r in page.query_selector_all("#compare tr")}
    assert {"funnel_s", "tube", "arrival"} <= rows
    assert page.query_selector("#compare td.better") is not None
    assert len(page.query_selector_all("#grid polyline.exec-path")) == 2  # both paths
    p.shot("24-compared")
    assert p.errors == [], p.errors
