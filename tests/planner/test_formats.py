"""The exports of the explicit TBA (planner.automata.formats) and their readers.

* every format on hand-built TBAs (invariants, rational constants, several
  acceptance sets, several initial locations, no acceptance set), deterministic;
* JSON: exact round trip, strict reader with JSON paths in its errors;
* HOA: Spot parses ours; Spot's automata read back are equivalent (random LTL);
* TChecker: the documented syntax (declared before use, identifiers, labels),
  the counter degeneralisation, line-numbered reader errors;
* DOT, UPPAAL: well formed;
* the round-trip criterion: ``accepts(read(export(tba(f))), w) == holds(f, w)``
  on random formulas and lasso words (json and tchecker; hoa when untimed), and
  the same against the original automaton on random hand-made TBAs.
"""

from __future__ import annotations

import json
import random
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from fractions import Fraction as Q
from typing import Any, cast

import pytest

from planner.automata.formats import FORMATS, READERS, export, read
from planner.automata.formats._common import escape_ident, parse_guard_text, unescape_ident
from planner.automata.formats.hoa import from_hoa, is_untimed, to_hoa
from planner.automata.formats.tba_json import from_json, to_json
from planner.automata.formats.tchecker import from_tchecker, to_tchecker
from planner.automata.tba import (
    TBA,
    ClockConstraint,
    ComparisonOp,
    Cube,
    Edge,
    LetterGuard,
    Location,
)
from planner.errors import AutomatonFormatError, FormatNotSupportedError

C = ClockConstraint
G = LetterGuard


def timed_tba() -> TBA:
    """Invariants, rational constants, 2 named sets, 2 initial locations, a DNF guard."""
    locs = (
        Location(0, "start \"q\"", (C("x", "<=", Q(5, 2)),)),
        Location(1, "wait: x", (C("y", "<", Q(7)),)),
        Location(2, "done"),
    )
    edges = (
        Edge(0, 1, G((Cube(("p",), ("q",)), Cube(("r",)))), (C("x", ">", Q(1, 3)),), ("y",),
             frozenset({0})),
        Edge(1, 2, G.cube(["q"]), (C("y", ">=", Q(1)), C("x", "<", Q(4))), ("x", "y")),
        Edge(2, 0, G.TRUE, (), ("x",), frozenset({1})),
        Edge(2, 2, G.cube([], ["p"]), (C("x", "<=", Q(3, 2)),), (), frozenset({0, 1})),
        Edge(1, 1, G.FALSE),
    )
    return TBA(locs, (2, 0), ("x", "y"), ("p", "q", "r"), edges, 2, ("F[2,inf) q", "G F r"))


def untimed_tba() -> TBA:
    """No clock, 2 unnamed sets, 2 initial locations; edges sorted by source."""
    edges = (
        Edge(0, 0, G.cube(["a"]), acceptance=frozenset({0})),
        Edge(0, 1, G.cube([], ["a"])),
        Edge(1, 0, G((Cube(("b",)), Cube((), ("a",)))), acceptance=frozenset({1})),
        Edge(1, 1, G.TRUE, acceptance=frozenset({0, 1})),
    )
    return TBA((Location(0, "s0"), Location(1, "s1")), (0, 1), (), ("a", "b"), edges, 2)


def no_sets_tba() -> TBA:
    """No acceptance set (every infinite run accepts), a trivial clock guard."""
    edges = (Edge(0, 1, G.cube(["p"]), (C("z", ">=", Q(0)),), ("z",)),
             Edge(1, 0, G.cube([], ["p"])))
    return TBA((Location(0, "a"), Location(1, "b")), (0,), ("z",), ("p",), edges, 0)


HAND_BUILT: dict[str, Callable[[], TBA]] = {
    "timed": timed_tba, "untimed": untimed_tba, "no_sets": no_sets_tba,
}


# ============================================================================ registry


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("make", HAND_BUILT.values(), ids=HAND_BUILT.keys())
def test_every_format_is_deterministic(fmt: str, make: Callable[[], TBA]) -> None:
    a = make()
    if fmt == "hoa" and not is_untimed(a):
        with pytest.raises(FormatNotSupportedError, match="HOA has no clocks"):
            export(a, fmt)
        return
    text = export(a, fmt)
    assert text == export(make(), fmt) and text.endswith("\n")


def test_registry_errors_name_the_format() -> None:
    a = untimed_tba()
    with pytest.raises(FormatNotSupportedError, match="unknown format 'svg'"):
        export(a, "svg")
    with pytest.raises(FormatNotSupportedError, match="'uppaal' can be written but not read"):
        read("<nta/>", "uppaal")
    with pytest.raises(FormatNotSupportedError, match="unknown format 'xml'"):
        read("", "xml")
    assert set(READERS) == {"json", "tchecker", "hoa"}
    assert issubclass(FormatNotSupportedError, AutomatonFormatError)


def test_identifier_escaping_is_reversible() -> None:
    for name in ["x", "x3_0", "_", "", "F[2,inf) q", "a__b", "é", "0:pending 2:idle"]:
        ident = escape_ident(name)
        assert re.fullmatch(r"[A-Za-z0-9_]+", ident) and unescape_ident(ident) == name
    assert escape_ident("a_b") != escape_ident("a.b")


def test_guard_text_parser() -> None:
    for g in [G.TRUE, G.FALSE, G.cube(["p"], ["q"]), timed_tba().edges[0].guard]:
        assert parse_guard_text(str(g)) == g
    assert parse_guard_text("!(a & b)") == G((Cube((), ("a",)), Cube((), ("b",))))
    with pytest.raises(AutomatonFormatError, match="column 5"):
        parse_guard_text("a & |b")


# ============================================================================ JSON


@pytest.mark.parametrize("make", HAND_BUILT.values(), ids=HAND_BUILT.keys())
def test_json_round_trip_is_exact(make: Callable[[], TBA]) -> None:
    a = make()
    assert from_json(to_json(a)) == a and read(export(a, "json"), "json") == a


def test_json_schema() -> None:
    obj = json.loads(to_json(timed_tba()))
    assert list(obj) == ["format", "version", "propositions", "clocks", "initial",
                         "acceptance_sets", "non_zeno", "locations", "edges"]
    assert obj["non_zeno"] is False
    assert (obj["format"], obj["version"], obj["initial"]) == ("mitl-planner/tba", 1, [2, 0])
    assert obj["acceptance_sets"] == ["F[2,inf) q", "G F r"]
    assert obj["locations"][0]["invariant"] == [{"clock": "x", "op": "<=", "bound": "2.5"}]
    assert [loc["initial"] for loc in obj["locations"]] == [True, False, True]
    e0 = obj["edges"][0]
    assert e0["guard"] == "(p & !q) | r" and e0["clock_guard"][0]["bound"] == "1/3"
    assert e0["cubes"] == [{"pos": ["p"], "neg": ["q"]}, {"pos": ["r"], "neg": []}]
    assert json.loads(to_json(untimed_tba()))["acceptance_sets"] == [None, None]
    assert obj["edges"][4]["cubes"] == [] and obj["edges"][4]["guard"] == "false"


def test_json_says_whether_it_is_the_non_zeno_form() -> None:
    a = timed_tba()
    text = to_json(a, non_zeno=True)
    b = from_json(text)
    assert json.loads(text)["non_zeno"] is True and b.clocks == (*a.clocks, "_zeno")
    assert b.num_acceptance_sets == 3 and b.acceptance_names[-1] == "time progress: _zeno >= 1/6"
    assert b.num_edges == 2 * a.num_edges and to_json(b) == text  # the flag survives a trip
    obj = json.loads(to_json(a))
    del obj["non_zeno"]  # optional for readers
    assert from_json(json.dumps(obj)) == a
    with pytest.raises(AutomatonFormatError, match="false disagrees"):
        from_json(text.replace('"non_zeno": true', '"non_zeno": false'))


def test_json_accepts_guard_only_and_decimal_or_int_bounds() -> None:
    obj = json.loads(to_json(timed_tba()))
    del obj["edges"][0]["cubes"]
    obj["edges"][1]["clock_guard"][1]["bound"] = 1  # y >= 1
    obj["locations"][0]["invariant"][0]["bound"] = "5/2"
    assert from_json(json.dumps(obj)) == timed_tba()


def _broken(path: list[str | int], value: object = None, delete: bool = False) -> str:
    obj = json.loads(to_json(timed_tba()))
    node = obj
    for key in path[:-1]:
        node = node[key]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return json.dumps(obj)


@pytest.mark.parametrize(("text", "message"), [
    (_broken(["edges", 3, "clock_guard", 0, "bound"], 1.5),
     'edges[3].clock_guard[0].bound: 1.5 is a JSON float'),
    (_broken(["edges", 0, "clock_guard", 0, "bound"], "one"),
     "edges[0].clock_guard[0].bound: 'one' is not an exact non-negative rational"),
    (_broken(["edges", 0, "clock_guard", 0, "bound"], "-1"),
     "edges[0].clock_guard[0].bound: '-1' is not an exact"),
    (_broken(["edges", 0, "clock_guard", 0, "bound"], "1/0"),
     "edges[0].clock_guard[0].bound: '1/0' divides by zero"),
    (_broken(["edges", 1, "clock_guard", 1, "clock"], "w"),
     "edges[1].clock_guard[1].clock: unknown clock 'w'"),
    (_broken(["edges", 1, "clock_guard", 0, "op"], "=="),
     "edges[1].clock_guard[0].op: '==' is not one of"),
    (_broken(["locations", 0, "invariant", 0, "op"], ">"),
     "locations[0].invariant[0].op: '>' is not one of <, <="),
    (_broken(["edges", 2, "target"], 3), "edges[2].target: 3 is not a valid location id (0..2)"),
    (_broken(["edges", 2, "acceptance"], [2]),
     "edges[2].acceptance[0]: 2 is not a valid acceptance set (0..1)"),
    (_broken(["edges", 2, "resets", 0], "w"), "edges[2].resets[0]: unknown clock 'w'"),
    (_broken(["edges", 0, "cubes", 1, "pos", 0], "s"),
     "edges[0].cubes[1].pos[0]: unknown proposition 's'"),
    (_broken(["edges", 0, "guard"], "p | r"), "edges[0].guard: 'p | r' does not denote"),
    (_broken(["edges", 0, "guard"], "p & | r"), "edges[0].guard: column 5"),
    (_broken(["edges", 0, "colour"], "red"), "edges[0].colour: unknown key"),
    (_broken(["edges", 0, "resets"], delete=True), "edges[0]: missing key 'resets'"),
    (_broken(["locations", 1, "id"], 7), "locations[1].id: location 1 must have id 1"),
    (_broken(["locations", 1, "initial"], True), "locations[1].initial: true disagrees"),
    (_broken(["locations", 0, "name"], 3), "locations[0].name: expected a string, found an int"),
    (_broken(["initial"], []), "initial: an automaton needs at least one initial location"),
    (_broken(["clocks", 1], "x"), "clocks[1]: 'x' is listed twice"),
    (_broken(["acceptance_sets", 0], None), "acceptance_sets: either every set has a name"),
    (_broken(["format"], "hoa"), "format: expected 'mitl-planner/tba'"),
    (_broken(["version"], 2), "version: version 2 is not supported"),
    (_broken(["edges"], {}), "edges: expected a list, found an object"),
    (_broken(["non_zeno"], True), "non_zeno: true disagrees with the last acceptance set"),
    (_broken(["non_zeno"], "no"), "non_zeno: expected a boolean, found a string"),
    ('{"format": "mitl-planner/tba",\n "version": 1,,}', "line 2 column 15: invalid JSON"),
    ("[]", "$: expected an object, found a list"),
])
def test_json_reader_names_the_json_path(text: str, message: str) -> None:
    with pytest.raises(AutomatonFormatError) as info:
        from_json(text)
    assert message in str(info.value)


# ============================================================================ HOA


def _spot() -> Any:
    return pytest.importorskip("spot")


@pytest.mark.parametrize("make", [untimed_tba, no_sets_tba])
def test_hoa_is_parsed_by_spot(make: Callable[[], TBA]) -> None:
    spot = _spot()
    a = make()
    text = to_hoa(a)
    aut = spot.automaton(text)
    assert aut.num_sets() == a.num_acceptance_sets
    assert from_hoa(text).props == a.props
    assert ("Acceptance: 0 t" in text) == (a.num_acceptance_sets == 0)


def test_hoa_round_trip_of_an_untimed_tba() -> None:
    spot = _spot()
    a = untimed_tba()
    assert from_hoa(to_hoa(a)) == a
    text = to_hoa(a)
    assert "Start: 0\nStart: 1\n" in text and "acc-name: generalized-Buchi 2" in text
    assert "[!0 | 1] 0 {1}" in text and "[t] 1 {0 1}" in text
    # the language, by Spot: the two-initial-state automaton read back equals itself
    assert spot.are_equivalent(spot.automaton(text), spot.automaton(to_hoa(from_hoa(text))))


def test_hoa_refuses_clocks() -> None:
    with pytest.raises(FormatNotSupportedError, match="HOA has no clocks"):
        to_hoa(timed_tba())
    assert is_untimed(no_sets_tba())  # x >= 0 is trivial


def test_hoa_reader_on_spot_forms() -> None:
    text = """HOA: v1 /* a /* nested */ comment */
name: "demo"
States: 3
Start: 0
AP: 2 "a" "b"
Alias: @ab 0 & 1
acc-name: Buchi
Acceptance: 2 Inf(1)
properties: state-acc
--BODY--
State: 0 {1}
[@ab] 1
[!0 | f] 0 {0}
State: [0] 1 "one"
2
State: 2
0
1
2
2
--END--
"""
    a = from_hoa(text)
    assert a.num_acceptance_sets == 1 and a.props == ("a", "b")
    assert [str(e.guard) for e in a.edges] == [
        "a & b", "!a", "a", "!a & !b", "a & !b", "!a & b", "a & b"]
    assert [sorted(e.acceptance) for e in a.edges[:3]] == [[0], [0], []]
    assert [loc.name for loc in a.locations] == ["0", "one", "2"]
    assert from_hoa(text.replace("Inf(1)", "f")).num_acceptance_sets == 1
    assert not any(e.acceptance for e in from_hoa(text.replace("Inf(1)", "f")).edges)


@pytest.mark.parametrize(("patch", "message"), [
    (("Inf(0)", "Fin(0)"), "line 6: Fin(k) acceptance is not supported"),
    (("Inf(0)", "Inf(0) | Inf(0)"), "line 6: disjunctive acceptance"),
    (("[0] 0", "[2] 0"), "line 9: atomic proposition 2 is not declared"),
    (("[0] 0", "[@x] 0"), "line 9: alias @x is not defined"),
    (("--BODY--", ""), "missing --BODY--"),
    (("Start: 0", "Start: 0 & 0"), "line 3: alternating automata"),
    (("AP: 1", "AP: 2"), "line 4: AP: announces 2 propositions, lists 1"),
    (("[0] 0 {0}", "[0] 5 {0}"), "state 5 is out of range"),
    (("[0] 0 {0}", "[0] 0 {3}"), "line 9: acceptance set 3 is not declared"),
    (("HOA: v1", "HOA: v2"), "line 1: HOA version 'v2' is not supported"),
    (("--END--", "/* open"), "unterminated comment"),
    (("[0] 0", "[0] 0 %"), "line 9: unexpected character '%'"),
])
def test_hoa_reader_errors_name_the_line(patch: tuple[str, str], message: str) -> None:
    text = ("HOA: v1\nStates: 1\nStart: 0\nAP: 1 \"p\"\nacc-name: Buchi\nAcceptance: 1 Inf(0)\n"
            "--BODY--\nState: 0\n[0] 0 {0}\n--END--\n")
    assert from_hoa(text).num_edges == 1
    with pytest.raises(AutomatonFormatError) as info:
        from_hoa(text.replace(*patch))
    assert message in str(info.value)


def test_spot_automata_read_back_are_equivalent() -> None:
    """Spot's HOA (state- and transition-based, Büchi and generalized, implicit labels, state
    labels, v1.1) → TBA → our HOA: the same language as Spot's automaton."""
    spot = _spot()
    gen = spot.randltl(["a", "b", "c"], seed=7, tree_size=12)
    checked = 0
    for f in gen:
        if checked >= 60:
            break
        for opts, hoa_opt in (((), ""), (("BA",), "k"), (("deterministic", "sbacc"), "i"),
                              (("small",), "1.1"), (("complete",), "m")):
            ref = spot.translate(f, *opts)
            a = from_hoa(ref.to_str("hoa", hoa_opt))
            assert spot.are_equivalent(spot.automaton(to_hoa(a)), spot.translate(f)), str(f)
        checked += 1
    assert checked == 60


# ============================================================================ TChecker

_TCK_DECL = re.compile(r"^(system|event|clock|int|process|location|edge|sync):([^{}]*)"
                       r"(\{[^{}]*\})?$")
_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _check_tchecker_syntax(text: str) -> None:
    """The documented syntax: system first, every item declared before use."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    assert lines[0].startswith("system:")
    events: set[str] = set()
    clocks: set[str] = set()
    ints: set[str] = set()
    procs: set[str] = set()
    locs: set[tuple[str, str]] = set()
    for ln in lines:
        m = _TCK_DECL.match(ln)
        assert m, ln
        kind, fields = m.group(1), m.group(2).split(":")
        attrs = (m.group(3) or "{}")[1:-1]
        assert not re.search(r"[{}#]", attrs)
        idents = set(_ID.findall(attrs)) - {"initial", "labels", "invariant", "provided", "do",
                                            "accepting"}
        assert idents <= clocks | ints, (ln, idents - clocks - ints)
        if kind == "event":
            events.add(fields[0])
        elif kind == "clock":
            assert fields[0] == "1" and _ID.fullmatch(fields[1])
            clocks.add(fields[1])
        elif kind == "int":
            assert fields[:4] == ["1", "0", "1", "0"] and _ID.fullmatch(fields[4])
            ints.add(fields[4])
        elif kind == "process":
            procs.add(fields[0])
        elif kind == "location":
            assert fields[0] in procs and _ID.fullmatch(fields[1])
            locs.add((fields[0], fields[1]))
        elif kind == "edge":
            proc, src, dst, ev = fields
            assert (proc, src) in locs and (proc, dst) in locs and ev in events
            assert "||" not in attrs
            assert all(re.fullmatch(r"\s*\w+(<=|>=|==|<|>)\d+\s*", g)
                       for g in attrs.split(":")[1].split("&&")) if "provided" in attrs else True
        elif kind == "sync":
            for part in fields:
                proc, ev = part.split("@")
                assert proc in procs and ev in events


@pytest.mark.parametrize("make", HAND_BUILT.values(), ids=HAND_BUILT.keys())
@pytest.mark.parametrize("non_zeno", [True, False])
def test_tchecker_follows_the_documented_syntax(make: Callable[[], TBA], non_zeno: bool) -> None:
    a = make()
    text = to_tchecker(a, non_zeno=non_zeno)
    _check_tchecker_syntax(text)
    assert f"# time scale: {a.time_scale()}\n" in text
    assert "sync:Env@step:TBA@step" in text and "labels: accepting" in text
    assert ("# time progress: yes" in text) == non_zeno
    assert ("# time progress: no" in text) == (not non_zeno)
    b = from_tchecker(text)
    progress = ("_zeno",) if non_zeno else ()
    assert b.props == a.props and b.clocks == (*a.clocks, *progress)
    assert b.num_acceptance_sets == 1


def test_tchecker_scales_and_degeneralises() -> None:
    text = to_tchecker(timed_tba(), non_zeno=False)
    assert "# time scale: 6\n" in text  # lcm of 2, 3
    assert "c_x>2" in text and "c_x<=9" in text and "c_y<42" in text  # 1/3, 3/2, 7
    assert 'location:TBA:l0_0{invariant: c_x<=15}' in text  # 5/2 * 6
    accepting = re.findall(r"location:TBA:(l\d+_2)\{[^}]*labels: accepting", text)
    assert accepting and all(name.endswith("_2") for name in accepting)
    assert '# name: "start \\"q\\""' in text
    b = from_tchecker(text)
    assert b.locations[0].name == "start" and b.initial == (0,)
    assert {loc.name for loc in b.locations[1:]} == {"start \"q\"", "wait: x", "done"}
    # with no acceptance set every location is accepting
    text0 = to_tchecker(no_sets_tba(), non_zeno=False)
    assert text0.count("labels: accepting") == text0.count("location:TBA:") - 1


def test_tchecker_non_zeno_progress_set() -> None:
    """By default, entering an accepting location needs c___zeno>=1 (the last set)."""
    for a in (timed_tba(), no_sets_tba(), untimed_tba()):
        text = to_tchecker(a)
        assert text == to_tchecker(a, non_zeno=True)
        _check_tchecker_syntax(text)
        assert "clock:1:c___zeno" in text
        accepting = set(re.findall(r"location:TBA:(\w+)\{[^}]*labels: accepting", text))
        entering = [ln for ln in text.splitlines()
                    if ln.startswith("edge:TBA:") and ln.split(":")[3] in accepting]
        assert entering and all("c___zeno>=1" in ln and "c___zeno=0" in ln for ln in entering)
        b = from_tchecker(text)
        assert b.clocks == (*a.clocks, "_zeno")


@pytest.mark.parametrize(("patch", "message"), [
    (("system:tba", "event:tba"), "the first declaration must be system:NAME"),
    (("event:step", "evnt:step"), "not a TChecker declaration"),
    (("clock:1:c_x", "clock:2:c_x"), "a clock is clock:1:NAME"),
    (("int:1:0:1:0:ap_p", "int:1:0:2:0:ap_p"), "a proposition is int:1:0:1:0:ap_NAME"),
    (("c_x<=15}", "c_x>=15}"), "unsupported invariant 'c_x>=15'"),
    (("ap_r==1", "ap_r==2"), "proposition variable ap_r must be compared with ==0 or ==1"),
    (("ap_r==1", "ap_r+1==2"), "unsupported guard 'ap_r+1==2'"),
    (("do: _delay=0; c_x=0", "do: c_x=1"), "unsupported statement 'c_x=1'"),
    (("c_x>2", "c_w>2"), "'c_w' is not a declared clock"),
    (("edge:TBA:l0_0:", "edge:TBA:l9_9:"), "location 'l9_9' is not declared in process 'TBA'"),
    (("process:TBA", "process:TBA\nprocess:B"), "a second automaton process 'B'"),
    (("{initial:}\n# name", "\n# name"), "no initial location"),
    (("clock:1:c_x", "clock:1:x"), "clock 'x' does not start with 'c_'"),
])
def test_tchecker_reader_errors_name_the_line(patch: tuple[str, str], message: str) -> None:
    text = to_tchecker(timed_tba())
    assert patch[0] in text
    broken = text.replace(patch[0], patch[1], 1)
    with pytest.raises(AutomatonFormatError, match=r"^line \d+: ") as info:
        from_tchecker(broken)
    assert message in str(info.value)
    number = int(str(info.value).split()[1].rstrip(":"))
    line = broken.splitlines()[number - 1]
    assert any(part in line for part in patch[1].split("\n")) or "initial" in message


# ============================================================================ DOT, UPPAAL


def test_dot_labels_and_initial_arrows() -> None:
    text = export(timed_tba(), "dot")
    assert text.startswith('digraph "tba" {') and text.rstrip().endswith("}")
    assert "init0 -> 2;" in text and "init1 -> 0;" in text
    assert '0 [label="start \\"q\\"\\ninv: x <= 2.5"];' in text
    assert '0 -> 1 [label="(p & !q) | r\\nx > 1/3\\ny := 0\\n{0}", style=bold];' in text
    assert "acceptance: {0} F[2,inf) q, {1} G F r" in text
    assert "acceptance: every infinite run" in export(no_sets_tba(), "dot")


@pytest.mark.parametrize("make", HAND_BUILT.values(), ids=HAND_BUILT.keys())
def test_uppaal_is_valid_xml(make: Callable[[], TBA]) -> None:
    a = make()
    text = export(a, "uppaal")
    root = ET.fromstring(text)
    assert root.tag == "nta"
    decl = root.findtext("declaration") or ""
    assert "no Büchi (accepting-cycle) query" in decl
    for c in a.clocks:
        assert f"clock c_{escape_ident(c)};" in decl
    for p in a.props:
        assert f"bool ap_{escape_ident(p)} = false;" in decl
    tba = next(t for t in root.iter("template") if t.findtext("name") == "TBA")
    ids = {loc.get("id") for loc in tba.iter("location")}
    init = tba.find("init")
    assert init is not None and init.get("ref") == "start"
    for tr in tba.iter("transition"):
        src, dst = tr.find("source"), tr.find("target")
        assert src is not None and dst is not None
        assert src.get("ref") in ids and dst.get("ref") in ids
    n_acc = sum(len(e.guard.cubes) for e in a.edges if e.acceptance)
    comments = [lab.text for lab in tba.iter("label") if lab.get("kind") == "comments"
                and (lab.text or "").startswith("acceptance")]
    assert len(comments) >= n_acc


# ============================================================================ languages


def _random_tba(rng: random.Random) -> TBA:
    """A small random TBA: invariants, rational constants, sets, several initial locations."""
    props, clocks = ("p", "q"), ("x", "y")
    n, n_acc = rng.randint(1, 4), rng.randint(0, 2)
    consts = [Q(0), Q(1, 2), Q(1), Q(3, 2), Q(2), Q(3)]

    def constraint(upper: bool) -> ClockConstraint:
        op = rng.choice(("<", "<=") if upper else ("<", "<=", ">", ">="))
        bound = rng.choice(consts[1:] if op == "<" else consts)
        return C(rng.choice(clocks), cast(ComparisonOp, op), bound)

    locs = tuple(
        Location(i, f"l{i}", tuple({constraint(True) for _ in range(rng.randint(0, 1))}))
        for i in range(n)
    )
    edges = []
    for _ in range(rng.randint(2 * n, 4 * n)):
        cubes = []
        for _ in range(rng.choice((0, 1, 1, 2))):
            lits = {p: rng.choice((True, False)) for p in rng.sample(props, rng.randint(0, 2))}
            cubes.append(Cube(tuple(p for p, v in lits.items() if v),
                              tuple(p for p, v in lits.items() if not v)))
        edges.append(Edge(
            rng.randrange(n), rng.randrange(n), G(tuple(cubes)),
            tuple({constraint(False) for _ in range(rng.choice((0, 0, 1, 2)))}),
            tuple(c for c in clocks if rng.random() < 0.5),
            frozenset(k for k in range(n_acc) if rng.random() < 0.5)))
    initial = tuple(rng.sample(range(n), rng.randint(1, min(2, n))))
    return TBA(locs, initial, clocks, props, tuple(edges), n_acc)


def test_random_tbas_keep_their_language() -> None:
    membership = pytest.importorskip("planner.automata.membership")
    formulas = pytest.importorskip("tests.planner.formulas")
    rng = random.Random(2024)
    delays = (Q(1, 2), Q(1), Q(3, 2), Q(2))
    agree = accepted = 0
    for _ in range(150):
        a = _random_tba(rng)
        copies = {fmt: read(export(a, fmt), fmt) for fmt in ("json", "tchecker")}
        copies["tchecker-non-zeno"] = from_tchecker(to_tchecker(a, non_zeno=True))
        if is_untimed(a):
            copies["hoa"] = from_hoa(to_hoa(a))
        assert copies["json"] == a
        for _ in range(8):
            w = formulas.random_lasso(rng, a.props, delays=delays)
            want = membership.accepts(a, w)
            accepted += want
            for fmt, b in copies.items():
                assert membership.accepts(b, w) == want, (fmt, a, w)
                agree += 1
    assert agree >= 3600 and 100 <= accepted <= 1100  # both verdicts are well represented


def test_round_trip_keeps_the_language_of_translated_formulas() -> None:
    """The issue's criterion: ``accepts(read(export(tba(f))), w) == holds(f, w)``."""
    translate = pytest.importorskip("planner.automata")
    membership = pytest.importorskip("planner.automata.membership")
    semantics = pytest.importorskip("planner.logic.semantics")
    formulas = pytest.importorskip("tests.planner.formulas")
    from planner.errors import BudgetExceededError

    rng = random.Random(31)
    props = ("p", "q")
    budget = translate.Budget(max_locations=400, max_edges=2000)
    tested = {"json": 0, "tchecker": 0, "hoa": 0}
    formulas_done = untimed_done = 0
    verdicts = {True: 0, False: 0}
    while formulas_done < 120 or untimed_done < 40:
        untimed = formulas_done >= 120 or rng.random() < 0.3
        step = Q(1, 2) if rng.random() < 0.3 else Q(1)
        f = formulas.random_formula(rng, 3, props, 3, untimed=untimed, step=step)
        try:
            a = translate.to_tba(translate.translate(f, budget=budget))
        except BudgetExceededError:
            continue
        formulas_done += 1
        fmts = ["json", "tchecker"] + (["hoa"] if is_untimed(a) else [])
        untimed_done += "hoa" in fmts
        copies = {fmt: read(export(a, fmt), fmt) for fmt in fmts}
        assert copies["json"] == a
        delays = (Q(1, 2), Q(1), Q(2)) if step != 1 else (1, 2, 3)
        for _ in range(8):
            w = formulas.random_lasso(rng, props, delays=delays)
            want = semantics.holds(f, w)
            verdicts[want] += 1
            for fmt, b in copies.items():
                assert membership.accepts(b, w) == want, (fmt, f, w)
                tested[fmt] += 1
    assert formulas_done >= 120 and untimed_done >= 40
    assert min(tested.values()) >= 300 and min(verdicts.values()) >= 200


def test_every_format_writes_odd_names_and_fractional_bounds() -> None:
    # issue 31: every printer spells any exact bound and any name. The JSON guard text wrote
    # "x y" bare, so the reader refused its own output; TChecker and UPPAAL need integers and
    # scale every constant by the time scale (here 3: 500/3 becomes 500)
    from grammar import parse
    from planner import to_tba, translate

    f = parse("F[0,500/3] 'a\"b}$%' & G[0,7/3) \"x y\" & F 'true'")
    tba = to_tba(translate(f, dense=True))
    assert tba.time_scale() == 3
    for fmt in FORMATS:
        if fmt == "hoa":
            with pytest.raises(FormatNotSupportedError, match="no clocks"):
                export(tba, fmt)
            continue
        text = export(tba, fmt)
        if fmt in READERS:
            back = read(text, fmt)
            assert set(back.props) == set(tba.props) == {'a"b}$%', "x y", "true"}
            if fmt == "json":
                assert back == tba
        if fmt == "uppaal":
            ET.fromstring(text.split("\n", 1)[1] if text.startswith("<?xml") else text)
        if fmt in ("tchecker", "uppaal"):
            code = [ln for ln in text.splitlines() if not ln.lstrip().startswith(("#", "//"))]
            assert "time scale: 3" in text and any(
                "<=500" in ln.replace(" ", "").replace("&lt;", "<") for ln in code)
            assert not any("500/3" in ln or "1/3" in ln for ln in code), "a fraction in the model"
    assert str(parse_guard_text('"x y" & !"a\\"b" | true')) == "true"
    assert str(parse_guard_text('"x y" & !"a\\"b"')) == '!"a\\"b" & "x y"'
