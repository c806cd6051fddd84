"""The planner end to end: the paper's example, infeasible tasks, warnings, budgets, W1/W2."""

from __future__ import annotations

from fractions import Fraction

import pytest

from grammar import parse
from planner.errors import BudgetExceededError, PlannerError
from planner.logic.semantics import holds
from planner.search.planning import PlanOptions, plan
from planner.search.run import TimedRun, Visit
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts

PAPER_FORMULA = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"
PAPER_LABELS = {5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}}


def paper_wts() -> WTS:
    ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5", labels=PAPER_LABELS)
    return build_wts(ws, "5")


def test_paper_example_is_time_optimal() -> None:
    result = plan(paper_wts(), parse(PAPER_FORMULA))
    assert result.status == "feasible" and result.certified and result.shape == "deadline"
    assert result.objective is not None
    assert result.objective.kind == "completion" and result.objective.value == 40
    run = result.run
    assert run is not None
    # one of the two time-optimal plans; the tie-break (smaller region ids first) picks 11
    assert [v.region for v in run.prefix] == [1, 8, 9, 16, 15, 14, 11, 12, 5]
    assert [v.time for v in run.prefix] == [5 * k for k in range(9)]
    assert [(v.region, v.time) for v in run.cycle] == [(4, 45), (5, 50)]
    assert run.period == 10
    green = next(v.time for v in run.prefix if "green" in v.labels)
    assert green == 25
    assert run.prefix[0].center == (2, 2, 2)
    assert not result.warnings


def test_paper_example_is_deterministic() -> None:
    a = plan(paper_wts(), parse(PAPER_FORMULA))
    b = plan(paper_wts(), parse(PAPER_FORMULA))
    assert a.run == b.run and a.objective == b.objective


def test_the_papers_own_run_is_accepted_by_the_evaluator() -> None:
    wts = paper_wts()
    regions = [1, 2, 3, 4, 5, 12, 13, 14, 11, 12, 5]

    def visit(r: int, t: int) -> Visit:
        return Visit(r, Fraction(t), wts.labels(r), wts.center(r))

    run = TimedRun(
        prefix=tuple(visit(r, 5 * k) for k, r in enumerate(regions)),
        cycle=(visit(12, 55), visit(5, 60)),
        period=Fraction(10),
    )
    assert holds(parse(PAPER_FORMULA), run.word())
    # but not with a 30 s deadline: green is only reached at 35 s
    assert not holds(parse("G !obs & F[0,30] (green & F[0,20] blue)"), run.word())


def test_weighted_objective_on_the_paper_example() -> None:
    result = plan(paper_wts(), parse(PAPER_FORMULA), PlanOptions(objective="weighted",
                                                                alpha=Fraction(1)))
    assert result.status == "feasible" and result.objective is not None
    assert result.objective.kind == "weighted"
    assert result.objective.value == result.objective.prefix_cost + result.objective.cycle_cost


def test_deadline_shorter_than_the_distance_is_infeasible() -> None:
    result = plan(paper_wts(), parse("G !obs & F[0,20] green"))  # green is 25 s away
    assert result.status == "infeasible" and result.run is None
    assert result.explanation and "explored" in result.explanation


def test_goal_walled_in_by_obstacles_is_infeasible() -> None:
    labels = {5: {"goal"}, 4: {"obs"}, 6: {"obs"}, 12: {"obs"}}
    ws = Workspace(cells=(4, 4), l_hat=1, l0=1, labels=labels)
    result = plan(build_wts(ws, 1), parse("G !obs & F goal"))
    assert result.status == "infeasible"
    ok = plan(build_wts(ws, 1), parse("F goal"))
    assert ok.status == "feasible"


def test_unknown_proposition_is_warned_about() -> None:
    result = plan(paper_wts(), parse("G !obs & F[0,50] gren"))
    assert result.status == "infeasible"
    assert any("'gren' labels no region" in w for w in result.warnings)


def test_interval_without_a_lattice_point_is_warned_about() -> None:
    result = plan(paper_wts(), parse("F(0,5) green"))
    assert result.status == "infeasible"
    assert any("contains no multiple of the time step 5 s" in w for w in result.warnings)


def test_budget_is_enforced() -> None:
    with pytest.raises(BudgetExceededError) as info:
        plan(paper_wts(), parse(PAPER_FORMULA), PlanOptions(max_states=10))
    assert info.value.budget == "max_states"


def test_completion_needs_the_deadline_shape() -> None:
    with pytest.raises(PlannerError, match="deadline shape"):
        plan(paper_wts(), parse("G F green"), PlanOptions(objective="completion"))


def _grid(n: int, obstacle: bool) -> WTS:
    def rid(x: int, y: int) -> int:
        return 1 + x + n * y

    labels: dict[int, set[str]] = {rid(n - 1, 0): {"a"}, rid(n - 1, n - 1): {"b"},
                                   rid(0, n - 1): {"c"}}
    if obstacle:
        for y in range(1, n - 1):
            labels.setdefault(rid(n // 2, y), set()).add("o")
    ws = Workspace(cells=(n, n), l_hat=0, l0=Fraction(1, 2), numbering="row-major",
                   labels=labels)
    return build_wts(ws, 1)


@pytest.mark.parametrize("n", [5, 8])
def test_w1_recurrence_costs(n: int) -> None:
    result = plan(_grid(n, True), parse("G F a & G F b & G F c & G !o"),
                  PlanOptions(alpha=Fraction(10)))
    assert result.status == "feasible" and result.objective is not None
    assert result.objective.kind == "weighted"
    # the perimeter (the least cycle through a, b and c) passes the start: no prefix
    assert (result.objective.prefix_cost, result.objective.cycle_cost) == (0, 4 * (n - 1))
    old = plan(_grid(n, True), parse("G F a & G F b & G F c & G !o"),
               PlanOptions(alpha=Fraction(10), split="accepting"))
    assert old.objective is not None
    assert (old.objective.prefix_cost, old.objective.cycle_cost) == (3 * (n - 1), 4 * (n - 1))


@pytest.mark.parametrize("n", [5, 6])
def test_w2_nested_deadlines(n: int) -> None:
    f = f"F[0,{4 * n}] (a & F[0,{4 * n}] (b & F[0,{4 * n}] c))"
    result = plan(_grid(n, False), parse(f))
    assert result.status == "feasible" and result.objective is not None
    assert result.objective.value == 3 * (n - 1)
    half = n // 2
    tight = f"F[0,{half}] (a & F[0,{half}] (b & F[0,{half}] c))"
    assert plan(_grid(n, False), parse(tight)).status == "infeasible"


def test_a_task_never_complete_falls_back_to_the_weighted_objective() -> None:
    ws = Workspace(cells=(3, 1), l_hat=1, l0=1, labels={3: {"goal", "c"}, 1: {"c"}, 2: {"c"}})
    wts = build_wts(ws, 1, stay=1)
    shaped = plan(wts, parse("F G goal"))  # not of the deadline shape: weighted directly
    assert shaped.status == "feasible" and shaped.objective is not None
    assert shaped.objective.kind == "weighted" and shaped.shape == "general"
    # of the deadline shape, but the release is never released: no completion, still a plan
    result = plan(wts, parse("G !x & (b R c)"))
    assert result.status == "feasible" and result.objective is not None
    assert result.objective.kind == "weighted"
    assert any("no run completes the task" in w for w in result.warnings)


def test_huge_durations_stay_exact() -> None:
    ws = Workspace(cells=(2, 1), l_hat=1, l0=1, labels={2: {"a"}})
    result = plan(build_wts(ws, "1e19"), parse("F a"), PlanOptions(objective="weighted"))
    assert result.status == "feasible" and result.objective is not None and result.run
    # prefix [1], cycle [2, 1]: the cycle meets a (the accepting-state split: prefix to 2)
    assert (result.objective.prefix_cost, result.objective.cycle_cost) == (0, 2 * 10**19)
    assert result.run.cycle[-1].time == 2 * 10**19
    old = plan(build_wts(ws, "1e19"), parse("F a"),
               PlanOptions(objective="weighted", split="accepting"))
    assert old.objective is not None and old.objective.prefix_cost == 10**19
    assert old.run is not None and old.run.prefix[-1].time == 10**19


def test_negative_alpha_is_refused() -> None:
    with pytest.raises(PlannerError, match="alpha must be >= 0"):
        PlanOptions(alpha=Fraction(-1))


def test_the_tour_bound_never_changes_the_weighted_answer() -> None:
    """``best_alpha_lasso`` skips heads that cannot win even with a cycle as short as the
    recurrent sets' tour (:func:`planner.search.bounds.recurrent_tour`): on random recurrence
    tasks the lasso is the one found without the bound, and the bound is never above
    its cycle."""
    import random

    from planner.automata.network import translate
    from planner.search.bounds import recurrent_tour
    from planner.search.lasso import best_alpha_lasso
    from planner.search.objectives import keeping_regions, recurrent_regions
    from planner.search.product import explore

    rng = random.Random(4242)
    bounded = 0
    for _ in range(120):
        nx_, ny = rng.choice([(2, 2), (3, 2), (3, 3), (4, 3)])
        labels = {r: {p for p in "abco" if rng.random() < (0.1 if p == "o" else 0.3)}
                  for r in range(2, nx_ * ny + 1)}
        ws = Workspace(cells=(nx_, ny), l_hat=1, l0=1,
                       labels={k: v for k, v in labels.items() if v})
        wts = build_wts(ws, rng.choice(["1", "1.5", "2.25"]))
        props = rng.sample("abc", rng.choice([2, 3]))
        text = " & ".join([*(f"G F {p}" for p in props), *(["G !o"] if rng.random() < 0.6 else [])])
        f = parse(text)
        alpha = Fraction(rng.choice([0, 1, 3, 10]))
        g = explore(wts, translate(f, time_denominator=wts.tick_scale))
        floor = recurrent_tour(wts, recurrent_regions(f, wts), keeping_regions(f, wts))
        plain, pruned = best_alpha_lasso(g, alpha), best_alpha_lasso(g, alpha, floor)
        assert plain == pruned, (text, ws.labels)
        if plain is not None:
            assert floor <= plain.cycle_cost * wts.tick_scale, (text, floor, plain)
            bounded += floor > 0
    assert bounded >= 40


def test_the_components_are_those_of_networkx() -> None:
    """``lasso.scc_ids`` against networkx on random graphs: the same partition into
    strongly connected components, and "holds a cycle" exactly when the component has
    two nodes or more or a self-loop."""
    import random

    import networkx as nx

    from planner.search.lasso import scc_ids
    from planner.search.product import ProductGraph

    rng = random.Random(77)
    wts = paper_wts()
    for _ in range(200):
        n = rng.randint(1, 40)
        g = ProductGraph(wts, None, 1, 1)  # type: ignore[arg-type]
        g.key = [(1, None, 0)] * n  # type: ignore[list-item]
        g.succ = [[(rng.randrange(n), 1, False) for _ in range(rng.choice([0, 1, 2, 3]))]
                  for _ in range(n)]
        comp, cyclic = scc_ids(g)
        ref = nx.DiGraph()
        ref.add_nodes_from(range(n))
        ref.add_edges_from((v, w) for v, out in enumerate(g.succ) for w, _, _ in out)
        want = {frozenset(c) for c in nx.strongly_connected_components(ref)}
        got: dict[int, set[int]] = {}
        for v, c in enumerate(comp):
            got.setdefault(c, set()).add(v)
        assert {frozenset(c) for c in got.values()} == want
        for c, members in got.items():
            loop = any(ref.has_edge(v, v) for v in members)
            assert cyclic[c] == (len(members) > 1 or loop)


def test_a_plan_pauses_the_cyclic_collector_and_restores_it() -> None:
    """The collector is off while a plan runs (its tuples hold no cycles) and back in the
    state it was in afterwards, also when the plan fails or plans overlap in threads."""
    import gc
    import threading

    import planner.search.planning as planning

    seen: list[bool] = []
    real = planning.weighted_search  # "G F ..." plans with the weighted objective

    def spy(*args, **kwargs):  # type: ignore[no-untyped-def]
        seen.append(gc.isenabled())
        return real(*args, **kwargs)

    planning.weighted_search = spy  # type: ignore[assignment]
    try:
        assert gc.isenabled()
        plan(paper_wts(), parse("G F green"))
        assert seen == [False] and gc.isenabled()
        with pytest.raises(BudgetExceededError):
            plan(paper_wts(), parse("G F green"), PlanOptions(max_states=3))
        assert gc.isenabled()
        gc.disable()
        try:
            plan(paper_wts(), parse("G F green"))
            assert not gc.isenabled()
        finally:
            gc.enable()
        threads = [threading.Thread(target=plan, args=(paper_wts(), parse("G F blue")))
                   for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert gc.isenabled() and planning._gc_depth == 0
    finally:
        planning.weighted_search = real  # type: ignore[assignment]
