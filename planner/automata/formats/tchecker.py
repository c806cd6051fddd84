"""TChecker's text format (v0.3 and later) for a TBA, and a reader for it.

The export is a network of two processes, for ``tck-liveness``::

    tck-liveness -a couvscc -l accepting model.tck     (or -a ndfs)

**Letters.** TChecker has no alphabet, so each proposition ``p`` is a bounded
int ``ap_p`` (``int:1:0:1:0:ap_p``, 1 when ``p`` holds) and the process ``Env``
chooses the letter: from ``e0`` it sets the propositions one after the other
(``e0 → e1 → … → en``, two ``choose`` edges per proposition, ``do: ap_p=0`` or
``ap_p=1``), then takes ``step`` back to ``e0`` synchronised with the automaton
(``sync:Env@step:TBA@step``). The automaton's ``step`` edges read the letter in
their guards (``ap_p==1 && ap_q==0``); a guard with several cubes becomes one
edge per cube (TChecker has no ``||``). Every cycle of the network takes
``step``, so an accepting cycle is an infinite run of the TBA. To check the
automaton against a workspace instead, replace ``Env`` by a WTS process that
sets the ``ap_`` variables and takes its moves on ``step``.

**Time.** Constants are integers: every constant is multiplied by
``tba.time_scale()``, stated in the line ``# time scale: k``. A fresh clock
``_delay`` (reset by every ``step``) enforces the TBA's semantics: the first
letter is read at time 0 (``_delay<=0`` on the edges leaving the fresh initial
location ``start``, copies of the edges leaving the TBA's initial locations,
whose invariants join their guards) and later delays are positive
(``_delay>0``). TBA clocks are ``c_<name>``; names are escaped by
:func:`~planner.automata.formats._common.escape_ident` (``_`` doubles, other characters
become ``_<hex>_``).

**Zeno runs.** ``tck-liveness`` looks for accepting cycles of the zone graph and
does not exclude Zeno runs (infinitely many steps in bounded time), which accept
no timed word. So the export is *non-Zeno* by default: it is the TBA of
:func:`~planner.automata.formats.zeno.with_time_progress`, with the clock ``_zeno``
(``c___zeno``) and the acceptance set *time progress* (a copy of every edge
guarded by ``c___zeno>=1``, in scaled units, that resets it), so that every
accepting cycle lets time diverge and ``tck-liveness`` answers for timed words.
The header line ``# time progress: ...`` says which automaton the file holds;
``non_zeno=False`` writes the plain one (exact only where time progress is
guaranteed otherwise, e.g. in a product with a WTS whose moves take fixed
positive durations).

**Acceptance.** The transition-based generalized Büchi condition with ``n``
sets is degeneralised by a counter into locations labelled ``accepting``:
location ``l<i>_<k>`` is TBA location ``i`` while waiting for set ``k``; an edge
in sets ``k, k+1, …, j-1`` (consecutively) moves to level ``j``; level ``n`` is
labelled ``accepting`` and waits for set 0 again. With ``n = 0`` every location
is accepting. Only the reachable pairs are written; a comment line
``# name: "…"`` before a location gives its TBA name.

:func:`from_tchecker` reads this form back (line-numbered
:class:`~planner.errors.AutomatonFormatError` otherwise): the automaton process
becomes the TBA (``start`` included, initial), ``Env`` and ``_delay`` are
dropped (the progress clock of a non-Zeno export is kept, as the clock
``_zeno``), constants are divided by the time scale, edges between the same
locations with the same clocks and acceptance merge into one DNF guard, and an
edge entering an ``accepting`` location is in the one acceptance set. The
result accepts the same timed words as the original TBA (it is not equal to it).

>>> from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0"),), (0,), ("x",), ("p",),
...         (Edge(0, 0, LetterGuard.cube(["p"]), (ClockConstraint("x", "<", Fraction(1, 2)),),
...               ("x",), frozenset({0})),), 1)
>>> text = to_tchecker(a, non_zeno=False)
>>> [line for line in text.splitlines() if line.startswith(("edge:TBA", "# time"))]
['# time scale: 2', '# time progress: no (the plain automaton: accepting cycles may be Zeno)', \
'edge:TBA:start:l0_1:step{provided: _delay<=0 && ap_p==1 && c_x<1 : do: _delay=0; c_x=0}', \
'edge:TBA:l0_1:l0_1:step{provided: _delay>0 && ap_p==1 && c_x<1 : do: _delay=0; c_x=0}']
>>> b = from_tchecker(text)
>>> b.num_locations, b.num_acceptance_sets, b.edges[1].clock_guard
(2, 1, (ClockConstraint(clock='x', op='<', bound=Fraction(1, 2)),))
>>> from_tchecker(to_tchecker(a)).clocks  # the default: non-Zeno
('x', '_zeno')
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from fractions import Fraction
from typing import cast

from planner.automata.formats._common import escape_ident, unescape_ident
from planner.automata.formats.zeno import has_time_progress, with_time_progress
from planner.automata.tba import (
    TBA,
    ClockConstraint,
    ComparisonOp,
    Cube,
    Edge,
    LetterGuard,
    Location,
)
from planner.errors import AutomatonFormatError, TBAFormatError

__all__ = ["ACCEPTING", "from_tchecker", "to_tchecker"]

ACCEPTING = "accepting"
"""The label of the accepting locations (``tck-liveness -l accepting``)."""

_DELAY = "_delay"
_OURS = (_DELAY,)
_PROC = "TBA"
_ENV = "Env"


def _prop(p: str) -> str:
    return "ap_" + escape_ident(p)


def _clock(c: str) -> str:
    return "c_" + escape_ident(c)


def _constraint(c: ClockConstraint, scale: int) -> str:
    return f"{_clock(c.clock)}{c.op}{c.bound * scale}"


def _cube(c: Cube) -> list[str]:
    lits = [(p, 1) for p in c.pos] + [(p, 0) for p in c.neg]
    return [f"{_prop(p)}=={v}" for p, v in sorted(lits)]


def _one_line(text: str) -> str:
    return " ".join(text.split())


def to_tchecker(tba: TBA, name: str = "tba", *, non_zeno: bool = True) -> str:
    """The TChecker model of ``tba`` (see the module docstring); ``name`` names the system.

    ``non_zeno`` (the default) writes :func:`~planner.automata.formats.zeno.with_time_progress`
    of ``tba``, so that every accepting cycle lets time diverge; ``False`` writes the
    plain automaton, whose accepting cycles may be Zeno.
    """
    if non_zeno:
        tba = with_time_progress(tba)
    scale = tba.time_scale()
    n = tba.num_acceptance_sets
    sets = _one_line(", ".join(tba.acceptance_names)) if tba.acceptance_names else ""
    progress = (
        f"yes (the clock {_clock(tba.clocks[-1])} and the last acceptance set): every "
        "accepting cycle lets time diverge" if has_time_progress(tba)
        else "no (the plain automaton: accepting cycles may be Zeno)"
    )
    out = [
        "# TBA exported by planner.automata.formats.tchecker",
        f"# {tba.summary()}",
        f"# time scale: {scale}",
        f"# time progress: {progress}",
        f"# acceptance: {n} generalized Büchi set(s)"
        f"{' (' + sets + ')' if sets else ''}, "
        f"degeneralised into the location label '{ACCEPTING}'",
        f"# check: tck-liveness -a couvscc -l {ACCEPTING} FILE  (or -a ndfs)",
        f"system:{escape_ident(name)}",
        "",
        "event:choose",
        "event:step",
        "",
        f"clock:1:{_DELAY}",
        *(f"clock:1:{_clock(c)}" for c in tba.clocks),
        *(f"int:1:0:1:0:{_prop(p)}" for p in tba.props),
        "",
        "# the environment chooses the letter, one proposition after the other",
        f"process:{_ENV}",
        *(f"location:{_ENV}:e{i}{{initial:}}" if i == 0 else f"location:{_ENV}:e{i}"
          for i in range(len(tba.props) + 1)),
    ]
    for i, p in enumerate(tba.props):
        out += [f"edge:{_ENV}:e{i}:e{i + 1}:choose{{do: {_prop(p)}={v}}}" for v in (0, 1)]
    out += [f"edge:{_ENV}:e{len(tba.props)}:e0:step", "", f"process:{_PROC}",
            f"location:{_PROC}:start{{initial:}}"]
    # Degeneralisation: reachable (location, level) pairs, discovered breadth first.
    ids: dict[tuple[int, int], str] = {}
    order: list[tuple[int, int]] = []
    edges: list[str] = []

    def node(loc: int, level: int) -> str:
        key = (loc, level)
        if key not in ids:
            ids[key] = f"l{loc}_{level}"
            order.append(key)
        return ids[key]

    def emit(src: str, e: Edge, level: int, first: bool) -> None:
        j = 0 if level == n else level
        while j < n and j in e.acceptance:
            j += 1
        dst = node(e.target, j)
        guard = [*tba.locations[e.source].invariant, *e.clock_guard] if first else e.clock_guard
        clocks = [_constraint(c, scale) for c in sorted(set(guard))]
        resets = "; ".join([f"{_DELAY}=0", *(f"{_clock(c)}=0" for c in e.resets)])
        for cube in e.guard.cubes:
            conj = " && ".join([f"{_DELAY}{'<=0' if first else '>0'}", *_cube(cube), *clocks])
            edges.append(f"edge:{_PROC}:{src}:{dst}:step{{provided: {conj} : do: {resets}}}")

    for i in dict.fromkeys(tba.initial):
        for e in tba.out_edges(i):
            emit("start", e, 0, True)
    k = 0
    while k < len(order):
        loc, level = order[k]
        for e in tba.out_edges(loc):
            emit(ids[(loc, level)], e, level, False)
        k += 1
    for loc, level in order:
        attrs = []
        inv = tba.locations[loc].invariant
        if inv:
            attrs.append("invariant: " + " && ".join(_constraint(c, scale) for c in inv))
        if level == n:
            attrs.append(f"labels: {ACCEPTING}")
        out.append(f"# name: {json.dumps(tba.locations[loc].name)}")  # (ASCII, one line)
        out.append(f"location:{_PROC}:{ids[(loc, level)]}" +
                   ("{" + " : ".join(attrs) + "}" if attrs else ""))
    out += edges
    out += ["", f"sync:{_ENV}@step:{_PROC}@step"]
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ reader


_DECL = re.compile(r"^\s*(system|event|clock|int|process|location|edge|sync)\s*:([^{]*)"
                   r"(?:\{([^{}]*)\})?\s*$")
_ATOM = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|==|<|>)\s*(\d+)\s*$")
_ASSIGN = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*0\s*$")


@dataclass
class _Loc:
    name: str
    line: int
    initial: bool = False
    accepting: bool = False
    invariant: tuple[ClockConstraint, ...] = ()


@dataclass
class _Model:
    scale: int = 1
    clocks: dict[str, str] = field(default_factory=dict)  # TChecker id -> TBA clock
    props: dict[str, str] = field(default_factory=dict)  # TChecker id -> proposition
    processes: list[str] = field(default_factory=list)
    locs: dict[str, _Loc] = field(default_factory=dict)  # automaton locations, in order
    edges: dict[tuple[int, int, tuple[ClockConstraint, ...], tuple[str, ...], bool],
                list[Cube]] = field(default_factory=dict)


def _fail(line: int, msg: str) -> AutomatonFormatError:
    return AutomatonFormatError(f"line {line}: {msg}")


def _attrs(text: str | None, line: int) -> dict[str, str]:
    if text is None or not text.strip():
        return {}
    parts = text.split(":")
    if len(parts) % 2:
        raise _fail(line, f"attributes {{{text}}} are not 'key: value' pairs separated by ':'")
    out: dict[str, str] = {}
    for key, value in zip(parts[::2], parts[1::2], strict=True):
        out[key.strip()] = value.strip()
    return out


def _name(ident: str, prefix: str, line: int, what: str) -> str:
    if not ident.startswith(prefix):
        raise _fail(line, f"{what} {ident!r} does not start with {prefix!r} (written by "
                    "planner.automata.formats.tchecker?)")
    try:
        return unescape_ident(ident[len(prefix):])
    except ValueError as exc:
        raise _fail(line, str(exc)) from None


def _clock_atom(m: _Model, ident: str, op: str, value: int, line: int) -> list[ClockConstraint]:
    if ident not in m.clocks:
        raise _fail(line, f"{ident!r} is not a declared clock")
    c, b = m.clocks[ident], Fraction(value, m.scale)
    if op == "==":
        return [ClockConstraint(c, ">=", b), ClockConstraint(c, "<=", b)]
    return [ClockConstraint(c, cast(ComparisonOp, op), b)]


def _edge(m: _Model, f: list[str], attrs: dict[str, str], line: int) -> None:
    if len(f) != 4:
        raise _fail(line, "an edge is edge:PROCESS:SOURCE:TARGET:EVENT")
    proc, src, dst, _event = f
    if proc == _ENV:
        return
    if proc not in m.processes:
        raise _fail(line, f"process {proc!r} is not declared")
    names = list(m.locs)
    for loc in (src, dst):
        if loc not in m.locs:
            raise _fail(line, f"location {loc!r} is not declared in process {proc!r}")
    pos: list[str] = []
    neg: list[str] = []
    clock_guard: list[ClockConstraint] = []
    guard = attrs.get("provided", "")
    for atom in (a for a in guard.split("&&") if a.strip()) if guard.strip() else ():
        am = _ATOM.match(atom)
        if am is None:
            raise _fail(line, f"unsupported guard {atom.strip()!r} (expected a conjunction of "
                        "ap_p==0/1 and clock comparisons with integers)")
        ident, op, num = am.group(1), am.group(2), int(am.group(3))
        if ident in _OURS:
            continue
        if ident in m.props:
            if op != "==" or num not in (0, 1):
                raise _fail(line, f"proposition variable {ident} must be compared with ==0 "
                            "or ==1")
            (pos if num else neg).append(m.props[ident])
        else:
            clock_guard += _clock_atom(m, ident, op, num, line)
    resets: list[str] = []
    for st in (s for s in attrs.get("do", "").split(";") if s.strip()):
        sm = _ASSIGN.match(st)
        if sm is None or (sm.group(1) not in _OURS and sm.group(1) not in m.clocks):
            raise _fail(line, f"unsupported statement {st.strip()!r} (expected clock resets "
                        "x=0 separated by ';')")
        if sm.group(1) not in _OURS:
            resets.append(m.clocks[sm.group(1)])
    try:
        cube = Cube(tuple(pos), tuple(neg))
        e = Edge(0, 0, LetterGuard.FALSE, tuple(clock_guard), tuple(resets))
    except TBAFormatError as exc:
        raise _fail(line, str(exc)) from None
    key = (names.index(src), names.index(dst), e.clock_guard, e.resets, m.locs[dst].accepting)
    m.edges.setdefault(key, []).append(cube)


def from_tchecker(text: str) -> TBA:
    """The TBA of a TChecker model written by :func:`to_tchecker` (see the module docstring)."""
    m = _Model()
    pending_name: str | None = None
    seen_system = False
    for line, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if stripped.startswith("#"):
            sm = re.fullmatch(r"#\s*time scale:\s*(\d+).*", stripped)
            if sm:
                m.scale = int(sm.group(1))
                if m.scale <= 0:
                    raise _fail(line, "the time scale must be positive")
            nm = re.fullmatch(r"#\s*name:\s*(\".*\")\s*", stripped)
            if nm:
                try:
                    pending_name = str(json.loads(nm.group(1)))
                except json.JSONDecodeError:
                    raise _fail(line, "bad location name comment") from None
            continue
        body = raw.split("#", 1)[0]
        if not body.strip():
            continue
        dm = _DECL.match(body)
        if dm is None:
            raise _fail(line, f"not a TChecker declaration: {body.strip()!r}")
        kind, head, attr_text = dm.group(1), dm.group(2), dm.group(3)
        f = [x.strip() for x in head.split(":")]
        attrs = _attrs(attr_text, line)
        if not seen_system and kind != "system":
            raise _fail(line, "the first declaration must be system:NAME")
        if kind == "system":
            if seen_system:
                raise _fail(line, "a second system declaration")
            seen_system = True
        elif kind == "clock":
            if len(f) != 2 or f[0] != "1":
                raise _fail(line, "a clock is clock:1:NAME (arrays are not supported)")
            if f[1] not in _OURS:
                m.clocks[f[1]] = _name(f[1], "c_", line, "clock")
        elif kind == "int":
            if len(f) != 5 or f[:4] != ["1", "0", "1", "0"]:
                raise _fail(line, "a proposition is int:1:0:1:0:ap_NAME")
            m.props[f[4]] = _name(f[4], "ap_", line, "proposition variable")
        elif kind == "process":
            if len(f) != 1:
                raise _fail(line, "a process is process:NAME")
            if f[0] != _ENV:
                if m.processes:
                    raise _fail(line, f"a second automaton process {f[0]!r} (only {_ENV!r} and "
                                "one automaton are supported)")
                m.processes.append(f[0])
        elif kind == "location":
            if len(f) != 2:
                raise _fail(line, "a location is location:PROCESS:NAME")
            if f[0] != _ENV:
                if f[0] not in m.processes:
                    raise _fail(line, f"process {f[0]!r} is not declared")
                if f[1] in m.locs:
                    raise _fail(line, f"location {f[1]!r} is declared twice")
                inv: list[ClockConstraint] = []
                for atom in (a for a in attrs.get("invariant", "").split("&&") if a.strip()):
                    am = _ATOM.match(atom)
                    if am is None or am.group(2) not in ("<", "<="):
                        raise _fail(line, f"unsupported invariant {atom.strip()!r}")
                    inv += _clock_atom(m, am.group(1), am.group(2), int(am.group(3)), line)
                labels = {x.strip() for x in attrs.get("labels", "").split(",")}
                m.locs[f[1]] = _Loc(pending_name if pending_name is not None else f[1], line,
                                    "initial" in attrs, ACCEPTING in labels, tuple(inv))
        elif kind == "edge":
            _edge(m, f, attrs, line)
        pending_name = None
    if not seen_system:
        raise _fail(1, "empty model: no system declaration")
    if not m.locs:
        raise _fail(len(text.splitlines()), "the automaton process has no location")
    initial = tuple(i for i, loc in enumerate(m.locs.values()) if loc.initial)
    if not initial:
        raise _fail(len(text.splitlines()), "no initial location in the automaton process")
    locations = tuple(Location(i, loc.name, loc.invariant) for i, loc in enumerate(m.locs.values()))
    edges = tuple(
        Edge(s, t, LetterGuard(tuple(cubes)), g, r, frozenset({0}) if acc else frozenset())
        for (s, t, g, r, acc), cubes in m.edges.items()
    )
    try:
        return TBA(locations, initial, tuple(m.clocks.values()), tuple(m.props.values()),
                   edges, 1)
    except TBAFormatError as exc:  # pragma: no cover - checked while reading
        raise _fail(len(text.splitlines()), str(exc)) from None

