"""The explicit TBA model: guards, constraints, validation, facts, scaling."""

from __future__ import annotations

from fractions import Fraction

import pytest

from grammar import parse
from planner.automata import to_tba, translate
from planner.automata.tba import TBA, ClockConstraint, Cube, Edge, LetterGuard, Location
from planner.errors import PlannerError, TBAFormatError


def test_clock_constraints() -> None:
    half = Fraction(1, 2)
    cases = {"<": (True, False, False), "<=": (True, True, False),
             ">": (False, False, True), ">=": (False, True, True)}
    for op, expected in cases.items():
        c = ClockConstraint("x", op, half)  # type: ignore[arg-type]
        assert tuple(c.holds(v) for v in (Fraction(0), half, Fraction(1))) == expected
        assert c.is_upper == (op in ("<", "<="))
    assert str(ClockConstraint("x", ">=", Fraction(5, 2))) == "x >= 2.5"
    assert ClockConstraint("x", "<", Fraction(1, 3)).scaled(3).bound == 1
    with pytest.raises(TBAFormatError):
        ClockConstraint("x", "==", Fraction(1))  # type: ignore[arg-type]
    with pytest.raises(TBAFormatError):
        ClockConstraint("x", "<", Fraction(-1))


def test_cubes_and_guards() -> None:
    c = Cube(("q", "p", "p"), ("r",))
    assert c.pos == ("p", "q") and c.neg == ("r",)
    assert c.holds(frozenset({"p", "q"})) and not c.holds(frozenset({"p", "q", "r"}))
    assert Cube(("p",)).conjoin(Cube((), ("p",))) is None
    assert Cube(("p", "q")).implies(Cube(("p",)))
    with pytest.raises(TBAFormatError):
        Cube(("p",), ("p",))
    g = LetterGuard((Cube(("p",)), Cube(("p", "q")), Cube((), ("p",))))
    assert g.cubes == (Cube((), ("p",)), Cube(("p",)))  # the implied cube p & q is dropped
    assert str(g) == "!p | p" and g.holds(frozenset())
    assert LetterGuard.TRUE.is_true and LetterGuard.FALSE.is_false
    assert not LetterGuard.FALSE.holds(frozenset({"p"}))
    assert str(LetterGuard.FALSE) == "false" and str(LetterGuard.TRUE) == "true"
    assert LetterGuard.cube(["p"]).disjoin(LetterGuard.cube([], ["q"])).props() == {"p", "q"}
    assert LetterGuard((Cube(("p",)), Cube(()))) == LetterGuard.TRUE
    assert str(LetterGuard((Cube(("p", "q")), Cube((), ("r",))))) == "!r | (p & q)"


def test_edge_normalisation() -> None:
    x, y = ClockConstraint("x", "<", Fraction(2)), ClockConstraint("y", ">", Fraction(1))
    e = Edge(0, 1, LetterGuard.TRUE, (y, x, y), ("y", "x", "x"), frozenset({1}))
    assert e.clock_guard == (x, y) and e.resets == ("x", "y")
    assert e.enabled(frozenset(), {"x": Fraction(1), "y": Fraction(3, 2)})
    assert not e.enabled(frozenset(), {"x": Fraction(2), "y": Fraction(3, 2)})


def _tba(**over: object) -> TBA:
    base: dict[str, object] = dict(
        locations=(Location(0, "a"), Location(1, "b", (ClockConstraint("x", "<=", Fraction(4)),))),
        initial=(0,),
        clocks=("x",),
        props=("p",),
        edges=(
            Edge(0, 1, LetterGuard.cube(["p"]), (), ("x",), frozenset({0})),
            Edge(1, 0, LetterGuard.TRUE, (ClockConstraint("x", ">", Fraction(3, 2)),)),
        ),
        num_acceptance_sets=1,
    )
    base.update(over)
    return TBA(**base)  # type: ignore[arg-type]


def test_facts() -> None:
    a = _tba()
    assert (a.num_locations, a.num_edges, a.num_clocks, a.num_acceptance_sets) == (2, 2, 1, 1)
    assert a.max_constants() == {"x": Fraction(4)}
    assert a.time_scale() == 2
    assert [e.target for e in a.out_edges(0)] == [1]
    s = a.scaled(2)
    assert s.max_constants() == {"x": Fraction(8)} and s.time_scale() == 1
    assert s.locations[1].invariant[0].bound == 8
    assert "2 locations, 2 edges, 1 clocks" in a.summary()
    assert a == _tba()  # structural equality, the cached index does not count


@pytest.mark.parametrize(
    "bad",
    [
        dict(locations=(Location(1, "a"),)),
        dict(initial=()),
        dict(initial=(5,)),
        dict(clocks=("x", "x")),
        dict(props=()),
        dict(edges=(Edge(0, 7, LetterGuard.TRUE),)),
        dict(edges=(Edge(0, 0, LetterGuard.TRUE, (ClockConstraint("z", "<", Fraction(1)),)),)),
        dict(edges=(Edge(0, 0, LetterGuard.TRUE, (), ("z",)),)),
        dict(edges=(Edge(0, 0, LetterGuard.TRUE, (), (), frozenset({3})),)),
        dict(acceptance_names=("a", "b")),
        dict(locations=(Location(0, "a", (ClockConstraint("x", ">", Fraction(1)),)),
                        Location(1, "b"))),
    ],
)
def test_validation(bad: dict[str, object]) -> None:
    with pytest.raises(TBAFormatError) as err:
        _tba(**bad)
    assert isinstance(err.value, PlannerError) and isinstance(err.value, ValueError)


def test_scale_must_be_positive() -> None:
    with pytest.raises(TBAFormatError):
        _tba().scaled(0)


def test_translated_tba_is_well_formed() -> None:
    a = to_tba(translate(parse("G (p -> F[1,2] q) & G F r")))
    assert a.initial == (0,) and a.locations[0].name == "init"
    assert set(a.props) == {"p", "q", "r"}
    assert a.acceptance_names == ("F r",)
    assert all(g.props() <= set(a.props) for g in (e.guard for e in a.edges))
    assert all(not e.guard.is_false for e in a.edges)
    assert all(c.clock in a.clocks for e in a.edges for c in e.clock_guard)
    assert a.num_clocks == 8  # F[1,2]: 2⌈2/(2−1)⌉ = 4 groups, two clocks each
