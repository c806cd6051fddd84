"""The goal-directed weighted search (prefix + alpha x cycle) against the exhaustive reference.

Both splits: ``"free"`` (the minimum over runs; its exhaustive reference explores the whole
generalised product, ``free_reference.free_split_exhaustive``; the independent check is the brute
force of ``test_lasso_optimum.py``) and, on every fourth instance, ``"accepting"`` (the LTL
planners' convention, against ``lasso.best_alpha_lasso``).

* On 1,000 random instances (fixed seeds: grids up to 4x3, durations with decimals, stay
  loops, recurrences, responses, untils under G, a one-off eventuality, literal
  invariants; alpha from 0 to 10) both searches agree on feasibility, on the objective and
  on the prefix's cost, and, for alpha > 0, on the cycle's cost; every run is certified.
  With alpha = 0 the cycle's cost does not count, and the two may pick different cycles.
* Guards against slow-downs that do not depend on the machine: the product states the
  search stores on fixed instances stay within committed bounds (the exhaustive product
  of W1 N=40 has 10,925 states; ``bench/plan.py`` measures the seconds).
"""

from __future__ import annotations

import random
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from grammar import parse
from planner.search.free_split import Split
from planner.search.planning import PlanOptions, plan
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bench.plan import W1, grid, w4_grid

ALPHAS = [Fraction(0), Fraction(1, 2), Fraction(1), Fraction(3), Fraction(10)]


def _instance(rng: random.Random) -> tuple[WTS, str]:
    nx_, ny = rng.choice([(2, 1), (2, 2), (3, 2), (3, 3), (4, 3)])
    labels = {r: {p for p in "abcoq" if rng.random() < (0.1 if p == "o" else 0.3)}
              for r in range(2, nx_ * ny + 1)}
    ws = Workspace(cells=(nx_, ny), l_hat=1, l0=1, labels={k: v for k, v in labels.items() if v})
    stay = rng.choice([None, None, "1", "0.5"])
    if rng.random() < 0.3:
        durations = {(r.id, o): Fraction(rng.randint(8, 15), 10)
                     for r in ws.regions for o in ws.neighbours(r.id)}
        wts = build_wts(ws, durations=durations, stay=stay)
    else:
        wts = build_wts(ws, rng.choice(["1", "1.5", "2.25"]), stay=stay)
    parts = [f"G F {p}" for p in rng.sample("abc", rng.choice([1, 1, 2, 3]))]
    if rng.random() < 0.6:
        parts.append("G !o")
    if rng.random() < 0.3:
        parts.append("G (q -> F a)")
    if rng.random() < 0.25:
        parts.append("F b")
    if rng.random() < 0.15:
        parts.append("G (a U b)")
    if rng.random() < 0.15:
        parts.append("G F[0,6] c")
    rng.shuffle(parts)
    return wts, " & ".join(parts)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10))
def test_weighted_search_equals_the_exhaustive_reference(seed: int) -> None:
    rng = random.Random(2200 + seed)
    counts = {"feasible": 0, "infeasible": 0}
    for k in range(100):
        wts, text = _instance(rng)
        f = parse(text)
        alpha = rng.choice(ALPHAS)
        split: Split = "accepting" if k % 4 == 0 else "free"
        goal = plan(wts, f, PlanOptions(objective="weighted", alpha=alpha, split=split))
        ref = plan(wts, f, PlanOptions(objective="weighted", alpha=alpha, search="exhaustive",
                                       split=split))
        where = (seed, k, text, str(alpha), split)
        assert goal.status == ref.status, where
        if ref.status == "infeasible":
            counts["infeasible"] += 1
            continue
        assert goal.certified and ref.certified
        g, r = goal.objective, ref.objective
        assert g is not None and r is not None
        assert (g.value, g.prefix_cost) == (r.value, r.prefix_cost), where
        if alpha > 0:
            assert g.cycle_cost == r.cycle_cost, where
        counts["feasible"] += 1
    print(f"weighted goal vs exhaustive, seed {seed}: {counts}")
    assert counts["feasible"] >= 40 and counts["infeasible"] >= 3


# States the weighted search stores on fixed instances (deterministic: no clock involved).
# Measured when committed: W1 N=20 149, W1 N=40 309, W1 N=200 1,589, W4 N=10 1,094 (its
# exhaustive product: 1,572); the exhaustive product of W1 N=40 has 10,925 states.
NODE_BOUNDS = {"W1 N=20": 200, "W1 N=40": 400, "W1 N=200": 2000, "W4 N=10": 1300}


def test_the_weighted_search_stays_within_its_committed_node_counts() -> None:
    got: dict[str, int] = {}
    for n in (20, 40, 200):
        result = plan(grid(n, True), parse(W1), PlanOptions(alpha=Fraction(10)))
        assert result.objective is not None
        # the perimeter cycle passes the start: with the split free, the prefix is empty
        assert (result.objective.prefix_cost, result.objective.cycle_cost) == (0, 4 * (n - 1))
        old = plan(grid(n, True), parse(W1), PlanOptions(alpha=Fraction(10), split="accepting"))
        assert old.objective is not None
        assert (old.objective.prefix_cost, old.objective.cycle_cost) == (3 * (n - 1), 4 * (n - 1))
        got[f"W1 N={n}"] = result.statistics.product_states
    w4 = plan(w4_grid(10), parse("G (q -> F[0,40] r) & G F q & G !o"))
    assert w4.status == "feasible" and w4.objective is not None
    assert w4.objective.kind == "weighted"
    got["W4 N=10"] = w4.statistics.product_states
    for name, bound in NODE_BOUNDS.items():
        assert got[name] <= bound, (name, got[name], bound)
