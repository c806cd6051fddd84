"""``/v1/workspaces``: preview a partitioned workspace before planning on it."""

from __future__ import annotations

import base64

from fastapi import APIRouter

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import problem_responses
from app.models.workspaces import PreviewRequest, PreviewResponse, RegionOut
from app.services.convert import workspace_from

router = APIRouter(prefix="/v1/workspaces", tags=["workspaces"], dependencies=[ApiKeyDep])


@router.post(
    "/preview",
    operation_id="previewWorkspace",
    summary="Preview a workspace",
    response_model=PreviewResponse,
    responses=problem_responses(401, 413, 422),
)
def preview(body: PreviewRequest, settings: SettingsDep) -> PreviewResponse:
    """Region ids, centres, labels and adjacency of a workspace, with a picture of it."""
    ws = workspace_from(body.workspace.model_dump(), settings.max_grid_cells)
    regions = [
        RegionOut(
            id=r.id, index=list(r.index), center=[float(c) for c in r.center],
            lower=[float(c) for c in r.lower], upper=[float(c) for c in r.upper],
            labels=sorted(r.labels), neighbours=list(ws.neighbours(r.id)),
        )
        for r in ws.regions
    ]
    picture: str | None = None
    media: str | None = None
    if body.picture != "none":
        from sim.plots import workspace_image

        data = workspace_image(ws, fmt=body.picture)
        if body.picture == "svg":
            picture, media = data.decode("utf-8"), "image/svg+xml"
        else:
            picture, media = base64.b64encode(data).decode("ascii"), "image/png"
    return PreviewResponse(
        planar=ws.planar, side=float(ws.side), regions=regions,
        propositions=sorted(ws.propositions()), picture_media_type=media, picture=picture,
    )
