"""Bodies of ``POST /v1/workspaces/preview``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from app.models.base import Out, Strict, strict_with_examples
from app.models.workspace import WorkspaceIn


class PreviewRequest(Strict):
    """A workspace to preview, and the picture format."""

    model_config = strict_with_examples({
        "workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                      "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}},
        "picture": "svg",
    })

    workspace: WorkspaceIn
    picture: Literal["png", "svg", "none"] = Field(
        "svg", description="A picture of the regions from above: png, svg, or none."
    )


class RegionOut(Out):
    """One region of the partition."""

    id: int = Field(..., description="The stable region id (1-based).")
    index: list[int] = Field(..., description="Grid index, x fastest (0-based).")
    center: list[float] = Field(..., description="Centre (m), x, y, z.")
    lower: list[float] = Field(..., description="Lower corner of the cell (m).")
    upper: list[float] = Field(..., description="Upper corner of the cell (m), excluded.")
    labels: list[str]
    neighbours: list[int] = Field(..., description="Ids of the face-adjacent regions.")


class PreviewResponse(Out):
    """The regions of a workspace, their labels and adjacency, and a picture."""

    planar: bool
    side: float = Field(..., description="Cell side D = 2 l_hat + 2 l0 (m).")
    regions: list[RegionOut]
    propositions: list[str]
    picture_media_type: str | None = None
    picture: str | None = Field(
        None, description="The picture: SVG text, or PNG as base64."
    )
