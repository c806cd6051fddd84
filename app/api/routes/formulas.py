"""``/v1/formulas``: parse a formula."""

from __future__ import annotations

from fastapi import APIRouter

from app.api.deps import ApiKeyDep, SettingsDep
from app.api.problems import formula_problem, problem_responses
from app.models.formulas import FormulaFactsOut, ParseRequest, ParseResponse, Spellings
from grammar import Formula, FormulaError, parse
from grammar.facts import facts
from grammar.normal_forms import nnf
from grammar.printers import to_string
from grammar.serialize import to_dict

router = APIRouter(prefix="/v1/formulas", tags=["formulas"], dependencies=[ApiKeyDep])


def parse_formula(text: str, settings: SettingsDep, field: str = "formula") -> Formula:
    """Parse with the configured limits; a bad formula becomes a 422 problem naming ``field``."""
    try:
        return parse(
            text, max_length=settings.max_formula_length, max_depth=settings.max_formula_depth,
            max_number_digits=settings.max_number_digits,
        )
    except FormulaError as exc:
        raise formula_problem(exc, field) from None


def _spellings(f: Formula) -> Spellings:
    return Spellings(
        ascii=to_string(f, "ascii"), unicode=to_string(f, "unicode"), latex=to_string(f, "latex")
    )


@router.post(
    "/parse",
    operation_id="parseFormula",
    summary="Parse a formula",
    response_model=ParseResponse,
    responses=problem_responses(401, 413, 422),
)
def parse_route(body: ParseRequest, settings: SettingsDep) -> ParseResponse:
    """Parse an MITL formula: its syntax tree, spellings, negation normal form and facts."""
    f = parse_formula(body.formula, settings)
    n = nnf(f)
    info = facts(f)
    return ParseResponse(
        ast=to_dict(f),
        text=_spellings(f),
        nnf=_spellings(n),
        nnf_ast=to_dict(n),
        facts=FormulaFactsOut(
            propositions=list(info.propositions),
            largest_constant=str(info.largest_constant),
            size=info.size,
            temporal_depth=info.temporal_depth,
            temporal_operators=info.temporal_operators,
            untimed=info.untimed,
        ),
    )
