"""Diagnosis benchmark: what explaining an infeasible plan costs (planner.search.diagnosis).

Cases:

* the issue's ``G !obs & F[0,20] green`` and ``F G blue`` on the paper's workspace;
* nested deadlines on the paper's workspace, ``G !obs & F[0,T] (green & F[0,5] blue)``
  for T = 30 and 10 (two deadlines: factor, increase and per-deadline searches);
* W2 of ``bench/plan.py`` made infeasible on an N x N grid (unit moves):
  ``F[0,T] (a & F[0,T] (b & F[0,T] c))`` with T = N/2, for N = 5, 10, 20.

For each: the plan calls, the seconds of the failed plan and of the diagnosis, the
cause and the relaxations found (medians over R repeats of the seconds).

Run: ``python bench/diagnose.py [--repeats R] [--calls C] [--budget S]``; writes
``bench/results/diagnose.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from grammar import parse
from grammar.ast import format_number
from grammar.printers import to_ascii
from planner.search.diagnosis import diagnose
from planner.search.planning import PlanOptions, plan
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts


def paper() -> WTS:
    ws = Workspace(cells=(4, 4), l_hat=Fraction(3, 2), l0=Fraction(1, 2),
                   labels={5: frozenset({"blue"}), 14: frozenset({"green"}),
                           6: frozenset({"obs"}), 10: frozenset({"obs"})})
    return build_wts(ws, 5)


def grid(n: int) -> WTS:
    """The W2 grid of bench/plan.py: a at (N-1,0), b at (N-1,N-1), c at (0,N-1)."""
    ws = Workspace(cells=(n, n), l_hat=Fraction(1), l0=Fraction(1, 10), numbering="row-major",
                   labels={n: frozenset({"a"}), n * n: frozenset({"b"}),
                           n * (n - 1) + 1: frozenset({"c"})},
                   max_regions=n * n)
    return build_wts(ws, 1)


def cases() -> list[tuple[str, WTS, str]]:
    out = [("paper", paper(), "G !obs & F[0,20] green"), ("paper", paper(), "F G blue")]
    out += [("paper", paper(), f"G !obs & F[0,{t}] (green & F[0,5] blue)") for t in (30, 10)]
    for n in (5, 10, 20):
        t = n // 2
        out.append((f"grid {n}x{n}", grid(n), f"F[0,{t}] (a & F[0,{t}] (b & F[0,{t}] c))"))
    return out


def run(repeats: int, calls: int, budget: float) -> list[dict[str, Any]]:
    rows = []
    print(f"{'workspace':<11} {'formula':<46} {'cause':<9} {'calls':>5} {'plan s':>7} "
          f"{'diag s':>7}  relaxations")
    for name, wts, text in cases():
        f = parse(text)
        options = PlanOptions(max_seconds=budget)
        plan_s, diag_s = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = plan(wts, f, options)
            plan_s.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            d = diagnose(wts, f, result, options, max_calls=calls, max_seconds=budget)
            diag_s.append(time.perf_counter() - t0)
        rel = [{"kind": r.kind, "value": format_number(r.value), "formula": to_ascii(r.formula)}
               for r in d.relaxations]
        row = {"workspace": name, "formula": text, "cause": d.cause, "plan_calls": d.plan_calls,
               "complete": d.complete, "plan_seconds": statistics.median(plan_s),
               "diagnosis_seconds": statistics.median(diag_s), "relaxations": rel,
               "waiting": d.waiting is not None}
        rows.append(row)
        summary = ", ".join(f"{r['kind']} {r['value']}" for r in rel) or (
            "stay loops" if d.waiting is not None else "-")
        print(f"{name:<11} {text:<46} {d.cause:<9} {d.plan_calls:>5} "
              f"{row['plan_seconds']:>7.3f} {row['diagnosis_seconds']:>7.3f}  {summary}"
              + ("" if d.complete else "  (cut short)"))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--calls", type=int, default=40, help="plan calls per diagnosis")
    ap.add_argument("--budget", type=float, default=60.0, help="seconds per diagnosis")
    args = ap.parse_args()
    out = {"benchmark": "diagnose", **environment(),
           "repeats": args.repeats, "max_calls": args.calls, "max_seconds": args.budget,
           "cases": run(args.repeats, args.calls, args.budget)}
    path = Path(__file__).resolve().parent / "results" / "diagnose.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
