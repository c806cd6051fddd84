"""The goal-directed search against the exhaustive reference, and the completion time.

* The examples of the completion time's definition (``planner.search.objectives``).
* On random instances (fixed seeds: grids up to 3x3, per-edge durations with
  decimals, bounded tasks with invariants that are literals or timed recurrences,
  infeasible ones too) the goal-directed search and the exhaustive search of the
  whole product agree on feasibility and on the completion time, and every run is
  certified. The periods agree too, and the goal search's link (time from
  completion to the cycle) is never longer.
* Guards against slow-downs that do not depend on the machine: the number of
  product states the search stores on fixed instances stays within committed
  bounds (``bench/plan.py`` measures the seconds).
"""

from __future__ import annotations

import random
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from grammar import parse
from grammar.ast import Always, And, Eventually, Formula, Interval, Not, Or, Prop
from grammar.printers import to_ascii
from planner.search.planning import PlanOptions, plan
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts
from tests.planner.test_plan_oracle import _formula

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bench.plan import grid, grid_durations

PAPER = "G !obs & F[0,50] (green & F[0,20] blue)"


def corridor(label: str) -> WTS:
    ws = Workspace(cells=(2, 1), l_hat=1, l0=1, labels={2: {label}})
    return build_wts(ws, 5)


@pytest.mark.parametrize("text", [
    "G !o & F[0,20] c", "G (a -> F[0,5] b) & F[0,20] c",
    "G !o & X[0,10] c", "G (a -> F[0,5] b) & X[0,10] c",
])
def test_a_task_completes_when_its_witness_is_seen(text: str) -> None:
    for search in ("goal", "exhaustive"):
        result = plan(corridor("c"), parse(text), PlanOptions(search=search))  # type: ignore[arg-type]
        assert result.objective is not None and result.objective.value == 5, (text, search)


def test_nested_deadlines_complete_at_the_inner_witness() -> None:
    ws = Workspace(cells=(4, 1), l_hat=1, l0=1, labels={4: {"b"}})
    wts = build_wts(ws, 5)  # b first reached at 15
    result = plan(wts, parse("G !o & F[2.5,17.5] F[5,15] b"))
    assert result.objective is not None and result.objective.value == 15


def test_a_bounded_always_completes_when_its_window_closes() -> None:
    ws = Workspace(cells=(3, 1), l_hat=1, l0=1, labels={1: {"a"}, 2: {"a"}, 3: {"a"}})
    result = plan(build_wts(ws, 5), parse("G[0,10] a"))
    assert result.objective is not None and result.objective.value == 10


def test_the_paper_completes_at_40_with_the_same_run() -> None:
    ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5",
                   labels={5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}})
    for search in ("goal", "exhaustive"):
        result = plan(build_wts(ws, 5), parse(PAPER), PlanOptions(search=search))  # type: ignore[arg-type]
        assert result.objective is not None and result.objective.value == 40
        assert result.run is not None
        assert [v.region for v in result.run.prefix] == [1, 8, 9, 16, 15, 14, 11, 12, 5]
        assert [v.region for v in result.run.cycle] == [4, 5]


def _invariant(rng: random.Random, unit: Fraction) -> Formula | None:
    kind = rng.choice(["none", "lit", "lit", "recur", "response"])
    if kind == "none":
        return None
    if kind == "lit":
        return Always(Interval(), Not(Prop("o")))
    t = unit * rng.choice([6, 8, 12])
    if kind == "recur":
        return Always(Interval(), Eventually(Interval(Fraction(0), t), Prop(rng.choice("ab"))))
    return Always(Interval(), Or(Not(Prop("a")), Eventually(Interval(Fraction(0), t), Prop("b"))))


def _instance(rng: random.Random) -> tuple[WTS, Formula]:
    nx_, ny = rng.choice([(2, 1), (3, 1), (2, 2), (3, 2), (3, 3)])
    labels: dict[int, set[str]] = {}
    for r in range(2, nx_ * ny + 1):
        names = {p for p in ("a", "b", "c", "o") if rng.random() < (0.12 if p == "o" else 0.35)}
        if names:
            labels[r] = names
    ws = Workspace(cells=(nx_, ny), l_hat=1, l0=1, labels=labels)
    decimals = rng.choice([0, 1, 2])
    unit = Fraction(rng.choice([1, 2]))
    durations = {}
    for r in ws.regions:
        for other in ws.neighbours(r.id):
            base = unit * rng.choice([1, 1, 2])
            jitter = Fraction(rng.randint(-3, 3), 10**decimals) if decimals else Fraction(0)
            durations[(r.id, other)] = max(base + jitter * unit / 4, Fraction(1, 10))
    stay = unit if rng.random() < 0.2 else None
    wts = build_wts(ws, durations=durations, stay=stay)
    task = _formula(rng, rng.choice([1, 2, 2, 3]), int(unit))
    inv = _invariant(rng, unit)
    return wts, task if inv is None else And(inv, task)


@pytest.mark.parametrize("seed", range(10))
def test_goal_search_equals_the_exhaustive_reference(seed: int) -> None:
    rng = random.Random(1000 + seed)
    counts = {"feasible": 0, "infeasible": 0}
    for k in range(100):
        wts, f = _instance(rng)
        text = to_ascii(f)
        goal = plan(wts, f, PlanOptions(objective="completion"))
        ref = plan(wts, f, PlanOptions(objective="completion", search="exhaustive"))
        assert goal.status == ref.status, (seed, k, text, ref.objective)
        if ref.status == "infeasible":
            counts["infeasible"] += 1
            continue
        assert goal.certified and ref.certified
        assert goal.objective is not None and ref.objective is not None
        assert goal.objective.value == ref.objective.value, (seed, k, text)
        assert goal.objective.cycle_cost == ref.objective.cycle_cost, (seed, k, text)
        # the link: the goal search also closes cycles by repeating them once (docs/search.md)
        assert goal.objective.prefix_cost <= ref.objective.prefix_cost, (seed, k, text)
        counts["feasible"] += 1
    print(f"goal vs exhaustive, seed {seed}: {counts}")
    assert counts["feasible"] >= 20 and counts["infeasible"] >= 5


# States the search stores on fixed instances (deterministic: no clock involved).
# Measured when committed: W2 N=10 63, W3 N=6 (two decimals) 136, the paper 19.
NODE_BOUNDS = {"W2 N=10": 80, "W3 N=6 2 decimals": 170, "paper": 25}


def test_the_search_stays_within_its_committed_node_counts() -> None:
    w2 = plan(grid(10, False), parse("F[0,40] (a & F[0,40] (b & F[0,40] c))"))
    w3 = plan(grid_durations(6, 2), parse("G !o & G F[0,125] a & G F[0,125] c"))
    ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5",
                   labels={5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}})
    paper = plan(build_wts(ws, 5), parse(PAPER))
    got = {"W2 N=10": w2.statistics.product_states,
           "W3 N=6 2 decimals": w3.statistics.product_states,
           "paper": paper.statistics.product_states}
    assert all(r.status == "feasible" for r in (w2, w3, paper))
    for name, bound in NODE_BOUNDS.items():
        assert got[name] <= bound, (name, got[name], bound)
