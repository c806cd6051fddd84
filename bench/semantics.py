"""Exact MITL evaluation on lasso words: the fast evaluator against the reference scan.

Run: ``python bench/semantics.py`` (``--repeats N``, ``--reference-repeats N``).
Prints a table and writes ``bench/results/semantics.json``. Each figure is the
median wall time of ``LassoEvaluator(word).holds(formula)`` (evaluator built
afresh, as :func:`planner.logic.semantics.holds` does) over the repeats, for the
fast path and for ``reference=True`` (the original ``O(n²)`` Fraction scan) in
the same process; ``speedup`` is their ratio. Both must give the same truth
vector, which is checked. Words are unit-delay lassos (40 % prefix, 60 % loop)
with seeded sparse random letters, a grid-like recurrence plan (the planner's
40×40 benchmark: a 117-step prefix and a 156-step cycle) and a 600-position
word for the paper's formula. The last rows time the finite-word evaluator on
the first 1000 positions of a word.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from grammar import parse
from grammar.ast import Formula
from planner.logic.semantics import FiniteEvaluator, LassoEvaluator
from planner.logic.words import FiniteWord, LassoWord

SIZES = (100, 300, 1000)

CASES = (
    ("untimed U", "!o U (p & q & r)"),
    ("G F (untimed)", "G F (p & q)"),
    ("F[a,inf)", "F[200,inf) (p & q & r)"),
    ("F[0,b]", "G F[0,40] (p & q)"),
    ("G[a,b], large b", "G[10,500] !(o & p & q)"),
    ("nested", "G (p -> F[0,20] (q U[5,30] r)) & G F[0,100] (r & X[1,2] q) & (!o R[0,60] !r)"),
)
GRID = "G F a & G F b & G F c & G !o"
PAPER = "G !obs & F[0,50] (green & F[0,20] blue)"


def random_word(n: int, seed: int) -> LassoWord:
    """A unit-delay lasso of ``n`` positions with rare propositions p, q, r, o."""
    rng = random.Random(seed)
    density = {"p": 0.3, "q": 0.3, "r": 0.2, "o": 0.01}
    entries = [({x for x, d in density.items() if rng.random() < d}, 1) for _ in range(n)]
    cut = 2 * n // 5
    return LassoWord.from_delays(entries[:cut], entries[cut:])


def grid_word(prefix: int = 117, cycle: int = 156) -> LassoWord:
    """Like the planner's recurrence plan on a 40×40 grid: a, b, c around a unit-delay cycle."""
    labels = {prefix: {"a"}, prefix + cycle // 4: {"b"}, prefix + cycle // 2: {"c"},
              prefix + 3 * cycle // 4: {"b"}}
    entries = [(labels.get(k, set()), 1) for k in range(prefix + cycle)]
    return LassoWord.from_delays(entries[:prefix], entries[prefix:])


def paper_word(n: int = 600) -> LassoWord:
    """``n`` unit-delay positions, green every 37 and blue every 53, no obstacle."""
    def letter(k: int) -> set[str]:
        return ({"green"} if k % 37 == 36 else set()) | ({"blue"} if k % 53 == 52 else set())

    entries = [(letter(k), 1) for k in range(n)]
    return LassoWord.from_delays(entries[: n // 3], entries[n // 3 :])


def median_ms(run: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, value = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e3, value


def lasso_row(
    case: str, text: str, f: Formula, w: LassoWord, repeats: int, ref_repeats: int
) -> dict[str, Any]:
    fast_ms, fast = median_ms(lambda: LassoEvaluator(w).vector(f), repeats)
    ref_ms, ref = median_ms(lambda: LassoEvaluator(w, reference=True).vector(f), ref_repeats)
    if fast != ref:
        raise AssertionError(f"fast and reference evaluators disagree on {text}")
    assert isinstance(fast, tuple)
    return {"case": case, "formula": text, "positions": len(w), "loop": w.loop_length,
            "fast_ms": fast_ms, "reference_ms": ref_ms, "speedup": ref_ms / fast_ms,
            "holds": bool(fast[0]), "repeats": repeats, "reference_repeats": ref_repeats}


def finite_row(text: str, f: Formula, w: FiniteWord, repeats: int, ref_repeats: int
               ) -> dict[str, Any]:
    fast_ms, fast = median_ms(lambda: FiniteEvaluator(w).vector(f), repeats)
    ref_ms, ref = median_ms(lambda: FiniteEvaluator(w, reference=True).vector(f), ref_repeats)
    if fast != ref:
        raise AssertionError(f"fast and reference finite evaluators disagree on {text}")
    assert isinstance(fast, tuple)
    return {"case": "finite: " + text, "formula": text, "positions": len(w), "loop": 0,
            "fast_ms": fast_ms, "reference_ms": ref_ms, "speedup": ref_ms / fast_ms,
            "holds": fast[0], "repeats": repeats, "reference_repeats": ref_repeats}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9, help="repeats of the fast evaluator")
    ap.add_argument("--reference-repeats", type=int, default=3,
                    help="repeats of the reference (1 at 1000 positions and more)")
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []
    header = (f"{'case':<22} {'n':>5} {'loop':>5} {'fast ms':>9} {'ref ms':>10} "
              f"{'speedup':>8}  holds")
    print(header)
    print("-" * len(header))

    def show(row: dict[str, Any]) -> None:
        rows.append(row)
        print(f"{row['case'][:22]:<22} {row['positions']:>5} {row['loop']:>5} "
              f"{row['fast_ms']:>9.2f} {row['reference_ms']:>10.1f} {row['speedup']:>7.0f}x"
              f"  {row['holds']}")

    for case, text in CASES:
        f = parse(text)
        for n in SIZES:
            ref_repeats = 1 if n >= 1000 else args.reference_repeats
            show(lasso_row(case, text, f, random_word(n, seed=n), args.repeats, ref_repeats))
    show(lasso_row("grid recurrence", GRID, parse(GRID), grid_word(), args.repeats,
                   args.reference_repeats))
    show(lasso_row("paper formula", PAPER, parse(PAPER), paper_word(), args.repeats,
                   args.reference_repeats))
    prefix = random_word(1500, seed=7).prefix(1000)
    for text in ("G F[0,40] (p & q)", "G[10,500] !(o & p & q)", CASES[-1][1]):
        show(finite_row(text, parse(text), prefix, args.repeats, 1))
    out = Path(__file__).resolve().parent / "results" / "semantics.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(
        json.dumps(
            {"benchmark": "semantics", **environment(), "rows": rows},
            indent=2,
        )
        + "\n"
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
