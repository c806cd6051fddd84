"""The MITL → network / TBA translation: rewriting, clock and location counts, the
network interface, budgets, and the untimed fragment against Spot."""

from __future__ import annotations

import math
import random
from fractions import Fraction

import pytest

from grammar import parse
from grammar.ast import Always as G
from grammar.ast import (
    And,
    BoolConst,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
)
from grammar.ast import Eventually as F
from planner.automata import Budget, NetState, Network, rewrite, to_tba, translate
from planner.automata.components_groups import FGroups, FLattice, GWindows
from planner.automata.components_product import location_bound
from planner.automata.components_single import NextComp, ReleaseComp, UntilOldest, UntilYoungest
from planner.errors import BudgetExceededError, WordError
from planner.logic.semantics import holds
from planner.logic.words import LassoWord
from tests.planner.formulas import random_formula, random_lasso


def kinds(net: Network, symbolic: bool = False) -> list[tuple[str, int]]:
    comps = net.symbolic if symbolic else net.components
    return sorted((type(c).__name__, c.nslots) for c in comps)


# ------------------------------------------------------------------ rewriting


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("p U[1,2] q", "F[1,2] q & p U[1,inf) q"),
        ("p U(1,2) q", "F(1,2) q & p U(1,inf) q"),
        ("p R[1,2) q", "G[1,2) q | p R[1,inf) q"),
        ("!(p U(0,2] q)", "!p R(0,2] !q"),
        ("true U[0,3] p", "F[0,3] p"),
        ("false R(2,inf) p", "G(2,inf) p"),
        ("!X[1,2] p", "WX[1,2] !p"),
        ("p U false", "false"),
        ("p & (q | true)", "p"),
    ],
)
def test_rewrite(text: str, expected: str) -> None:
    assert rewrite(parse(text)) == parse(expected)


def test_rewrite_preserves_semantics() -> None:
    rng = random.Random(3)
    for _ in range(200):
        f = random_formula(rng, 3, ("p", "q"), 4)
        w = random_lasso(rng, ("p", "q"))
        assert holds(f, w) == holds(rewrite(f), w), f


def test_hash_consing_shares_subformulas() -> None:
    net = translate(parse("G (p -> F[0,2] q) & F (F[0,2] q) & X F[0,2] q"))
    assert [c.name for c in net.components].count("F[0,2] q") == 1
    assert net.num_components == 4


# ------------------------------------------------------------------ clock counts


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("X p", [("NextComp", 0)]),
        ("X(0,inf) p", [("NextComp", 0)]),
        ("X[1,2] p", [("NextComp", 1)]),
        ("WX(0,3) p", [("NextComp", 1)]),
        ("p U q", [("UntilYoungest", 0)]),
        ("p U(0,inf) q", [("UntilYoungest", 0)]),
        ("p U[2,inf) q", [("UntilYoungest", 1)]),
        ("p U[0,2) q", [("UntilOldest", 1)]),
        ("p U(0,2] q", [("UntilOldest", 1)]),
        ("p R q", [("ReleaseComp", 0)]),
        ("p R[0,2] q", [("ReleaseComp", 1)]),
        ("p R(3,inf) q", [("ReleaseComp", 1)]),
        ("F p", [("UntilYoungest", 0)]),
        ("F(1,inf) p", [("UntilYoungest", 1)]),
        ("G[0,4) p", [("ReleaseComp", 1)]),
        ("G(1,inf) p", [("ReleaseComp", 1)]),
        ("G[1,2] p", [("GWindows", 4)]),
        ("G(3,4) p", [("GWindows", 8)]),
        ("F[1,2] p", [("FLattice", 0)]),
        ("p U[1,2] q", [("FLattice", 0), ("UntilYoungest", 1)]),
        ("p R(1,3] q", [("GWindows", 4), ("ReleaseComp", 1)]),
    ],
)
def test_component_clocks(text: str, expected: list[tuple[str, int]]) -> None:
    assert kinds(translate(parse(text))) == expected


@pytest.mark.parametrize("lo_closed", [True, False])
@pytest.mark.parametrize("hi_closed", [True, False])
@pytest.mark.parametrize(("a", "b"), [(1, 2), (2, 3), (3, 4), (1, 4), (2, 5), (Fraction(1, 2), 3)])
def test_window_clock_bounds(a: Fraction, b: Fraction, lo_closed: bool, hi_closed: bool) -> None:
    """G_⟨a,b⟩ ≤ 2⌈b/(b−a)⌉ clocks; dense F_⟨a,b⟩ 2 per group, ≤ 2⌈b/(b−a)⌉ groups."""
    from grammar.ast import Interval

    iv = Interval(Fraction(a), Fraction(b), lo_closed, hi_closed)
    k = math.ceil(Fraction(b) / (Fraction(b) - Fraction(a)))
    [g] = translate(G(iv, Prop("p"))).components
    assert isinstance(g, GWindows) and g.nslots <= 2 * k
    [f] = translate(F(iv, Prop("p")), dense=True).components
    assert isinstance(f, FGroups) and f.k <= 2 * k and f.nslots == 2 * f.k
    [lat] = translate(F(iv, Prop("p"))).components
    assert isinstance(lat, FLattice) and isinstance(lat.symbolic, FGroups)
    tba = to_tba(translate(G(iv, Prop("p"))))
    assert tba.num_clocks <= 2 * k
    assert to_tba(translate(F(iv, Prop("p")))).num_clocks <= 4 * k


def test_untimed_formulas_have_no_clocks() -> None:
    rng = random.Random(11)
    for _ in range(100):
        f = random_formula(rng, 3, ("p", "q"), 4, untimed=True)
        assert to_tba(translate(f)).num_clocks == 0


def test_clock_count_is_the_sum_of_the_table() -> None:
    table = {NextComp: 1, UntilOldest: 1, UntilYoungest: 1, ReleaseComp: 1}
    rng = random.Random(5)
    for _ in range(100):
        net = translate(random_formula(rng, 3, ("p", "q"), 4))
        for c in net.symbolic:
            if isinstance(c, (GWindows, FGroups)):
                assert c.iv.hi is not None
                k = math.ceil(Fraction(c.iv.hi, c.iv.hi - c.iv.lo))
                assert c.nslots == 2 * (k if isinstance(c, GWindows) else 2 * k)
            else:
                assert c.nslots <= table[type(c)]
        if location_bound(net) <= 300:
            assert to_tba(net).num_clocks <= sum(c.nslots for c in net.symbolic)


@pytest.mark.parametrize(
    ("text", "locations", "clocks", "sets"),
    [
        ("p U q", 3, 0, 1),
        ("G F p", 3, 0, 1),
        ("G (p -> F[0,2] q)", 3, 1, 0),
        ("G !obs & F[0,50] (green & F[0,20] blue)", 4, 2, 0),
        ("F[1,2] p", 3, 1, 0),  # fires once, at time 0: the global clock t
        ("G[1,2] p", 3, 1, 0),
        ("p U[1,2] q", 5, 1, 1),
        ("F[1,2] p1 & F[1,2] p2 & F[1,2] p3 & F[1,2] p4 & F[1,2] p5", 33, 1, 0),  # E_5
        ("G[1,2] p1 & G[1,2] p2 & G[1,2] p3 & G[1,2] p4 & G[1,2] p5", 3, 1, 0),  # A_5
        ("G (q -> F[1,2] p)", 18, 8, 0),  # 4 groups
        ("G (q -> G[1,2] p)", 6, 4, 0),  # 2 windows
        ("G (q -> F(3,4) p)", 66, 16, 0),  # 8 groups
        ("G (q -> G(3,4) p)", 18, 8, 0),  # 4 windows
        ("!((G F p & G F q) -> G (r -> F[100,1000] s))", 13, 2, 3),
    ],
)
def test_tba_sizes(text: str, locations: int, clocks: int, sets: int) -> None:
    tba = to_tba(translate(parse(text)))
    assert (tba.num_locations, tba.num_clocks, tba.num_acceptance_sets) == (
        locations, clocks, sets,
    ), tba.summary()
    assert tba.num_locations <= location_bound(translate(parse(text)))


def test_constants_are_scaled_exactly() -> None:
    from grammar.ast import Interval

    third = Interval(Fraction(0), Fraction(1, 3), True, True)
    net = translate(And(F(third, Prop("p")), parse("G (q -> G[0,0.5] r)")))
    assert net.scale == 6 and net.max_constant() == Fraction(1, 2)
    tba = to_tba(net)
    assert sorted(tba.max_constants().values()) == [Fraction(1, 3), Fraction(1, 2)]
    assert tba.time_scale() == 6
    assert all(c.bound.denominator == 1 for e in tba.scaled(6).edges for c in e.clock_guard)


# ------------------------------------------------------------------ network interface


def test_network_interface() -> None:
    net = translate(parse("G (p -> F[0,2] q)"))
    [s0] = net.initial()
    assert isinstance(s0, NetState) and not s0.started
    with pytest.raises(WordError):
        net.step(s0, frozenset({"p"}), Fraction(1))
    [(s1, acc)] = net.step(s0, frozenset({"p"}), 0)
    assert s1.started and acc == frozenset()
    assert hash(s1) == hash(NetState(True, s1.parts))
    with pytest.raises(WordError):
        net.step(s1, frozenset(), 0)
    assert net.step(s1, frozenset(), Fraction(3)) == ()
    # the same call is answered from the memo; a second network answers identically
    assert net.step(s1, frozenset({"q"}), 2) is net.step(s1, frozenset({"q"}), Fraction(2))
    other = translate(parse("G (p -> F[0,2] q)"))
    [o0] = other.initial()
    [(o1, _)] = other.step(o0, frozenset({"p"}), 0)
    assert o1 == s1 and other.step(o1, frozenset({"q"}), 2) == net.step(s1, frozenset({"q"}), 2)
    # letters may hold propositions the formula does not mention
    assert net.step(s1, frozenset({"q", "zzz"}), 2) == net.step(s1, frozenset({"q"}), 2)


def test_ages_are_capped_and_idle_clocks_none() -> None:
    net = translate(parse("G (p -> F[0,2] q)"))
    [s0] = net.initial()
    [(s, _)] = net.step(s0, frozenset({"p"}), 0)
    [(t, _)] = net.step(s, frozenset({"p"}), Fraction(1, 2))
    f_state = t.parts[-1]
    assert f_state == (1, (Fraction(1, 2),))
    idle = [(s2, a) for s2, a in net.step(t, frozenset({"q"}), 1) if s2.parts[-1][0] == 0]
    assert idle and idle[0][0].parts[-1] == (0, (None,))
    g = translate(parse("G[0,10] p & F[20,inf) q"))
    [g0] = g.initial()
    [(g1, _)] = g.step(g0, frozenset({"p"}), 0)
    succ = g.step(g1, frozenset({"p"}), 100)
    ages = {a for st, _ in succ for _, (a,) in st.parts if a is not None}
    assert ages and ages <= {0, 11, 21}


def test_step_is_deterministic() -> None:
    f = parse("G (p -> F[1,3] q) & G (q -> F[0,2] !q) & G F p")
    net = translate(f)
    rng = random.Random(1)
    for _ in range(20):
        w = random_lasso(rng, ("p", "q"), max_prefix=6, max_loop=6)
        [s] = net.initial()
        frontier = [st for st, _ in net.step(s, w.letters[0], 0)]
        for k in range(1, 12):
            nxt = []
            for st in frontier:
                nxt += [t for t, _ in net.step(st, w.letter_at(k), w.time_at(k) - w.time_at(k - 1))]
            frontier = list(dict.fromkeys(nxt))
    again = translate(f)
    [s] = again.initial()
    assert [t for t, _ in again.step(s, frozenset({"p"}), 0)] == [
        t for t, _ in net.step(net.initial()[0], frozenset({"p"}), 0)
    ]


# ------------------------------------------------------------------ budgets


def test_budgets() -> None:
    f = parse("G (p -> F(3,4) q) & G (q -> F(2,3) p)")
    with pytest.raises(BudgetExceededError) as err:
        to_tba(translate(f), budget=Budget(max_locations=10))
    assert err.value.budget == "max_locations" and err.value.limit == 10
    with pytest.raises(BudgetExceededError) as err:
        to_tba(translate(f), budget=Budget(max_edges=10))
    assert err.value.budget == "max_edges"
    with pytest.raises(BudgetExceededError) as err:
        to_tba(translate(f), budget=Budget(max_clocks=5))
    assert err.value.budget == "max_clocks"
    with pytest.raises(BudgetExceededError) as err:
        translate(parse("G(3,4) p"), budget=Budget(max_clocks=5))
    assert err.value.budget == "max_clocks"
    with pytest.raises(BudgetExceededError) as err:
        translate(parse("X X X p"), budget=Budget(max_components=2))
    assert err.value.budget == "max_components"
    wide = " & ".join(f"(p{i} | q{i} | X r{i})" for i in range(12))
    with pytest.raises(BudgetExceededError) as err:
        to_tba(translate(parse(wide)))
    assert err.value.budget == "max_dnf_terms"
    net = translate(f, budget=Budget(max_states=3))
    [s] = net.initial()
    with pytest.raises(BudgetExceededError) as err:
        frontier = [s]
        for k in range(10):
            frontier = [t for st in frontier
                        for t, _ in net.step(st, frozenset({"p", "q"}), 0 if k == 0 else 1)]
    assert err.value.budget == "max_states"


# ------------------------------------------------------------------ untimed fragment vs Spot


def to_spot(f: Formula) -> str:
    """The LTL text of an untimed formula for Spot (WX is X on infinite words)."""
    match f:
        case BoolConst(v):
            return "true" if v else "false"
        case Prop(name):
            return name
        case Not(a):
            return f"!({to_spot(a)})"
        case And(a, b):
            return f"({to_spot(a)}) & ({to_spot(b)})"
        case Or(a, b):
            return f"({to_spot(a)}) | ({to_spot(b)})"
        case Implies(a, b):
            return f"({to_spot(a)}) -> ({to_spot(b)})"
        case Iff(a, b):
            return f"({to_spot(a)}) <-> ({to_spot(b)})"
        case Next(_, a) | WeakNext(_, a):
            return f"X({to_spot(a)})"
        case F(_, a):
            return f"F({to_spot(a)})"
        case G(_, a):
            return f"G({to_spot(a)})"
        case Until(_, a, b):
            return f"({to_spot(a)}) U ({to_spot(b)})"
        case Release(_, a, b):
            return f"({to_spot(a)}) R ({to_spot(b)})"
    raise TypeError(f)


def test_untimed_against_spot() -> None:
    spot = pytest.importorskip("spot")
    from planner.automata.formats.hoa import to_hoa

    rng = random.Random(42)
    checked = 0
    for _ in range(120):
        f = random_formula(rng, 3, ("p", "q", "r"), 4, untimed=True)
        for net in (translate(f), translate(f, dense=True)):
            aut = spot.automaton(to_hoa(to_tba(net)))
            ref = spot.translate(to_spot(f))
            assert spot.are_equivalent(aut, ref), (f, ref.exclusive_word(aut))
        checked += 1
    assert checked >= 100


# ------------------------------------------------------------------ 2^T oracle, trigger choice


def _oracle_step(net: Network, state: NetState, letter: frozenset[str], delay: Fraction) -> list[
    tuple[NetState, frozenset[int]]
]:
    """Every trigger set, every combination of alternatives: the brute-force step."""
    import itertools

    sk = net.skeletons
    parts = state.parts
    if state.started:
        d = Fraction(delay) * net.scale
        parts = tuple(c.advance(p, d) for c, p in zip(net.components, parts, strict=True))

    def sat(req: tuple[int, ...], trig: frozenset[int]) -> bool:
        return any(t.pos <= letter and not (t.neg & letter) and t.trig <= trig
                   for t in sk.sym_dnf(req))

    out = []
    n = len(net.components)
    for bits in itertools.product((False, True), repeat=n):
        trig = frozenset(k for k in range(n) if bits[k])
        if not state.started and not sat((net.root,), trig):
            continue
        choices = [c.alternatives(p, bits[k]) for k, (c, p) in
                   enumerate(zip(net.components, parts, strict=True))]
        for combo in itertools.product(*choices):
            if all(sat(alt.req, trig) for alt in combo):
                acc = frozenset(c.acceptance for c, alt in zip(net.components, combo, strict=True)
                                if alt.accepting and c.acceptance is not None)
                out.append((NetState(True, tuple(alt.state for alt in combo)), acc))
    return out


def test_trigger_choice_against_the_power_set_oracle() -> None:
    """The top-down DNF choice (with dominance pruning) accepts exactly what 2^T accepts."""
    from planner.automata.membership import accepting_cycle_exists, network_accepts

    rng = random.Random(99)
    checked = 0
    while checked < 150:
        f = random_formula(rng, 3, ("p", "q"), 3)
        net = translate(f)
        if not 1 <= net.num_components <= 4:
            continue
        for _ in range(2):
            w = random_lasso(rng, ("p", "q"))
            first = _oracle_step(net, net.initial()[0], w.letters[0], Fraction(0))
            roots = [(0, s) for s, _ in first]

            def succ(node: tuple[int, NetState], w: LassoWord = w, net: Network = net) -> list[
                tuple[tuple[int, NetState], frozenset[int]]
            ]:
                p, st = node
                q = p + 1 if p + 1 < len(w) else w.loop_start
                return [((q, t), a) for t, a in _oracle_step(net, st, w.letters[q],
                                                             w.delay_after(p))]

            oracle = accepting_cycle_exists(roots, succ, net.num_acceptance_sets)
            assert oracle == network_accepts(net, w) == holds(f, w), (f, w)
            checked += 1
