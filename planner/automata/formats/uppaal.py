"""UPPAAL XML (``nta``) of a TBA, for viewing and simulating it in UPPAAL; there is no reader.

UPPAAL has no Büchi (accepting-cycle) query, so the acceptance condition is
only shown, not checked: each transition's ``comments`` label lists its
acceptance sets (``acceptance {0 1}``) and the global declaration names them.
Check the Büchi condition with ``tck-liveness`` on the TChecker export
(:mod:`planner.automata.formats.tchecker`). The file says so in its declaration.

The model has two templates:

* ``Env`` sets the letter: each proposition ``p`` is a global ``bool ap_p``,
  toggled by a self-loop of ``Env`` (click it in the simulator);
* ``TBA`` is the automaton: location ``l<i>`` is TBA location ``i`` (its name is
  in a ``comments`` label, its invariant an ``invariant`` label); a transition per
  cube of the letter guard has the ``guard`` (propositions, clocks) and the
  ``assignment`` (resets). The urgent initial location ``start`` has copies of
  the edges leaving the TBA's initial locations, so the first letter is read
  at time 0; the clock ``t_delay``, reset on every transition, makes later
  delays positive (``t_delay > 0``), as in the TBA's semantics.

**Zeno runs.** By default the model is the non-Zeno TBA of
:func:`~planner.automata.formats.zeno.with_time_progress` (the clock ``c___zeno`` and the
set *time progress*: an accepting run must take the copies guarded by
``c___zeno >= 1`` infinitely often, so its time diverges); ``non_zeno=False``
keeps the plain automaton. The declaration says which (``// time progress:``).

Clock ``x`` is ``c_x`` and proposition ``p`` is ``ap_p`` (names escaped by
:func:`~planner.automata.formats._common.escape_ident`); constants are multiplied by
``tba.time_scale()`` to make them integers (stated in the declaration).
The XML is well formed (``xml.etree`` parses it) and deterministic.

>>> import xml.etree.ElementTree as ET
>>> from planner.automata.tba import TBA, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0"),), (0,), (), ("p",),
...         (Edge(0, 0, LetterGuard.cube(["p"]), acceptance=frozenset({0})),), 1)
>>> root = ET.fromstring(to_uppaal(a, non_zeno=False))
>>> [t.findtext("name") for t in root.iter("template")], root.findtext("system")
(['Env', 'TBA'], 'system Env, TBA;')
>>> [lab.text for lab in root.iter("label") if lab.get("kind") == "guard"]
['t_delay <= 0 && ap_p', 't_delay > 0 && ap_p']
>>> [lab.text for lab in ET.fromstring(to_uppaal(a)).iter("label") if lab.get("kind") == "guard"]
['t_delay <= 0 && ap_p', 't_delay <= 0 && ap_p && c___zeno >= 1', 't_delay > 0 && ap_p', \
't_delay > 0 && ap_p && c___zeno >= 1']
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from planner.automata.formats._common import escape_ident
from planner.automata.formats.zeno import has_time_progress, with_time_progress
from planner.automata.tba import TBA, ClockConstraint, Cube, Edge

__all__ = ["to_uppaal"]

_DOCTYPE = ("<!DOCTYPE nta PUBLIC '-//Uppaal Team//DTD Flat System 1.1//EN' "
            "'http://www.it.uu.se/research/group/darts/uppaal/flat-1_2.dtd'>")
_DELAY = "t_delay"


def _prop(p: str) -> str:
    return "ap_" + escape_ident(p)


def _clock(c: str) -> str:
    return "c_" + escape_ident(c)


def _constraint(c: ClockConstraint, scale: int) -> str:
    return f"{_clock(c.clock)} {c.op} {c.bound * scale}"


def _cube(c: Cube) -> list[str]:
    lits = [(p, _prop(p)) for p in c.pos] + [(p, "!" + _prop(p)) for p in c.neg]
    return [s for _, s in sorted(lits)]


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attrs: str) -> ET.Element:
    el = ET.SubElement(parent, tag, attrs)
    if text is not None:
        el.text = text
    return el


def _location(tmpl: ET.Element, ident: str, name: str, pos: int,
              invariant: str = "", comment: str = "", urgent: bool = False) -> None:
    loc = _sub(tmpl, "location", id=ident, x=str(200 * (pos % 6)), y=str(150 * (pos // 6)))
    _sub(loc, "name", name)
    if invariant:
        _sub(loc, "label", invariant, kind="invariant")
    if comment:
        _sub(loc, "label", comment, kind="comments")
    if urgent:
        _sub(loc, "urgent")


def _transition(tmpl: ET.Element, src: str, dst: str, guard: str = "", assign: str = "",
                comment: str = "") -> None:
    tr = _sub(tmpl, "transition")
    _sub(tr, "source", ref=src)
    _sub(tr, "target", ref=dst)
    if guard:
        _sub(tr, "label", guard, kind="guard")
    if assign:
        _sub(tr, "label", assign, kind="assignment")
    if comment:
        _sub(tr, "label", comment, kind="comments")


def to_uppaal(tba: TBA, *, non_zeno: bool = True) -> str:
    """The UPPAAL XML text of ``tba`` (see the module docstring); ``non_zeno=False``
    writes the plain automaton instead of its non-Zeno form."""
    if non_zeno:
        tba = with_time_progress(tba)
    scale = tba.time_scale()
    progress = (
        f"yes (clock {_clock(tba.clocks[-1])}, the last set): an accepting run lets time "
        "diverge" if has_time_progress(tba) else "no (plain automaton: accepting runs may be "
        "Zeno)"
    )
    names = tba.acceptance_names
    decl = [
        "// TBA exported by planner.automata.formats.uppaal, for viewing and simulating.",
        f"// {tba.summary()}",
        "// UPPAAL has no Büchi (accepting-cycle) query: the acceptance sets below are shown in",
        "// the transitions' comments, not checked; use tck-liveness on the TChecker export.",
        f"// acceptance: {tba.num_acceptance_sets} transition-based generalized Büchi set(s)",
        *(f"//   set {k}: {' '.join(names[k].split())}" for k in range(len(names))),
        f"// time scale: {scale} (every clock constant is multiplied by {scale})",
        f"// time progress: {progress}",
        f"clock {_DELAY};  // time since the last letter: later delays must be positive",
        *(f"clock {_clock(c)};  // TBA clock {c}" for c in tba.clocks),
        *(f"bool {_prop(p)} = false;  // proposition {p}" for p in tba.props),
    ]
    nta = ET.Element("nta")
    _sub(nta, "declaration", "\n".join(decl) + "\n")

    env = _sub(nta, "template")
    _sub(env, "name", "Env")
    _location(env, "env0", "choose", 0, comment="toggle the propositions of the next letter")
    _sub(env, "init", ref="env0")
    for p in tba.props:
        _transition(env, "env0", "env0", assign=f"{_prop(p)} = !{_prop(p)}",
                    comment=f"toggle {p}")

    tmpl = _sub(nta, "template")
    _sub(tmpl, "name", "TBA")
    _location(tmpl, "start", "start", 0, comment="initial: the first letter is read at time 0",
              urgent=True)
    for loc in tba.locations:
        inv = " && ".join(_constraint(c, scale) for c in loc.invariant)
        _location(tmpl, f"id{loc.id}", f"l{loc.id}", loc.id + 1, inv, loc.name)
    _sub(tmpl, "init", ref="start")

    def emit(src: str, e: Edge, first: bool) -> None:
        guard = [*tba.locations[e.source].invariant, *e.clock_guard] if first else e.clock_guard
        clocks = [_constraint(c, scale) for c in sorted(set(guard))]
        assign = ", ".join([f"{_DELAY} = 0", *(f"{_clock(c)} = 0" for c in e.resets)])
        acc = "acceptance {" + " ".join(str(k) for k in sorted(e.acceptance)) + "}" \
            if e.acceptance else ""
        for cube in e.guard.cubes:
            conj = [f"{_DELAY} <= 0" if first else f"{_DELAY} > 0", *_cube(cube), *clocks]
            _transition(tmpl, src, f"id{e.target}", " && ".join(conj), assign, acc)

    for i in dict.fromkeys(tba.initial):
        for e in tba.out_edges(i):
            emit("start", e, True)
    for e in tba.edges:
        emit(f"id{e.source}", e, False)
    _sub(nta, "system", "system Env, TBA;")
    ET.indent(nta, space="  ")
    body = ET.tostring(nta, encoding="unicode")
    return f'<?xml version="1.0" encoding="utf-8"?>\n{_DOCTYPE}\n{body}\n'
