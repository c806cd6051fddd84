"""Workspaces of tens of thousands of regions: answers and node counts (no timing).

W2 N=240 (57,600 regions) and W5 (a 3-D 60 x 60 x 10 warehouse, 36,000 regions) from
``bench/plan.py``: the plans are the expected ones and the product states stored stay
within committed bounds; the memory the WTS holds is a few dozen bytes per region.
"""

from __future__ import annotations

import sys
from fractions import Fraction
from pathlib import Path

from grammar import parse
from planner.search.planning import PlanOptions, plan

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from bench.plan import grid, warehouse

# Measured when committed: W2 N=240 1,443 states; W5 T=130 2,745, its recurrence 730.
NODE_BOUNDS = {"W2 N=240": 1_800, "W5 T=130": 3_400, "W5 recurrence": 1_000}


def test_large_workspaces_stay_within_their_committed_node_counts() -> None:
    got: dict[str, int] = {}
    wts = grid(240, False)
    assert wts.num_regions == 57_600 and wts.num_edges == 4 * 240 * 239
    arrays = wts.indptr.nbytes + wts.targets.nbytes + wts.duration_index.nbytes
    assert arrays / wts.num_regions < 40
    w2 = plan(wts, parse("F[0,960] (a & F[0,960] (b & F[0,960] c))"))
    assert w2.status == "feasible" and w2.objective is not None
    assert w2.objective.value == 3 * 239
    got["W2 N=240"] = w2.statistics.product_states
    w5 = warehouse(60, 60, 10)
    timed = plan(w5, parse("G !o & F[0,130] (a & F[0,130] (b & F[0,130] c))"))
    assert timed.status == "feasible" and timed.certified
    got["W5 T=130"] = timed.statistics.product_states
    recur = plan(w5, parse("G F a & G F c & G !o"), PlanOptions(alpha=Fraction(10)))
    ref_cycle = 2 * (59 + 59 + 5)  # a -> c -> a around the wall, through a gap
    assert recur.objective is not None and recur.objective.cycle_cost == ref_cycle
    got["W5 recurrence"] = recur.statistics.product_states
    for name, bound in NODE_BOUNDS.items():
        assert got[name] <= bound, (name, got[name], bound)
