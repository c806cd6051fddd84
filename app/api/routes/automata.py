"""``/v1/automata``: the timed Büchi automaton of a formula, exported."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import ProblemError, problem_responses
from app.api.routes.formulas import parse_formula
from app.models.automata import AutomatonFacts, AutomatonRequest, AutomatonResponse
from grammar.ast import format_number
from grammar.printers import to_ascii
from planner import Budget, export, to_tba, translate
from planner.errors import FormatNotSupportedError, TBAFormatError

router = APIRouter(prefix="/v1", tags=["automata"], dependencies=[ApiKeyDep])

MEDIA = {
    "json": "application/json", "dot": "text/vnd.graphviz", "tchecker": "text/plain",
    "hoa": "text/plain", "uppaal": "application/xml",
}


@router.post(
    "/automata",
    operation_id="exportAutomaton",
    summary="Export a formula's timed Büchi automaton",
    response_model=AutomatonResponse,
    responses=problem_responses(401, 413, 422),
)
def export_automaton(body: AutomatonRequest, settings: SettingsDep) -> AutomatonResponse:
    """Translate a formula to its timed Büchi automaton and export it."""
    f = parse_formula(body.formula, settings)
    budget = Budget(max_clocks=settings.max_tba_clocks, max_locations=settings.max_tba_locations)
    tba = to_tba(translate(f, dense=True, budget=budget), budget=budget)
    try:
        content = export(tba, body.format, non_zeno=body.non_zeno)
    except (FormatNotSupportedError, TBAFormatError) as exc:
        raise ProblemError(422, "formula-invalid", f"format {body.format}: {exc}") from None
    return AutomatonResponse(
        formula=to_ascii(f), format=body.format, media_type=MEDIA[body.format], content=content,
        non_zeno=body.non_zeno and body.format != "hoa",
        facts=AutomatonFacts(
            locations=tba.num_locations, edges=tba.num_edges, clocks=tba.num_clocks,
            acceptance_sets=tba.num_acceptance_sets,
            max_constants={c: format_number(v) for c, v in tba.max_constants().items()},
        ),
    )
