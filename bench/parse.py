"""Parse time for formulas of 10, 100, 1,000 and 10,000 operators, in µs per operator.

Run: ``python bench/parse.py`` (``--repeats N``). Prints a table and writes
``bench/results/parse.json``. Figures are medians over repeated parses of the
same text; formulas are random but fixed (seeded), balanced so that their
nesting stays shallow, and the length limit is raised explicitly.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from fractions import Fraction
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from grammar import ast, parse
from grammar.printers import to_ascii

SIZES = (10, 100, 1_000, 10_000)


def random_formula(rng: random.Random, n: int) -> ast.Formula:
    """A formula with exactly ``n`` operators, about half of them temporal."""
    if n == 0:
        return ast.Prop(rng.choice(["p", "q", "obs", "green", "blue"]))
    lo = Fraction(rng.randint(0, 20))
    interval = ast.Interval(lo, lo + rng.randint(1, 30), True, rng.random() < 0.5)
    if n == 1 or rng.random() < 0.2:
        unary = rng.choice([ast.Not, ast.Next, ast.Eventually, ast.Always])
        arg = random_formula(rng, n - 1)
        return ast.Not(arg) if unary is ast.Not else unary(interval, arg)
    left_n = (n - 1) // 2
    left, right = random_formula(rng, left_n), random_formula(rng, n - 1 - left_n)
    kind = rng.choice(["and", "or", "implies", "until", "release"])
    if kind == "and":
        return ast.And(left, right)
    if kind == "or":
        return ast.Or(left, right)
    if kind == "implies":
        return ast.Implies(left, right)
    return (ast.Until if kind == "until" else ast.Release)(interval, left, right)


def measure(text: str, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        parse(text, max_length=len(text), max_depth=10_000)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    rng = random.Random(2017)
    parse("p")  # load the grammar once, outside the timings
    rows = []
    print(f"{'operators':>10} {'chars':>8} {'median ms':>10} {'µs/op':>8} {'min ms':>8}")
    for n in SIZES:
        text = to_ascii(random_formula(rng, n))
        times = measure(text, args.repeats if n < 10_000 else max(5, args.repeats // 3))
        med = statistics.median(times)
        row = {
            "operators": n,
            "characters": len(text),
            "repeats": len(times),
            "median_ms": med * 1e3,
            "min_ms": min(times) * 1e3,
            "us_per_operator": med * 1e6 / n,
        }
        rows.append(row)
        print(
            f"{n:>10} {len(text):>8} {row['median_ms']:>10.2f} "
            f"{row['us_per_operator']:>8.1f} {row['min_ms']:>8.2f}"
        )
    out = Path(__file__).resolve().parent / "results" / "parse.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(
        json.dumps(
            {"benchmark": "parse", **environment(), "rows": rows}, indent=2
        )
        + "\n"
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
