"""The project's own Büchi emptiness check (planner.automata.emptiness) on exports read back.

The TChecker export is non-Zeno by default, so the plain accepting-cycle check
that ``tck-liveness`` performs answers for timed words on it:

* ``F[0,50] p & G !p`` and 21 more unsatisfiable formulas: empty;
* 20 satisfiable formulas: not empty (each with a lasso word the exact
  evaluator accepts, found by a seeded search: satisfiability is not assumed);
* the plain export of ``F[0,50] p & G !p`` has a Zeno accepting cycle: the plain
  check finds it (the problem the non-Zeno default addresses), the non-Zeno
  check does not;
* random TBAs: a word accepted by membership means not empty, and the plain check
  of the non-Zeno export agrees with the non-Zeno check of the automaton.
"""

from __future__ import annotations

import random
from fractions import Fraction as Q

import pytest

from grammar import parse
from planner.automata import to_tba, translate
from planner.automata.emptiness import check, is_empty
from planner.automata.formats import export, read
from planner.automata.formats.tchecker import from_tchecker, to_tchecker
from planner.automata.formats.zeno import has_time_progress, with_time_progress
from planner.automata.membership import accepts
from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
from planner.errors import BudgetExceededError
from planner.logic.semantics import holds
from tests.planner.formulas import random_lasso
from tests.planner.test_formats import _random_tba

UNSATISFIABLE = [
    "F[0,50] p & G !p",
    "p & !p",
    "F[0,5] p & G[0,10] !p",
    "G p & F !p",
    "F[2,3] p & G[0,4] !p",
    "G[0,5] p & F[0,3] !p",
    "G (p -> F[0,2] q) & F p & G !q",
    "(p U[0,5] q) & G !q",
    "F G p & G F !p",
    "G F p & F G !p",
    "F[0,3] (p & q) & G (p -> !q)",
    "F[0,2] p & F[0,2] !p & G (p -> G p) & G (!p -> G !p)",
    "X[0,1] p & X[2,3] p",
    "X[0,1] p & X[0,1] !p",
    "(p U[0,2] q) & G[0,3] !q",
    "G[0,10] (p & !q) & F[0,5] q",
    "F[3,4] p & G[0,5) !p",
    "!F[0,5] p & F[1,2] p",
    "G (p <-> !p)",
    "F[0,1] p & G (p -> X false)",
    "G !p & (q U p)",
    "F[0,10] (p & G[0,1] !p)",
]

SATISFIABLE = [
    "F[0,50] p",
    "G F p",
    "G (p -> F[0,2] q) & F p",
    "p U[0,5] q",
    "F[2,3] p & G[0,1] !p",
    "G[0,5] p & F[6,7] !p",
    "F G p",
    "G (p -> F[0,1] q) & G (q -> G[0,5] !p) & F p",
    "X[1,2] p",
    "X[0,1] p & X[0,2] !q",
    "F[0,2] p & F[0,2] !p",
    "G[0,10] !q & F[11,12] q",
    "(p U[0,2] q) & G[0,1] !q",
    "!F[0,5] p & F[6,8] p",
    "G (p -> X !p) & G F p",
    "F[0,10] (p & G(0,1] !p)",
    "G F p & G F !p",
    "F[3,4] p & G[0,3) !p",
    "G (q -> F[0,3] p) & G F q",
    "F[0,1] (p & F[1,2] (q & F[0,1] p))",
]


def _tba(text: str) -> TBA:
    return to_tba(translate(parse(text), dense=True))


def _witness(text: str, tries: int = 4000) -> bool:
    """A lasso word satisfying ``text`` (seeded search), checked by the exact evaluator."""
    f = parse(text)
    rng = random.Random(text)
    for _ in range(tries):
        w = random_lasso(rng, ("p", "q"), max_prefix=6, max_loop=3,
                         delays=(Q(1, 2), Q(1), Q(2), Q(5)))
        if holds(f, w):
            return True
    return False


def test_the_issue_formula_is_empty_only_without_zeno_runs() -> None:
    a = _tba("F[0,50] p & G !p")
    plain = from_tchecker(to_tchecker(a, non_zeno=False))
    default = from_tchecker(to_tchecker(a))
    # tck-liveness's question (an accepting cycle, Zeno or not) on the plain export: yes
    zeno = check(plain, non_zeno=False)
    assert not zeno.empty and zeno.cycle
    # ... on the default (non-Zeno) export: no; and the non-Zeno check agrees on both
    assert check(default, non_zeno=False).empty
    assert check(plain).empty and check(a).empty
    assert not check(a, non_zeno=False).empty  # the Zeno self-loop guarded by t <= 50


@pytest.mark.parametrize("text", UNSATISFIABLE)
def test_unsatisfiable_formulas_export_empty_automata(text: str) -> None:
    a = _tba(text)
    back = from_tchecker(to_tchecker(a))
    assert check(back, non_zeno=False).empty, text
    assert check(a).empty  # the non-Zeno check of the automaton itself agrees
    assert not _witness(text, tries=200)  # (a sanity check only: the proof is the check)


@pytest.mark.parametrize("text", SATISFIABLE)
def test_satisfiable_formulas_export_non_empty_automata(text: str) -> None:
    assert _witness(text), text  # satisfiable indeed
    a = _tba(text)
    back = from_tchecker(to_tchecker(a))
    result = check(back, non_zeno=False)
    assert not result.empty and result.cycle, text
    assert not check(a).empty


def test_json_and_uppaal_say_which_automaton_they_hold() -> None:
    a = _tba("F[0,50] p & G !p")
    assert not has_time_progress(read(export(a, "json"), "json"))
    nz = read(export(a, "json", non_zeno=True), "json")
    assert has_time_progress(nz) and nz == with_time_progress(a)
    assert check(nz, non_zeno=False).empty and not check(a, non_zeno=False).empty
    assert '"non_zeno": true' in export(a, "json", non_zeno=True)
    assert "// time progress: yes" in export(a, "uppaal")
    assert "// time progress: no" in export(a, "uppaal", non_zeno=False)
    assert "c___zeno &gt;= 1" in export(a, "uppaal")
    hoa = export(_tba("G F p"), "hoa", non_zeno=True)
    assert 'time-progress: "untimed' in hoa and read(hoa, "hoa").clocks == ()


def test_random_tbas_agree_with_membership() -> None:
    """A word accepted means not empty; the non-Zeno export's plain check is the
    non-Zeno check; non-Zeno non-empty implies plain non-empty."""
    rng = random.Random(7)
    delays = (Q(1, 2), Q(1), Q(3, 2), Q(2))
    verdicts = {True: 0, False: 0}
    witnessed = 0
    for _ in range(60):  # 23 empty, 37 not, 21 witnessed with this seed: all checks bite
        a = _random_tba(rng)
        nz = check(a)
        verdicts[nz.empty] += 1
        assert check(from_tchecker(to_tchecker(a)), non_zeno=False).empty == nz.empty
        if not nz.empty:
            assert not check(a, non_zeno=False).empty
        for _ in range(8):
            if accepts(a, random_lasso(rng, a.props, delays=delays)):
                assert not nz.empty, a
                witnessed += 1
                break
    assert verdicts[True] >= 10 and verdicts[False] >= 10 and witnessed >= 10


def test_zeno_only_cycles_and_budget() -> None:
    # a self-loop that may only be taken while x < 1, x never reset: Zeno only
    x = ClockConstraint("x", "<", Q(1))
    a = TBA((Location(0, "l0"),), (0,), ("x",), (),
            (Edge(0, 0, LetterGuard.TRUE, (x,), (), frozenset({0})),), 1)
    assert check(a).empty and not check(a, non_zeno=False).empty
    # resetting x each time makes time divergence possible
    b = TBA(a.locations, a.initial, a.clocks, (),
            (Edge(0, 0, LetterGuard.TRUE, (x,), ("x",), frozenset({0})),), 1)
    assert not is_empty(b)
    # a false letter guard is never taken; an invariant x <= 0 stops time
    c = TBA(a.locations, a.initial, a.clocks, (),
            (Edge(0, 0, LetterGuard.FALSE, (), (), frozenset({0})),), 1)
    assert is_empty(c, non_zeno=False)
    d = TBA((Location(0, "l0", (ClockConstraint("x", "<=", Q(0)),)),), (0,), ("x",), (),
            (Edge(0, 0, LetterGuard.TRUE, (), ("x",), frozenset({0})),), 1)
    assert is_empty(d, non_zeno=False)  # delays must be positive, the invariant says 0
    with pytest.raises(BudgetExceededError, match="zone graph"):
        check(_tba("G (p -> F[0,2] q) & F[0,50] p"), max_nodes=5)
