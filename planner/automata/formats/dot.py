"""Graphviz DOT drawing of a TBA, for viewing (``dot -Tsvg tba.dot``); there is no reader.

Locations are circles labelled with their name (and invariant, ``inv: x <= 3``),
initial ones marked by an arrow from a point; edge labels have one line per
part: the letter guard, the clock guard, the resets (``x := 0``) and the
acceptance marks (``{0 1}``, the indices of the sets, named in the graph
label). Edges in some acceptance set are drawn bold. The output depends only
on the automaton (same TBA, same text). ``non_zeno=True`` draws the non-Zeno
form (:func:`~planner.automata.formats.zeno.with_time_progress`); a comment says which.

>>> from fractions import Fraction
>>> from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0", (ClockConstraint("x", "<=", Fraction(3)),)),), (0,), ("x",),
...         ("p",), (Edge(0, 0, LetterGuard.cube(["p"]), (), ("x",), frozenset({0})),), 1)
>>> print(to_dot(a), end="")
digraph "tba" {
  // 1 locations, 1 edges, 1 clocks [x:3], 1 acceptance sets
  // time progress: no (the plain automaton: accepting runs may be Zeno)
  rankdir=LR;
  label="acceptance: {0}";
  node [shape=circle, fontname="Helvetica"];
  edge [fontname="Helvetica"];
  init0 [shape=point, label=""];
  init0 -> 0;
  0 [label="l0\\ninv: x <= 3"];
  0 -> 0 [label="p\\nx := 0\\n{0}", style=bold];
}
"""

from __future__ import annotations

from planner.automata.formats._common import quote
from planner.automata.formats.zeno import has_time_progress, with_time_progress
from planner.automata.tba import TBA, ClockConstraint

__all__ = ["to_dot"]


def _conj(cs: tuple[ClockConstraint, ...]) -> str:
    return " && ".join(str(c) for c in cs)


def to_dot(tba: TBA, name: str = "tba", *, non_zeno: bool = False) -> str:
    """The DOT text of ``tba`` (see the module docstring)."""
    if non_zeno:
        tba = with_time_progress(tba)
    progress = ("yes (the last set): every accepting run lets time diverge"
                if has_time_progress(tba)
                else "no (the plain automaton: accepting runs may be Zeno)")
    out = [f"digraph {quote(name)} {{", f"  // {tba.summary()}",
           f"  // time progress: {progress}", "  rankdir=LR;"]
    if tba.num_acceptance_sets:
        sets = [
            f"{{{k}}}" + (f" {tba.acceptance_names[k]}" if tba.acceptance_names else "")
            for k in range(tba.num_acceptance_sets)
        ]
        out.append(f"  label={quote('acceptance: ' + ', '.join(sets))};")
    else:
        out.append(f"  label={quote('acceptance: every infinite run')};")
    out += ['  node [shape=circle, fontname="Helvetica"];', '  edge [fontname="Helvetica"];']
    for k, i in enumerate(dict.fromkeys(tba.initial)):
        out += [f'  init{k} [shape=point, label=""];', f"  init{k} -> {i};"]
    for loc in tba.locations:
        label = loc.name + (f"\ninv: {_conj(loc.invariant)}" if loc.invariant else "")
        out.append(f"  {loc.id} [label={_label(label)}];")
    for e in tba.edges:
        parts = [str(e.guard)]
        if e.clock_guard:
            parts.append(_conj(e.clock_guard))
        if e.resets:
            parts.append(", ".join(f"{c} := 0" for c in e.resets))
        if e.acceptance:
            parts.append("{" + " ".join(str(k) for k in sorted(e.acceptance)) + "}")
        style = ", style=bold" if e.acceptance else ""
        out.append(f"  {e.source} -> {e.target} [label={_label(chr(10).join(parts))}{style}];")
    out.append("}")
    return "\n".join(out) + "\n"


def _label(text: str) -> str:
    """A DOT string with ``\\n`` line breaks (the text itself is escaped)."""
    return quote(text).replace("\n", "\\n")

