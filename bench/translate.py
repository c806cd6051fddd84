"""Translation benchmark: the MightyL / MightyPPL families, network and explicit TBA sizes.

Families (design note, section 7), k = 1..6 (theta: 1..4):

* E_k = F[1,2] p1 & ... & F[1,2] pk
* A_k = G[1,2] p1 & ... & G[1,2] pk
* U_k = ((p1 U[1,2] p2) U[1,2] p3) ... U[1,2] p(k+1)
* R_k = the same with R
* theta_k = !((G F p1 & ... & G F pk) -> G (q -> F[100,1000] r))

For each formula: the time to build the component network, its components and clocks,
and, where the explicit TBA fits in the budget (``--max-edges``), the time to build it and
its clocks, locations and edges (``-`` when it does not fit). Medians over R repeats.

Run: ``python bench/translate.py [--repeats R] [--max-edges N]``; writes
``bench/results/translate.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from grammar import parse
from planner.automata import Budget, to_tba, translate
from planner.errors import BudgetExceededError


def families() -> list[tuple[str, int, str]]:
    """(family, k, formula) for every benchmark formula."""
    out = []
    for k in range(1, 7):
        out.append(("E", k, " & ".join(f"F[1,2] p{i}" for i in range(1, k + 1))))
    for k in range(1, 7):
        out.append(("A", k, " & ".join(f"G[1,2] p{i}" for i in range(1, k + 1))))
    for name, op in (("U", "U"), ("R", "R")):
        for k in range(1, 7):
            f = "p1"
            for i in range(2, k + 2):
                f = f"({f}) {op}[1,2] p{i}" if i > 2 else f"{f} {op}[1,2] p{i}"
            out.append((name, k, f))
    for k in range(1, 5):
        gf = " & ".join(f"G F p{i}" for i in range(1, k + 1))
        out.append(("theta", k, f"!(({gf}) -> G (q -> F[100,1000] r))"))
    return out


def measure(formula: str, repeats: int, max_edges: int) -> dict[str, Any]:
    f = parse(formula)
    times = []
    net = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        net = translate(f, dense=True)
        times.append(time.perf_counter() - t0)
    assert net is not None
    row: dict[str, Any] = {
        "network_ms": 1e3 * statistics.median(times),
        "components": net.num_components,
        "network_clocks": sum(c.nslots for c in net.components),
        "acceptance_sets": net.num_acceptance_sets,
    }
    budget = Budget(max_edges=max_edges, max_locations=max_edges)
    try:
        tba_times = []
        tba = None
        for _ in range(repeats):
            t0 = time.perf_counter()
            tba = to_tba(translate(f, dense=True), budget=budget)
            tba_times.append(time.perf_counter() - t0)
        assert tba is not None
        row.update(tba_ms=1e3 * statistics.median(tba_times), clocks=tba.num_clocks,
                   locations=tba.num_locations, edges=tba.num_edges)
    except BudgetExceededError as exc:
        row.update(tba_ms=None, clocks=None, locations=None, edges=None,
                   over_budget=exc.budget)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max-edges", type=int, default=200_000)
    args = ap.parse_args()
    rows = []
    print(f"{'family':>6} {'k':>2} {'comps':>5} {'net ms':>8} {'clocks':>6} {'locations':>9} "
          f"{'edges':>8} {'tba ms':>9}")
    for family, k, formula in families():
        row = {"family": family, "k": k, "formula": formula,
               **measure(formula, args.repeats, args.max_edges)}
        rows.append(row)

        def show(key: str, fmt: str, row: dict[str, Any] = row) -> str:
            v = row.get(key)
            return "-" if v is None else format(v, fmt)

        print(f"{family:>6} {k:>2} {row['components']:>5} {row['network_ms']:>8.2f} "
              f"{show('clocks', 'd'):>6} {show('locations', 'd'):>9} {show('edges', 'd'):>8} "
              f"{show('tba_ms', '.1f'):>9}")
    path = Path(__file__).resolve().parent / "results" / "translate.json"
    path.write_text(json.dumps({"benchmark": "translate", **environment(),
                                "max_edges": args.max_edges, "rows": rows}, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
