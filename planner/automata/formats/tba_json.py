"""The JSON form of a TBA: a documented, versioned schema, and a strict reader.

Schema ``mitl-planner/tba`` version 1 (keys in this order; every key is required
unless marked optional, and no other key is allowed)::

    {
      "format": "mitl-planner/tba",
      "version": 1,
      "propositions": ["p", "q"],               # atomic propositions, in order
      "clocks": ["x"],                          # clock names, distinct
      "initial": [0],                           # initial location ids, in order
      "acceptance_sets": ["F q", null],         # one entry per set: its name or null
      "non_zeno": false,                        # optional: see below
      "locations": [                            # location i has "id": i
        {"id": 0, "name": "l0", "initial": true,
         "invariant": [{"clock": "x", "op": "<=", "bound": "5/2"}]}
      ],
      "edges": [
        {"source": 0, "target": 0,
         "guard": "p & !q",                     # optional if "cubes" is given
         "cubes": [{"pos": ["p"], "neg": ["q"]}], # optional if "guard" is given
         "clock_guard": [{"clock": "x", "op": "<", "bound": "2.5"}],
         "resets": ["x"], "acceptance": [0]}
      ]
    }

* ``bound`` is an exact non-negative rational: a string ``"5/2"``, ``"2.5"`` or
  ``"3"``, or a JSON integer; a JSON float is refused (it is not exact). The
  writer spells it with :func:`~grammar.ast.format_number` (decimal when exact).
* ``op`` is one of ``<``, ``<=``, ``>``, ``>=``; invariants use ``<``/``<=`` only.
* ``cubes`` is the letter guard in disjunctive normal form (``[]`` is false,
  ``[{"pos": [], "neg": []}]`` is true); ``guard`` is its readable spelling
  (``str(LetterGuard)``: ``!``, ``&``, ``|``, parentheses, ``true``, ``false``).
  The writer gives both; the reader takes ``cubes`` when present and then
  requires ``guard``, if present too, to denote the same letters.
* ``acceptance_sets`` has one entry per transition-based generalized Büchi set:
  all names (strings) or all ``null`` (unnamed). A run accepts iff it takes,
  for every set, infinitely many edges whose ``acceptance`` lists it.
* ``non_zeno`` says which automaton this is: ``true`` for the non-Zeno form of
  :func:`~planner.automata.formats.zeno.with_time_progress` (its last set is named
  ``"time progress: z >= u"``; every accepting run lets time diverge), ``false``
  for a plain one (accepting runs may be Zeno: a checker must then require time
  divergence itself). The writer always gives it; the reader requires it, when
  present, to agree with the last set's name.
* the per-location ``initial`` flag must agree with the ``initial`` list (the
  list keeps the order, which the TBA value has).

:func:`from_json` validates strictly and raises
:class:`~planner.errors.AutomatonFormatError` naming the JSON path of the first
problem, e.g. ``edges[3].clock_guard[0].bound: ...``. The round trip is exact:
``from_json(to_json(a)) == a``. A future incompatible change bumps ``version``;
this reader refuses any version but 1.

>>> from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0"),), (0,), ("x",), ("p",),
...         (Edge(0, 0, LetterGuard.cube(["p"]), (ClockConstraint("x", "<", Fraction(5, 2)),),
...               ("x",), frozenset({0})),), 1, ("F p",))
>>> from_json(to_json(a)) == a
True
>>> from_json(to_json(a).replace('"bound": "2.5"', '"bound": 2.5'))
Traceback (most recent call last):
...
planner.errors.AutomatonFormatError: edges[0].clock_guard[0].bound: 2.5 is a JSON float, \
which is not exact: write the string "2.5"
"""

from __future__ import annotations

import json
import re
from fractions import Fraction
from typing import Any, cast

from grammar.ast import format_number
from planner.automata.formats._common import parse_guard_text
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

__all__ = ["FORMAT", "VERSION", "from_json", "to_json", "to_json_obj"]

FORMAT = "mitl-planner/tba"
"""The value of the ``format`` key."""
VERSION = 1
"""The schema version this module writes and reads."""


# ------------------------------------------------------------------ writer


def _constraint(c: ClockConstraint) -> dict[str, Any]:
    return {"clock": c.clock, "op": c.op, "bound": format_number(c.bound)}


def to_json_obj(tba: TBA) -> dict[str, Any]:
    """The JSON value (dicts and lists) of ``tba``, in the schema of the module docstring."""
    names: list[str | None] = (
        list(tba.acceptance_names) if tba.acceptance_names else [None] * tba.num_acceptance_sets
    )
    init = set(tba.initial)
    return {
        "format": FORMAT,
        "version": VERSION,
        "propositions": list(tba.props),
        "clocks": list(tba.clocks),
        "initial": list(tba.initial),
        "acceptance_sets": names,
        "non_zeno": has_time_progress(tba),
        "locations": [
            {"id": loc.id, "name": loc.name, "initial": loc.id in init,
             "invariant": [_constraint(c) for c in loc.invariant]}
            for loc in tba.locations
        ],
        "edges": [
            {"source": e.source, "target": e.target, "guard": str(e.guard),
             "cubes": [{"pos": list(c.pos), "neg": list(c.neg)} for c in e.guard.cubes],
             "clock_guard": [_constraint(c) for c in e.clock_guard],
             "resets": list(e.resets), "acceptance": sorted(e.acceptance)}
            for e in tba.edges
        ],
    }


def to_json(tba: TBA, *, non_zeno: bool = False) -> str:
    """The JSON text of ``tba``: one location or edge per line, deterministic.

    ``non_zeno=True`` writes :func:`~planner.automata.formats.zeno.with_time_progress` of ``tba``.
    """
    obj = to_json_obj(with_time_progress(tba) if non_zeno else tba)

    def dump(v: Any) -> str:
        return json.dumps(v, ensure_ascii=False)

    lines = ["{"]
    keys = list(obj)
    for k in keys:
        comma = "," if k != keys[-1] else ""
        v = obj[k]
        if k in ("locations", "edges") and v:
            lines.append(f"  {dump(k)}: [")
            lines += [f"    {dump(x)}," for x in v[:-1]] + [f"    {dump(v[-1])}"]
            lines.append(f"  ]{comma}")
        else:
            lines.append(f"  {dump(k)}: {dump(v)}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ reader


class _Reader:
    """Strict validation with JSON paths."""

    def fail(self, path: str, msg: str) -> AutomatonFormatError:
        return AutomatonFormatError(f"{path or '$'}: {msg}")

    def obj(self, v: Any, path: str, required: tuple[str, ...],
            optional: tuple[str, ...] = ()) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise self.fail(path, f"expected an object, found {_kind(v)}")
        for k in required:
            if k not in v:
                raise self.fail(path, f"missing key {k!r}")
        for k in v:
            if k not in required and k not in optional:
                raise self.fail(_join(path, k), "unknown key (allowed: "
                                f"{', '.join(required + optional)})")
        return cast(dict[str, Any], v)

    def lst(self, v: Any, path: str) -> list[Any]:
        if not isinstance(v, list):
            raise self.fail(path, f"expected a list, found {_kind(v)}")
        return v

    def string(self, v: Any, path: str) -> str:
        if not isinstance(v, str):
            raise self.fail(path, f"expected a string, found {_kind(v)}")
        return v

    def strings(self, v: Any, path: str, distinct: bool = True) -> tuple[str, ...]:
        out = tuple(self.string(x, f"{path}[{i}]") for i, x in enumerate(self.lst(v, path)))
        if distinct:
            for i, x in enumerate(out):
                if x in out[:i]:
                    raise self.fail(f"{path}[{i}]", f"{x!r} is listed twice")
        return out

    def nat(self, v: Any, path: str, below: int | None = None, what: str = "") -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(path, f"expected a non-negative integer, found {_kind(v)}")
        if v < 0 or (below is not None and v >= below):
            rng = f" (0..{below - 1})" if below is not None else ""
            raise self.fail(path, f"{v} is not a valid {what or 'index'}{rng}")
        return v

    def bound(self, v: Any, path: str) -> Fraction:
        if isinstance(v, bool):
            raise self.fail(path, "expected a rational, found a boolean")
        if isinstance(v, int):
            value = Fraction(v)
        elif isinstance(v, float):
            raise self.fail(path, f"{v!r} is a JSON float, which is not exact: write the "
                            f"string \"{v!r}\"")
        elif isinstance(v, str) and re.fullmatch(r"\d+(\.\d+)?|\d+/\d+", v.strip()):
            try:
                value = Fraction(v.strip())
            except ZeroDivisionError:
                raise self.fail(path, f"{v!r} divides by zero") from None
        else:
            raise self.fail(path, f"{v!r} is not an exact non-negative rational "
                            "(write e.g. \"5/2\" or \"2.5\")")
        if value < 0:
            raise self.fail(path, f"{v!r} is negative")
        return value

    def constraint(self, v: Any, path: str, clocks: tuple[str, ...],
                   upper_only: bool = False) -> ClockConstraint:
        o = self.obj(v, path, ("clock", "op", "bound"))
        clock = self.string(o["clock"], f"{path}.clock")
        if clock not in clocks:
            raise self.fail(f"{path}.clock", f"unknown clock {clock!r} (clocks: {list(clocks)})")
        op = self.string(o["op"], f"{path}.op")
        ops = ("<", "<=") if upper_only else ("<", "<=", ">", ">=")
        if op not in ops:
            raise self.fail(f"{path}.op", f"{op!r} is not one of {', '.join(ops)}")
        return ClockConstraint(clock, cast(ComparisonOp, op), self.bound(o["bound"],
                                                                          f"{path}.bound"))

    def guard(self, o: dict[str, Any], path: str, props: tuple[str, ...]) -> LetterGuard:
        if "cubes" not in o and "guard" not in o:
            raise self.fail(path, "missing key 'cubes' (or 'guard')")
        text_guard: LetterGuard | None = None
        if "guard" in o:
            text = self.string(o["guard"], f"{path}.guard")
            try:
                text_guard = parse_guard_text(text)
            except AutomatonFormatError as exc:
                raise self.fail(f"{path}.guard", str(exc)) from None
            for p in sorted(text_guard.props()):
                if p not in props:
                    raise self.fail(f"{path}.guard", f"unknown proposition {p!r}")
        if "cubes" not in o:
            assert text_guard is not None
            return text_guard
        cubes = []
        for i, c in enumerate(self.lst(o["cubes"], f"{path}.cubes")):
            cp = f"{path}.cubes[{i}]"
            co = self.obj(c, cp, ("pos", "neg"))
            pos = self.strings(co["pos"], f"{cp}.pos")
            neg = self.strings(co["neg"], f"{cp}.neg")
            for key, names in (("pos", pos), ("neg", neg)):
                for j, p in enumerate(names):
                    if p not in props:
                        raise self.fail(f"{cp}.{key}[{j}]", f"unknown proposition {p!r}")
            both = sorted(set(pos) & set(neg))
            if both:
                raise self.fail(cp, f"{both} both positive and negative")
            cubes.append(Cube(pos, neg))
        guard = LetterGuard(tuple(cubes))
        if text_guard is not None and not _same_letters(text_guard, guard, props):
            raise self.fail(f"{path}.guard", f"{o['guard']!r} does not denote the same letters "
                            f"as cubes ({guard})")
        return guard

    def tba(self, v: Any) -> TBA:
        o = self.obj(v, "", ("format", "version", "propositions", "clocks", "initial",
                             "acceptance_sets", "locations", "edges"), ("non_zeno",))
        if o["format"] != FORMAT:
            raise self.fail("format", f"expected {FORMAT!r}, found {o['format']!r}")
        ver = o["version"]
        if isinstance(ver, bool) or not isinstance(ver, int) or ver != VERSION:
            raise self.fail("version", f"version {o['version']!r} is not supported (this "
                            f"reader knows version {VERSION})")
        props = self.strings(o["propositions"], "propositions")
        clocks = self.strings(o["clocks"], "clocks")
        sets = self.lst(o["acceptance_sets"], "acceptance_sets")
        names = []
        for i, s in enumerate(sets):
            if s is not None and not isinstance(s, str):
                raise self.fail(f"acceptance_sets[{i}]", f"expected a string or null, "
                                f"found {_kind(s)}")
            names.append(s)
        if any(s is None for s in names) and any(s is not None for s in names):
            raise self.fail("acceptance_sets", "either every set has a name or none has")
        n_acc = len(names)
        locs_raw = self.lst(o["locations"], "locations")
        n = len(locs_raw)
        if n == 0:
            raise self.fail("locations", "an automaton needs at least one location")
        initial = tuple(
            self.nat(x, f"initial[{i}]", n, "location id")
            for i, x in enumerate(self.lst(o["initial"], "initial"))
        )
        if not initial:
            raise self.fail("initial", "an automaton needs at least one initial location")
        locations = []
        for i, lv in enumerate(locs_raw):
            lp = f"locations[{i}]"
            lo = self.obj(lv, lp, ("id", "name", "initial", "invariant"))
            if self.nat(lo["id"], f"{lp}.id") != i:
                raise self.fail(f"{lp}.id", f"location {i} must have id {i}, found {lo['id']}")
            name = self.string(lo["name"], f"{lp}.name")
            if not isinstance(lo["initial"], bool):
                raise self.fail(f"{lp}.initial",
                                f"expected a boolean, found {_kind(lo['initial'])}")
            if lo["initial"] != (i in initial):
                raise self.fail(f"{lp}.initial", f"{str(lo['initial']).lower()} disagrees with "
                                f"the 'initial' list {list(initial)}")
            inv = tuple(
                self.constraint(c, f"{lp}.invariant[{j}]", clocks, upper_only=True)
                for j, c in enumerate(self.lst(lo["invariant"], f"{lp}.invariant"))
            )
            locations.append(Location(i, name, inv))
        edges = []
        for i, ev in enumerate(self.lst(o["edges"], "edges")):
            ep = f"edges[{i}]"
            eo = self.obj(ev, ep, ("source", "target", "clock_guard", "resets", "acceptance"),
                          ("guard", "cubes"))
            src = self.nat(eo["source"], f"{ep}.source", n, "location id")
            dst = self.nat(eo["target"], f"{ep}.target", n, "location id")
            guard = self.guard(eo, ep, props)
            cg = tuple(
                self.constraint(c, f"{ep}.clock_guard[{j}]", clocks)
                for j, c in enumerate(self.lst(eo["clock_guard"], f"{ep}.clock_guard"))
            )
            resets = self.strings(eo["resets"], f"{ep}.resets")
            for j, r in enumerate(resets):
                if r not in clocks:
                    raise self.fail(f"{ep}.resets[{j}]", f"unknown clock {r!r}")
            acc_raw = self.lst(eo["acceptance"], f"{ep}.acceptance")
            acc = [self.nat(k, f"{ep}.acceptance[{j}]", n_acc, "acceptance set")
                   for j, k in enumerate(acc_raw)]
            edges.append(Edge(src, dst, guard, cg, resets, frozenset(acc)))
        try:
            out = TBA(tuple(locations), initial, clocks, props, tuple(edges), n_acc,
                      tuple(cast(list[str], names)) if names and names[0] is not None else ())
        except TBAFormatError as exc:
            raise self.fail("", str(exc)) from None
        if "non_zeno" in o:
            flag = o["non_zeno"]
            if not isinstance(flag, bool):
                raise self.fail("non_zeno", f"expected a boolean, found {_kind(flag)}")
            if flag != has_time_progress(out):
                raise self.fail("non_zeno", f"{str(flag).lower()} disagrees with the last "
                                "acceptance set, which is " + (
                                    "" if has_time_progress(out) else "not ")
                                + "the time progress set ('time progress: z >= u')")
        return out


def _same_letters(a: LetterGuard, b: LetterGuard, props: tuple[str, ...]) -> bool:
    if a == b:
        return True
    used = sorted(a.props() | b.props())
    if len(used) > 16:  # pragma: no cover - too large to compare by enumeration
        return False
    for k in range(2 ** len(used)):
        letter = frozenset(p for j, p in enumerate(used) if k >> j & 1)
        if a.holds(letter) != b.holds(letter):
            return False
    return True


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _kind(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    return {dict: "an object", list: "a list", str: "a string", int: "an integer",
            float: "a number"}.get(type(v), type(v).__name__)


def from_json(text: str) -> TBA:
    """The TBA of a JSON text in the schema of the module docstring (strictly validated)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise AutomatonFormatError(
            f"line {exc.lineno} column {exc.colno}: invalid JSON: {exc.msg}"
        ) from None
    return _Reader().tba(value)
