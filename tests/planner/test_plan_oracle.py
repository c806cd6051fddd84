"""The planner against an exhaustive enumeration of runs (fixed seeds).

Random small grids (up to 4x4, random labels and per-edge durations) and random
formulas of bounded horizon (bounded operators, plus ``G`` of a literal;
horizon at most 8 moves): the planner and the oracle of ``tests/planner/oracle``
agree on whether a plan exists and on the optimal completion time (the earliest
time at which a run's prefix is informative for the task).
"""

from __future__ import annotations

import random
from fractions import Fraction

import pytest

from grammar.ast import (
    Always,
    And,
    Eventually,
    Formula,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from grammar.printers import to_ascii
from planner.search.planning import PlanOptions, plan
from planner.search.workspace import Workspace
from planner.search.wts import build_wts
from tests.planner.oracle import completion_time, horizon

PROPS = ("a", "b", "c")


def _interval(rng: random.Random, unit: int) -> Interval:
    lo = Fraction(rng.choice([0, 0, 0, 1, 2]) * unit, rng.choice([1, 1, 2]))
    hi = lo + Fraction(rng.choice([1, 2, 3, 4]) * unit, rng.choice([1, 1, 2]))
    return Interval(lo, hi, rng.random() < 0.6, rng.random() < 0.6)


def _formula(rng: random.Random, depth: int, unit: int) -> Formula:
    if depth == 0 or rng.random() < 0.25:
        p: Formula = Prop(rng.choice(PROPS))
        return Not(p) if rng.random() < 0.3 else p
    op = rng.choice(["F", "F", "G", "X", "WX", "U", "R", "&", "|"])
    sub = _formula(rng, depth - 1, unit)
    if op in ("&", "|"):
        other = _formula(rng, depth - 1, unit)
        return And(sub, other) if op == "&" else Or(sub, other)
    i = _interval(rng, unit)
    if op == "F":
        return Eventually(i, sub)
    if op == "G":
        return Always(i, sub)
    if op == "X":
        return Next(i, sub)
    if op == "WX":
        return WeakNext(i, sub)
    other = _formula(rng, depth - 1, unit)
    return Until(i, sub, other) if op == "U" else Release(i, sub, other)


def _case(rng: random.Random) -> tuple[object, Formula, Formula, dict[int, bool]]:
    nx_, ny = rng.choice([(2, 2), (3, 2), (3, 3), (3, 3), (4, 1), (2, 4), (4, 4)])
    labels: dict[int, set[str]] = {}
    n = nx_ * ny
    for r in range(2, n + 1):
        names = {p for p in (*PROPS, "o") if rng.random() < (0.15 if p == "o" else 0.35)}
        if names:
            labels[r] = names
    ws = Workspace(cells=(nx_, ny), l_hat=1, l0=1, labels=labels)
    unit = rng.choice([1, 2])
    durations = {}
    for r in ws.regions:
        for other in ws.neighbours(r.id):
            if r.id < other:
                durations[(r.id, other)] = unit * rng.choice([1, 1, 2])
    wts = build_wts(ws, durations=durations)
    while True:
        bounded = _formula(rng, rng.choice([1, 2, 2, 3]), unit)
        if horizon(bounded) <= 8 * unit:
            break
    invariant = rng.random() < 0.6
    f = And(Always(Interval(), Not(Prop("o"))), bounded) if invariant else bounded
    keeps = {r.id: (not invariant) or "o" not in r.labels for r in ws.regions}
    return wts, f, bounded, keeps


@pytest.mark.parametrize("seed", [20170524, 5, 11, 42])
def test_planner_matches_exhaustive_enumeration(seed: int) -> None:
    rng = random.Random(seed)
    counts = {"feasible": 0, "infeasible": 0}
    for k in range(120):
        wts, f, bounded, keeps = _case(rng)
        expected = completion_time(wts, bounded, keeps)  # type: ignore[arg-type]
        result = plan(wts, f, PlanOptions(objective="completion"))  # type: ignore[arg-type]
        ref = plan(wts, f, PlanOptions(objective="completion", search="exhaustive"))  # type: ignore[arg-type]
        assert (ref.objective and ref.objective.value) == (
            result.objective and result.objective.value)
        text = to_ascii(f)
        if expected is None:
            assert result.status == "infeasible", (k, text, result.objective)
            counts["infeasible"] += 1
        else:
            assert result.status == "feasible", (k, text, expected)
            assert result.objective is not None and result.certified
            assert result.objective.value == expected, (k, text, result.objective, expected)
            counts["feasible"] += 1
    print(f"planner vs exhaustive enumeration: {counts}")
    assert counts["feasible"] >= 30 and counts["infeasible"] >= 10


def test_completion_waits_for_the_witness_of_a_disjunction() -> None:
    # From the middle of a b-_-a corridor every move meets a or b within 2 s, but the
    # prefix at time 0 has seen no witness: the task completes at the first move (1 s).
    ws = Workspace(cells=(3, 1), l_hat=1, l0=1, labels={1: {"a"}, 3: {"b"}})
    wts = build_wts(ws, 1, initial=[2])
    for text in ("F[0,2] a | F[0,2] b", "X[0,2] a | X[0,2] b", "F[0,1] (a | b)"):
        from grammar import parse

        result = plan(wts, parse(text), PlanOptions(objective="completion"))
        assert result.objective is not None and result.objective.value == 1, text
