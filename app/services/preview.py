"""The workspace preview, computed in a planning worker: regions, labels, adjacency, picture.

Runs off the event loop (:class:`app.services.planning.PlanningPool`) under the same budgets as
a plan: the grid's cells, the cells its label boxes cover, and the seconds (the pool stops the
worker when they run out, or when the client leaves). The answer is returned as JSON bytes,
so the server only passes it on.
"""

from __future__ import annotations

import base64
import json
import time
from typing import Any

from app.services.convert import workspace_from
from planner.errors import BudgetExceededError

__all__ = ["preview_workspace"]


def preview_workspace(request: dict[str, Any], limits: dict[str, Any]) -> bytes:
    """The ``PreviewResponse`` body of a ``PreviewRequest`` body, as JSON."""
    started = time.monotonic()
    ws = workspace_from(request["workspace"], limits["max_grid_cells"],
                        max_label_cells=limits["max_label_cells"])
    regions = [
        {"id": r.id, "index": list(r.index), "center": [float(c) for c in r.center],
         "lower": [float(c) for c in r.lower], "upper": [float(c) for c in r.upper],
         "labels": sorted(r.labels), "neighbours": list(ws.neighbours(r.id))}
        for r in ws.regions
    ]
    picture: str | None = None
    media: str | None = None
    fmt = request.get("picture", "svg")
    if fmt != "none":
        budget = limits["plan_time_budget_s"]
        if time.monotonic() - started > budget:
            raise BudgetExceededError(
                f"building the workspace took the whole time budget of {budget:g} s",
                budget="max_seconds", limit=budget)
        from sim.plots import workspace_image

        data = workspace_image(ws, fmt=fmt)
        if fmt == "svg":
            picture, media = data.decode("utf-8"), "image/svg+xml"
        else:
            picture, media = base64.b64encode(data).decode("ascii"), "image/png"
    body = {
        "planar": ws.planar, "side": float(ws.side), "regions": regions,
        "propositions": sorted(ws.propositions()), "picture_media_type": media,
        "picture": picture,
    }
    return json.dumps(body, separators=(",", ":"), allow_nan=False).encode()
