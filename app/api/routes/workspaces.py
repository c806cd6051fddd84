"""``/v1/workspaces``: preview a partitioned workspace before planning on it."""

from __future__ import annotations

import math
from typing import Any

from fastapi import APIRouter, Request, Response

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.api.routes.plans import limits_of, pooled
from app.models.workspaces import PreviewRequest, PreviewResponse
from app.services.preview import preview_workspace

router = APIRouter(prefix="/v1/workspaces", tags=["workspaces"], dependencies=[ApiKeyDep])


@router.post(
    "/preview",
    operation_id="previewWorkspace",
    summary="Preview a workspace",
    response_model=PreviewResponse,
    responses=problem_responses(401, 413, 422, 503),
)
async def preview(body: PreviewRequest, request: Request, settings: SettingsDep) -> Any:
    """Region ids, centres, labels and adjacency of a workspace, with a picture of it.

    Computed in a planning worker under the plan budgets (cells, cells covered by label
    boxes, seconds); a picture is drawn for grids of at most max_preview_picture_cells.
    """
    cells = math.prod(body.workspace.cells)
    limit = settings.max_preview_picture_cells
    if body.picture != "none" and cells > limit:
        raise ProblemError(
            422, "budget-exceeded",
            f"picture: the grid has {cells} cells, over the limit of {limit} for a picture "
            "(max_preview_picture_cells); ask for picture 'none'",
            budget="max_preview_picture_cells", limit=limit)
    data = await pooled(request, preview_workspace, body.model_dump(), limits_of(settings),
                        backstop_s=settings.plan_time_budget_s)
    return Response(data, media_type="application/json")
