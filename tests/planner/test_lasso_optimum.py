"""The weighted objective is the minimum over runs: an independent brute force over lassos.

A lasso of the WTS is a prefix ``u = r0 … rk`` (``r0`` initial, each step a move of the WTS)
and a cycle ``c = c1 … cm`` with ``cm = rk`` (``rk → c1`` and each ``ci → ci+1`` moves); its
cost is ``time(u) + α · time(c)`` and its word is the timed lasso word ``u · c^ω``. The brute
force below enumerates lassos from the WTS alone and judges each word with the exact evaluator
:func:`planner.logic.semantics.holds` (the independent oracle of acceptance); it does not use
the planner's automata, product or searches. The planner's answer must equal the least cost
of an accepted lasso, on 1,000+ seeded instances (grids of 2 to 4 regions, stay loops, unit,
1.5 s and one-decimal durations), α in {0, 1/2, 1, 3}.

**Why the enumeration covers the optimum.**

* α > 0: let ``V`` be the planner's value; its run is a lasso of cost ``V`` certified by
  ``holds`` (checked here), so the optimum is at most ``V``. Every lasso of cost below ``V``
  has ``time(u) < V`` and ``time(c) < V / α``; every move takes at least the WTS's shortest
  duration ``δ > 0``, so such a lasso has fewer than ``V/δ`` prefix steps and ``V/(αδ)`` cycle
  steps: finitely many, and the brute force enumerates all of them (depth-first, cut at those
  times) and asserts that ``holds`` rejects each. So the optimum is exactly ``V``.
* α = 0: the cost is ``time(u)`` alone and cycles are not bounded by it. The instances with
  α = 0 use only ``G F p``, ``G !o``, ``G (q -> F a)`` and ``F b`` (no interval, no until), whose
  truth on ``u · c^ω`` depends on ``u`` and on the *set* of regions ``c`` visits only (each
  visit of ``c`` recurs forever: ``G F p`` holds iff a region of ``c`` has ``p``; ``G !o`` iff
  no region of ``u`` or ``c`` has ``o``; ``G (q -> F a)`` iff every ``q`` of ``u`` is followed by
  an ``a`` in ``u`` or ``c`` has an ``a``, and ``c`` has no ``q`` unless it has an ``a``;
  ``F b`` iff ``u`` or ``c`` has ``b``). So it suffices to try, for each prefix ``u`` of time
  below ``V``, one closed walk from ``rk`` per set ``S`` of regions containing ``rk`` in which
  the moves inside ``S`` connect every region to every other (a walk visiting exactly ``S``
  exists iff so). With at most 4 regions that is at most 8 walks per prefix.
* Infeasible verdicts: the brute force checks that no lasso within a horizon (prefix and
  cycle each at most 12 s) is accepted; that part is a bounded check, not a proof.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Iterator
from fractions import Fraction

from grammar import parse
from grammar.ast import Formula
from planner.logic.semantics import holds
from planner.logic.words import LassoWord
from planner.search.planning import PlanOptions, plan
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts

ALPHAS = (Fraction(0), Fraction(1, 2), Fraction(1), Fraction(3))
PRE_STEPS, CYCLE_STEPS = 2, 5
"""The bounded check of an infeasible verdict: prefixes of at most 2 moves, cycles of 5."""


def _edges(wts: WTS) -> dict[int, list[tuple[int, Fraction]]]:
    return {r: [(t, Fraction(d)) for t, d in wts.successors(r)] for r in wts.regions}


Edges = dict[int, list[tuple[int, Fraction]]]


def _word(wts: WTS, prefix: list[int], cycle: list[int], edges: Edges
          ) -> tuple[LassoWord, Fraction, Fraction]:
    dur = {(a, b): d for a in edges for b, d in edges[a]}
    times = [Fraction(0)]
    for a, b in itertools.pairwise(prefix):
        times.append(times[-1] + dur[(a, b)])
    pre_t = times[-1]
    prev = prefix[-1]
    for r in cycle:
        times.append(times[-1] + dur[(prev, r)])
        prev = r
    period = times[-1] - pre_t
    regions = prefix + cycle
    return (LassoWord([wts.labels(r) for r in regions], times, loop_start=len(prefix),
                      period=period), pre_t, period)


def _paths(edges: dict[int, list[tuple[int, Fraction]]], start: int, limit: Fraction | None,
           steps: int | None = None) -> Iterator[tuple[list[int], Fraction]]:
    """Every walk from ``start`` (as regions, ``start`` first) of time at most ``limit``
    (``None``: of at most ``steps`` moves)."""
    stack: list[tuple[list[int], Fraction]] = [([start], Fraction(0))]
    while stack:
        path, t = stack.pop()
        yield path, t
        if steps is not None and len(path) > steps:
            continue
        for b, d in edges[path[-1]]:
            nt = t + d
            if limit is None or nt <= limit:
                stack.append(([*path, b], nt))


def _cycles(edges: dict[int, list[tuple[int, Fraction]]], home: int, limit: Fraction | None,
            steps: int | None = None) -> Iterator[list[int]]:
    """Every closed walk from ``home`` back to it (regions after ``home``, ending with it) of
    time at most ``limit`` (``None``: of at most ``steps`` moves)."""
    for path, _t in _paths(edges, home, limit, steps):
        if len(path) > 1 and path[-1] == home:
            yield path[1:]


def _connected(edges: dict[int, list[tuple[int, Fraction]]], s: frozenset[int]) -> bool:
    for a in s:
        seen, todo = {a}, [a]
        while todo:
            x = todo.pop()
            for b, _ in edges[x]:
                if b in s and b not in seen:
                    seen.add(b)
                    todo.append(b)
        if seen != s:
            return False
    return True


def _covering_walk(edges: dict[int, list[tuple[int, Fraction]]], home: int,
                   s: frozenset[int]) -> list[int]:
    """A closed walk from ``home`` inside ``s`` visiting every region of ``s`` (``s`` strongly
    connected): breadth-first hops to the nearest unvisited region, then home."""
    def hop(a: int, goal: set[int]) -> list[int]:
        parent: dict[int, int] = {a: a}
        todo = [a]
        while todo:
            nxt = []
            for x in todo:
                for b, _ in edges[x]:
                    if b in s and b not in parent:
                        parent[b] = x
                        nxt.append(b)
            for b in nxt:
                if b in goal:
                    out = [b]
                    while parent[out[-1]] != a:
                        out.append(parent[out[-1]])
                    return out[::-1]
            todo = nxt
        raise AssertionError("not connected")

    if s == {home}:
        return [home]  # its stay loop (``s`` connected and a single region: it has one)
    walk: list[int] = []
    at, left = home, set(s) - {home}
    while left:
        part = hop(at, left)
        walk += part
        left -= set(part)
        at = walk[-1]
    return walk + hop(at, {home})


def _canonical(prefix: list[int], cycle: list[int]) -> bool:
    """Whether the lasso is in its shortest form: the cycle is not a repetition of a shorter
    one, and the prefix cannot give its last move to the cycle (``prefix[-2]`` is not the
    cycle's second last region, which would make ``prefix[:-1]`` with the cycle rotated by
    one the same word). Every lasso has a shortest form of the same word and no higher cost
    (less prefix time, no longer period), so the minimum is over shortest forms."""
    m = len(cycle)
    for k in range(1, m):
        if m % k == 0 and cycle == cycle[:k] * (m // k):
            return False
    before = cycle[-2] if m >= 2 else cycle[-1]
    return not (len(prefix) >= 2 and prefix[-2] == before)


def brute_force(wts: WTS, f: Formula, alpha: Fraction, value: Fraction | None,
                letters_only: bool) -> tuple[Fraction | None, int]:
    """The least cost of an accepted lasso of cost at most ``value`` (the horizon when
    ``None``), and how many lassos were judged; see the module doc."""
    edges = _edges(wts)
    best: Fraction | None = None
    judged = 0
    regions = list(wts.regions)
    for r0 in wts.initial:
        for prefix, t in _paths(edges, r0, value, None if value is not None else PRE_STEPS):
            if best is not None and t > best:
                continue
            home = prefix[-1]
            cycles: Iterator[list[int]]
            if letters_only:
                sets = []
                for mask in range(1 << len(regions)):
                    s = frozenset(r for i, r in enumerate(regions) if mask >> i & 1)
                    if home in s and _connected(edges, s) and (
                            len(s) > 1 or any(b == home for b, _ in edges[home])):
                        sets.append(s)
                cycles = iter([_covering_walk(edges, home, s) for s in sets])
            elif value is not None:
                cycles = _cycles(edges, home, (value - t) / alpha)
            else:
                cycles = _cycles(edges, home, None, CYCLE_STEPS)
            for cycle in cycles:
                if not _canonical(prefix, cycle):
                    continue
                word, pre_t, period = _word(wts, prefix, cycle, edges)
                cost = pre_t + alpha * period
                if value is not None and cost > value:
                    continue
                if best is not None and cost >= best:
                    continue
                judged += 1
                if holds(f, word):
                    best = cost
    return best, judged


LETTERS_ONLY_PARTS = ("G F a", "G F b", "G !o", "G (q -> F a)", "F b")


def _instance(rng: random.Random, alpha: Fraction) -> tuple[WTS, str, bool]:
    nx_, ny = rng.choice([(2, 1), (3, 1), (2, 2), (4, 1)])
    labels = {r: {p for p in "abcoq" if rng.random() < (0.15 if p == "o" else 0.35)}
              for r in range(2, nx_ * ny + 1)}
    for p in "abc":  # mostly feasible: each of a, b, c labels some region (but an obstacle)
        if rng.random() < 0.9 and not any(p in v for v in labels.values()):
            labels[rng.randint(2, nx_ * ny)].add(p)
    if rng.random() < 0.5:
        labels[1] = {p for p in "abq" if rng.random() < 0.3}
    ws = Workspace(cells=(nx_, ny), l_hat=1, l0=1, labels={k: v for k, v in labels.items() if v})
    stay = rng.choice([None, None, "1", "0.5", "0.7"])
    kind = rng.random()
    if kind < 0.4:
        durations = {(r.id, o): Fraction(rng.randint(8, 15), 10)
                     for r in ws.regions for o in ws.neighbours(r.id)}
        wts = build_wts(ws, durations=durations, stay=stay)
    else:
        wts = build_wts(ws, rng.choice(["1", "1", "1.5"]), stay=stay)
    letters_only = alpha == 0
    if letters_only:
        parts = [p for p in LETTERS_ONLY_PARTS if rng.random() < 0.4] or ["G F a"]
    else:
        parts = [f"G F {p}" for p in rng.sample("abc", rng.choice([1, 1, 2]))]
        if rng.random() < 0.5:
            parts.append("G !o")
        if rng.random() < 0.25:
            parts.append("G (q -> F a)")
        if rng.random() < 0.2:
            parts.append("F b")
        if rng.random() < 0.12:
            parts.append("G (a U b)")
        if rng.random() < 0.2:
            parts.append(rng.choice(["G F[0,4] c", "G (q -> F[0,3] a)", "F[0,3] b"]))
    rng.shuffle(parts)
    return wts, " & ".join(parts), letters_only


def test_the_2x1_example_answers_2() -> None:
    """Region 1 {a}, region 2 {b}, duration 1, ``G F a & G F b``, α = 1: the run 1 2 1 2 …
    split as prefix [1], cycle [2, 1] costs 0 + 2 (the accepting-state convention says 3)."""
    ws = Workspace(cells=(2, 1), l_hat=1, l0=1, labels={1: {"a"}, 2: {"b"}})
    wts = build_wts(ws, 1)
    f = parse("G F a & G F b")
    free = plan(wts, f, PlanOptions(objective="weighted", alpha=Fraction(1)))
    assert free.objective is not None and free.objective.value == 2
    assert free.run is not None
    assert [v.region for v in free.run.prefix] == [1]
    assert [v.region for v in free.run.cycle] == [2, 1]
    assert brute_force(wts, f, Fraction(1), Fraction(2), False)[0] == 2
    old = plan(wts, f, PlanOptions(objective="weighted", alpha=Fraction(1), split="accepting"))
    assert old.objective is not None and old.objective.value == 3


def test_a_cycle_may_need_a_letter_its_first_round_does_not() -> None:
    """A 1x4 corridor: 1 {}, 2 {q}, 3 {b}, 4 {a, c}; stays 1 s, moves 1.5 s;
    ``G (q -> F a) & F b``, α = 0. From region 1 the cycle 2 3 4 3 2 1 repeats (it has an
    a after each q); the walk 1 2 3 2 reaches the same product node (b seen, q pending) with
    the same acceptance sets met more cheaply, but without the a that later rounds need. The
    cycle search keeps the letters seen since its start apart (an earlier version pruned the
    walk through 4 and answered 3/2: prefix [1, 2])."""
    ws = Workspace(cells=(4, 1), l_hat=1, l0=1,
                   labels={2: {"q"}, 3: {"b"}, 4: {"a", "c"}})
    wts = build_wts(ws, "1.5", stay="1")
    f = parse("G (q -> F a) & F b")
    got = plan(wts, f, PlanOptions(objective="weighted", alpha=Fraction(0)))
    assert got.objective is not None and got.objective.value == 0
    assert brute_force(wts, f, Fraction(0), Fraction(0), True)[0] == 0


def _check(seed: int, count: int) -> dict[str, int]:
    rng = random.Random(3000 + seed)
    tally = {"feasible": 0, "infeasible": 0, "judged": 0}
    for k in range(count):
        alpha = ALPHAS[k % len(ALPHAS)]
        wts, text, letters_only = _instance(rng, alpha)
        f = parse(text)
        where = (seed, k, text, str(alpha), wts.num_regions)
        got = plan(wts, f, PlanOptions(objective="weighted", alpha=alpha))
        if got.status == "feasible":
            assert got.certified and got.objective is not None and got.run is not None, where
            value = got.objective.value
            assert holds(f, got.run.word()), where
            best, judged = brute_force(wts, f, alpha, value, letters_only)
            assert best == value, (*where, "brute force", best, "planner", value)
            tally["feasible"] += 1
        else:
            best, judged = brute_force(wts, f, alpha, None, letters_only)
            assert best is None, (*where, "brute force found", best)
            tally["infeasible"] += 1
        tally["judged"] += judged
    return tally


def test_the_weighted_objective_is_the_brute_force_minimum_over_lassos() -> None:
    total = {"feasible": 0, "infeasible": 0, "judged": 0}
    for seed in range(4):
        for key, n in _check(seed, 260).items():
            total[key] += n
    print("weighted vs brute force over lassos:", total)
    assert total["feasible"] + total["infeasible"] >= 1000
    assert total["feasible"] >= 600 and total["infeasible"] >= 20
