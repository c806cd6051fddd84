"""Figures of a workspace and of an execution, rendered without a display (matplotlib Agg).

Each ``plot_*`` returns a :class:`matplotlib.figure.Figure` (built without ``pyplot``, so it is
safe in a server thread); :func:`render` turns it into PNG or SVG bytes, and each
``*_image`` function does both.

* :func:`plot_workspace`: the partition from above with region ids and labels; with a result,
  also the desired path, the object's path and the ball ``B(p_O, L_hat)`` at the switches
  (the paper's Fig. 4b and Fig. 5 in one view). Without a result it is the workspace preview.
* :func:`plot_tracking`: ``p_O`` against ``p_d`` per axis inside the shrinking position
  funnel ``p_d +/- rho_s`` and the ``l0`` bounds (Fig. 5).
* :func:`plot_tube`: the paper's claim itself, ``||p_O - p_d||`` against ``l0`` over time
  (x-y on a planar grid), with the switching times marked.
* :func:`plot_inputs`: the inputs ``u_i`` of each agent (Fig. 6): forces (rows 1-3, N) with
  ``||f_i||`` and its peak marked, and the Euler-rate moments (rows 4-6, N m), at most four
  agents a row.
* :func:`plot_funnels`: each error ``e_s,k``, ``e_v,k`` against ``+/- rho`` (its funnel), and
  ``xi`` against ``+/- 1``, the largest ``|xi|`` of each funnel marked.

Where peaks matter (inputs, funnels, tube) the curves are drawn from the solver-resolution
record: the trace at the solver's accepted steps (``ExecutionResult.steps``, the rows the
verdicts and ``summary.peak_inputs`` are computed from) merged with the samples
(``ExecutionResult.samples``), so a 10-30 ms spike after a switch is drawn, and the peak
marked on the plot is the one the summary reports.

Legends sit outside the data (above the panels or beside the map) and every panel has its
time axis labelled. :func:`figure` builds one of :data:`FIGURES` by name; :func:`render_all`
gives all of an execution as ``{file name: bytes}``.
"""

from __future__ import annotations

import io
import math
import textwrap
from typing import Literal

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from planner import Workspace
from sim.figures.decimate import extremes
from sim.verdicts.results import Trace
from sim.verdicts.verify import ExecutionResult

__all__ = [
    "FIGURES",
    "figure",
    "funnels_image",
    "inputs_image",
    "plot_funnels",
    "plot_inputs",
    "plot_tracking",
    "plot_tube",
    "plot_workspace",
    "render",
    "render_all",
    "tracking_image",
    "tube_image",
    "workspace_image",
]

ImageFormat = Literal["png", "svg"]
NAMED = {"green": "#2ca02c", "blue": "#1f77b4", "red": "#d62728", "orange": "#ff7f0e",
         "purple": "#9467bd", "yellow": "#e5c700"}
"""Labels named after a colour get it; the same palette as the page (app/ui/static/grid.js)."""
OTHERS = ("#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
"""The other labels' colours, in the order of their sorted names (as on the page)."""
OBSTACLE = "#5d6670"
_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
_TIME = "t (s)"
COLUMNS_PER_INCH = 110
"""Columns a curve is decimated to per inch of its axes' width: one per pixel at
:func:`render`'s default dpi (see :func:`sim.figures.decimate.extremes`)."""


def _grid(fig: Figure, rows: int, cols: int, *, left: float, right: float, bottom: float,
          top: float, wgap: float = 0.0, hgap: float = 0.0) -> None:
    """Fixed margins and gaps (inches) for the figure's ``rows x cols`` axes, set before they
    are added. Not ``tight_layout``: it measures every tick label of every axes, and cost
    about as much as drawing them."""
    w, h = fig.get_size_inches()
    aw = (w - left - right - (cols - 1) * wgap) / cols
    ah = (h - top - bottom - (rows - 1) * hgap) / rows
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, bottom=bottom / h,
                        top=1.0 - top / h, wspace=wgap / aw, hspace=hgap / ah)


def _curve(ax: object, t: np.ndarray, y: np.ndarray, **style: object) -> None:
    """``ax.plot(t, y)`` decimated to the axes' pixel columns by :func:`extremes`: at most
    five points a column, every column's lowest and highest row drawn exactly."""
    width = ax.get_position().width * ax.figure.get_figwidth()  # type: ignore[attr-defined]
    rows = extremes(t, y, max(1, math.ceil(width * COLUMNS_PER_INCH)))
    ax.plot(t[rows], y[rows], **style)  # type: ignore[attr-defined]


def _title(ax: object, text: str, size: float) -> None:
    """A title at a fixed height (the automatic placement measures the axes' ticks)."""
    ax.set_title(text, fontsize=size, y=1.0, pad=4.0)  # type: ignore[attr-defined]


def render(fig: Figure, fmt: ImageFormat = "png", dpi: int = 110) -> bytes:
    """The figure as PNG or SVG bytes."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"format must be 'png' or 'svg', got {fmt!r}")
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


def label_colours(names: set[str], obstacles: frozenset[str]) -> dict[str, str]:
    """Each label's colour: :data:`OBSTACLE` for an obstacle, its :data:`NAMED` colour, else
    the next of :data:`OTHERS` in sorted order (the page's ``labelColours``)."""
    out, k = {}, 0
    for n in sorted(names):
        if n in obstacles:
            out[n] = OBSTACLE
        elif n in NAMED:
            out[n] = NAMED[n]
        else:
            out[n] = OTHERS[k % len(OTHERS)]
            k += 1
    return out


def plot_workspace(workspace: Workspace, result: ExecutionResult | None = None,
                   obstacles: frozenset[str] | None = None) -> Figure:
    """The workspace from above: cells with ids and labels, and the run if ``result`` is given.

    Obstacles (``obstacles``; by default the result's, else ``obs``) are hatched grey, the
    other labels take the page's palette. A 3-D grid is drawn as its x-y footprint; stacked
    cells list all their ids.
    """
    if obstacles is None:
        obstacles = frozenset(result.settings.get("obstacles", ["obs"]) if result is not None
                              else ["obs"])
    title = _workspace_title(workspace, result)
    with_run = result is not None and len(result.samples) > 0
    fig = Figure(figsize=(6.4, 6.0))
    _grid(fig, 1, 1, left=0.7, right=0.25, bottom=0.95 if with_run else 0.55,
          top=0.25 + 0.17 * title.count("\n"))
    ax = fig.add_subplot(1, 1, 1)
    cells: dict[tuple[int, int], list[int]] = {}
    for r in workspace.regions:
        cells.setdefault((r.index[0], r.index[1]), []).append(r.id)
    colours = label_colours(set().union(*(r.labels for r in workspace.regions)), obstacles)
    for ids in cells.values():
        reg = workspace.region(ids[0])
        x0, y0 = float(reg.lower[0]), float(reg.lower[1])
        side = float(workspace.side)
        labels: frozenset[str] = frozenset().union(*(workspace.region(i).labels for i in ids))
        blocked = bool(labels & obstacles)
        free = sorted(labels - obstacles)
        colour = OBSTACLE if blocked else colours[free[0]] if free else None
        ax.add_patch(Rectangle((x0, y0), side, side, facecolor=colour or "white",
                               alpha=0.8 if blocked else 0.35 if colour else 1.0,
                               hatch="//" if blocked else None, edgecolor="0.3", lw=1.0))
        text = ",".join(str(i) for i in ids)
        if labels:
            text += "\n" + " ".join(sorted(labels))
        ax.text(x0 + 0.08 * side, y0 + 0.9 * side, text, fontsize=8, va="top")
    nx, ny = workspace.cells[0], workspace.cells[1]
    ox, oy = float(workspace.origin[0]), float(workspace.origin[1])
    side = float(workspace.side)
    ax.set_xlim(ox, ox + nx * side)
    ax.set_ylim(oy, oy + ny * side)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if result is not None and with_run:
        s = result.samples
        ax.plot(s.x_d[:, 0], s.x_d[:, 1], color="#2ca02c", lw=2.0, label="p_d")
        ax.plot(s.x[:, 0], s.x[:, 1], color="k", lw=1.0, label="p_O")
        l_hat = float(workspace.l_hat)
        l0 = float(workspace.l0)
        for v in result.visits:
            k = int(np.argmin(np.abs(s.t - float(v.time))))
            ax.add_patch(Circle((s.x[k, 0], s.x[k, 1]), l_hat, fill=False, color="#9467bd",
                                lw=0.8, alpha=0.7))
            ax.add_patch(Circle((s.x_d[k, 0], s.x_d[k, 1]), l0, fill=False, color="#d62728",
                                lw=0.8))
        ax.plot([], [], color="#9467bd", lw=0.8, label="B(p_O, L_hat) at switches")
        ax.plot([], [], color="#d62728", lw=0.8, label="B(p_d, l0)")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, fontsize=7,
                  frameon=False)
    _title(ax, title, 9)
    return fig


def _workspace_title(workspace: Workspace, result: ExecutionResult | None) -> str:
    """The workspace's size, or the executed run's regions (a stopped one's too), wrapped."""
    if result is not None and len(result.samples):
        title = "Executed run: " + (plan := " -> ".join(str(v.region) for v in result.visits))
        if (f := result.failure) is not None:  # a stopped run: where it stopped, then the plan
            done = [str(v.region) for v in result.visits[:f.transition + 2]]
            title = (f"Executed run, stopped at t = {f.time:.3g} s in transition "
                     f"{' -> '.join(done[-2:])}: {' -> '.join(done)} (planned: {plan})")
    else:
        title = (f"Workspace: {workspace.cells[0]}x{workspace.cells[1]}"
                 + (f"x{workspace.cells[2]}" if not workspace.planar else "")
                 + f" cells of side D = {float(workspace.side):g} m")
    return "\n".join(textwrap.wrap(title, 78, break_on_hyphens=False))


def _switches(ax: object, result: ExecutionResult, *, label: bool = False) -> None:
    """Dotted vertical lines at the switching times (the visits' times)."""
    times = sorted({float(v.time) for v in result.visits})
    for k, t in enumerate(times):
        ax.axvline(t, color="0.55", ls=":", lw=0.8,  # type: ignore[attr-defined]
                   label="switch t_j" if label and k == 0 else None)


def _top_legend(fig: Figure, ax: object, ncol: int) -> None:
    handles, labels = ax.get_legend_handles_labels()  # type: ignore[attr-defined]
    fig.legend(handles, labels, loc="upper center", ncol=ncol, fontsize=7, frameon=False,
               bbox_to_anchor=(0.5, 0.995))


def plot_tracking(result: ExecutionResult) -> Figure:
    """``p_O`` (black) against ``p_d`` (green) per axis, inside the shrinking position funnel
    ``p_d +/- rho_s`` (red band) and the fixed ``p_d +/- l0`` (dashed)."""
    s = result.samples
    l0 = float(result.workspace.l0)
    fig = Figure(figsize=(7.0, 7.0))
    _grid(fig, 3, 1, left=0.8, right=0.2, bottom=0.5, top=0.62, hgap=0.55)
    axes = [fig.add_subplot(3, 1, k + 1) for k in range(3)]
    for k, ax in enumerate(axes):
        ax.fill_between(s.t, s.x_d[:, k] - s.rho_s[:, k], s.x_d[:, k] + s.rho_s[:, k],
                        color="#d62728", alpha=0.18, lw=0, label="funnel p_d +/- rho_s")
        for sign in (-1.0, 1.0):
            ax.plot(s.t, s.x_d[:, k] + sign * l0, color="#d62728", lw=0.7, ls="--",
                    label="p_d +/- l0" if sign > 0 else None)
        ax.plot(s.t, s.x_d[:, k], color="#2ca02c", lw=1.5, label="p_d")
        ax.plot(s.t, s.x[:, k], color="k", lw=0.9, label="p_O")
        _switches(ax, result, label=k == 0)
        ax.set_ylabel(f"{'xyz'[k]} (m)")
        ax.set_xlabel(_TIME, fontsize=8)
    _top_legend(fig, axes[0], 5)
    fig.suptitle("Object position against the desired trajectory and its funnel", fontsize=9,
                 y=0.955)
    return fig


def _tube_rows(result: ExecutionResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, ``||p_O - p_d||`` and the per-axis funnel's bound ``||rho_s(pos)||`` at the
    samples and the solver's steps (the steps catch the short peaks after a switch)."""
    dim = 2 if result.workspace.planar else 3
    parts = [tr for tr in (result.samples, result.steps) if len(tr)]
    if not parts:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    t = np.concatenate([p.t for p in parts])
    dist = np.concatenate([np.linalg.norm(p.x[:, :dim] - p.x_d[:, :dim], axis=1)
                           for p in parts])
    bound = np.concatenate([np.linalg.norm(p.rho_s[:, :dim], axis=1) for p in parts])
    order = np.argsort(t, kind="stable")
    return t[order], dist[order], bound[order]


def plot_tube(result: ExecutionResult) -> Figure:
    """``||p_O - p_d||`` (black; x-y on a planar grid) against ``l0`` (red), with the bound
    the per-axis funnel gives, ``||rho_s||`` (dashed), and the switching times (dotted)."""
    t, dist, bound = _tube_rows(result)
    l0 = float(result.workspace.l0)
    fig = Figure(figsize=(7.0, 3.8))
    _grid(fig, 1, 1, left=0.8, right=0.2, bottom=0.5, top=0.6)
    ax = fig.add_subplot(1, 1, 1)
    ax.axhline(l0, color="#d62728", lw=1.2, label=f"l0 = {l0:g} m")
    if len(t):
        _curve(ax, t, bound, color="#ff7f0e", lw=0.8, ls="--", label="||rho_s|| (funnel bound)")
        _curve(ax, t, dist, color="k", lw=0.9, label="||p_O - p_d||")
        k = int(np.argmax(dist))
        ax.plot([t[k]], [dist[k]], "o", color="#1f77b4", ms=4,
                label=f"max {dist[k]:.3g} m at t = {t[k]:.3g} s")
    _switches(ax, result, label=True)
    # the axes hold every curve: the funnel's bound too, which jumps back up at each switch
    top = max([1.15 * l0, *(1.05 * float(np.nanmax(c)) for c in (dist, bound) if len(c))])
    ax.set_ylim(0.0, top)
    ax.set_xlabel(_TIME)
    ax.set_ylabel("m")
    _top_legend(fig, ax, 3)
    plane = " (x-y)" if result.workspace.planar else ""
    fig.suptitle(f"The tube: ||p_O - p_d||{plane} < l0 at all times", fontsize=9, y=0.89)
    return fig


def solver_resolution(result: ExecutionResult) -> Trace:
    """The samples and the solver's accepted steps together, in time order: the record the
    verdicts and the peaks are computed from (``result.steps`` and ``result.samples``)."""
    parts = [tr for tr in (result.samples, result.steps) if len(tr)]
    if not parts:
        return result.samples
    both = Trace.concat(parts)
    order = np.argsort(both.t, kind="stable")
    return both.select(order)


def _mark_peak(ax: object, t: np.ndarray, y: np.ndarray, what: str, unit: str) -> None:
    if not len(t):
        return
    k = int(np.argmax(y))
    late = bool(t[k] > 0.5 * (float(t[0]) + float(t[-1])))
    ax.plot([t[k]], [y[k]], "o", color="#d62728", ms=5, zorder=5)  # type: ignore[attr-defined]
    ax.annotate(f"peak {what} = {y[k]:.4g} {unit}\nat t = {t[k]:.2f} s",  # type: ignore[attr-defined]
                # the note on the side away from the peak, so it covers neither
                (t[k], y[k]), xytext=(0.02, 0.96) if late else (0.98, 0.96),
                textcoords="axes fraction", ha="left" if late else "right",
                va="top", fontsize=7, color="#b3261e",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85},
                arrowprops={"arrowstyle": "-", "color": "#b3261e", "lw": 0.6})


def plot_inputs(result: ExecutionResult) -> Figure:
    """Per agent: the force rows ``u_i(1..3)`` (N) with ``||f_i||`` and its peak marked, and
    the moment rows ``u_i(4..6)`` (N m); four agents a row at most. Drawn from
    :func:`solver_resolution`: the peak is the one ``summary.peak_inputs`` reports."""
    s = solver_resolution(result)
    n = result.agents
    cols = min(n, 4)
    rows = -(-n // cols)
    fig = Figure(figsize=(max(3.2 * cols, 5.0), 5.0 * rows + 0.4))
    _grid(fig, 2 * rows, cols, left=0.75, right=0.15, bottom=0.45, top=0.85, wgap=0.75,
          hgap=0.75)
    first = None
    for i in range(n):
        r, c = divmod(i, cols)
        top = fig.add_subplot(2 * rows, cols, 2 * r * cols + c + 1)
        bottom = fig.add_subplot(2 * rows, cols, (2 * r + 1) * cols + c + 1)
        for k in range(3):
            _curve(top, s.t, s.u[:, i, k], lw=0.8, color=f"C{k}",
                   label=f"u({k + 1}) / u({k + 4}): {'xyz'[k]} / {_AXES[3 + k]}")
            _curve(bottom, s.t, s.u[:, i, 3 + k], lw=0.8, color=f"C{k}")
        norm = np.linalg.norm(s.u[:, i, :3], axis=1)
        _curve(top, s.t, norm, lw=0.6, color="0.35", label="||f_i||")
        _mark_peak(top, s.t, norm, "||f||", "N")
        _title(top, f"agent {i + 1}: force", 9)
        _title(bottom, f"agent {i + 1}: moment (Euler-rate dual)", 9)
        top.set_ylabel("N")
        bottom.set_ylabel("N m")
        for ax in (top, bottom):
            ax.set_xlabel(_TIME, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
        first = first or top
    assert first is not None
    _top_legend(fig, first, 4)
    return fig


def plot_funnels(result: ExecutionResult) -> Figure:
    """``e_s,k`` and ``e_v,k`` (black) against ``+/- rho_s,k``, ``+/- rho_v,k`` (red), and the
    normalized errors ``xi`` against ``+/- 1`` below each, the largest ``|xi|`` of each funnel
    marked (its ``1 - max |xi|`` is the verdict's margin). Drawn from
    :func:`solver_resolution`, each curve decimated by :func:`_curve` (every column's extremes
    kept, the marked one among them)."""
    s = solver_resolution(result)
    fig = Figure(figsize=(11.0, 8.2))
    _grid(fig, 4, 6, left=0.45, right=0.15, bottom=0.35, top=0.5, wgap=0.5, hgap=0.55)
    first = None
    worst = [int(np.argmax(np.abs(x).max(axis=0))) if len(s) else -1 for x in (s.xi_s, s.xi_v)]
    for row, (name, err, rho, unit) in enumerate((
        ("e_s", s.e_s, s.rho_s, ("m", "rad")), ("e_v", s.e_v, s.rho_v, ("m/s", "rad/s")),
    )):
        for k in range(6):
            ax = fig.add_subplot(4, 6, 12 * row + k + 1)
            _curve(ax, s.t, rho[:, k], color="#d62728", lw=0.8, label="+/- rho (funnel)")
            _curve(ax, s.t, -rho[:, k], color="#d62728", lw=0.8)
            _curve(ax, s.t, err[:, k], color="k", lw=0.8, label="error e")
            _title(ax, f"{name},{_AXES[k]} ({unit[0] if k < 3 else unit[1]})", 8)
            low = fig.add_subplot(4, 6, 12 * row + k + 7)
            xi = err[:, k] / rho[:, k]
            for sign in (-1.0, 1.0):
                low.axhline(sign, color="#d62728", lw=0.7, ls="--",
                            label="+/- 1" if sign > 0 else None)
            _curve(low, s.t, xi, color="#1f77b4", lw=0.8, label="xi = e / rho")
            if k == worst[row] and len(s):
                j = int(np.argmax(np.abs(xi)))
                low.plot([s.t[j]], [xi[j]], "o", color="#d62728", ms=4, zorder=5)
                low.annotate(f"max |xi| = 1 - {1.0 - abs(float(xi[j])):.2g}\nat t = "
                             f"{s.t[j]:.2f} s", (s.t[j], xi[j]), xytext=(0.03, 0.06),
                             textcoords="axes fraction", fontsize=6, color="#b3261e")
            low.set_ylim(-1.1, 1.1)
            _title(low, f"xi_{name[-1]},{_AXES[k]}", 8)
            for a in (ax, low):
                a.tick_params(labelsize=6)
                a.locator_params(nbins=4)  # small panels: fewer ticks, each an artist to draw
                a.set_xlabel(_TIME, fontsize=6, labelpad=1)
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
            if first is None:
                first = (ax, low)
    assert first is not None
    handles, labels = first[0].get_legend_handles_labels()
    more_h, more_l = first[1].get_legend_handles_labels()
    fig.legend(handles + more_h, labels + more_l, loc="upper center", ncol=4, fontsize=7,
               frameon=False, bbox_to_anchor=(0.5, 0.998))
    return fig


def workspace_image(workspace: Workspace, result: ExecutionResult | None = None,
                    fmt: ImageFormat = "png") -> bytes:
    """:func:`plot_workspace` rendered (the preview when ``result`` is ``None``)."""
    return render(plot_workspace(workspace, result), fmt)


def tracking_image(result: ExecutionResult, fmt: ImageFormat = "png") -> bytes:
    """:func:`plot_tracking` rendered."""
    return render(plot_tracking(result), fmt)


def inputs_image(result: ExecutionResult, fmt: ImageFormat = "png") -> bytes:
    """:func:`plot_inputs` rendered."""
    return render(plot_inputs(result), fmt)


def funnels_image(result: ExecutionResult, fmt: ImageFormat = "png") -> bytes:
    """:func:`plot_funnels` rendered."""
    return render(plot_funnels(result), fmt)


def tube_image(result: ExecutionResult, fmt: ImageFormat = "png") -> bytes:
    """:func:`plot_tube` rendered."""
    return render(plot_tube(result), fmt)


FIGURES: tuple[str, ...] = ("workspace", "tracking", "tube", "inputs", "funnels")
"""The figures of an execution, by name (the plots' file names without extension)."""


def figure(name: str, result: ExecutionResult) -> Figure:
    """The figure ``name`` (one of :data:`FIGURES`) of an execution."""
    if name == "workspace":
        return plot_workspace(result.workspace, result)
    makers = {"tracking": plot_tracking, "tube": plot_tube, "inputs": plot_inputs,
              "funnels": plot_funnels}
    if name not in makers:
        raise ValueError(f"figure must be one of {FIGURES}, got {name!r}")
    return makers[name](result)


def render_all(result: ExecutionResult, fmt: ImageFormat = "png") -> dict[str, bytes]:
    """Every figure of an execution: ``{"workspace.png": ..., "tracking.png": ...,
    "tube.png": ..., "inputs.png": ..., "funnels.png": ...}`` (``.svg`` names for
    ``fmt="svg"``)."""
    return {f"{name}.{fmt}": render(figure(name, result), fmt) for name in FIGURES}
