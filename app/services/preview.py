"""The workspace preview, computed in a planning worker: regions, labels, adjacency, picture.

Runs off the event loop (:class:`app.services.planning.PlanningPool`) under the same budgets as
a plan: the grid's cells, the cells its label boxes cover, and the seconds (the pool stops the
worker when they run out, or when the client leaves). The answer is returned as JSON bytes,
so the server only passes it on.

The regions are read from the workspace's arrays (:mod:`planner.search.workspace`), never one
:class:`~planner.Region` at a time: every coordinate is one of the grid lines of its axis,
converted from its exact value once per line (the same float as converting each region's
own Fraction), the neighbours come from the grid's adjacency arrays, and the labels from its
table of distinct labels. A 316 x 316 grid (99,856 regions) is previewed in well under a
second. The picture is drawn only for grids of at most ``max_preview_picture_cells`` (the
route refuses larger ones), so its cost is bounded too.
"""

from __future__ import annotations

import base64
import json
import time
from fractions import Fraction
from typing import Any

import numpy as np
import numpy.typing as npt

from app.services.convert import workspace_from
from planner import Workspace
from planner.errors import BudgetExceededError

__all__ = ["preview_regions", "preview_workspace"]


def _lines(origin: Fraction, side: Fraction, count: int, offset: Fraction) -> list[float]:
    """``float(origin + i * side + offset)`` for ``i`` in ``0..count``, each exact-rounded."""
    return [float(origin + i * side + offset) for i in range(count + 1)]


def _json(value: object) -> str:
    return json.dumps(value, separators=(",", ":"), allow_nan=False)


def preview_regions(ws: Workspace) -> str:
    """Every region of ``ws`` as a JSON array of objects (id, index, center, lower, upper,
    labels, neighbours), in id order: the text ``json.dumps`` would write for the list of
    their dicts, built column by column from the workspace's arrays (each column's text
    once per distinct value, each object by one ``%`` of a template)."""
    n, dim, side = ws.num_regions, ws.dim, ws.side
    index = ws.index_array

    def column(values: list[str], which: npt.NDArray[np.int64] | npt.NDArray[np.int32],
               ) -> list[str]:
        out: list[str] = np.asarray(values, dtype=object)[which].tolist()
        return out

    def axis(k: int, offset: Fraction, shift: int = 0) -> list[str]:
        lines = [repr(v) for v in _lines(ws.origin[k], side, ws.cells[k], offset)]
        return column(lines, index[:, k] + shift)

    mids = [axis(k, side / 2) for k in range(dim)]
    if dim == 2:
        assert ws.height is not None
        mids.append([repr(float(ws.height))] * n)
    ints = [str(i) for i in range(max(max(ws.cells), n) + 2)]
    grid = [column(ints, index[:, k]) for k in range(dim)]
    labels = column([_json(sorted(letter)) for letter in ws.letters], ws.letter_of[1:])
    src, dst = ws.adjacency()
    cuts = np.searchsorted(src, np.arange(1, n + 2)).tolist()
    targets = [ints[t] for t in dst.tolist()]
    around = ["[" + ",".join(targets[cuts[r]:cuts[r + 1]]) + "]" for r in range(n)]
    lows = [axis(k, Fraction(0)) for k in range(dim)]
    highs = [axis(k, Fraction(0), 1) for k in range(dim)]
    point = ",".join(["%s"] * dim)
    template = ('{"id":%s,"index":[' + point + '],"center":[%s,%s,%s],"lower":[' + point
                + '],"upper":[' + point + '],"labels":%s,"neighbours":%s}')
    columns = [ints[1:n + 1], *grid, *mids, *lows, *highs, labels, around]
    rows = [template % row for row in zip(*columns, strict=True)]
    return "[" + ",".join(rows) + "]"


def preview_workspace(request: dict[str, Any], limits: dict[str, Any]) -> bytes:
    """The ``PreviewResponse`` body of a ``PreviewRequest`` body, as JSON."""
    started = time.monotonic()
    ws = workspace_from(request["workspace"], limits["max_grid_cells"],
                        max_label_cells=limits["max_label_cells"])
    regions = preview_regions(ws)
    picture: str | None = None
    media: str | None = None
    fmt = request.get("picture", "svg")
    if fmt != "none":
        budget = limits["plan_time_budget_s"]
        if time.monotonic() - started > budget:
            raise BudgetExceededError(
                f"building the workspace took the whole time budget of {budget:g} s",
                budget="max_seconds", limit=budget)
        from sim.figures.plots import workspace_image

        data = workspace_image(ws, fmt=fmt)
        if fmt == "svg":
            picture, media = data.decode("utf-8"), "image/svg+xml"
        else:
            picture, media = base64.b64encode(data).decode("ascii"), "image/png"
    # The keys in the order of the response model; the regions' text is spliced in as is.
    return ('{"planar":' + _json(ws.planar) + ',"side":' + _json(float(ws.side))
            + ',"regions":' + regions + ',"propositions":' + _json(sorted(ws.propositions()))
            + ',"picture_media_type":' + _json(media) + ',"picture":' + _json(picture)
            + "}").encode()
