"""Figures: each renders without a display, is not blank, and has the expected axes."""

from __future__ import annotations

import io
from fractions import Fraction

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest

from planner.search.run import TimedRun, Visit
from sim.control.options import ControllerOptions
from sim.figures import plots
from sim.model.paper import paper_initial_state, paper_workspace
from sim.run.execute import ExecutionResult, execute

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
    forces = [a for a in fig.axes if a.get_title().endswith(": force")]
    assert all(len(a.lines) == 5 for a in forces)  # u(1..3), ||f_i|| and its peak
    assert all(len(a.lines) == 3 for a in fig.axes if a not in forces)
    not_blank(plots.inputs_image(result))


def test_the_plots_show_the_peaks_the_summary_reports(result: ExecutionResult) -> None:
    """Issue 19, case 2: the inputs and funnels plots read the solver-resolution record (the
    solver's steps with the samples), mark the peak, and say the summary's figure."""
    fig = plots.plot_inputs(result)
    forces = [a for a in fig.axes if a.get_title().endswith(": force")]
    for ax, peak in zip(forces, result.summary["peak_inputs"], strict=True):
        norm = next(line for line in ax.lines if line.get_label() == "||f_i||")
        assert float(np.max(norm.get_ydata())) == pytest.approx(peak["force_norm"], rel=1e-12)
        (note,) = [t.get_text() for t in ax.texts]
        assert note == (f"peak ||f|| = {peak['force_norm']:.4g} N\n"
                        f"at t = {peak['force_at']:.2f} s")
    # drawn from the solver-resolution record, decimated per pixel column: each curve's rows
    # are rows of the record (the solver's steps among them), at most five a column, and the
    # record's extremes are drawn exactly
    record = plots.solver_resolution(result)
    assert len(record) == len(result.samples) + len(result.steps)
    sample_times = set(result.samples.t.tolist())
    for i, ax in enumerate(forces):
        width = ax.get_position().width * fig.get_figwidth() * plots.COLUMNS_PER_INCH
        for k, line in enumerate(ax.lines[:3]):
            t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
            assert len(t) <= 5 * np.ceil(width)
            assert set(t.tolist()) <= set(record.t.tolist())
            assert not set(t.tolist()) <= sample_times  # the solver's steps are drawn
            assert y.max() == record.u[:, i, k].max() and y.min() == record.u[:, i, k].min()
    funnels = plots.plot_funnels(result)
    # every funnel curve decimated to its axes' columns, its extremes those of the record
    for ax in funnels.axes:
        width = ax.get_position().width * funnels.get_figwidth() * plots.COLUMNS_PER_INCH
        curves = [line for line in ax.lines if len(line.get_xdata()) > 2]
        assert curves and all(len(c.get_xdata()) <= 5 * np.ceil(width) for c in curves)
    xi = record.e_s[:, 0] / record.rho_s[:, 0]
    (xi_axes,) = [a for a in funnels.axes if a.get_title() == "xi_s,x"]
    drawn = next(line for line in xi_axes.lines if line.get_label() == "xi = e / rho")
    assert drawn.get_ydata().max() == xi.max() and drawn.get_ydata().min() == xi.min()
    notes = [t.get_text() for a in funnels.axes for t in a.texts]
    margin = {v["name"]: v["margin"] for v in result.summary["verdicts"]}
    assert len(notes) == 2
    for note, name in zip(notes, ("funnel_s", "funnel_v"), strict=True):
        assert note.startswith(f"max |xi| = 1 - {margin[name]:.2g}\n"), (note, margin[name])


def test_axes_hold_their_curves_and_titles_wrap(result: ExecutionResult) -> None:
    fig = plots.plot_tube(result)
    (ax,) = fig.axes
    top = ax.get_ylim()[1]
    curves = [line for line in ax.lines if len(line.get_ydata()) > 2]  # not the switch lines
    assert len(curves) == 2
    assert all(float(np.nanmax(line.get_ydata())) <= top for line in curves)
    long = ExecutionResult(**{**result.__dict__, "visits": result.visits * 8})
    title = plots.plot_workspace(WS, long).axes[0].get_title()
    assert "\n" in title and all(len(line) <= 78 for line in title.splitlines())
    assert title.replace("\n", " ").endswith("-> 1")


def test_the_workspace_uses_the_page_palette() -> None:
    fig = plots.plot_workspace(WS, obstacles=frozenset({"obs"}))
    colours = {p.get_facecolor()[:3] for p in fig.axes[0].patches}
    hexes = {matplotlib.colors.to_hex(c) for c in colours}
    assert {"#2ca02c", "#1f77b4", plots.OBSTACLE} <= hexes
    assert plots.label_colours({"wall", "obs", "green", "zone", "blue"}, frozenset({"wall"})) \
        == {"blue": "#1f77b4", "green": "#2ca02c", "obs": "#ff7f0e", "wall": plots.OBSTACLE,
            "zone": "#9467bd"}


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


def test_a_stopped_run_is_titled_with_where_it_stopped(result: ExecutionResult) -> None:
    from sim.verdicts.results import Failure

    stopped = ExecutionResult(**{**result.__dict__, "failure": Failure(
        0, 1.0215, "genuine", "v_x", (0.0,) * 12, (0.0,) * 12, (1.0,) * 12, "funnel exit", {})})
    title = plots.plot_workspace(WS, stopped).axes[0].get_title().replace("\n", " ")
    assert title.startswith("Executed run, stopped at t = 1.02 s in transition 1 -> 8: 1 -> 8 ")
    assert title.endswith("(planned: 1 -> 8 -> 1)")
