"""Membership: the network and the explicit TBA of f accept a lasso word iff f holds.

The cross-check (issue 3's acceptance criterion) compares, for at least 300
random formulas (fixed seed, depth ≤ 3, constants ≤ 4, every operator and all
six interval kinds) and random lasso words (delays 1–3), the verdict of the
exact evaluator :func:`planner.logic.semantics.holds` with acceptance by

* the on-the-fly network of ``f`` and of ``¬f``, with the lattice ``F_⟨a,b⟩``
  and with the dense-time groups, and
* the explicit TBA of ``f`` and of ``¬f`` (dense-time ``F_⟨a,b⟩`` groups),

and requires zero mismatches and at least 25 % of the pairs of each verdict.
"""

from __future__ import annotations

import random
import time
from collections import Counter
from fractions import Fraction

import pytest

from grammar import parse
from grammar.ast import (
    Always,
    And,
    Eventually,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Release,
    Until,
    WeakNext,
    children,
)
from grammar.normal_forms import negate
from planner.automata import to_tba, translate
from planner.automata.components_product import location_bound
from planner.automata.membership import (
    accepting_cycle_exists,
    accepts,
    live_clocks,
    network_accepts,
)
from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
from planner.errors import BudgetExceededError
from planner.logic.semantics import holds
from planner.logic.words import LassoWord
from tests.planner.formulas import random_formula, random_lasso

PROPS = ("p", "q")
EXPLICIT_LOCATION_BOUND = 1000  # build the explicit TBA when its a-priori bound is below this


def _kinds(f: Formula, ops: Counter[str], intervals: Counter[str]) -> None:
    ops[type(f).__name__] += 1
    iv = getattr(f, "interval", None)
    if iv is not None:
        left = "[" if iv.lo_closed else "("
        right = "inf)" if iv.hi is None else ("]" if iv.hi_closed else ")")
        intervals[f"{left}a,{'b' if iv.hi is not None else ''}{right}"] += 1
    for c in children(f):
        _kinds(c, ops, intervals)


def _words(rng: random.Random, f: Formula, n: int) -> list[tuple[LassoWord, bool]]:
    """``n`` random lassos for ``f``, balanced between the two verdicts when possible."""
    want = {True: (n + 1) // 2, False: n // 2}
    out: list[tuple[LassoWord, bool]] = []
    spare: list[tuple[LassoWord, bool]] = []
    for _ in range(12 * n):
        w = random_lasso(rng, PROPS)
        v = holds(f, w)
        if want[v]:
            want[v] -= 1
            out.append((w, v))
            if not any(want.values()):
                break
        else:
            spare.append((w, v))
    out += spare[: n - len(out)]
    return out


def test_membership_cross_check(capsys: pytest.CaptureFixture[str]) -> None:
    rng = random.Random(20261214)
    verdicts: Counter[bool] = Counter()
    explicit: Counter[bool] = Counter()
    ops: Counter[str] = Counter()
    intervals: Counter[str] = Counter()
    mismatches: list[str] = []
    formulas = explicit_formulas = skipped = 0
    t_net = t_tba = 0.0
    while explicit_formulas < 300:
        f = random_formula(rng, 3, PROPS, 4)
        formulas += 1
        assert formulas < 400, "too many formulas with a large explicit TBA"
        _kinds(f, ops, intervals)
        g = negate(f)
        nets = (translate(f), translate(g))
        dense = (translate(f, dense=True), translate(g, dense=True))
        tbas: tuple[TBA, ...] = ()
        if all(location_bound(d) <= EXPLICIT_LOCATION_BOUND for d in dense):
            tbas = tuple(to_tba(d) for d in dense)
            explicit_formulas += 1
        else:
            skipped += 1
        for w, v in _words(rng, f, 4):
            verdicts[v] += 1
            t0 = time.perf_counter()
            got = [network_accepts(nets[0], w), network_accepts(nets[1], w)]
            got += [network_accepts(dense[0], w), network_accepts(dense[1], w)]
            t1 = time.perf_counter()
            t_net += t1 - t0
            want = [v, not v, v, not v]
            if tbas:
                explicit[v] += 1
                got += [accepts(tbas[0], w), accepts(tbas[1], w)]
                want += [v, not v]
                t_tba += time.perf_counter() - t1
            if got != want:
                mismatches.append(
                    f"{f} on {w}: holds={v}, accepted by the networks (f, !f, dense f, dense !f)"
                    f" and the TBAs (f, !f): {got}"
                )
    total = sum(verdicts.values())
    with capsys.disabled():
        print(
            f"\nmembership cross-check: {formulas} formulas ({explicit_formulas} also as explicit "
            f"TBA, {skipped} too large for it), {total} words: {verdicts[True]} hold, "
            f"{verdicts[False]} do not; explicit TBA on {sum(explicit.values())} words "
            f"({explicit[True]} / {explicit[False]}); mismatches: {len(mismatches)}; membership "
            f"time {t_net:.2f}s network, {t_tba:.2f}s explicit TBA"
        )
    assert not mismatches, "\n".join(mismatches[:10])
    assert explicit_formulas >= 300 and formulas >= 300
    for counts in (verdicts, explicit):
        n = sum(counts.values())
        assert counts[True] >= n / 4 and counts[False] >= n / 4, counts
    for op in (Not, And, Or, Implies, Iff, Next, WeakNext, Eventually, Always, Until, Release):
        assert ops[op.__name__] > 0, op
    assert set(intervals) >= {"[a,b]", "[a,b)", "(a,b]", "(a,b)", "[a,inf)", "(a,inf)"}


def test_membership_cross_check_networks_only(capsys: pytest.CaptureFixture[str]) -> None:
    """More formulas, the networks only (cheap): lattice and dense F_⟨a,b⟩, f and ¬f (700
    formulas beyond the 300 above: another seed, the same generator)."""
    rng = random.Random(314)
    verdicts: Counter[bool] = Counter()
    mismatches = []
    start = time.perf_counter()
    for _ in range(700):
        f = random_formula(rng, 3, PROPS, 4)
        nets = (translate(f), translate(negate(f)), translate(f, dense=True),
                translate(negate(f), dense=True))
        for w, v in _words(rng, f, 2):
            verdicts[v] += 1
            got = [network_accepts(n, w) for n in nets]
            if got != [v, not v, v, not v]:
                mismatches.append(f"{f} on {w}: holds={v}, networks: {got}")
    with capsys.disabled():
        print(f"\nnetwork cross-check: 700 formulas, {sum(verdicts.values())} words "
              f"({verdicts[True]} / {verdicts[False]}), mismatches: {len(mismatches)}, "
              f"{time.perf_counter() - start:.1f}s")
    assert not mismatches, "\n".join(mismatches[:10])
    n = sum(verdicts.values())
    assert verdicts[True] >= n / 4 and verdicts[False] >= n / 4


def test_membership_dense_delays() -> None:
    """Fractional delays exercise the dense-time groups of F_⟨a,b⟩ off the integer lattice."""
    rng = random.Random(7)
    delays = (Fraction(1, 2), Fraction(1), Fraction(3, 2), Fraction(5, 2))
    mism = checked = 0
    for _ in range(60):
        f = random_formula(rng, 2, PROPS, 4)
        g = negate(f)
        dense = (translate(f, dense=True), translate(g, dense=True))
        if any(location_bound(d) > EXPLICIT_LOCATION_BOUND for d in dense):
            continue
        tbas = (to_tba(dense[0]), to_tba(dense[1]))
        nets = (translate(f), translate(g))
        for _ in range(3):
            w = random_lasso(rng, PROPS, delays=delays)
            v = holds(f, w)
            got = [accepts(tbas[0], w), accepts(tbas[1], w)]
            got += [network_accepts(nets[0], w), network_accepts(nets[1], w)]
            got += [network_accepts(dense[0], w), network_accepts(dense[1], w)]
            checked += 1
            mism += got != [v, not v] * 3
    assert checked > 100 and mism == 0


@pytest.mark.parametrize(
    ("text", "prefix", "loop", "expected"),
    [
        # the pitfall of "accept only when idle": youngest request never discharged
        ("G F[2,inf) q", [], [({"q"}, 1)], True),
        ("G F(0,inf) q", [], [({"q"}, 1)], True),
        # dominance pruning must not trade an accepting successor for a covering one
        ("G[1,inf) F(2,inf) WX[2,inf) !p", [], [({"q"}, 1)], True),
        ("G F[2,inf) q", [({"q"}, 1)], [(set(), 1)], False),
        # the evaluator's own pitfall: the loop starts late
        ("F p", [(set(), 10), (set(), 10), (set(), 10)], [({"p"}, 5)], True),
        ("F[0,30) p", [(set(), 10), (set(), 10), (set(), 10)], [({"p"}, 5)], False),
        # open intervals need 2⌈b/(b−a)⌉ groups
        ("G F(3,6) p", [], [({"p"}, 1), (set(), 1)], True),
        ("G F(3,6) p", [], [({"p"}, 1), (set(), 1), (set(), 1)], False),
        ("G (q -> F(3,6) p)", [], [({"q"}, Fraction(1, 2)), ({"p"}, Fraction(7, 2))], True),
        ("G[1,2] p", [(set(), 1)], [({"p"}, 1)], True),
        ("G[1,2] p", [(set(), 1), ({"p"}, 1), (set(), 1)], [({"p"}, 1)], False),
        ("p U[1,2] q", [({"p"}, 1)], [({"q"}, 1)], True),
        ("p R[1,2] q", [({"q"}, 3)], [(set(), 1)], True),
        ("X(1,2] p", [(set(), 2)], [({"p"}, 1)], True),
        ("WX(1,2] p", [(set(), 1)], [(set(), 1)], True),
        ("X[0,1] p", [(set(), 2)], [({"p"}, 1)], False),
    ],
)
def test_membership_cases(
    text: str,
    prefix: list[tuple[set[str], Fraction | int]],
    loop: list[tuple[set[str], Fraction | int]],
    expected: bool,
) -> None:
    f = parse(text)
    w = LassoWord.from_delays(prefix, loop)
    assert holds(f, w) is expected
    assert network_accepts(translate(f), w) is expected
    assert network_accepts(translate(negate(f)), w) is not expected
    assert accepts(to_tba(translate(f, dense=True)), w) is expected
    assert accepts(to_tba(translate(negate(f), dense=True)), w) is not expected


def test_accepting_cycle_needs_every_set() -> None:
    g = {0: [(1, frozenset({0}))], 1: [(0, frozenset({1}))], 2: [(2, frozenset({0}))]}
    assert accepting_cycle_exists([0], g.__getitem__, 2)
    assert not accepting_cycle_exists([2], g.__getitem__, 2)
    assert accepting_cycle_exists([2], g.__getitem__, 1)
    assert not accepting_cycle_exists([0], lambda n: [], 0)


def test_accepts_hand_made_tba() -> None:
    # x is reset on every p; q must come within 2 of the last p, infinitely often
    x = "x"
    tba = TBA(
        (Location(0, "wait"),),
        (0,),
        (x,),
        ("p", "q"),
        (
            Edge(0, 0, LetterGuard.cube(["p"]), (), (x,)),
            Edge(0, 0, LetterGuard.cube([], ["p"]), ()),
            Edge(0, 0, LetterGuard.cube(["q"], ["p"]), (ClockConstraint(x, "<=", Fraction(2)),),
                 (), frozenset({0})),
        ),
        1,
    )
    near = LassoWord.from_delays([], [({"p"}, 2), ({"q"}, 1)])
    far = LassoWord.from_delays([], [({"p"}, 3), ({"q"}, 1)])
    assert accepts(tba, near) and not accepts(tba, far)
    assert live_clocks(tba) == (frozenset({x}),)


def test_budget_on_configurations() -> None:
    net = translate(parse("G (p -> F[0,3] q)"))
    w = LassoWord.from_delays([], [({"p"}, 1), ({"q"}, 1)])
    with pytest.raises(BudgetExceededError) as err:
        network_accepts(net, w, max_configs=1)
    assert err.value.budget == "max_configs"
