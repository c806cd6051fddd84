"""The exact lasso semantics and the finite-prefix verdicts: hand cases and identities."""

from __future__ import annotations

import random
from decimal import Decimal
from fractions import Fraction
from functools import cache

import pytest

from grammar import parse
from grammar.ast import (
    FULL,
    Always,
    And,
    BoolConst,
    Eventually,
    Formula,
    Iff,
    Implies,
    Interval,
    Next,
    Not,
    Or,
    Prop,
    Release,
    Until,
    WeakNext,
    children,
)
from grammar.normal_forms import core, negate, nnf
from planner.errors import PlannerError, WordError
from planner.logic.semantics import (
    FiniteEvaluator,
    LassoEvaluator,
    Verdict,
    evaluate_finite,
    finite_truth_vector,
    holds,
    truth_vector,
)
from planner.logic.words import FiniteWord, LassoWord, as_time
from tests.planner.formulas import random_formula, random_interval, random_lasso

PROPS = ("p", "q", "r")
E: frozenset[str] = frozenset()


def H(text: str, w: LassoWord) -> bool:
    return holds(parse(text), w)


def I(  # noqa: E743
    lo: int | str, hi: int | str | None, lo_closed: bool = True, hi_closed: bool = True
) -> Interval:
    return Interval(
        Fraction(lo), None if hi is None else Fraction(hi), lo_closed, hi_closed and hi is not None
    )


# ====================================================================== words


def test_lasso_word_constructors_agree() -> None:
    a = LassoWord([{"p"}, set(), {"q"}], [0, "2.5", 4], loop_start=1, period=3)
    b = LassoWord.from_pairs([({"p"}, 0)], [(set(), Fraction(5, 2)), ({"q"}, Decimal("4"))], "3")
    c = LassoWord.from_delays([({"p"}, "2.5")], [(set(), "1.5"), ({"q"}, "1.5")])
    assert a == b == c
    assert a.loop_length == 2 and len(a) == 3
    half = Fraction(1, 2)
    assert [a.time_at(k) for k in range(7)] == [0, 5 * half, 4, 11 * half, 7, 17 * half, 10]
    assert [a.position(k) for k in range(6)] == [0, 1, 2, 1, 2, 1]
    assert a.delay_after(2) == Fraction(3, 2)
    assert a.prefix(4) == FiniteWord([{"p"}, set(), {"q"}, set()], [0, "2.5", 4, "5.5"])
    assert a.propositions() == {"p", "q"}


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: LassoWord([set()], [1], 0, 1), "time 0 is 1"),
        (lambda: LassoWord([set(), set()], [0, 0], 0, 5), "time 1 is 0"),
        (lambda: LassoWord([set(), set(), set()], [0, 2, 1], 0, 5), "time 2 is 1"),
        (lambda: LassoWord([set()], [0], 1, 1), "loop_start 1"),
        (lambda: LassoWord([set()], [0], -1, 1), "loop_start -1"),
        (lambda: LassoWord([set(), set()], [0, 1], 0, 1), "period 1 must exceed"),
        (lambda: LassoWord([set()], [0], 0, 0), "period 0 must exceed"),
        (lambda: LassoWord([], [], 0, 1), "at least one position"),
        (lambda: LassoWord([set()], [0, 1], 0, 1), "1 letters but 2 times"),
        (lambda: LassoWord([set(), set()], [0, 0.5], 0, 1), "time 1 0.5 is a float"),
        (lambda: LassoWord([set()], [0], 0, 1.0), "period 1.0 is a float"),
        (lambda: LassoWord([set()], [True], 0, 1), "time 0 True is a bool"),
        (lambda: LassoWord([set()], ["soon"], 0, 1), "time 0 'soon' is not a number"),
        (lambda: LassoWord([set(), "blue"], [0, 1], 0, 5), "letter 1 'blue' is a string"),
        (lambda: LassoWord([{"a", 3}], [0], 0, 5), "letter 0"),
        (lambda: LassoWord.from_pairs([(set(), 0)], [], 1), "loop of a lasso word"),
        (lambda: LassoWord.from_pairs([(set(), 0, 1)], [(set(), 1)], 1), "entry 0"),
        (lambda: LassoWord.from_delays([(set(), 1)], [(set(), 0)]), "delay 1 is 0"),
        (lambda: LassoWord.from_delays([(set(), -1)], [(set(), 1)]), "delay 0 is -1"),
        (lambda: FiniteWord([set(), set()], [0, 0]), "time 1 is 0"),
        (lambda: FiniteWord([], []), "at least one position"),
        (lambda: FiniteWord.from_delays([set(), set()], []), "2 letters need 1 delays"),
        (lambda: FiniteWord.from_delays([set(), set()], [0]), "delay 0 is 0"),
    ],
)
def test_malformed_words_are_refused(build: object, message: str) -> None:
    with pytest.raises(WordError, match=message) as info:
        build()  # type: ignore[operator]
    assert isinstance(info.value, PlannerError) and isinstance(info.value, ValueError)


def test_times_are_exact() -> None:
    assert as_time("0.1") == Fraction(1, 10)
    assert as_time(Decimal("0.1")) == Fraction(1, 10)
    assert as_time(" 5/2 ") == Fraction(5, 2)
    for bad in (0.1, float("nan"), Decimal("NaN"), "inf", None, [1]):
        with pytest.raises(WordError):
            as_time(bad)


# ====================================================================== hand cases


def test_the_notes_pitfall_loop_starting_late() -> None:
    # F p on (∅,0)(∅,10)(∅,20)·(p,30)^ω: stopping one period past τi + a alone is wrong.
    w = LassoWord.from_pairs([(E, 0), (E, 10), (E, 20)], [({"p"}, 30)], period=1)
    assert H("F p", w) and H("F[0,inf) p", w) and H("F[30,inf) p", w) and H("F(29,inf) p", w)
    assert not H("G !p", w) and not H("F[0,30) p", w) and H("F[0,30] p", w)
    assert H("F(30,31] p", w) and not H("F(30,31) p", w) and H("F[45,inf) p", w)
    assert truth_vector(parse("F[0,10] p"), w) == (False, False, True, True)
    assert truth_vector(parse("!p U p"), w) == (True, True, True, True)
    assert truth_vector(parse("!p U[0,15] p"), w) == (False, False, True, True)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # p at times 0, 3, 6, ... (loop (p,0)(∅,1), period 3): closed/open ends at the boundary.
        ("F[3,4] p", True), ("F(3,4] p", False), ("F[2,3] p", True), ("F[2,3) p", False),
        ("F(2,3) p", False), ("F(2,3] p", True), ("F(3,inf) p", True), ("F[1,2] p", False),
        ("X[1,1.5] !p", True), ("X(1,2] !p", False), ("X[0,1) !p", False),
        ("WX(1,2] p", True), ("WX[1,2] p", False), ("WX[1,2] !p", True),
        ("X X[2,2.5] p", True), ("X X(2,3] p", False),
        ("G[0,inf) F[0,3] p", True), ("G F[0,3) p", True), ("G F[0,2) p", False),
        ("G (p -> F[3,3.5] p)", True),
        ("G[5,8] !p", False), ("G(0,3) !p", True), ("G(0,3] !p", False), ("G[4,5] !p", True),
        # p only at multiples of 3: the large lower bound skips whole copies of the loop.
        ("F[100,101] p", False), ("F[100,102] p", True), ("F[100,102) p", False),
        ("F[99,100) p", True), ("F(99,100) p", False), ("F[1000,1000.5] !p", True),
        ("G[100,102) !p", True), ("G[100,102] !p", False), ("F[1000000,1000001] p", False),
    ],
)
def test_interval_ends_at_the_exact_boundary(text: str, expected: bool) -> None:
    w = LassoWord.from_pairs([], [({"p"}, 0), (E, 1)], period=3)
    assert H(text, w) is expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # a,b,a,c,... delays 1,2,1,2 (loop of 2 after a prefix of 2): a(0) b(1) a(3) c(4) a(6) c(7)
        ("a U b", True), ("a U[1,1.5] b", True), ("a U[0,1) b", False), ("(a | b) U[3,4] c", True),
        ("(a | b) U[3,4) c", False), ("a U c", False), ("true U[4,5] c", True),
        ("!c U[0,1] b", True), ("a R[0,2] !c", True), ("false R[0,4] !c", False),
        ("false R[0,4) !c", True), ("c R !b", False), ("X b R !c", True),
        ("X c R (!c & !b)", False),
        ("G[3,inf) (a <-> !c)", True), ("G(1,inf) !b", True), ("G[1,inf) !b", False),
        ("F[6,6.5] a & F[7,7.5] c & G[7,inf) (a | c)", True), ("a -> X[1,1.5] b", True),
        ("G (c -> X[2,2.5] a)", True), ("G (c -> X(2,3] a)", False),
        ("G (c -> WX[0,1] false)", True),
        ("G F c & F G (a | c) & G !b -> false", True), ("X(0,1] X(1,2] (a U[0,0.5] false)", False),
        ("F[2,inf) (a U[1,inf) c)", True), ("F[2,inf) (a U(1,inf) c)", False),
        ("F[2,inf) (a U(0.5,2) c)", True), ("G[2,inf) (a R[0,3] !b)", True),
    ],
)
def test_operators_on_a_lasso(text: str, expected: bool) -> None:
    w = LassoWord.from_delays([({"a"}, 1), ({"b"}, 2)], [({"a"}, 1), ({"c"}, 2)])
    assert H(text, w) is expected


def test_next_at_the_end_of_the_loop_wraps() -> None:
    w = LassoWord.from_pairs([(E, 0)], [({"p"}, 1), ({"q"}, 2)], period=5)
    # From q at time 2 the next position is p at time 6: delay 4.
    assert truth_vector(parse("X[4,4.5] p"), w) == (False, False, True)
    assert truth_vector(parse("X[0,4) p"), w) == (True, False, False)
    assert truth_vector(parse("WX[0,4) q"), w) == (False, True, True)
    assert truth_vector(parse("WX(1,4) false"), w) == (True, True, True)
    assert truth_vector(parse("WX[0,1] q"), w) == (False, True, True)


PAPER = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"
LABELS = {5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}}


def _run(regions: list[int], loop: list[int]) -> LassoWord:
    """Regions visited every 5 s from time 0, then ``loop`` repeated."""
    letters = [(LABELS.get(r, set()), 5) for r in regions]
    return LassoWord.from_delays(letters, [(LABELS.get(r, set()), 5) for r in loop])


def test_the_papers_run_satisfies_the_papers_formula() -> None:
    # (π1,0)(π2,5)(π3,10)(π4,15)(π5,20)(π12,25)(π13,30)(π14,35)(π11,40)(π12,45)(π5,50),
    # closed by the cycle 5 -> 12 -> 5: loop (12,55)(5,60), period 10.
    w = _run([1, 2, 3, 4, 5, 12, 13, 14, 11, 12, 5], [12, 5])
    assert w.loop_start == 11 and w.times[11:] == (55, 60) and w.period == 10
    assert holds(parse(PAPER), w)
    assert holds(parse("F[35,36) green & F[50,51) blue & !F[0,35) green"), w)
    # The paper's own until (φ also at the witness) is φ U (φ & ψ).
    assert holds(parse("!green U (!green & green)"), w) is False
    assert holds(parse("!green U green"), w)
    assert not holds(parse("F[0,34] green"), w)
    assert not holds(parse("F[0,50] (green & F[0,15) blue)"), w)
    obs = _run([1, 2, 3, 4, 5, 6, 7], [8])
    assert not holds(parse("G !obs"), obs)


def test_the_fastest_plan_meets_green_at_25_and_blue_at_40() -> None:
    w = _run([1, 8, 9, 16, 15, 14, 11, 12], [5, 12])
    assert holds(parse(PAPER), w)
    assert holds(parse("F[0,25] green & !F[0,25) green & F[0,40] blue & !F[0,40) blue"), w)
    vec = truth_vector(parse("green & F[0,20] blue"), w)
    assert [i for i, v in enumerate(vec) if v] == [5]
    assert w.times[5] == 25 and w.letters[8] == {"blue"} and w.times[8] == 40
    assert holds(parse("F[0,30] (green & F[0,15] blue)"), w)
    assert not holds(parse("F[0,30] (green & F[0,15) blue)"), w)


def test_equal_subformulas_are_evaluated_once() -> None:
    f = parse("(F[0,5] (p U q) & G (p U q)) | X (F[0,5] (p U q))")
    ev = LassoEvaluator(random_lasso(random.Random(1), PROPS))
    ev.holds(f)
    # p, q, p U q, F[0,5](p U q), G(p U q), the &, X(...), the |: 8 distinct subformulas.
    assert len(ev._memo) == 8
    ev.holds(parse("p U q"))
    assert len(ev._memo) == 8


def test_long_words_and_large_formulas_evaluate() -> None:
    # Its speed is measured by bench/semantics.py; here: it finishes and agrees with NNF.
    rng = random.Random(3)
    w = random_lasso(rng, PROPS, max_prefix=200, max_loop=150, delays=(1, 2, Fraction(1, 3)))
    f = parse(
        "G[0,inf) (p -> F[0,40] (q & G[2,30] !r)) & (p U[50,inf) (q R r)) "
        "& G F[100,200] (p & X[0,1] q) & F[0,1000] (r U[900,1000] (G[0,10] p | !q))"
        " & G (q -> (p U[3,9) r) | F[2,inf) G[0,5] !p) & X[0,inf) (WX[0,1] p U G F p)"
    )
    ev = LassoEvaluator(w)
    assert ev.vector(f) == ev.vector(nnf(f))


def test_deep_formulas_do_not_recurse() -> None:
    f: Formula = Prop("p")
    for k in range(300):
        f = Next(FULL, f) if k % 2 else Until(I(0, 3), Prop("q"), f)
    w = LassoWord.from_delays([], [({"p"}, 1), ({"q"}, 1)])
    assert isinstance(holds(f, w), bool)
    assert evaluate_finite(f, w.prefix(5)) in set(Verdict)


def test_bad_arguments() -> None:
    with pytest.raises(TypeError):
        holds(parse("p"), FiniteWord([set()], [0]))  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        evaluate_finite(parse("p"), LassoWord([set()], [0], 0, 1))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="not a formula: 'p'"):
        holds(And(Prop("p"), "p"), LassoWord([set()], [0], 0, 1))  # type: ignore[arg-type]


# ====================================================================== identities


def _cases(seed: int, count: int, max_const: int = 4) -> list[tuple[Formula, Formula, LassoWord]]:
    rng = random.Random(seed)
    step = Fraction(1, 2)
    out = []
    for _ in range(count):
        f = random_formula(rng, 2, PROPS, max_const, step=step)
        g = random_formula(rng, 2, PROPS, max_const, step=step)
        w = random_lasso(rng, PROPS, delays=(1, 2, 3, Fraction(1, 2), Fraction(5, 2)))
        out.append((f, g, w))
    return out


def test_interval_splitting() -> None:
    rng = random.Random(11)
    for f, _, w in _cases(1, 300):
        a, b = sorted(rng.sample(range(0, 9), 2))
        c = rng.choice([None, b + rng.randint(1, 4)])
        lc, rc = rng.random() < 0.5, rng.random() < 0.5
        whole = Eventually(I(a, c, lc, rc), f)
        for mid_closed_left in (True, False):
            left = Eventually(I(a, b, lc, mid_closed_left), f)
            right = Eventually(I(b, c, not mid_closed_left, rc), f)
            ev = LassoEvaluator(w)
            assert ev.vector(whole) == ev.vector(Or(left, right)), (whole, w)
            glob = Always(I(a, c, lc, rc), f)
            gl, gr = Always(left.interval, f), Always(right.interval, f)
            assert ev.vector(glob) == ev.vector(And(gl, gr)), (glob, w)


def test_until_and_release_decomposition() -> None:
    rng = random.Random(12)
    for f, g, w in _cases(2, 300):
        kind = rng.choice(["[a,b]", "[a,b)", "(a,b]", "(a,b)"])
        i = random_interval(rng, 6, Fraction(1, 2), kind=kind)
        if i.lo == 0:
            continue
        assert i.hi is not None
        tail = Interval(i.lo, None, i.lo_closed, False)
        ev = LassoEvaluator(w)
        u = ev.vector(Until(i, f, g))
        assert u == ev.vector(And(Eventually(i, g), Until(tail, f, g))), (i, f, g, w)
        r = ev.vector(Release(i, f, g))
        assert r == ev.vector(Or(Always(i, g), Release(tail, f, g))), (i, f, g, w)


def test_dualities_and_normal_forms() -> None:
    rng = random.Random(13)
    t, ff = BoolConst(True), BoolConst(False)
    for f, g, w in _cases(3, 300):
        i = random_interval(rng, 4, Fraction(1, 2))
        ev = LassoEvaluator(w)
        assert ev.vector(Always(i, f)) == ev.vector(Not(Eventually(i, Not(f))))
        assert ev.vector(Eventually(i, f)) == ev.vector(Until(i, t, f))
        assert ev.vector(Always(i, f)) == ev.vector(Release(i, ff, f))
        assert ev.vector(Release(i, f, g)) == ev.vector(Not(Until(i, Not(f), Not(g))))
        assert ev.vector(WeakNext(i, f)) == ev.vector(Not(Next(i, Not(f))))
        assert ev.vector(Implies(f, g)) == ev.vector(Or(Not(f), g))
        assert ev.vector(Iff(f, g)) == ev.vector(And(Implies(f, g), Implies(g, f)))
        h = Until(i, f, g)
        vec = ev.vector(h)
        assert ev.vector(nnf(h)) == vec and ev.vector(core(h)) == vec
        assert ev.vector(negate(h)) == tuple(not x for x in vec)
        assert ev.vector(nnf(f)) == ev.vector(f) == ev.vector(core(f))
        assert ev.vector(negate(f)) == tuple(not x for x in ev.vector(f))


def _scale(f: Formula, c: Fraction) -> Formula:
    """``f`` with every interval bound multiplied by ``c``."""
    kids = [_scale(k, c) for k in children(f)]
    interval = getattr(f, "interval", None)
    if interval is None:
        return type(f)(*kids) if kids else f  # type: ignore[call-arg]
    hi = None if interval.hi is None else interval.hi * c
    scaled = Interval(interval.lo * c, hi, interval.lo_closed, interval.hi_closed)
    return type(f)(scaled, *kids)  # type: ignore[call-arg]


def _reshape(w: LassoWord, copies: int, shift: int) -> LassoWord:
    """The same infinite word with the loop unrolled ``copies`` times after ``shift`` more."""
    k = w.loop_start + (shift + copies) * w.loop_length
    letters = [w.letter_at(j) for j in range(k)]
    times = [w.time_at(j) for j in range(k)]
    return LassoWord(letters, times, w.loop_start + shift * w.loop_length, copies * w.period)


def test_time_scaling_and_representation_do_not_matter() -> None:
    rng = random.Random(14)
    for f, _, w in _cases(4, 200, max_const=8):
        c = rng.choice([Fraction(1, 3), Fraction(2), Fraction(7, 2)])
        scaled = LassoWord(w.letters, [t * c for t in w.times], w.loop_start, w.period * c)
        vec = truth_vector(f, w)
        assert truth_vector(_scale(f, c), scaled) == vec, (f, w, c)
        other = _reshape(w, rng.randint(1, 3), rng.randint(0, 2))
        ovec = truth_vector(f, other)
        # Stored position j of `other` is unrolled position j of `w`.
        assert ovec == tuple(vec[w.position(j)] for j in range(len(other))), (f, w, other)


def test_untimed_formulas_ignore_time() -> None:
    rng = random.Random(15)
    for _ in range(200):
        f = random_formula(rng, 3, PROPS, 0, untimed=True)
        w = random_lasso(rng, PROPS)
        times = [Fraction(0)]
        for _ in range(len(w) - 1):
            times.append(times[-1] + rng.choice([Fraction(1, 7), Fraction(5), Fraction(1)]))
        other = LassoWord(w.letters, times, w.loop_start, times[-1] - times[w.loop_start] + 1)
        assert truth_vector(f, w) == truth_vector(f, other)


def _naive(w: LassoWord, horizon: int):  # type: ignore[no-untyped-def]
    """A brute-force evaluator on the unrolled word, scanning at most ``horizon`` positions."""

    @cache
    def at(f: Formula, k: int) -> bool:
        match f:
            case BoolConst(v):
                return v
            case Prop(name):
                return name in w.letter_at(k)
            case Not(a):
                return not at(a, k)
            case And(a, b):
                return at(a, k) and at(b, k)
            case Or(a, b):
                return at(a, k) or at(b, k)
            case Implies(a, b):
                return not at(a, k) or at(b, k)
            case Iff(a, b):
                return at(a, k) == at(b, k)
            case Next(i, a):
                return i.contains(w.time_at(k + 1) - w.time_at(k)) and at(a, k + 1)
            case WeakNext(i, a):
                return not i.contains(w.time_at(k + 1) - w.time_at(k)) or at(a, k + 1)
            case Eventually(i, a):
                return at(Until(i, BoolConst(True), a), k)
            case Always(i, a):
                return not at(Until(i, BoolConst(True), Not(a)), k)
            case Release(i, a, b):
                return not at(Until(i, Not(a), Not(b)), k)
            case Until(i, a, b):
                for j in range(k, k + horizon):
                    d = w.time_at(j) - w.time_at(k)
                    if i.above(d):
                        return False
                    if i.contains(d) and at(b, j):
                        return True
                    if not at(a, j):
                        return False
                return False
        raise TypeError(f)

    return at


def test_against_a_brute_force_unrolling() -> None:
    """Large lower bounds (whole loop copies skipped) vs scanning a long unrolled word."""
    rng = random.Random(16)
    checked = 0
    for n in range(150):
        f = random_formula(rng, 3, PROPS, 12 if n % 2 else 4, step=Fraction(1, 2))
        w = random_lasso(rng, PROPS, max_prefix=3, max_loop=3, delays=(1, 2, Fraction(1, 2)))
        at = _naive(w, horizon=len(w) + 40 * w.loop_length + 100)
        assert truth_vector(f, w) == tuple(at(f, k) for k in range(len(w))), (f, w)
        checked += len(w)
    assert checked > 300


# ====================================================================== finite prefixes


def V(text: str, w: FiniteWord) -> Verdict:
    return evaluate_finite(parse(text), w)


S, X_, U = Verdict.SATISFIED, Verdict.VIOLATED, Verdict.UNDETERMINED


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # Word: ∅@0, obs@2, green@5, ∅@9 (last position, time 9).
        ("F[0,5] green", S), ("F[0,5) green", X_), ("F[6,9] green", X_), ("F[6,10] green", U),
        ("F[0,9] !green & F[9,9.5] !obs", S), ("F[10,inf) green", U), ("F(9,10) !obs", U),
        ("G !obs", X_), ("G[3,9] !obs", S), ("G[3,9) !obs", S), ("G[3,10) !obs", U),
        ("G[0,2) !obs", S), ("X[2,3) obs", S), ("X[1,2) obs", X_), ("X X X X p", U),
        ("X X X X true", S), ("X X X X false", X_), ("X X X X[0,1] true", U),
        ("X X X WX[0,1] false", U), ("X X X WX[0,inf) false", X_), ("X X X WX(0,inf) true", S),
        ("X X X X(0,inf) true", S), ("!obs U green", X_), ("!green U[0,4] obs", S),
        ("!green U[0,8] blue", X_), ("!blue U[0,10] blue", U), ("F green & G[0,1] !obs", S),
        ("F q | G !q", U), ("green | !green", S), ("obs", X_), ("!obs & (obs -> green)", S),
        ("true U false", X_), ("p U false", X_), ("false R true", S), ("F[20,30] true", U),
        ("F true", S), ("G[20,30] false", U), ("(X X X X p) R[0,3] !green", S),
        ("G[0,9] (obs -> F[0,3] green)", S), ("G[0,9] (obs -> F[0,2] green)", X_),
        ("G (obs -> F[0,3] green)", U), ("F[0,9] green <-> X[0,inf) true", S),
        ("X X X X F[1,2] true", U), ("X X X X F[0,2] true", S), ("X X X X F(0,2] true", U),
        ("X X X X (false U[1,2] true)", X_), ("X X X X (true U[0,inf) false)", X_),
        ("X X X X (p U[0,inf) true)", S), ("X X X X G[1,inf) true", S),
    ],
)
def test_finite_verdicts(text: str, expected: Verdict) -> None:
    w = FiniteWord.from_pairs([(E, 0), ({"obs"}, 2), ({"green"}, 5), (E, 9)])
    assert V(text, w) is expected


def test_finite_truth_vector() -> None:
    w = FiniteWord.from_delays([{"p"}, {"p"}, {"q"}], [1, 1])
    assert finite_truth_vector(parse("p U q"), w) == (True, True, True)
    assert finite_truth_vector(parse("G p"), w) == (False, False, False)
    assert finite_truth_vector(parse("F p"), w) == (True, True, None)
    assert finite_truth_vector(parse("X[0,1] q"), w) == (False, True, None)
    assert FiniteEvaluator(w).verdict(parse("p & X p & X X q")) is Verdict.SATISFIED


def _continue(w: LassoWord, m: int, rng: random.Random) -> LassoWord:
    """A lasso that starts with the first ``m`` positions of ``w`` and goes on at random."""
    tail = random_lasso(rng, PROPS, max_prefix=3, max_loop=3,
                        delays=(Fraction(1, 10), 1, 7))
    gap = rng.choice([Fraction(1, 10), Fraction(1), Fraction(7)])
    letters = [w.letter_at(k) for k in range(m)] + list(tail.letters)
    t_end = w.time_at(m - 1) + gap
    times = [w.time_at(k) for k in range(m)] + [t_end + t for t in tail.times]
    return LassoWord(letters, times, m + tail.loop_start, tail.period)


def test_finite_verdicts_are_sound() -> None:
    """A decided verdict agrees with every extension: the lasso itself and random others."""
    rng = random.Random(21)
    counts = {v: 0 for v in Verdict}
    for _ in range(250):
        f = random_formula(rng, 3, PROPS, 4, step=Fraction(1, 2))
        w = random_lasso(rng, PROPS, delays=(1, 2, Fraction(1, 2)))
        truth = truth_vector(f, w)
        for m in range(1, len(w) + 2 * w.loop_length + 2):
            prefix = w.prefix(m)
            vec = finite_truth_vector(f, prefix)
            for k, value in enumerate(vec):
                if value is not None:
                    assert value == truth[w.position(k)], (f, w, m, k)
            verdict = evaluate_finite(f, prefix)
            counts[verdict] += 1
            if verdict is not Verdict.UNDETERMINED:
                assert (verdict is Verdict.SATISFIED) == truth[0]
                other = _continue(w, m, rng)
                assert holds(f, other) == truth[0], (f, w, m, other)
    print("finite verdicts:", {v.value: c for v, c in counts.items()})
    assert all(c > 200 for c in counts.values())


def test_propositional_formulas_are_always_decided() -> None:
    rng = random.Random(22)
    for _ in range(200):
        f = random_formula(rng, 0, PROPS, 0)
        for _ in range(3):
            f = rng.choice([And, Or, Implies, Iff])(f, random_formula(rng, 0, PROPS, 0))
        w = random_lasso(rng, PROPS)
        assert evaluate_finite(f, w.prefix(1)) is (S if holds(f, w) else X_)
