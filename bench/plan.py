"""Planner benchmark: two workload families, each beside an in-process baseline.

* W1, untimed recurrence on an N x N grid (4-connected, unit moves, start at
  (0,0), a at (N-1,0), b at (N-1,N-1), c at (0,N-1), obstacle o on column N//2
  for rows 1..N-2): ``G F a & G F b & G F c & G !o``, objective prefix + 10 x
  cycle. Expected costs with the free split (the default): prefix 0, cycle 4(N-1) (the
  perimeter passes the start); with ``split="accepting"`` (the baseline's objective, timed
  beside it): prefix 3(N-1), cycle 4(N-1).
* W2, nested deadlines on the same grid without the obstacle:
  ``F[0,T] (a & F[0,T] (b & F[0,T] c))`` with T = 4N (feasible) and T = N/2
  (infeasible).
* W3, timed recurrence with non-round durations: ``G !o & G F[0,T] a & G F[0,T] c``
  on the W1 grid (a, c and the obstacle as there), T = 25 (N-1) s, every move's
  duration drawn uniformly from [4.5, 5.5] s with 0, 1 and 2 decimals (fixed
  seed; one duration per direction of each edge). Completion is immediate (the
  task is all invariants): the figure is the search for the shortest cycle.
* W4, the response pattern ``G (q -> F[0,T] r) & G F q & G !o`` on the W1 grid (q
  where a is, r where c is), T = 4N, unit moves, objective prefix + cycle.

* W5, a 3-D warehouse of 60 x 60 x 10 unit cells (36,000 regions, a wall across the middle
  on every level with gaps at both ends): the nested deadlines
  ``G !o & F[0,T] (a & F[0,T] (b & F[0,T] c))`` with T = 130 (feasible) and 32
  (infeasible), and the recurrence ``G F a & G F c & G !o`` (prefix + 10 x cycle).

Every row times the build of the workspace and its WTS and the plan, in process (medians;
``total_s`` is build + plan), and records ``bytes_per_region``: the tracemalloc peak of one
more build and plan, over the number of regions.

The baseline is the algorithm of P_MAS_TG, a Python LTL planner: build the whole
product explicitly as a networkx graph, then run one Dijkstra per accepting
product state (prefix from the start, cycle back to the state). It uses the same
automaton as the planner, so the ratio measures the search alone.

Run: ``python bench/plan.py [--quick] [--repeats R] [--budget S]``. Prints tables and
writes ``bench/results/plan.json`` (with the load average at the start and the end).
Figures are medians over R runs. The baseline runs up to W1 N=120 and W2 N=80 (beyond, it
would only hit the budget).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import random
import statistics
import sys
import time
import tracemalloc
from fractions import Fraction
from pathlib import Path
from typing import Any

import networkx as nx

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from grammar import parse
from grammar.ast import format_number
from planner.automata.network import translate
from planner.errors import BudgetExceededError
from planner.search.planning import PlanOptions, plan
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts

W1 = "G F a & G F b & G F c & G !o"


def grid(n: int, obstacle: bool) -> WTS:
    """The benchmark grid: row-major ids, unit cells, unit moves."""

    def rid(x: int, y: int) -> int:
        return 1 + x + n * y

    labels: dict[int, set[str]] = {rid(n - 1, 0): {"a"}, rid(n - 1, n - 1): {"b"},
                                   rid(0, n - 1): {"c"}}
    if obstacle:
        for y in range(1, n - 1):
            labels.setdefault(rid(n // 2, y), set()).add("o")
    ws = Workspace(cells=(n, n), l_hat=Fraction(0), l0=Fraction(1, 2), numbering="row-major",
                   labels={k: frozenset(v) for k, v in labels.items()}, max_regions=10**6)
    return build_wts(ws, 1)


def grid_durations(n: int, decimals: int, seed: int = 7) -> WTS:
    """The W1 grid (with its obstacle) with per-edge durations in [4.5, 5.5] s."""
    base = grid(n, True)
    rng = random.Random(seed * 1000 + n)
    step = Fraction(1, 10**decimals)
    lo, hi = Fraction(9, 2), Fraction(11, 2)
    durations: dict[tuple[int, int], Fraction] = {}
    for a, b, _d in base.edges():
        x = Fraction(rng.uniform(float(lo), float(hi))).limit_denominator(10**6)
        durations[(a, b)] = min(max(round(x / step) * step, lo), hi)
    return build_wts(base.workspace, durations=durations)


def baseline(wts: WTS, formula: str, alpha: int) -> tuple[Fraction, Fraction, int] | None:
    """P_MAS_TG's algorithm on the same automaton: explicit product, Dijkstra per accepting state.

    Acceptance is state-based after degeneralising with the set of acceptance
    sets seen (as the planner does), so the answers are comparable.
    """
    net = translate(parse(formula))
    full = (1 << net.num_acceptance_sets) - 1
    g: nx.DiGraph[Any] = nx.DiGraph()
    [q0] = net.initial()
    start = ("start",)
    todo = []
    for r0 in wts.initial:
        for q, sets in net.step(q0, wts.labels(r0), Fraction(0)):
            level = 0
            for k in sets:
                level |= 1 << k
            node = (r0, q, level)
            g.add_edge(start, node, weight=0)
            todo.append(node)
    seen = set(todo)
    while todo:
        node = todo.pop()
        region, q, level = node
        base = 0 if level == full else level
        for target, d in wts.successors(region):
            for q2, sets in net.step(q, wts.labels(target), d):
                lv = base
                for k in sets:
                    lv |= 1 << k
                nxt = (target, q2, lv)
                g.add_edge(node, nxt, weight=float(d))
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
    accepting = [v for v in g.nodes if v != start and v[2] == full]
    prefix_len = nx.single_source_dijkstra_path_length(g, start)
    best: tuple[float, float, float] | None = None
    for a in accepting:
        if a not in prefix_len:
            continue
        dist = nx.single_source_dijkstra_path_length(g, a)
        cycle = min((dist[u] + g.edges[u, a]["weight"] for u in g.predecessors(a)
                     if u in dist and u != start), default=None)
        if cycle is None:
            continue
        total = prefix_len[a] + alpha * cycle
        if best is None or total < best[0]:
            best = (total, prefix_len[a], cycle)
    if best is None:
        return None
    return Fraction(best[1]), Fraction(best[2]), g.number_of_nodes()


def _baseline_job(args: tuple[int, bool, str, int]) -> tuple[float, Any]:
    n, obstacle, formula, alpha = args
    wts = grid(n, obstacle)
    t0 = time.perf_counter()
    out = baseline(wts, formula, alpha)
    return time.perf_counter() - t0, out


def baseline_within(n: int, obstacle: bool, formula: str, alpha: int,
                    limit: float) -> tuple[float | None, Any]:
    """The baseline in a child process, given up after ``limit`` seconds (time None)."""
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        res = pool.apply_async(_baseline_job, ((n, obstacle, formula, alpha),))
        try:
            return res.get(timeout=limit)
        except multiprocessing.TimeoutError:
            pool.terminate()
            return None, None


def timed(fn: Any, repeats: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def built_and_planned(make: Any, formula: Any, options: PlanOptions,
                      repeats: int) -> tuple[dict[str, Any], Any]:
    """Median seconds of building the WTS (``make()``: workspace and WTS) and of planning on
    it, in process; then one more run under tracemalloc for the peak memory (bytes) per
    region of the build and the plan together (the row's ``bytes_per_region``)."""
    builds, plans, result = [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        wts = make()
        t1 = time.perf_counter()
        result = plan(wts, formula, options)
        t2 = time.perf_counter()
        builds.append(t1 - t0)
        plans.append(t2 - t1)
    gc.collect()
    tracemalloc.start()
    try:
        wts = make()
        plan(wts, formula, options)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    regions = wts.num_regions
    totals = [b + p for b, p in zip(builds, plans, strict=True)]
    return {"build_s": statistics.median(builds), "plan_s": statistics.median(plans),
            "total_s": statistics.median(totals), "regions": regions,
            "bytes_per_region": peak / regions}, result


def run_w1(
    sizes: list[int], repeats: int, budget: float, with_baseline: bool, baseline_max: int = 120,
) -> list[dict[str, Any]]:
    rows = []
    print("W1: G F a & G F b & G F c & G !o, alpha = 10 (free split; the baseline's objective "
          "is the accepting split, timed too in the JSON)")
    print(f"{'N':>4} {'prefix':>7} {'cycle':>6} {'states':>8} {'build+plan s':>12} "
          f"{'B/region':>9} {'baseline s':>11} {'ratio':>7}")
    for n in sizes:
        options = PlanOptions(alpha=Fraction(10), max_seconds=budget)
        try:
            times, result = built_and_planned(lambda n=n: grid(n, True), parse(W1), options,
                                              repeats)
            sec = times["total_s"]
        except BudgetExceededError as exc:
            rows.append({"N": n, "status": f"over budget ({exc.budget})"})
            print(f"{n:>4} over budget: {exc}")
            continue
        o = result.objective
        # the free split (default): the perimeter passes the start, no prefix
        assert (o.prefix_cost, o.cycle_cost) == (0, 4 * (n - 1)), o
        acc_times, acc = built_and_planned(
            lambda n=n: grid(n, True), parse(W1),
            PlanOptions(alpha=Fraction(10), max_seconds=budget, split="accepting"), repeats)
        ao = acc.objective
        assert (ao.prefix_cost, ao.cycle_cost) == (3 * (n - 1), 4 * (n - 1)), ao
        row: dict[str, Any] = {
            "N": n, "prefix": float(o.prefix_cost), "cycle": float(o.cycle_cost),
            "product_states": result.statistics.product_states, **times,
            "accepting_split": {"prefix": float(ao.prefix_cost), "cycle": float(ao.cycle_cost),
                                "product_states": acc.statistics.product_states,
                                "total_s": acc_times["total_s"]},
        }
        base_txt, ratio_txt = "-", "-"
        if with_baseline and n <= baseline_max:
            bsec, bres = baseline_within(n, True, W1, 10, budget)
            if bsec is None:
                row["baseline_s"], base_txt = None, f"> {budget:g}"
            else:
                # the baseline's objective is the accepting split's
                assert bres is not None and (bres[0], bres[1]) == (ao.prefix_cost, ao.cycle_cost)
                row["baseline_s"], row["ratio"] = bsec, bsec / sec
                row["ratio_accepting_split"] = bsec / acc_times["total_s"]
                base_txt, ratio_txt = f"{bsec:.3f}", f"{bsec / sec:.1f}x"
        rows.append(row)
        print(f"{n:>4} {row['prefix']:>7.0f} {row['cycle']:>6.0f} {row['product_states']:>8} "
              f"{sec:>12.3f} {row['bytes_per_region']:>9.0f} {base_txt:>11} {ratio_txt:>7}")
    return rows


def run_w2(
    sizes: list[int], repeats: int, budget: float, with_baseline: bool, baseline_max: int = 80,
) -> list[dict[str, Any]]:
    rows = []
    print("W2: F[0,T] (a & F[0,T] (b & F[0,T] c)), T = 4N (feasible) and N/2 (infeasible)")
    print(f"{'N':>4} {'T':>5} {'status':>10} {'value':>6} {'states':>8} {'build+plan s':>12} "
          f"{'B/region':>9} {'baseline s':>11} {'ratio':>7}")
    for n in sizes:
        for t in (Fraction(4 * n), Fraction(n, 2)):
            x = format_number(t)
            f = f"F[0,{x}] (a & F[0,{x}] (b & F[0,{x}] c))"
            options = PlanOptions(max_seconds=budget)
            try:
                times, result = built_and_planned(lambda n=n: grid(n, False), parse(f), options,
                                                  repeats)
                sec = times["total_s"]
            except BudgetExceededError as exc:
                rows.append({"N": n, "T": float(t), "status": f"over budget ({exc.budget})"})
                print(f"{n:>4} {float(t):>5g} over budget: {exc}")
                continue
            value = None if result.objective is None else float(result.objective.value)
            row: dict[str, Any] = {
                "N": n, "T": float(t), "status": result.status, "value": value,
                "product_states": result.statistics.product_states, **times,
            }
            base_txt, ratio_txt = "-", "-"
            if with_baseline and n <= baseline_max:
                bsec, _ = baseline_within(n, False, f, 1, budget)
                if bsec is None:
                    row["baseline_s"], base_txt = None, f"> {budget:g}"
                else:
                    row["baseline_s"], row["ratio"] = bsec, bsec / sec
                    base_txt, ratio_txt = f"{bsec:.3f}", f"{bsec / sec:.1f}x"
            rows.append(row)
            print(f"{n:>4} {float(t):>5g} {result.status:>10} "
                  f"{'-' if value is None else f'{value:g}':>6} {row['product_states']:>8} "
                  f"{sec:>12.3f} {row['bytes_per_region']:>9.0f} {base_txt:>11} {ratio_txt:>7}")
    return rows


def _row(result: Any, sec: float) -> dict[str, Any]:
    st = result.statistics
    return {"status": result.status,
            "value": None if result.objective is None else float(result.objective.value),
            "period": None if result.objective is None else float(result.objective.cycle_cost),
            "product_states": st.product_states, "product_edges": st.product_edges,
            "plan_s": sec}


def run_w3(sizes: list[int], repeats: int, budget: float) -> list[dict[str, Any]]:
    rows = []
    print("W3: G !o & G F[0,T] a & G F[0,T] c, T = 25 (N-1), durations in [4.5, 5.5] s")
    print(f"{'N':>4} {'dec':>4} {'status':>10} {'period':>8} {'states':>8} {'plan s':>8} "
          f"{'vs 0 dec':>9}")
    for n in sizes:
        t = format_number(Fraction(25 * (n - 1)))
        f = parse(f"G !o & G F[0,{t}] a & G F[0,{t}] c")
        whole: float | None = None
        for decimals in (0, 1, 2):
            options = PlanOptions(max_seconds=budget)
            try:
                times, result = built_and_planned(
                    lambda n=n, decimals=decimals: grid_durations(n, decimals), f, options,
                    repeats)
                sec = times["plan_s"]  # the ratio compares the searches
            except BudgetExceededError as exc:
                rows.append({"N": n, "decimals": decimals, "status": f"over budget ({exc.budget})"})
                print(f"{n:>4} {decimals:>4} over budget: {exc}")
                continue
            row = {"N": n, "decimals": decimals, "T": float(Fraction(t)), **_row(result, sec),
                   **times}
            if decimals == 0:
                whole = sec
            elif whole:
                row["ratio_to_whole"] = sec / whole
            rows.append(row)
            ratio = f"{sec / whole:.2f}x" if whole and decimals else "-"
            period = "-" if row["period"] is None else f"{row['period']:g}"
            print(f"{n:>4} {decimals:>4} {result.status:>10} {period:>8} "
                  f"{row['product_states']:>8} {sec:>8.3f} {ratio:>9}")
    return rows


def w4_grid(n: int) -> WTS:
    """The W1 grid with q where a is, r where c is, and no b."""
    base = grid(n, True)
    labels = {r: set(base.labels(r)) for r in base.regions if base.labels(r)}
    a_reg, c_reg = n, 1 + n * (n - 1)  # where W1 puts a and c
    labels[a_reg] = (labels[a_reg] - {"a"}) | {"q"}
    labels[c_reg] = (labels[c_reg] - {"c"}) | {"r"}
    labels[n * n] = labels[n * n] - {"b"}
    ws = Workspace(cells=(n, n), l_hat=Fraction(0), l0=Fraction(1, 2), numbering="row-major",
                   labels={k: frozenset(v) for k, v in labels.items() if v}, max_regions=10**6)
    return build_wts(ws, 1)


def warehouse(nx_: int, ny: int, nz: int) -> WTS:
    """W5's 3-D grid (unit cells, unit moves, row-major ids): a wall o across x = nx/2 on
    every level but for a gap at y = 0 and y = ny-1; a at (nx-1, 0, 0), b at (nx-1, ny-1,
    nz-1), c at (0, ny-1, nz/2), the start at (0, 0, 0)."""

    def rid(x: int, y: int, z: int) -> int:
        return 1 + x + nx_ * (y + ny * z)

    labels: dict[int, frozenset[str]] = {
        rid(nx_ - 1, 0, 0): frozenset({"a"}), rid(nx_ - 1, ny - 1, nz - 1): frozenset({"b"}),
        rid(0, ny - 1, nz // 2): frozenset({"c"})}
    for z in range(nz):
        for y in range(1, ny - 1):
            labels[rid(nx_ // 2, y, z)] = frozenset({"o"})
    ws = Workspace(cells=(nx_, ny, nz), l_hat=Fraction(0), l0=Fraction(1, 2),
                   numbering="row-major", labels=labels, max_regions=10**6)
    return build_wts(ws, 1)


W5_SIZE = (60, 60, 10)


def run_w5(repeats: int, budget: float) -> list[dict[str, Any]]:
    rows = []
    nx_, ny, nz = W5_SIZE
    span = nx_ + ny + nz
    print(f"W5: 3-D {nx_}x{ny}x{nz}: G !o & F[0,T] (a & F[0,T] (b & F[0,T] c)), T = {span} "
          f"(feasible) and T = {span // 4} (infeasible), and G F a & G F c & G !o (alpha 10)")
    print(f"{'task':>10} {'status':>10} {'value':>7} {'states':>8} {'build+plan s':>12} "
          f"{'B/region':>9}")
    tasks = [(f"T={span}", f"G !o & F[0,{span}] (a & F[0,{span}] (b & F[0,{span}] c))",
              PlanOptions(max_seconds=budget)),
             (f"T={span // 4}", f"G !o & F[0,{span // 4}] (a & F[0,{span // 4}] (b & "
              f"F[0,{span // 4}] c))", PlanOptions(max_seconds=budget)),
             ("recurrence", "G F a & G F c & G !o",
              PlanOptions(alpha=Fraction(10), max_seconds=budget))]
    for name, text, options in tasks:
        try:
            times, result = built_and_planned(lambda: warehouse(nx_, ny, nz), parse(text),
                                              options, repeats)
        except BudgetExceededError as exc:
            rows.append({"task": name, "status": f"over budget ({exc.budget})"})
            print(f"{name:>10} over budget: {exc}")
            continue
        row = {"task": name, "formula": text, "cells": list(W5_SIZE),
               **_row(result, times["total_s"]), **times}
        rows.append(row)
        value = "-" if row["value"] is None else f"{row['value']:g}"
        print(f"{name:>10} {result.status:>10} {value:>7} {row['product_states']:>8} "
              f"{times['total_s']:>12.3f} {row['bytes_per_region']:>9.0f}")
    return rows


def run_w4(sizes: list[int], repeats: int, budget: float) -> list[dict[str, Any]]:
    rows = []
    print("W4: G (q -> F[0,T] r) & G F q & G !o, T = 4N, prefix + cycle")
    print(f"{'N':>4} {'status':>10} {'value':>7} {'states':>8} {'plan s':>8}")
    for n in sizes:
        t = format_number(Fraction(4 * n))
        f = parse(f"G (q -> F[0,{t}] r) & G F q & G !o")
        options = PlanOptions(max_seconds=budget)
        try:
            times, result = built_and_planned(lambda n=n: w4_grid(n), f, options, repeats)
            sec = times["total_s"]
        except BudgetExceededError as exc:
            rows.append({"N": n, "status": f"over budget ({exc.budget})"})
            print(f"{n:>4} over budget: {exc}")
            continue
        row = {"N": n, "T": 4 * n, **_row(result, sec), **times}
        rows.append(row)
        value = "-" if row["value"] is None else f"{row['value']:g}"
        print(f"{n:>4} {result.status:>10} {value:>7} {row['product_states']:>8} {sec:>8.3f}")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=float, default=60.0, help="seconds per plan")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--more-w1", type=int, nargs="*", default=[],
                    help="more W1 sizes, to find the largest N within the budget")
    ap.add_argument("--more-w2", type=int, nargs="*", default=[])
    ap.add_argument("--only", nargs="*", default=["W1", "W2", "W3", "W4", "W5"],
                    help="workloads to run (W1 W2 W3 W4 W5)")
    ap.add_argument("--output", default="plan.json", help="file name in bench/results/")
    args = ap.parse_args()
    w1 = [5, 10, 20] if args.quick else [5, 10, 20, 40, 80, 120, 200, *args.more_w1]
    w2 = [5, 10] if args.quick else [5, 10, 20, 40, 80, 160, 240, *args.more_w2]
    w3 = [4, 6] if args.quick else [4, 6, 8, 10]
    w4 = [5, 10] if args.quick else [5, 10, 20, 40]
    out: dict[str, Any] = {
        "benchmark": "plan", **environment(), "repeats": args.repeats,
        "load_average_at_start": list(os.getloadavg()),
    }
    if "W1" in args.only:
        out["W1"] = run_w1(w1, args.repeats, args.budget, not args.no_baseline)
    if "W2" in args.only:
        out["W2"] = run_w2(w2, args.repeats, args.budget, not args.no_baseline)
    if "W3" in args.only:
        out["W3"] = run_w3(w3, args.repeats, args.budget)
    if "W4" in args.only:
        out["W4"] = run_w4(w4, args.repeats, args.budget)
    if "W5" in args.only:
        out["W5"] = run_w5(args.repeats, args.budget)
    out["load_average_at_end"] = list(os.getloadavg())
    path = Path(__file__).resolve().parent / "results" / args.output
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
