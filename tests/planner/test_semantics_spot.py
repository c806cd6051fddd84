"""The lasso evaluator against Spot, an independent LTL tool.

* Untimed formulas (every interval ``[0, inf)``) do not look at time: their LTL
  reading is checked on lasso words with random delays.
* Timed formulas on unit-delay words (every delay 1, so ``τj − τi = j − i``)
  become LTL by ``X^k`` expansion:
  ``F_I φ = ∨_{k ∈ I∩ℕ} X^k φ`` (bounded I), ``X^m F φ`` (unbounded, m = min I∩ℕ);
  ``φ U_I ψ = ∨_{k ∈ I∩ℕ} (∧_{j<k} X^j φ) ∧ X^k ψ`` or ``(∧_{j<m} X^j φ) ∧ X^m (φ U ψ)``;
  ``X_I φ = X φ`` if 1 ∈ I else false; ``WX_I φ = X φ`` if 1 ∈ I else true;
  ``G``, ``R`` by duality.

Membership of a lasso word in Spot: the word as ``spot.parse_word`` text (every
letter a full assignment of the propositions), turned into an automaton, and
``spot.translate(ltl).intersects(word)``.
"""

from __future__ import annotations

import math
import random
from fractions import Fraction
from functools import cache

import pytest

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
from planner.logic.semantics import holds, truth_vector
from planner.logic.words import LassoWord
from tests.planner.formulas import INTERVAL_KINDS, OPERATORS, random_formula, random_lasso

spot = pytest.importorskip("spot")

PROPS = ("p", "q", "r")

# ------------------------------------------------------------------ Spot-syntax printer


def _x(k: int, s: str) -> str:
    return "X" * k + f"({s})" if k else s


def _conj(parts: list[str]) -> str:
    return " & ".join(f"({p})" for p in parts) if parts else "true"


def _disj(parts: list[str]) -> str:
    return " | ".join(f"({p})" for p in parts) if parts else "false"


def _naturals(i: Interval) -> list[int]:
    """I ∩ ℕ for a bounded interval."""
    assert i.hi is not None
    return [k for k in range(math.ceil(i.lo), math.floor(i.hi) + 1) if i.contains(k)]


def _least_natural(i: Interval) -> int:
    k = math.ceil(i.lo)
    return k if i.contains(k) else k + 1


def _until(i: Interval, a: str, b: str) -> str:
    if i.hi is None:
        m = _least_natural(i)
        return _conj([_x(j, a) for j in range(m)] + [_x(m, f"({a}) U ({b})")])
    return _disj([_conj([_x(j, a) for j in range(k)] + [_x(k, b)]) for k in _naturals(i)])


def to_spot(f: Formula, unit: bool) -> str:
    """``f`` in Spot's LTL syntax.

    With ``unit`` timed operators are expanded for unit-delay words; without it
    every interval must be ``[0, inf)``.
    """
    if not unit:
        for g in _subformulas(f):
            interval = getattr(g, "interval", None)
            assert interval is None or interval.is_full, f"timed operator in {f}"
    match f:
        case BoolConst(v):
            return "true" if v else "false"
        case Prop(name):
            return f'"{name}"'
        case Not(a):
            return f"!({to_spot(a, unit)})"
        case And(a, b):
            return f"({to_spot(a, unit)}) & ({to_spot(b, unit)})"
        case Or(a, b):
            return f"({to_spot(a, unit)}) | ({to_spot(b, unit)})"
        case Implies(a, b):
            return f"({to_spot(a, unit)}) -> ({to_spot(b, unit)})"
        case Iff(a, b):
            return f"({to_spot(a, unit)}) <-> ({to_spot(b, unit)})"
        case Next(i, a):
            return f"X({to_spot(a, unit)})" if i.contains(1) else "false"
        case WeakNext(i, a):
            return f"X({to_spot(a, unit)})" if i.contains(1) else "true"
        case Eventually(i, a):
            return _until(i, "true", to_spot(a, unit))
        case Always(i, a):
            return f"!({_until(i, 'true', f'!({to_spot(a, unit)})')})"
        case Until(i, a, b):
            return _until(i, to_spot(a, unit), to_spot(b, unit))
        case Release(i, a, b):
            return f"!({_until(i, f'!({to_spot(a, unit)})', f'!({to_spot(b, unit)})')})"
    raise TypeError(f)


def _subformulas(f: Formula) -> list[Formula]:
    out, stack = [], [f]
    while stack:
        g = stack.pop()
        out.append(g)
        stack.extend(children(g))
    return out


def spot_word(w: LassoWord) -> str:
    """The letter sequence of ``w`` as a Spot word (full assignments over PROPS)."""

    def letter(s: frozenset[str]) -> str:
        return " & ".join(f'"{p}"' if p in s else f'!"{p}"' for p in PROPS)

    prefix = [letter(s) for s in w.letters[: w.loop_start]]
    loop = [letter(s) for s in w.letters[w.loop_start :]]
    return "; ".join([*prefix, "cycle{" + "; ".join(loop) + "}"])


@cache
def _automaton(ltl: str) -> object:
    return spot.translate(ltl, "low")


def spot_holds(ltl: str, w: LassoWord) -> bool:
    word_aut = spot.parse_word(spot_word(w)).as_automaton()
    return bool(_automaton(ltl).intersects(word_aut))  # type: ignore[attr-defined]


# ------------------------------------------------------------------ the cross-checks


def test_printer_and_word_basics() -> None:
    w = LassoWord.from_delays([(set(), 1)], [({"p"}, 1), ({"q"}, 1)])
    assert spot_word(w) == '!"p" & !"q" & !"r"; cycle{"p" & !"q" & !"r"; !"p" & "q" & !"r"}'
    assert spot_holds('X "p" & G F "q"', w)
    assert not spot_holds('G "p"', w)
    f = Eventually(Interval(Fraction(1), Fraction(3), False, True), Prop("q"))
    assert spot.formula(to_spot(f, unit=True)) == spot.formula("XXq | XXXq")
    g = Until(Interval(Fraction(1, 2), None, True, False), Prop("p"), Next(FULL, Prop("q")))
    assert spot.formula(to_spot(g, unit=True)) == spot.formula("p & X(p U Xq)")
    h = Release(Interval(Fraction(0), Fraction(2), True, False), Prop("p"), Prop("q"))
    assert spot.are_equivalent(spot.formula(to_spot(h, unit=True)), spot.formula("q & (p | Xq)"))
    assert to_spot(WeakNext(Interval(Fraction(2), None), Prop("p")), unit=True) == "true"
    below_one = Interval(Fraction(0), Fraction(1), True, False)
    assert to_spot(Next(below_one, Prop("p")), unit=True) == "false"


def _cross_check(pairs: list[tuple[Formula, LassoWord]], unit: bool) -> tuple[int, int]:
    sat = vio = 0
    mismatches = []
    for f, w in pairs:
        ours = holds(f, w)
        theirs = spot_holds(to_spot(f, unit), w)
        if ours != theirs:
            mismatches.append((f, w, ours, theirs))
        sat += ours
        vio += not ours
    assert not mismatches, mismatches[:3]
    return sat, vio


@pytest.mark.slow
def test_untimed_fragment_vs_spot() -> None:
    rng = random.Random(20240301)
    pairs = []
    for _ in range(300):
        f = random_formula(rng, 3, PROPS, 4, untimed=True)
        for _ in range(3):
            pairs.append((f, random_lasso(rng, PROPS, delays=(1, 2, Fraction(1, 2)))))
    sat, vio = _cross_check(pairs, unit=False)
    print(f"untimed vs Spot: {len(pairs)} pairs, {sat} satisfied, {vio} violated")
    assert sat > 100 and vio > 100


@pytest.mark.slow
def test_unit_delay_timed_vs_spot() -> None:
    rng = random.Random(77)
    pairs = []
    kinds_seen: set[str] = set()
    ops_seen: set[type] = set()
    for n in range(600):
        # Integer constants, and every third formula with half-integer ones.
        step = Fraction(1, 2) if n % 3 == 2 else Fraction(1)
        f = random_formula(rng, 3, PROPS, 4, step=step)
        for g in _subformulas(f):
            ops_seen.add(type(g))
            i = getattr(g, "interval", None)
            if i is not None:
                kinds_seen.add(("[" if i.lo_closed else "(") + ("a,inf)" if i.hi is None else (
                    "a,b]" if i.hi_closed else "a,b)")))
        for _ in range(3):
            pairs.append((f, random_lasso(rng, PROPS, max_prefix=5, max_loop=5, delays=(1,))))
    sat, vio = _cross_check(pairs, unit=True)
    print(f"unit-delay timed vs Spot: {len(pairs)} pairs, {sat} satisfied, {vio} violated")
    assert kinds_seen == set(INTERVAL_KINDS)
    assert ops_seen == {*OPERATORS, Prop, BoolConst}
    assert sat > 100 and vio > 100


@pytest.mark.slow
def test_truth_vectors_vs_spot_on_suffixes() -> None:
    """Every position's value, not just position 0: compare with Spot on each suffix."""
    rng = random.Random(5)
    checked = 0
    for _ in range(60):
        f = random_formula(rng, 3, PROPS, 3)
        w = random_lasso(rng, PROPS, delays=(1,))
        vec = truth_vector(f, w)
        ltl = to_spot(f, unit=True)
        for i in range(len(w)):
            suffix = _suffix(w, i)
            assert spot_holds(ltl, suffix) == vec[i], (f, w, i)
            checked += 1
    assert checked > 200


def _suffix(w: LassoWord, i: int) -> LassoWord:
    """The unit-delay word read from stored position ``i`` on."""
    if i < w.loop_start:
        letters = w.letters[i:]
        return LassoWord(letters, list(range(len(letters))), w.loop_start - i, w.loop_length)
    loop = w.letters[i:] + w.letters[w.loop_start : i]
    return LassoWord(loop, list(range(len(loop))), 0, len(loop))
