"""The fast evaluators against the original scans they replaced, and their speed.

``LassoEvaluator(word, reference=True)`` and ``FiniteEvaluator(word,
reference=True)`` run the original forward scans (exact Fractions); the
default path scales times to integers and answers each until with pointers,
binary searches and prefix counts. Every subformula's vector must agree (the
memo of both evaluators is compared entry by entry), on random formulas and
words chosen to stress the fast path: constants far larger than the period
(windows spanning many loop copies), long prefixes and loops, times and
bounds with unrelated denominators, empty integer windows, one-position loops.
"""

from __future__ import annotations

import random
from fractions import Fraction

import pytest

from grammar import parse
from grammar.ast import (
    Always,
    Eventually,
    Formula,
    Interval,
    Next,
    Not,
    Prop,
    Release,
    Until,
    WeakNext,
    children,
)
from planner.logic.semantics import FiniteEvaluator, LassoEvaluator, holds, truth_vector
from planner.logic.words import FiniteWord, LassoWord
from tests.planner.formulas import random_formula, random_lasso, random_letter
from tests.planner.test_semantics import _naive

PROPS = ("p", "q", "r")
STEPS = (Fraction(1), Fraction(1, 2), Fraction(1, 3), Fraction(2, 7))
DELAYS = (
    (1,),
    (1, 2, 3),
    (1, 2, Fraction(1, 2)),
    (Fraction(1, 3), Fraction(5, 2), 1),
    (Fraction(3, 7), Fraction(2, 5), 4),
)


TEMPORAL = (Until, Release, Eventually, Always)


def _rich_formula(
    rng: random.Random, depth: int, max_const: int, step: Fraction, temporal: int = 2
) -> Formula:
    """A random formula with at least ``temporal`` until-like operators."""
    while True:
        f = random_formula(rng, depth, PROPS, max_const, step=step)
        if sum(isinstance(g, TEMPORAL) for g in _subformulas(f)) >= temporal:
            return f


def _subformulas(f: Formula) -> list[Formula]:
    out, stack = [], [f]
    while stack:
        g = stack.pop()
        out.append(g)
        stack.extend(children(g))
    return out


def _sparse_lasso(
    rng: random.Random, max_prefix: int, max_loop: int, delays: tuple[int | Fraction, ...]
) -> LassoWord:
    """A random lasso whose propositions are rare (density 1/2 to 1/20), for long words."""
    density = rng.choice([0.5, 0.2, 0.05])

    def entry() -> tuple[frozenset[str], int | Fraction]:
        return frozenset(x for x in PROPS if rng.random() < density), rng.choice(delays)

    prefix = [entry() for _ in range(rng.randint(0, max_prefix))]
    loop = [entry() for _ in range(rng.randint(1, max_loop))]
    return LassoWord.from_delays(prefix, loop)


def _same_lasso(f: Formula, w: LassoWord) -> None:
    fast, ref = LassoEvaluator(w), LassoEvaluator(w, reference=True)
    assert fast.vector(f) == ref.vector(f), (f, w)
    assert fast._memo == ref._memo, (f, w)  # every subformula, not just the root


def _same_finite(f: Formula, w: FiniteWord) -> None:
    fast, ref = FiniteEvaluator(w), FiniteEvaluator(w, reference=True)
    assert fast.vector(f) == ref.vector(f), (f, w)
    assert fast._memo == ref._memo, (f, w)  # including the values beyond the end
    assert fast.verdict(f) is ref.verdict(f)


# ====================================================================== lasso words


@pytest.mark.parametrize("seed", range(4))
def test_fast_equals_reference_on_small_lassos(seed: int) -> None:
    rng = random.Random(1000 + seed)
    for n in range(400):
        step = STEPS[n % len(STEPS)]
        f = _rich_formula(rng, 3, rng.choice([3, 8, 20, 50]), step, temporal=1 + n % 2)
        w = random_lasso(rng, PROPS, delays=DELAYS[n % len(DELAYS)])
        _same_lasso(f, w)


def test_large_constants_relative_to_the_period() -> None:
    """Constants up to 50 with delays 1–3: windows spanning many copies of short loops."""
    rng = random.Random(7)
    for _ in range(300):
        f = _rich_formula(rng, 3, 50, rng.choice(STEPS[:2]))
        w = random_lasso(rng, PROPS, max_prefix=3, max_loop=2, delays=(1, 2, 3))
        _same_lasso(f, w)


def test_long_prefixes_and_loops() -> None:
    rng = random.Random(8)
    for n in range(30):
        f = _rich_formula(rng, 4, 50, STEPS[n % len(STEPS)], temporal=3)
        w = _sparse_lasso(rng, 200, 200, DELAYS[n % len(DELAYS)])
        _same_lasso(f, w)


def test_against_brute_force_with_large_constants() -> None:
    """An oracle independent of both evaluators: scanning the unrolled word."""
    rng = random.Random(9)
    for _ in range(60):
        f = random_formula(rng, 3, PROPS, 50, step=Fraction(1, 2))
        w = random_lasso(rng, PROPS, max_prefix=3, max_loop=3, delays=(1, 2, Fraction(1, 2)))
        at = _naive(w, horizon=len(w) + 110 * w.loop_length + 10)
        assert truth_vector(f, w) == tuple(at(f, k) for k in range(len(w))), (f, w)


def _iv(lo: str, hi: str | None, lo_closed: bool = True, hi_closed: bool = True) -> Interval:
    return Interval(
        Fraction(lo), None if hi is None else Fraction(hi), lo_closed, hi is not None and hi_closed
    )


def test_bounds_between_grid_points_and_empty_integer_windows() -> None:
    # Unit delays: (0,1) and (2,3) contain no delay; [1/3, 5/7] neither; (1/2, 3/2) only 1.
    w = LassoWord.from_delays([({"p"}, 1)], [({"q"}, 1), ({"p", "q"}, 1)])
    p, q = Prop("p"), Prop("q")
    for interval in (_iv("0", "1", False, False), _iv("2", "3", False, False),
                     _iv("1/3", "5/7"), _iv("1/2", "3/2", False, False), _iv("5/2", None)):
        for f in (Eventually(interval, q), Always(interval, p), Until(interval, p, q),
                  Release(interval, p, q), Next(interval, q), WeakNext(interval, p)):
            _same_lasso(f, w)
    assert truth_vector(Eventually(_iv("0", "1", False, False), q), w) == (False,) * 3
    assert truth_vector(Always(_iv("2", "3", False, False), Not(q)), w) == (True,) * 3
    # p at 0 and 2 + 2k, q at 1 + 2k (the loop q·pq has period 2).
    assert truth_vector(Eventually(_iv("1/2", "3/2", False, False), p), w) == (
        False, True, False)


def test_huge_constants_and_one_position_loops() -> None:
    w = LassoWord.from_pairs([({"p"}, 0), (set(), "1/3")], [({"q"}, 1)], period="7/3")
    big = 10**12
    # q at 1 + 7k/3: a delay d from 0 to a q has 3d ≡ 3 (mod 7), and 3·10^12 ≡ 3.
    third = Fraction(1, 3)
    for lo, hi, hi_closed, expected in (
        (big, big + third, True, True), (big + third, big + 2 * third, True, False),
        (big + third, big + 7 * third, True, True), (big + third, big + 7 * third, False, False),
    ):
        f = Eventually(Interval(Fraction(lo), Fraction(hi), True, hi_closed), Prop("q"))
        assert holds(f, w) is expected
        assert LassoEvaluator(w, reference=True).holds(f) is expected
    assert holds(parse("G[1000000,inf) q"), w)
    assert not holds(parse("F[1000000,inf) p"), w)
    assert holds(parse("p U[5,inf) (G q)"), w) is False  # p fails at 1/3
    assert holds(parse("p U (G q)"), w) is False
    p_or_q, not_p = parse("p | q"), parse("!p")
    assert holds(Until(_iv("0", "1/3", True, False), p_or_q, not_p), w) is False
    assert holds(Until(_iv("0", "1/3"), p_or_q, not_p), w)
    rng = random.Random(10)
    for _ in range(200):
        h = _rich_formula(rng, 3, 10**6, Fraction(1, 3), temporal=1)
        w = random_lasso(rng, PROPS, max_prefix=2, max_loop=1, delays=(1, Fraction(2, 3)))
        _same_lasso(h, w)


def test_representation_of_the_loop_does_not_matter() -> None:
    """Unrolling the loop k times (period k·T) gives the same values at every copy."""
    rng = random.Random(11)
    for _ in range(100):
        f = random_formula(rng, 3, PROPS, 30)
        w = random_lasso(rng, PROPS, delays=(1, 2, Fraction(1, 2)))
        k = rng.randint(2, 4)
        size = w.loop_start + k * w.loop_length
        other = LassoWord([w.letter_at(j) for j in range(size)],
                          [w.time_at(j) for j in range(size)], w.loop_start, k * w.period)
        vec = truth_vector(f, w)
        assert truth_vector(f, other) == tuple(vec[w.position(j)] for j in range(size))


# ====================================================================== finite words


def _random_finite(rng: random.Random, size: int, delays: tuple[int | Fraction, ...]) -> FiniteWord:
    letters = [random_letter(rng, PROPS) for _ in range(size)]
    return FiniteWord.from_delays(letters, [rng.choice(delays) for _ in range(size - 1)])


@pytest.mark.parametrize("seed", range(3))
def test_finite_fast_equals_reference(seed: int) -> None:
    rng = random.Random(2000 + seed)
    for n in range(400):
        f = _rich_formula(rng, 3, rng.choice([3, 10, 50]), STEPS[n % len(STEPS)], 1 + n % 2)
        w = _random_finite(rng, rng.randint(1, 12), DELAYS[n % len(DELAYS)])
        _same_finite(f, w)


def test_finite_fast_equals_reference_on_long_words() -> None:
    rng = random.Random(2100)
    for n in range(15):
        f = _rich_formula(rng, 4, 50, STEPS[n % len(STEPS)], temporal=3)
        w = _random_finite(rng, rng.randint(100, 300), DELAYS[n % len(DELAYS)])
        _same_finite(f, w)


def test_finite_edge_cases() -> None:
    w = FiniteWord.from_delays([{"p"}, {"p"}, set(), {"q"}], ["1/2", 1, "1/3"])
    for text in ("p U q", "p U[0,1] q", "F(0,0.5) q", "F[1,2) q",
                 "G[0,5] p", "(p | !p) U[3,inf) q", "F[0,1.8) q", "F[0,1.9] q", "G(0.5,2) p",
                 "q R[0,1] p", "X(0,0.5] p", "WX[0,0.5) p", "X X X X[0,1] true", "F[2,3] p"):
        _same_finite(parse(text), w)
        _same_finite(parse(text), FiniteWord([{"q"}], [0]))


# ====================================================================== speed


def _grid_like(prefix: int, loop: int) -> LassoWord:
    """A unit-delay lasso visiting a, b, c in the loop, like a recurrence plan on a grid."""
    labels = {prefix + loop // 4: {"a"}, prefix + loop // 2: {"b"}, prefix + 3 * loop // 4: {"c"}}
    entries = [(labels.get(k, set()), 1) for k in range(prefix + loop)]
    return LassoWord.from_delays(entries[:prefix], entries[prefix:])


def test_the_benchmark_plan_is_certified() -> None:
    # Its speed is measured by bench/semantics.py, not asserted here.
    w = _grid_like(117, 156)
    f = parse("G F a & G F b & G F c & G !o")
    assert holds(f, w)
    assert LassoEvaluator(w, reference=True).holds(f)
