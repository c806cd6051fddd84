"""The answers of ``POST /v1/formulas/parse`` and ``POST /v1/verify``, computed in a planning
worker (plain data in, JSON text out), each under a size budget; the pool adds the time
budget (its backstop, :meth:`app.services.planning.PlanningPool.run`).

A parse answer grows with the formula's size times its depth (the spellings of every
sub-formula of the syntax trees): a 9.9 KB formula answered 254 KB. It is serialised here,
in the worker, and refused (``budget-exceeded``) when it is over ``max_parse_answer_bytes``,
so that the server process only forwards bytes. A verdict costs about the word's positions
times the formula's size; it is refused before it runs when that is over
``verify_max_work``.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from typing import Any, TypeVar

from app.models.formulas import FormulaFactsOut, ParseResponse, Spellings
from app.services.convert import parse_task, verify_word
from grammar import Formula
from grammar.facts import facts
from grammar.normal_forms import nnf
from grammar.printers import to_string
from grammar.serialize import to_dict
from planner.errors import BudgetExceededError

_T = TypeVar("_T")

__all__ = ["BodyInvalid", "BodyUnreadable", "parse_answer", "verify_answer", "verify_raw",
           "within"]

BACKSTOP_MARGIN_S = 30.0
"""The pool kills a worker this long after a budget that its alarm did not end (a call stuck
in C code); the budget itself is the alarm of :func:`within`."""


def within(seconds: float, budget: str, fn: Callable[..., _T], *args: Any) -> _T:
    """``fn(*args)`` stopped with :class:`BudgetExceededError` (``budget``) once it has run
    ``seconds`` (a ``SIGALRM`` timer of the worker process, started when the call starts:
    the time a new worker takes to start is not counted)."""

    def expired(signum: int, frame: Any) -> None:
        raise BudgetExceededError(
            f"the computation overran its time budget of {seconds:g} s ({budget})",
            budget=budget, limit=seconds)

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return fn(*args)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class BodyInvalid(Exception):
    """A body that breaks the model: ``errors`` as FastAPI's validation errors (plain data,
    picklable), with the location under ``body``."""

    def __init__(self, errors: list[dict[str, Any]]) -> None:
        super().__init__(errors)
        self.errors = errors


class BodyUnreadable(Exception):
    """A body the JSON decoder could not read (too deep, not UTF-8, too many digits);
    ``cause`` is the decoder's exception."""

    def __init__(self, cause: BaseException) -> None:
        super().__init__(cause)
        self.cause = cause


def _plain(value: Any) -> Any:
    return value if isinstance(value, (int, float, str, bool, type(None))) else str(value)


def _spellings(f: Formula) -> Spellings:
    return Spellings(
        ascii=to_string(f, "ascii"), unicode=to_string(f, "unicode"), latex=to_string(f, "latex")
    )


def parse_answer(text: str, limits: dict[str, Any]) -> bytes:
    """The ``ParseResponse`` of ``text`` as JSON bytes (raises the parser's errors, or
    :class:`BudgetExceededError` past ``limits["max_parse_answer_bytes"]``)."""
    f = parse_task(text, limits)
    n = nnf(f)
    info = facts(f)
    answer = ParseResponse(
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
    ).model_dump_json().encode()
    limit = limits["max_parse_answer_bytes"]
    if len(answer) > limit:
        raise BudgetExceededError(
            f"the parse answer would be {len(answer)} bytes, over the budget of {limit} "
            "(max_parse_answer_bytes); send a smaller formula", budget="max_parse_answer_bytes",
            limit=limit)
    return answer


def verify_raw(raw: bytes, limits: dict[str, Any]) -> dict[str, Any]:
    """:func:`verify_answer` of a raw ``POST /v1/verify`` body, decoded and validated here:
    a 700 KB body takes a second of CPU to validate, which must not be the server's. Errors
    as FastAPI would give them: :class:`BodyInvalid`, :class:`BodyUnreadable`."""
    import json

    from pydantic import ValidationError

    from app.models.plans import VerifyRequest

    if not raw:
        raise BodyInvalid([{"type": "missing", "loc": ("body",), "msg": "Field required",
                            "input": None}])
    try:
        data = json.loads(raw)
    except json.JSONDecodeError as exc:
        raise BodyInvalid([{"type": "json_invalid", "loc": ("body", exc.pos),
                            "msg": "JSON decode error", "input": {},
                            "ctx": {"error": exc.msg}}]) from None
    except (ValueError, RecursionError) as exc:  # UnicodeDecodeError is a ValueError
        raise BodyUnreadable(exc) from None
    try:
        body = VerifyRequest.model_validate(data)
    except ValidationError as exc:
        raise BodyInvalid([
            {"type": e["type"], "loc": ("body", *e["loc"]), "msg": e["msg"],
             "ctx": {k: _plain(v) for k, v in (e.get("ctx") or {}).items()}}
            for e in exc.errors(include_url=False, include_input=False)]) from None
    return verify_answer(body.model_dump(), limits)


def verify_answer(request: dict[str, Any], limits: dict[str, Any]) -> dict[str, Any]:
    """The ``VerifyResponse`` of a ``VerifyRequest`` body, refused before it runs when the
    word's positions times the formula's size is over ``limits["verify_max_work"]``."""
    f = parse_task(request["formula"], limits)
    positions = len(request["word"]) + len(request.get("loop") or ())
    work = positions * facts(f).size
    limit = limits["verify_max_work"]
    if work > limit:
        raise BudgetExceededError(
            f"checking {positions} positions against a formula of size {facts(f).size} is "
            f"{work} steps of work, over the budget of {limit} (verify_max_work)",
            budget="verify_max_work", limit=limit)
    return verify_word(request, limits)
