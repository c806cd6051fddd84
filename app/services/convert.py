"""Wire data to domain objects and back: the only place the two meet.

Functions here take and return plain data (dicts from the wire models), so
they can run in a worker process. A plan's result goes back to wire data in
:mod:`app.services.plan_response` (shared with :mod:`app.services.diagnosis`).
"""

from __future__ import annotations

import math
import time
from fractions import Fraction
from typing import Any

from app.services.plan_response import plan_to_dict
from grammar import Formula, parse
from grammar.ast import format_number
from grammar.facts import facts
from grammar.printers import to_ascii
from planner import (
    WTS,
    Box,
    PlanOptions,
    Workspace,
    build_wts,
    exact,
    plan,
)
from planner.errors import BudgetExceededError, WorkspaceError

MAX_MAGNITUDE = Fraction(10**15)
"""The largest magnitude a wire number may have (m, s or a weight): far beyond any workspace,
and small enough for every float conversion of an answer."""


def number(x: object, what: str) -> Fraction:
    """A wire number (int, float read from its decimal, or decimal text) as a Fraction."""
    value = exact(x, what, error=WorkspaceError, allow_float=True)
    if abs(value) > MAX_MAGNITUDE:
        raise WorkspaceError(f"{what}: {x!r} is too large (at most 1e15 in magnitude)")
    return value


def parse_task(text: str, limits: dict[str, Any]) -> Formula:
    """Parse a formula with the limits of the service (length, depth, digits of numbers)."""
    return parse(text, max_length=limits["max_formula_length"],
                 max_depth=limits["max_formula_depth"],
                 max_number_digits=limits.get("max_number_digits", 50))


def workspace_from(
    data: dict[str, Any], max_cells: int, initial_position: list[Any] | None = None,
    max_label_cells: int = 1_000_000,
) -> Workspace:
    """The :class:`Workspace` of a ``WorkspaceIn`` body.

    A planar grid without an explicit height holds the object at the height of
    ``initial_position`` when one is given. The cells its ``label_boxes`` cover, summed
    over the boxes, are at most ``max_label_cells`` (counted before any is labelled).
    """
    labels: dict[int, list[str]] = {}
    for key, names in (data.get("labels") or {}).items():
        try:
            rid = int(key)
        except ValueError:
            raise WorkspaceError(f"workspace.labels: key {key!r} is not a region id") from None
        labels[rid] = list(names)
    cells = tuple(data["cells"])
    total = 1
    for n in cells:
        total *= n
    if total > max_cells:
        raise WorkspaceError(
            f"workspace.cells: the grid has {total} cells, over the limit of {max_cells}"
        )
    origin = tuple(number(v, f"workspace.origin[{k}]") for k, v in enumerate(data.get(
        "origin") or [0, 0, 0]))
    height = data.get("height")
    if height is None and len(cells) == 2 and initial_position is not None:
        height = initial_position[2]  # planar: the object's height is held where it starts
    ws = Workspace(
        cells=cells,
        l_hat=number(data["l_hat"], "workspace.l_hat"),
        l0=number(data["l0"], "workspace.l0"),
        origin=(origin[0], origin[1], origin[2]),
        numbering=data.get("numbering", "boustrophedon"),
        height=None if height is None else number(height, "workspace.height"),
        max_regions=max_cells,
        labels={rid: frozenset(v) for rid, v in labels.items()},
    )
    boxes = [
        (b["name"], Box(tuple(number(v, "label_boxes.lower") for v in b["lower"]),
                        tuple(number(v, "label_boxes.upper") for v in b["upper"])))
        for b in data.get("label_boxes") or []
    ]
    covered = 0
    for _, box in boxes:
        covered += ws.box_cells(box)
        if covered > max_label_cells:
            raise BudgetExceededError(
                f"workspace.label_boxes: the {len(boxes)} boxes cover more than "
                f"{max_label_cells} cells in all (max_label_cells)",
                budget="max_label_cells", limit=max_label_cells)
    points = [(p["name"], p["point"]) for p in data.get("label_points") or []]
    if boxes or points:
        ws = ws.labelled(boxes=boxes, points=points)
    return ws


def initial_region(ws: Workspace, data: dict[str, Any] | None) -> int:
    """The initial region: given, or found from the initial position (Definition 1)."""
    data = data or {}
    region = data.get("region")
    position = data.get("position")
    if position is not None:
        found = ws.check_initial([number(v, "initial.position") for v in position], region)
        return found.id
    if region is not None:
        return ws.region(region).id
    return 1


def wts_from(ws: Workspace, transitions: dict[str, Any] | None, initial: int) -> WTS:
    """The WTS of a workspace and a ``TransitionsIn`` body."""
    t = transitions or {}
    durations = {(d["source"], d["target"]): d["duration"] for d in t.get("durations") or []}
    return build_wts(
        ws,
        None if t.get("duration") is None else number(t["duration"], "transitions.duration"),
        durations=durations,
        stay=None if t.get("stay") is None else number(t["stay"], "transitions.stay"),
        initial=[initial],
    )


def check_lattice(formula: Formula, transitions: dict[str, Any] | None, max_ticks: int) -> None:
    """Refuse, before anything is built, a time lattice too fine for the task.

    The planner's clocks count time steps (the greatest common divisor of the durations):
    the task's largest interval bound and the shortest transition must each be at most
    ``max_ticks`` steps (``F[0,999999999999999] p`` with 5 s steps, or 1 µs transitions
    against a 50 s deadline, would fill the search with clock values). Raises
    :class:`BudgetExceededError` naming ``max_lattice_ticks``; costs a few operations per
    duration (the step only shrinks, so the check stops at the first that is too fine).

    >>> check_lattice(parse("F[0,50] p"), {"duration": "5"}, 10_000)
    >>> check_lattice(parse("F[0,50] p"), {"duration": "0.000001"}, 10_000)  # 5e7 steps
    Traceback (most recent call last):
    ...
    planner.errors.BudgetExceededError: transitions: the time step is 0.000001 s ...
    """
    t = transitions or {}
    given = [(t.get("duration"), "transitions.duration"), (t.get("stay"), "transitions.stay")]
    given += [(d.get("duration"), f"transitions.durations[{i}].duration")
              for i, d in enumerate(t.get("durations") or [])]
    values = [number(raw, what) for raw, what in given if raw is not None]
    if not values or min(values) <= 0:
        return  # nothing to measure, or a duration the WTS refuses with its own message
    largest = facts(formula).largest_constant
    shortest = min(values)
    floor = max(largest, shortest) / max_ticks
    step = values[0]
    for v in values[1:]:
        if step < floor:
            break
        step = Fraction(math.gcd(step.numerator, v.numerator),
                        math.lcm(step.denominator, v.denominator))
    if step >= floor:
        return
    what, span = ("the task's largest interval bound", largest) if largest >= shortest else (
        "the shortest transition", shortest)
    ratio = span / step
    shown = f"{float(ratio):.3g}" if ratio < 10**300 else "over 1e300"
    raise BudgetExceededError(
        f"transitions: the time step is {format_number(step)} s (the greatest common divisor "
        f"of the durations), so {what} {format_number(span)} s is {shown} steps, over the "
        f"limit of {max_ticks} (max_lattice_ticks); use coarser durations or smaller bounds",
        budget="max_lattice_ticks", limit=max_ticks)


def run_plan(request: dict[str, Any], limits: dict[str, Any]) -> dict[str, Any]:
    """Plan a ``PlanRequest`` body (runs in a worker process); returns a response body.

    The time budget covers everything from the start: parsing, the lattice check, building
    the workspace and its WTS, then the search. Domain errors propagate (the caller turns
    them into problems).
    """
    started = time.monotonic()
    formula = parse_task(request["formula"], limits)
    check_lattice(formula, request.get("transitions"), limits.get("max_lattice_ticks", 10_000))
    ws = workspace_from(request["workspace"], limits["max_grid_cells"],
                        (request.get("initial") or {}).get("position"),
                        limits.get("max_label_cells", 1_000_000))
    initial = initial_region(ws, request.get("initial"))
    wts = wts_from(ws, request.get("transitions"), initial)
    opts = request.get("options") or {}
    budget_s = min(opts.get("max_seconds") or limits["plan_time_budget_s"],
                   limits["plan_time_budget_s"])
    remaining = budget_s - (time.monotonic() - started)
    if remaining <= 0:
        raise BudgetExceededError(
            f"building the workspace and its transitions took the whole time budget of "
            f"{budget_s:g} s", budget="max_seconds", limit=budget_s)
    options = PlanOptions(
        objective=opts.get("objective", "auto"),
        alpha=number(opts.get("alpha", "1"), "options.alpha"),
        max_states=min(opts.get("max_states") or limits["plan_max_states"],
                       limits["plan_max_states"]),
        max_seconds=remaining,
    )
    result = plan(wts, formula, options)
    out = plan_to_dict(result, formula, initial)
    if result.status == "infeasible" and opts.get("diagnose", True):
        from app.services.diagnosis import add_diagnosis

        add_diagnosis(out, wts, formula, result, options, initial)
    return out


def _time(x: object) -> object:
    """Wire numbers: a float is read from its decimal text (0.1 is 1/10)."""
    return repr(x) if isinstance(x, float) else x


_FINITE_EXPLANATIONS = {
    "satisfied": "every infinite continuation of this prefix satisfies the formula",
    "violated": "no infinite continuation of this prefix satisfies the formula",
    "undetermined": "this prefix does not decide the formula (three-valued check)",
}


def verify_word(request: dict[str, Any], limits: dict[str, Any]) -> dict[str, Any]:
    """Judge a ``VerifyRequest`` body; returns a ``VerifyResponse`` body."""
    from planner import FiniteWord, LassoWord, evaluate_finite, holds
    from planner.errors import WordError

    f = parse_task(request["formula"], limits)
    prefix = [(frozenset(x.get("labels") or ()), _time(x["time"])) for x in request["word"]]
    loop = request.get("loop")
    if loop:
        if request.get("period") is None:
            raise WordError("period: a lasso word needs its period (s)")
        pairs = [(frozenset(x.get("labels") or ()), _time(x["time"])) for x in loop]
        word = LassoWord.from_pairs(prefix, pairs, _time(request["period"]))  # type: ignore[arg-type]
        verdict = "satisfied" if holds(f, word) else "violated"
        return {"verdict": verdict, "kind": "lasso", "formula": to_ascii(f),
                "explanation": "exact verdict on the infinite word prefix · loop^ω"}
    finite = evaluate_finite(f, FiniteWord.from_pairs(prefix)).value  # type: ignore[arg-type]
    return {"verdict": finite, "kind": "finite", "formula": to_ascii(f),
            "explanation": _FINITE_EXPLANATIONS[finite]}
