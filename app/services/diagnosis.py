"""The diagnosis of an infeasible plan (:mod:`planner.search.diagnosis`) as wire data.

Runs in the planning worker, after the plan, within what is left of the same
time budget, and with at most :data:`MAX_CALLS` more plan calls.
"""

from __future__ import annotations

from typing import Any

from app.services.plan_response import plan_to_dict
from grammar import Formula
from grammar.ast import format_number
from grammar.printers import to_ascii
from planner import WTS, Diagnosis, PlanOptions, PlanResult, diagnose

__all__ = ["MAX_CALLS", "add_diagnosis", "diagnosis_to_dict"]

MAX_CALLS = 40
"""The most plan calls one diagnosis may make."""


def _planned(result: PlanResult, formula: Formula, initial: int) -> dict[str, Any]:
    body = plan_to_dict(result, formula, initial)
    return {"run": body["run"], "objective": body["objective"]}


def diagnosis_to_dict(d: Diagnosis, initial: int) -> dict[str, Any]:
    """A :class:`~planner.search.diagnosis.Diagnosis` as a ``DiagnosisOut`` body."""
    waiting = None
    if d.waiting is not None and d.stay is not None:
        waiting = {"stay": float(d.stay), "stay_exact": format_number(d.stay),
                   **_planned(d.waiting, d.formula, initial)}
    return {
        "cause": d.cause,
        "invariants": [to_ascii(c) for c in d.invariants],
        "conjuncts": [{"conjunct": to_ascii(c.conjunct),
                       "feasible_with_invariants": c.with_invariants,
                       "feasible_alone": c.alone} for c in d.conjuncts],
        "reach": [{"proposition": r.proposition,
                   "time": None if r.time is None else float(r.time),
                   "time_exact": None if r.time is None else format_number(r.time),
                   "region": r.region,
                   "time_ignoring_invariants": None if r.time_ignoring_invariants is None
                   else float(r.time_ignoring_invariants)} for r in d.reach],
        "deadlines": [{"index": x.index, "subformula": x.text, "operator": x.operator,
                       "interval": x.interval.ascii(), "bound": float(x.bound),
                       "bound_exact": format_number(x.bound)} for x in d.deadlines],
        "feasible_without_deadlines": d.unbounded_feasible,
        "waiting": waiting,
        "relaxations": [{
            "kind": r.kind, "value": float(r.value), "value_exact": format_number(r.value),
            "deadline": r.deadline,
            "bounds": [{"deadline": i, "bound": float(b), "bound_exact": format_number(b)}
                       for i, b in sorted(r.bounds.items())],
            "formula": to_ascii(r.formula), **_planned(r.result, r.formula, initial),
        } for r in d.relaxations],
        "alone_useless": list(d.alone_useless),
        "search": {"plan_calls": d.plan_calls, "seconds": d.seconds,
                   "max_calls": d.max_calls, "max_seconds": d.max_seconds,
                   "complete": d.complete, "stopped": d.stopped or None},
    }


def add_diagnosis(out: dict[str, Any], wts: WTS, formula: Formula, result: PlanResult,
                  options: PlanOptions, initial: int) -> None:
    """Diagnose the infeasible ``result`` into the response body ``out`` (in place)."""
    left = max(0.0, options.max_seconds - result.statistics.seconds)
    d = diagnose(wts, formula, result, options, max_calls=MAX_CALLS, max_seconds=left)
    out["diagnosis"] = diagnosis_to_dict(d, initial)
    summary = d.summary().rstrip(".")
    if summary:
        # the useful part first (what fails, what would do), the search's account after it;
        # the first word is capitalised only when it is the diagnosis's own prose, never a
        # proposition's name ("a is first reachable", not "A is ...")
        if not _starts_with_a_name(summary, d):
            summary = summary[0].upper() + summary[1:]
        out["explanation"] = f"{summary}. {out['explanation']}"


def _starts_with_a_name(summary: str, d: Diagnosis) -> bool:
    return any(summary.startswith(r.proposition + " ") for r in d.reach)
