"""Diagnosis of infeasible plans and minimal relaxations (planner.search: diagnose, relax).

* the issue's cases on the paper's workspace: ``G !obs & F[0,20] green`` (green
  first reachable at 25 s, relaxation to 25) and ``F G goal`` without stay loops;
* typos stay warnings; the caps on plan calls hold;
* the deadlines and their polarity; relaxing them only weakens the formula
  (checked with the exact evaluator on random formulas and lasso words);
* random infeasible instances (fixed seeds): each relaxation found plans, and
  every smaller candidate on the lattice does not.
"""

from __future__ import annotations

import random
from fractions import Fraction as Q

import pytest

from grammar import parse
from grammar.ast import Formula
from grammar.printers import to_ascii
from planner.errors import PlannerError
from planner.logic.semantics import holds
from planner.search.diagnosis import diagnose, reach_times, with_stay
from planner.search.planning import PlanOptions, plan
from planner.search.relax import candidates, deadlines, relaxed, relaxed_bounds
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts
from tests.planner.formulas import random_formula, random_lasso

PAPER_LABELS = {5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}}


def paper_wts(**kw: object) -> WTS:
    ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5", labels=PAPER_LABELS)
    return build_wts(ws, 5, **kw)  # type: ignore[arg-type]


# ============================================================================ the cases


def test_green_needs_25_s_and_the_relaxation_says_so() -> None:
    wts, f = paper_wts(), parse("G !obs & F[0,20] green")
    result = plan(wts, f)
    assert result.status == "infeasible"
    d = diagnose(wts, f, result)
    assert d.cause == "deadline" and d.complete
    assert [(r.proposition, r.time, r.region) for r in d.reach] == [("green", 25, 14)]
    assert [to_ascii(c.conjunct) for c in d.conjuncts] == ["F[0,20] green"]
    assert d.conjuncts[0].with_invariants is False and d.conjuncts[0].alone is False
    assert d.unbounded_feasible is True and d.waiting is None  # waiting does not help
    by_kind = {r.kind: r for r in d.relaxations}
    assert set(by_kind) == {"factor", "increase"}  # one deadline: no per-deadline search
    assert by_kind["factor"].value == Q(5, 4) and by_kind["increase"].value == 5
    for r in d.relaxations:
        assert to_ascii(r.formula) == "G !obs & F[0,25] green"
        assert r.result.status == "feasible" and r.result.certified
        assert r.result.objective is not None and r.result.objective.completion_time == 25
    # the next smaller lattice bound is infeasible: 25 is minimal
    assert plan(wts, parse("G !obs & F[0,24.99] green")).status == "infeasible"
    text = d.summary()
    assert "green is first reachable at 25 s (region 14)" in text
    assert "x 1.25 -> G !obs & F[0,25] green" in text and "+ 5 s" in text


def test_f_g_goal_needs_a_stay_loop() -> None:
    wts, f = paper_wts(), parse("F G blue")
    d = diagnose(wts, f, plan(wts, f))
    assert d.cause == "waiting" and d.stay == 5
    assert d.waiting is not None and d.waiting.status == "feasible"
    assert d.waiting.run is not None and {v.region for v in d.waiting.run.cycle} == {5}
    assert plan(paper_wts(stay=5), f).status == "feasible"
    assert "transitions.stay = 5 s" in d.summary()
    assert [(r.proposition, r.time) for r in d.reach] == [("blue", 20)]
    # with stay loops already there, waiting is not offered
    assert diagnose(paper_wts(stay=5), parse("F[0,10] green"),
                    plan(paper_wts(stay=5), parse("F[0,10] green"))).stay is None


def test_a_typo_stays_a_warning_and_no_relaxation_helps() -> None:
    wts, f = paper_wts(), parse("G !obs & F[0,20] gren")
    result = plan(wts, f)
    assert any("'gren' labels no region" in w for w in result.warnings)
    d = diagnose(wts, f, result)
    assert d.cause == "conjunct" and d.unbounded_feasible is False and not d.relaxations
    assert [(r.proposition, r.time, r.time_ignoring_invariants) for r in d.reach] == [
        ("gren", None, None)]
    assert "no relaxation of the deadlines helps" in d.summary()


def test_invariants_that_block_the_goal() -> None:
    wts, f = paper_wts(), parse("G !green & F green")
    d = diagnose(wts, f, plan(wts, f))
    assert d.cause == "conjunct" and not d.deadlines
    assert d.conjuncts[0].with_invariants is False and d.conjuncts[0].alone is True
    assert [(r.time, r.time_ignoring_invariants) for r in d.reach] == [(None, 25)]


def test_reach_times_keep_the_propositional_invariants() -> None:
    # 1 2 3 4 / 8 7 6 5 ...: with 2 and 7 blocked, 3 is reached around the blockade
    ws = Workspace(cells=(4, 2), l_hat=1, l0="0.1", labels={2: {"obs"}, 7: {"obs"},
                                                            3: {"goal"}})
    wts = build_wts(ws, 2)
    [r] = reach_times(wts, parse("G !obs & F[0,1] goal"))
    assert (r.time, r.time_ignoring_invariants) == (None, 4)  # 3 is cut off: 1-8 only
    [r] = reach_times(build_wts(ws, 2), parse("G !(obs & goal) & F goal"))
    assert (r.time, r.region) == (4, 3)


def test_conflicting_conjuncts() -> None:
    wts = paper_wts()
    f = parse("G (green -> G !blue) & G (blue -> G !green) & F green & F blue")
    result = plan(wts, f)
    assert result.status == "infeasible"
    d = diagnose(wts, f, result)
    assert d.cause == "conflict" and not d.deadlines
    assert [(to_ascii(c.conjunct), c.with_invariants) for c in d.conjuncts] == [
        ("F green", True), ("F blue", True)]
    assert "each conjunct is feasible with the invariants, but not all together" in d.summary()


def test_the_caps_hold_and_say_so() -> None:
    wts, f = paper_wts(), parse("G !obs & F[0,10] green & F[0,10] blue")
    result = plan(wts, f)
    for cap in (0, 1, 3):
        d = diagnose(wts, f, result, max_calls=cap)
        assert d.plan_calls <= cap and not d.complete and d.cause == "unknown"
        assert "cut short" in d.summary()
        assert d.stopped == f"the cap of {cap} plan calls was reached"
    d = diagnose(wts, f, result, max_seconds=0)
    assert d.plan_calls == 0 and not d.complete and len(d.reach) == 2  # reach needs no plan
    assert d.stopped == "the cap of 0 s was reached"
    assert diagnose(wts, f, result).stopped == ""
    with pytest.raises(ValueError, match="infeasible"):
        diagnose(wts, parse("F green"), plan(wts, parse("F green")))


# ============================================================================ deadlines


@pytest.mark.parametrize(("text", "expected"), [
    ("F[0,5] a", ["F[0,5]"]),
    ("!F[0,5] a", []),
    ("G[0,5] a", []),
    ("!G[0,5) a", ["G[0,5)"]),
    ("a <-> F[0,3] b", []),
    ("a -> F[0,3] b", ["F[0,3]"]),
    ("F[0,3] b -> a", []),
    ("!(a -> G[1,3] b)", ["G[1,3]"]),
    ("a U[2,4] b & b R[0,1] a", ["U[2,4]"]),
    ("!(a R[0,1] b) | X[0,2] a | WX[0,2] a", ["R[0,1]", "X[0,2]"]),
    ("F[2,inf) a & G (a -> F[0,3] (b & F[1,2] a))", ["F[0,3]", "F[1,2]"]),
])
def test_deadlines_are_the_bounds_whose_widening_weakens(text: str, expected: list[str]) -> None:
    assert [d.operator + d.interval.ascii() for d in deadlines(parse(text))] == expected


def test_relaxed_closes_and_removes_bounds() -> None:
    f = parse("F[1,5) a & !G(2,3] b")
    assert to_ascii(relaxed(f, {0: Q(5)})) == "F[1,5] a & !G(2,3] b"
    assert to_ascii(relaxed(f, {1: None})) == "F[1,5) a & !G(2,inf) b"
    assert relaxed(f, {}) == f
    with pytest.raises(PlannerError, match="below"):
        relaxed(f, {0: Q(4)})


def test_candidates_are_the_lattice_crossings() -> None:
    ds = deadlines(parse("F[0,20] a & F[0,7) b"))
    assert candidates(ds, Q(5), "deadline", 3, which=0) == [25, 30, 35]
    assert candidates(ds, Q(5), "deadline", 2, which=1) == [10, 15]  # 7 is off the lattice
    assert candidates(ds, Q(5), "increase", 4) == [3, 5, 8, 10]
    assert candidates(ds, Q(5), "factor", 3) == [Q(5, 4), Q(10, 7), Q(3, 2)]
    on = deadlines(parse("F[0,20) a"))
    assert candidates(on, Q(5), "factor", 2) == [1, Q(5, 4)]  # closing [0,20) is a relaxation
    assert relaxed_bounds(ds, "factor", Q(3, 2)) == {0: 30, 1: Q(21, 2)}


def test_relaxing_only_weakens_random_formulas() -> None:
    """holds(f, w) implies holds(relaxed(f, wider), w): the monotonicity the search needs."""
    rng = random.Random(11)
    props = ("p", "q")
    checked = weakened = 0
    while checked < 150:
        f = random_formula(rng, 3, props, 4)
        ds = deadlines(f)
        if not ds:
            continue
        checked += 1
        wider: dict[int, Q | None] = {
            d.index: rng.choice((None, d.bound, d.bound + rng.choice((Q(1, 2), Q(1), Q(3)))))
            for d in ds if rng.random() < 0.8}
        g = relaxed(f, wider)
        for _ in range(10):
            w = random_lasso(rng, props, delays=(Q(1, 2), Q(1), Q(2)))
            if holds(f, w):
                assert holds(g, w), (to_ascii(f), to_ascii(g))
            elif holds(g, w):
                weakened += 1
    assert weakened > 0  # some relaxations really are weaker


# ============================================================================ random instances


def _random_instance(rng: random.Random) -> tuple[WTS, Formula]:
    nx, ny = rng.choice(((3, 3), (4, 3), (4, 4)))
    n = nx * ny
    regions = rng.sample(range(2, n + 1), 5)
    labels = {regions[0]: {"a"}, regions[1]: {"b"}, regions[2]: {"c"},
              regions[3]: {"obs"}, regions[4]: {"obs"}}
    ws = Workspace(cells=(nx, ny), l_hat=1, l0="0.1", labels=labels)
    if rng.random() < 0.5:
        wts = build_wts(ws, rng.choice((1, 2)))
    else:
        per_edge = {(r, s): rng.choice((1, 2, 3)) for r in range(1, n + 1)
                    for s in ws.neighbours(r) if r < s}
        wts = build_wts(ws, durations=per_edge)
    b1, b2, b3 = (rng.randint(1, 6) for _ in range(3))
    template = rng.choice((
        f"G !obs & F[0,{b1}] a & F[0,{b2}] (b & F[0,{b3}] c)",
        f"G !obs & F[0,{b1}] (a & F[0,{b2}] b)",
        f"F[0,{b1}] a & F[0,{b2}) b",
        f"G !obs & !G[0,{b1}] !a & (!b U[0,{b2}] c)",
    ))
    return wts, parse(template)


def test_random_infeasible_instances_have_minimal_relaxations() -> None:
    """Each relaxation found plans, and every smaller lattice candidate does not."""
    rng = random.Random(2026)
    options = PlanOptions()
    instances = relaxations = 0
    while instances < 12:
        wts, f = _random_instance(rng)
        result = plan(wts, f, options)
        if result.status == "feasible":
            continue
        d = diagnose(wts, f, result, options, max_calls=200, max_seconds=600)
        if not d.relaxations:
            continue
        instances += 1
        assert d.complete and d.cause in ("deadline", "waiting")
        step = wts.time_step()
        for r in d.relaxations:
            relaxations += 1
            assert plan(wts, r.formula, options).status == "feasible"
            assert r.result.status == "feasible" and r.result.certified
            which = r.deadline
            smaller = [v for v in candidates(d.deadlines, step, r.kind, 200, which)
                       if v < r.value]
            for v in smaller:
                g = relaxed(f, relaxed_bounds(d.deadlines, r.kind, v, which))
                assert plan(wts, g, options).status == "infeasible", (to_ascii(f), r.kind, v)
    assert relaxations >= 24


def test_waiting_is_offered_only_when_it_helps() -> None:
    wts = paper_wts()
    stayed = with_stay(wts, Q(5))
    assert all(stayed.has_edge(r, r) for r in stayed.regions) and stayed.has_stay()
    assert stayed.num_edges == wts.num_edges + 16 and stayed.duration(3, 3) == 5
    f = parse("G !obs & F[0,20] green")
    assert diagnose(wts, f, plan(wts, f)).waiting is None
