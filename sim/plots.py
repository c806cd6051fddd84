"""Figures of a workspace and of an execution, rendered without a display (matplotlib Agg).

Each ``plot_*`` returns a :class:`matplotlib.figure.Figure` (built without ``pyplot``, so it is
safe in a server thread); :func:`render` turns it into PNG or SVG bytes, and each
``*_image`` function does both.

* :func:`plot_workspace`: the partition from above with region ids and labels; with a result,
  also the desired path, the object's path and the ball ``B(p_O, L_hat)`` at the switches
  (the paper's Fig. 4b and Fig. 5 in one view). Without a result it is the workspace preview.
* :func:`plot_tracking`: ``p_O`` against ``p_d`` per axis with the ``l0`` tube (Fig. 5).
* :func:`plot_inputs`: the inputs ``u_i`` of each agent (Fig. 6): forces (rows 1-3, N) and
  the Euler-rate moments (rows 4-6, N m).
* :func:`plot_funnels`: each error ``e_s,k``, ``e_v,k`` against ``+/- rho`` (its funnel).

:func:`render_all` gives all four of an execution as ``{file name: bytes}``.
"""

from __future__ import annotations

import io
from typing import Literal

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from planner.workspace import Workspace
from sim.verify import ExecutionResult

__all__ = [
    "funnels_image",
    "inputs_image",
    "plot_funnels",
    "plot_inputs",
    "plot_tracking",
    "plot_workspace",
    "render",
    "render_all",
    "tracking_image",
    "workspace_image",
]

ImageFormat = Literal["png", "svg"]
_COLOURS = {"obs": "#d62728", "blue": "#1f77b4", "green": "#2ca02c"}
_AXES = ("x", "y", "z", "roll", "pitch", "yaw")


def render(fig: Figure, fmt: ImageFormat = "png", dpi: int = 110) -> bytes:
    """The figure as PNG or SVG bytes."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"format must be 'png' or 'svg', got {fmt!r}")
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi)
    return buf.getvalue()


def _label_colour(labels: frozenset[str]) -> str | None:
    for name in ("obs", "green", "blue"):
        if name in labels:
            return _COLOURS[name]
    if labels:
        return "#ff7f0e"
    return None


def plot_workspace(workspace: Workspace, result: ExecutionResult | None = None) -> Figure:
    """The workspace from above: cells with ids and labels, and the run if ``result`` is given.

    A 3-D grid is drawn as its x-y footprint; stacked cells list all their ids.
    """
    fig = Figure(figsize=(6.4, 6.0))
    ax = fig.add_subplot(1, 1, 1)
    cells: dict[tuple[int, int], list[int]] = {}
    for r in workspace.regions:
        cells.setdefault((r.index[0], r.index[1]), []).append(r.id)
    for ids in cells.values():
        reg = workspace.region(ids[0])
        x0, y0 = float(reg.lower[0]), float(reg.lower[1])
        side = float(workspace.side)
        labels: frozenset[str] = frozenset().union(*(workspace.region(i).labels for i in ids))
        colour = _label_colour(labels)
        ax.add_patch(Rectangle((x0, y0), side, side, facecolor=colour or "white",
                               alpha=0.35 if colour else 1.0, edgecolor="0.3", lw=1.0))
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
    title = f"Workspace: {nx}x{ny}" + (f"x{workspace.cells[2]}" if not workspace.planar else "")
    title += f" cells of side D = {side:g} m"
    if result is not None and len(result.samples):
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
        ax.legend(loc="upper right", fontsize=7)
        title = "Executed run: " + " -> ".join(str(v.region) for v in result.visits)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def plot_tracking(result: ExecutionResult) -> Figure:
    """``p_O`` (black) against ``p_d`` (green) per axis, with the tube ``p_d +/- l0`` (red)."""
    s = result.samples
    l0 = float(result.workspace.l0)
    fig = Figure(figsize=(7.0, 6.5))
    axes = [fig.add_subplot(3, 1, k + 1) for k in range(3)]
    for k, ax in enumerate(axes):
        ax.fill_between(s.t, s.x_d[:, k] - l0, s.x_d[:, k] + l0, color="#d62728", alpha=0.15,
                        label="p_d +/- l0")
        ax.plot(s.t, s.x_d[:, k], color="#2ca02c", lw=1.5, label="p_d")
        ax.plot(s.t, s.x[:, k], color="k", lw=0.9, label="p_O")
        ax.set_ylabel(f"{'xyz'[k]} (m)")
    axes[0].legend(loc="upper right", fontsize=7)
    axes[0].set_title("Object position against the desired trajectory and the l0 tube",
                      fontsize=9)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def plot_inputs(result: ExecutionResult) -> Figure:
    """Per agent: the force rows ``u_i(1..3)`` (N) and the moment rows ``u_i(4..6)`` (N m)."""
    s = result.samples
    n = result.agents
    fig = Figure(figsize=(3.2 * n, 5.5))
    for i in range(n):
        top = fig.add_subplot(2, n, i + 1)
        bottom = fig.add_subplot(2, n, n + i + 1)
        for k in range(3):
            top.plot(s.t, s.u[:, i, k], lw=0.8, label=f"u_{i + 1}({k + 1})")
            bottom.plot(s.t, s.u[:, i, 3 + k], lw=0.8, label=f"u_{i + 1}({k + 4})")
        top.set_title(f"agent {i + 1}: force", fontsize=9)
        bottom.set_title(f"agent {i + 1}: moment (Euler-rate dual)", fontsize=9)
        top.set_ylabel("N")
        bottom.set_ylabel("N m")
        bottom.set_xlabel("t (s)")
        top.legend(fontsize=6, loc="upper right")
        bottom.legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    return fig


def plot_funnels(result: ExecutionResult) -> Figure:
    """``e_s,k`` and ``e_v,k`` (black) against ``+/- rho_s,k``, ``+/- rho_v,k`` (red), and the
    normalized errors ``xi`` below each (at most ~2500 points per curve)."""
    s = result.samples
    k_step = max(1, len(s) // 2500)  # 24 panels: thin the smooth curves for rendering speed
    s = s.select(np.arange(len(s)) % k_step == 0) if k_step > 1 else s
    fig = Figure(figsize=(11.0, 7.5))
    for row, (name, err, rho, unit) in enumerate((
        ("e_s", s.e_s, s.rho_s, ("m", "rad")), ("e_v", s.e_v, s.rho_v, ("m/s", "rad/s")),
    )):
        for k in range(6):
            ax = fig.add_subplot(4, 6, 12 * row + k + 1)
            ax.plot(s.t, rho[:, k], color="#d62728", lw=0.8)
            ax.plot(s.t, -rho[:, k], color="#d62728", lw=0.8)
            ax.plot(s.t, err[:, k], color="k", lw=0.8)
            ax.set_title(f"{name},{_AXES[k]} ({unit[0] if k < 3 else unit[1]})", fontsize=8)
            ax.tick_params(labelsize=6)
            low = fig.add_subplot(4, 6, 12 * row + k + 7)
            xi = err[:, k] / rho[:, k]
            low.plot(s.t, xi, color="#1f77b4", lw=0.8)
            low.set_ylim(-1.05, 1.05)
            low.set_title(f"xi_{name[-1]},{_AXES[k]}", fontsize=8)
            low.tick_params(labelsize=6)
    fig.tight_layout()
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


def render_all(result: ExecutionResult, fmt: ImageFormat = "png") -> dict[str, bytes]:
    """Every figure of an execution: ``{"workspace.png": ..., "tracking.png": ...,
    "inputs.png": ..., "funnels.png": ...}`` (``.svg`` names for ``fmt="svg"``)."""
    figures = {
        "workspace": plot_workspace(result.workspace, result),
        "tracking": plot_tracking(result),
        "inputs": plot_inputs(result),
        "funnels": plot_funnels(result),
    }
    return {f"{name}.{fmt}": render(fig, fmt) for name, fig in figures.items()}
