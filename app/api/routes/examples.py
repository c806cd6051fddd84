"""``/v1/examples``: the paper's scenario as ready request bodies."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic import Field

from app.api.deps import ApiKeyDep
from app.api.problems import problem_responses
from app.models.base import Out
from app.models.plans import PAPER_PLAN_REQUEST
from app.models.simulations import PAPER_SIMULATION_REQUEST

router = APIRouter(prefix="/v1/examples", tags=["examples"], dependencies=[ApiKeyDep])

NOTES = [
    "Planar reading of the paper's partition: 4x4 x-y cells of side D = 2*1.5 + 2*0.5 = 4 m, "
    "the object's height held; the 3-D reading puts the centres at z = 2 m, 1.56 m above "
    "the object's start (0.44 m), which Definition 1 refuses.",
    "The paper's run reaches green at 35 s and blue at 50 s; the time-optimal plan reaches "
    "green at 25 s and blue at 40 s.",
    "The paper's until also asks the left operand at the witness; this service's until does "
    "not (write phi U (phi & psi) for the paper's reading).",
]


PRINTED = (1, 2, 3, 4, 5, 12, 13, 14, 11, 12, 5)
"""The run the paper prints (green at 35 s, blue at 50 s), one region every 5 s (the same as
:data:`sim.model.paper.PAPER_PLANS` ``["paper"]``, written out to keep the simulator's imports out
of this route)."""

PRINTED_RUN_REQUEST: dict[str, Any] = {
    "run": {"prefix": [{"region": r, "time": 5 * k} for k, r in enumerate(PRINTED)],
            "cycle": [{"region": 12, "time": 55}, {"region": 5, "time": 60}], "period": 10},
    "workspace": PAPER_PLAN_REQUEST["workspace"],
    "initial": PAPER_PLAN_REQUEST["initial"],
    "formula": PAPER_PLAN_REQUEST["formula"],
    "cycles": 1,
    "settings": {"sample_rate": 20, "seed": 0},
}


class PaperExample(Out):
    """Request bodies that reproduce the paper's simulation study."""

    plan: dict[str, Any] = Field(..., description="A body for POST /v1/plans.")
    simulation: dict[str, Any] = Field(
        ..., description="A body for POST /v1/simulations: plan the task, then execute it with "
        "the paper's gains and load shares."
    )
    printed_run: dict[str, Any] = Field(
        ..., description="A body for POST /v1/simulations: the run the paper prints (50 s, "
        "1-2-3-4-5-12-13-14-11-12-5), executed as given, beside the optimal plan (40 s)."
    )
    notes: list[str]


@router.get("/paper", operation_id="paperExample", response_model=PaperExample,
            summary="Get the paper's example",
            responses=problem_responses(401))
def paper_example() -> PaperExample:
    """The paper's example (Verginis and Dimarogonas, ACC 2017) as ready request bodies."""
    return PaperExample(plan=PAPER_PLAN_REQUEST, simulation=PAPER_SIMULATION_REQUEST,
                        printed_run=PRINTED_RUN_REQUEST, notes=NOTES)
