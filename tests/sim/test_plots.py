"""Figures: each renders without a display, is not blank, and has the expected axes."""

from __future__ import annotations

import io
from fractions import Fraction

import matplotlib.image
import numpy as np
import pytest

from planner.search.run import TimedRun, Visit
from sim import plots
from sim.execute import ExecutionResult, execute
from sim.options import ControllerOptions
from sim.paper import paper_initial_state, paper_workspace

WS = paper_workspace()


@pytest.fixture(scope="module")
def result() -> ExecutionResult:
    def visit(r: int, k: int) -> Visit:
        return Visit(r, Fraction(5 * k), WS.region(r).labels, WS.region(r).center)

    run = TimedRun((visit(1, 0),), (visit(8, 1), visit(1, 2)), Fraction(10))
    return execute(run, WS, initial_state=paper_initial_state(),
                   options=ControllerOptions(feedforward=True))


def pixels(png: bytes) -> np.ndarray:
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    return np.asarray(matplotlib.image.imread(io.BytesIO(png), format="png"))


def not_blank(png: bytes) -> None:
    img = pixels(png)
    assert img.shape[0] > 200 and img.shape[1] > 200
    rgb = img[..., :3].reshape(-1, 3)
    assert rgb.std() > 0.05  # something is drawn
    assert (np.abs(rgb - rgb[0]).sum(axis=1) > 0.1).mean() > 0.02  # not a single colour


def test_workspace_preview_has_ids_and_labels() -> None:
    fig = plots.plot_workspace(WS)
    (ax,) = fig.axes
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 16
    assert "5\nblue" in texts and "14\ngreen" in texts and "6\nobs" in texts
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    assert ax.get_xlim() == (0.0, 16.0)
    not_blank(plots.render(fig))
    svg = plots.workspace_image(WS, fmt="svg")
    assert svg.lstrip().startswith(b"<?xml") and b"<svg" in svg


def test_workspace_with_the_run(result: ExecutionResult) -> None:
    fig = plots.plot_workspace(WS, result)
    (ax,) = fig.axes
    assert len(ax.lines) >= 2  # p_d and p_O
    assert "1 -> 8 -> 1" in ax.get_title()
    not_blank(plots.render(fig))


def test_tracking_has_three_axes_and_the_tube(result: ExecutionResult) -> None:
    fig = plots.plot_tracking(result)
    assert [a.get_ylabel() for a in fig.axes] == ["x (m)", "y (m)", "z (m)"]
    assert fig.axes[-1].get_xlabel() == "t (s)"
    assert all(len(a.collections) >= 1 for a in fig.axes)  # the l0 tube
    not_blank(plots.tracking_image(result))


def test_inputs_per_agent(result: ExecutionResult) -> None:
    fig = plots.plot_inputs(result)
    assert len(fig.axes) == 6
    titles = [a.get_title() for a in fig.axes]
    assert "agent 1: force" in titles and "agent 3: moment (Euler-rate dual)" in titles
    assert all(len(a.lines) == 3 for a in fig.axes)
    not_blank(plots.inputs_image(result))


def test_funnels_per_dof(result: ExecutionResult) -> None:
    fig = plots.plot_funnels(result)
    assert len(fig.axes) == 24
    titles = {a.get_title() for a in fig.axes}
    assert {"e_s,x (m)", "e_v,yaw (rad/s)", "xi_s,x", "xi_v,yaw"} <= titles
    assert all(len(a.lines) >= 1 for a in fig.axes)  # rendered in test_render_all
    assert b"<svg" in plots.render(plots.plot_tracking(result), "svg")


def test_render_refuses_other_formats() -> None:
    with pytest.raises(ValueError):
        plots.render(plots.plot_workspace(WS), "jpg")  # type: ignore[arg-type]


def test_render_all(result: ExecutionResult) -> None:
    images = plots.render_all(result)
    assert sorted(images) == ["funnels.png", "inputs.png", "tracking.png", "tube.png",
                              "workspace.png"]
    for data in images.values():
        not_blank(data)
