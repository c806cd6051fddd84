"""HOA v1 (the Hanoi Omega-Automata format) for the untimed fragment, and a HOA reader.

:func:`to_hoa` writes a :class:`~planner.automata.tba.TBA` without clock constraints
(no clocks, or only the trivial guard ``x >= 0``, and no invariant; resets are
dropped, they are harmless without constraints) as a transition-based
generalized Büchi automaton: ``acc-name: generalized-Buchi n`` (``Buchi`` for
one set, ``all`` with ``Acceptance: 0 t`` for none), ``{k}`` marks on the edges,
labels as boolean expressions over the indices of ``AP`` (the propositions, in
the order of ``tba.props``). Several initial locations give several ``Start:``
lines. A timed automaton is refused with
:class:`~planner.errors.FormatNotSupportedError`.

HOA has no time, so it cannot hold the non-Zeno construction (a clock) and needs
none: without clock constraints, any accepting run can be timed with unit
delays, so Zeno runs never change emptiness. The header ``time-progress:``
(lowercase, so other tools ignore it) says so.

Semantics: HOA automata read an infinite word ``σ0σ1…``, the first letter on a
transition leaving a start state. Our TBA reads the first letter ``(σ0, 0)`` on
an edge from an initial location, so without clock constraints a TBA accepts a
timed word iff the HOA automaton accepts its letters: the mapping is direct.

:func:`from_hoa` reads HOA v1 (and v1.1): ours, and what Spot writes
(``spot.translate(f).to_str('hoa')``): state-based acceptance (``State: 0 {0}``
puts the sets on every edge leaving the state), ``t``/``f`` labels, ``Alias:``,
state labels, implicit labels, comments ``/* … */``, several ``Start:`` lines.
The acceptance must be ``t``, ``f`` or a conjunction of ``Inf(k)``; sets are
renumbered ``0..n-1`` in increasing order of ``k`` (``f`` gives one set that no
edge is in). Alternation (``&`` in ``Start:`` or in a successor) is refused.
Every error is an :class:`~planner.errors.AutomatonFormatError` naming the line.

>>> from planner.automata.tba import TBA, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0"),), (0,), (), ("p", "q"),
...         (Edge(0, 0, LetterGuard.cube(["p"], ["q"]), acceptance=frozenset({0})),
...          Edge(0, 0, LetterGuard.TRUE)), 1)
>>> print(to_hoa(a), end="")
HOA: v1
States: 1
Start: 0
AP: 2 "p" "q"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels trans-acc
time-progress: "untimed: every accepting run can let time diverge"
--BODY--
State: 0 "l0"
[0&!1] 0 {0}
[t] 0
--END--
>>> from_hoa(to_hoa(a)) == a
True
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from planner.automata.formats._common import BoolExpr, quote, to_letter_guard
from planner.automata.tba import TBA, Edge, LetterGuard, Location
from planner.errors import AutomatonFormatError, FormatNotSupportedError, TBAFormatError

__all__ = ["TIME_PROGRESS", "from_hoa", "is_untimed", "to_hoa"]

TIME_PROGRESS = "untimed: every accepting run can let time diverge"
"""The value of the ``time-progress:`` header: no non-Zeno construction is needed."""


# ------------------------------------------------------------------ writer


def is_untimed(tba: TBA) -> bool:
    """Whether ``tba`` has no invariant and no clock constraint but the trivial ``x >= 0``."""
    if any(loc.invariant for loc in tba.locations):
        return False
    return all(
        c.op == ">=" and c.bound == 0 for e in tba.edges for c in e.clock_guard
    )


def _label(guard: LetterGuard, index: dict[str, int]) -> str:
    if guard.is_false:
        return "f"
    if guard.is_true:
        return "t"
    cubes = []
    for c in guard.cubes:
        lits = sorted(
            [(index[p], str(index[p])) for p in c.pos] + [(index[p], f"!{index[p]}") for p in c.neg]
        )
        cubes.append("&".join(s for _, s in lits))
    if len(cubes) == 1:
        return cubes[0]
    return " | ".join(f"({c})" if "&" in c else c for c in cubes)


def _acceptance(n: int) -> tuple[str, str]:
    if n == 0:
        return "all", "0 t"
    name = "Buchi" if n == 1 else f"generalized-Buchi {n}"
    return name, f"{n} " + "&".join(f"Inf({k})" for k in range(n))


def to_hoa(tba: TBA, name: str | None = None) -> str:
    """The HOA v1 text of the untimed ``tba`` (see the module docstring).

    ``name`` becomes the ``name:`` header when given.
    """
    if not is_untimed(tba):
        raise FormatNotSupportedError(
            "HOA has no clocks: only a TBA without invariants and without clock constraints "
            "(other than x >= 0) can be written as HOA; use json, tchecker or uppaal"
        )
    index = {p: i for i, p in enumerate(tba.props)}
    acc_name, acc = _acceptance(tba.num_acceptance_sets)
    lines = ["HOA: v1"]
    if name is not None:
        lines.append(f"name: {quote(name)}")
    lines.append(f"States: {tba.num_locations}")
    lines += [f"Start: {i}" for i in tba.initial]
    lines.append(" ".join([f"AP: {len(tba.props)}", *(quote(p) for p in tba.props)]))
    lines += [f"acc-name: {acc_name}", f"Acceptance: {acc}"]
    lines.append("properties: trans-labels explicit-labels trans-acc")
    lines.append(f"time-progress: {quote(TIME_PROGRESS)}")
    lines.append("--BODY--")
    for loc in tba.locations:
        lines.append(f"State: {loc.id} {quote(loc.name)}")
        for e in tba.out_edges(loc.id):
            marks = " {" + " ".join(str(k) for k in sorted(e.acceptance)) + "}" \
                if e.acceptance else ""
            lines.append(f"[{_label(e.guard, index)}] {e.target}{marks}")
    lines.append("--END--")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ tokens


_TOKEN_RE = re.compile(
    r"""(?P<ws>[ \t\r]+)|(?P<nl>\n)|(?P<comment>/\*)
    |(?P<string>"(?:[^"\\]|\\.)*")
    |(?P<marker>--(?:BODY|END|ABORT)--)
    |(?P<header>[A-Za-z_][A-Za-z0-9_.-]*:)
    |(?P<int>\d+)
    |(?P<ident>[A-Za-z_][A-Za-z0-9_.-]*)
    |(?P<alias>@[A-Za-z0-9_-]+)
    |(?P<punct>[!&|()\[\]{}])""",
    re.VERBOSE,
)


@dataclass(frozen=True, slots=True)
class _Tok:
    kind: str
    text: str
    line: int


def _tokenize(text: str) -> list[_Tok]:
    toks: list[_Tok] = []
    pos, line = 0, 1
    while pos < len(text):
        m = _TOKEN_RE.match(text, pos)
        if m is None:
            raise AutomatonFormatError(f"line {line}: unexpected character {text[pos]!r}")
        kind = m.lastgroup or ""
        if kind == "comment":  # nested /* ... */
            depth, j = 1, m.end()
            while depth and j < len(text):
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            if depth:
                raise AutomatonFormatError(f"line {line}: unterminated comment")
            line += text.count("\n", pos, j)
            pos = j
            continue
        if kind == "nl":
            line += 1
        elif kind == "string":
            raw = m.group()[1:-1]
            toks.append(_Tok(kind, re.sub(r"\\(.)", r"\1", raw), line))
            line += raw.count("\n")
        elif kind != "ws":
            toks.append(_Tok(kind, m.group(), line))
        pos = m.end()
    toks.append(_Tok("eof", "", line))
    return toks


# ------------------------------------------------------------------ parser


class _Parser:
    def __init__(self, text: str) -> None:
        self.toks = _tokenize(text)
        self.i = 0
        self.aps: list[str] = []
        self.aliases: dict[str, BoolExpr] = {}

    # -- basics
    @property
    def tok(self) -> _Tok:
        return self.toks[self.i]

    def fail(self, msg: str, tok: _Tok | None = None) -> AutomatonFormatError:
        return AutomatonFormatError(f"line {(tok or self.tok).line}: {msg}")

    def take(self, kind: str, text: str | None = None) -> _Tok:
        t = self.tok
        if t.kind != kind or (text is not None and t.text != text):
            want = repr(text) if text is not None else kind
            raise self.fail(f"expected {want}, found {t.text or 'the end'!r}")
        self.i += 1
        return t

    def at(self, kind: str, text: str | None = None) -> bool:
        return self.tok.kind == kind and (text is None or self.tok.text == text)

    def nat(self) -> int:
        return int(self.take("int").text)

    # -- label expressions (over AP indices and aliases)
    def label_or(self) -> BoolExpr:
        args = [self.label_and()]
        while self.at("punct", "|"):
            self.i += 1
            args.append(self.label_and())
        return args[0] if len(args) == 1 else BoolExpr("or", args=tuple(args))

    def label_and(self) -> BoolExpr:
        args = [self.label_not()]
        while self.at("punct", "&"):
            self.i += 1
            args.append(self.label_not())
        return args[0] if len(args) == 1 else BoolExpr("and", args=tuple(args))

    def label_not(self) -> BoolExpr:
        t = self.tok
        if self.at("punct", "!"):
            self.i += 1
            return BoolExpr("not", args=(self.label_not(),))
        if self.at("punct", "("):
            self.i += 1
            e = self.label_or()
            self.take("punct", ")")
            return e
        if t.kind == "ident" and t.text in ("t", "f"):
            self.i += 1
            return BoolExpr("true" if t.text == "t" else "false")
        if t.kind == "int":
            self.i += 1
            k = int(t.text)
            if k >= len(self.aps):
                raise self.fail(f"atomic proposition {k} is not declared (AP: {len(self.aps)})", t)
            return BoolExpr("var", self.aps[k])
        if t.kind == "alias":
            self.i += 1
            if t.text not in self.aliases:
                raise self.fail(f"alias {t.text} is not defined", t)
            return self.aliases[t.text]
        raise self.fail(f"expected a label expression, found {t.text or 'the end'!r}")

    # -- acceptance condition: returns the Inf sets, or None for f
    def acc_cond(self) -> list[int] | None:
        sets: list[int] = []
        false = False
        start = self.tok
        while True:
            depth = 0
            while self.at("punct", "("):
                self.i += 1
                depth += 1
            t = self.tok
            if t.kind == "ident" and t.text == "Inf":
                self.i += 1
                self.take("punct", "(")
                if self.at("punct", "!"):
                    raise self.fail("Inf(!k) is not generalized Büchi acceptance")
                sets.append(self.nat())
                self.take("punct", ")")
            elif t.kind == "ident" and t.text in ("t", "f"):
                self.i += 1
                false = false or t.text == "f"
            elif t.kind == "ident" and t.text == "Fin":
                raise self.fail("Fin(k) acceptance is not supported (generalized Büchi only)", t)
            else:
                raise self.fail(f"bad acceptance condition at {t.text or 'the end'!r}", t)
            for _ in range(depth):
                self.take("punct", ")")
            if self.at("punct", "|"):
                raise self.fail("disjunctive acceptance is not supported (generalized Büchi "
                                "only: t, f or Inf(i)&Inf(j)&...)", start)
            if not self.at("punct", "&"):
                return None if false else sets
            self.i += 1

    def acc_sig(self) -> list[int]:
        out: list[int] = []
        if self.at("punct", "{"):
            self.i += 1
            while self.at("int"):
                out.append(self.nat())
            self.take("punct", "}")
        return out

    # -- the whole automaton
    def automaton(self) -> TBA:
        t = self.take("header", "HOA:")
        version = self.take("ident")
        if version.text not in ("v1", "v1.1"):
            raise self.fail(f"HOA version {version.text!r} is not supported (v1, v1.1)", t)
        n_states: int | None = None
        starts: list[int] = []
        num_sets = 0
        inf_sets: list[int] | None = []
        seen_acc = False
        while not self.at("marker", "--BODY--"):
            h = self.tok
            if h.kind == "eof" or (h.kind == "header" and h.text == "State:"):
                raise self.fail("missing --BODY--")
            self.take("header")
            name = h.text[:-1]
            if name == "States":
                n_states = self.nat()
            elif name == "Start":
                starts.append(self.nat())
                if self.at("punct", "&"):
                    raise self.fail("alternating automata (conjunctive Start:) are not supported")
            elif name == "AP":
                count = self.nat()
                while self.at("string"):
                    self.aps.append(self.take("string").text)
                if len(self.aps) != count:
                    raise self.fail(f"AP: announces {count} propositions, lists {len(self.aps)}",
                                    h)
                if len(set(self.aps)) != len(self.aps):
                    raise self.fail("AP: lists a proposition twice", h)
            elif name == "Alias":
                alias = self.take("alias").text
                self.aliases[alias] = self.label_or()
            elif name == "Acceptance":
                seen_acc = True
                num_sets = self.nat()
                inf_sets = self.acc_cond()
                for k in inf_sets or ():
                    if k >= num_sets:
                        raise self.fail(f"Inf({k}) uses a set beyond the {num_sets} declared", h)
            elif name[0].isupper() and name not in ("HOA",):
                raise self.fail(f"unsupported header {h.text!r}", h)
            else:  # name:, tool:, acc-name:, properties:, ... are informative
                while self.tok.kind not in ("header", "marker", "eof"):
                    self.i += 1
        if not seen_acc:
            raise self.fail("missing Acceptance: header")
        self.take("marker", "--BODY--")
        remap = {k: j for j, k in enumerate(sorted(set(inf_sets)))} if inf_sets is not None \
            else {}
        n_acc = len(remap) if inf_sets is not None else 1
        names: dict[int, str] = {}
        edges: list[tuple[int, int, LetterGuard, frozenset[int], int]] = []
        while self.at("header", "State:"):
            h = self.take("header")
            state_label: BoolExpr | None = None
            if self.at("punct", "["):
                self.i += 1
                state_label = self.label_or()
                self.take("punct", "]")
            s = self.nat()
            if s in names:
                raise self.fail(f"state {s} is defined twice", h)
            names[s] = self.take("string").text if self.at("string") else str(s)
            state_acc = self.acc_sig()
            implicit = 0
            while not self.at("header", "State:") and not self.at("marker"):
                et = self.tok
                label = state_label
                if self.at("punct", "["):
                    if state_label is not None:
                        raise self.fail("an edge label on a state that has a label")
                    self.i += 1
                    label = self.label_or()
                    self.take("punct", "]")
                elif label is None:
                    label = self._implicit(implicit, et)
                    implicit += 1
                target = self.nat()
                if self.at("punct", "&"):
                    raise self.fail("alternating automata (conjunctive successors) are not "
                                    "supported")
                sets = [*self.acc_sig(), *state_acc]
                for k in sets:
                    if k >= num_sets:
                        raise self.fail(f"acceptance set {k} is not declared "
                                        f"(Acceptance: {num_sets})", et)
                acc = frozenset(remap[k] for k in sets if k in remap)
                edges.append((s, target, to_letter_guard(label), acc, et.line))
        end = self.take("marker")
        if end.text != "--END--":
            raise self.fail(f"automaton ends with {end.text}", end)
        return self.build(n_states, starts, names, edges, n_acc, end)

    def _implicit(self, k: int, t: _Tok) -> BoolExpr:
        if k >= 2 ** len(self.aps):
            raise self.fail("more implicit-label edges than letters", t)
        lits = []
        for j, p in enumerate(self.aps):
            v = BoolExpr("var", p)
            lits.append(v if k >> j & 1 else BoolExpr("not", args=(v,)))
        return BoolExpr("and", args=tuple(lits)) if lits else BoolExpr("true")

    def build(
        self,
        n_states: int | None,
        starts: list[int],
        names: dict[int, str],
        edges: list[tuple[int, int, LetterGuard, frozenset[int], int]],
        n_acc: int,
        end: _Tok,
    ) -> TBA:
        used = [*starts, *names, *(e[1] for e in edges)]
        n = n_states if n_states is not None else max(used, default=-1) + 1
        for s in used:
            if s >= n:
                raise self.fail(f"state {s} is out of range (States: {n})", end)
        if not starts:
            raise self.fail("no Start: state (an automaton without initial state)", end)
        locs = tuple(Location(i, names.get(i, str(i))) for i in range(n))
        es = tuple(Edge(s, t, g, acceptance=a) for s, t, g, a, _ in edges)
        try:
            return TBA(locs, tuple(starts), (), tuple(self.aps), es, n_acc)
        except TBAFormatError as exc:  # pragma: no cover - checked above
            raise self.fail(str(exc), end) from None


def from_hoa(text: str) -> TBA:
    """The TBA (no clocks) of a HOA v1 automaton (see the module docstring)."""
    return _Parser(text).automaton()

