"""The non-Zeno construction: an accepting run must let time diverge.

A run of a TBA may take infinitely many edges within a bounded time (a *Zeno*
run): the TBA semantics only asks for positive delays. A timed word's times
diverge by definition, so a Zeno accepting run accepts no word, yet a plain
Büchi emptiness check (``tck-liveness``, which searches accepting cycles of the
zone graph) counts it: ``F[0,50] p & G !p`` has the accepting self-loop guarded
by ``t <= 50`` taken ever faster.

:func:`with_time_progress` is the standard construction (Tripakis et al.,
"strongly non-Zeno" automata): a fresh clock ``z`` (``_zeno``) and one more
acceptance set, *time progress*, holding a copy of every edge guarded by
``z >= u`` that resets ``z``, with ``u = 1 / tba.time_scale()`` (one unit of the
scaled integer constants). An accepting run takes such copies infinitely often,
each at least ``u`` after the previous one, so its time diverges; conversely a
run whose time diverges can take a copy whenever ``z >= u``, so the accepted
timed words are the same. The construction is recognised by the name of its
last acceptance set (:func:`has_time_progress`), so exports can say which
automaton they hold.

>>> from fractions import Fraction
>>> from planner.automata.tba import TBA, ClockConstraint, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0"),), (0,), ("x",), ("p",),
...         (Edge(0, 0, LetterGuard.TRUE, (ClockConstraint("x", "<=", Fraction(5, 2)),)),), 0)
>>> b = with_time_progress(a)
>>> b.clocks, b.num_acceptance_sets, b.acceptance_names, has_time_progress(b)
(('x', '_zeno'), 1, ('time progress: _zeno >= 0.5',), True)
>>> [(tuple(map(str, e.clock_guard)), e.resets, sorted(e.acceptance)) for e in b.edges]
[(('x <= 2.5',), (), []), (('_zeno >= 0.5', 'x <= 2.5'), ('_zeno',), [0])]
>>> with_time_progress(b) is b
True
"""

from __future__ import annotations

from fractions import Fraction

from planner.automata.tba import TBA, ClockConstraint, Edge

__all__ = ["PROGRESS", "has_time_progress", "with_time_progress"]

PROGRESS = "time progress"
"""The name of the acceptance set added by :func:`with_time_progress` (then ``: z >= u``)."""


def has_time_progress(tba: TBA) -> bool:
    """Whether ``tba`` was made by :func:`with_time_progress` (its last set is time progress)."""
    names = tba.acceptance_names
    return bool(names) and names[-1].startswith(PROGRESS + ":")


def _fresh(clocks: tuple[str, ...]) -> str:
    name, k = "_zeno", 1
    while name in clocks:
        name, k = f"_zeno{k}", k + 1
    return name


def with_time_progress(tba: TBA) -> TBA:
    """``tba`` with the progress clock and acceptance set (see the module docstring).

    Returns ``tba`` itself when it already has them.
    """
    if has_time_progress(tba):
        return tba
    z = _fresh(tba.clocks)
    unit = Fraction(1, tba.time_scale())
    n = tba.num_acceptance_sets
    names = tba.acceptance_names or tuple(f"acceptance set {k}" for k in range(n))
    edges: list[Edge] = []
    for e in tba.edges:
        edges.append(e)
        edges.append(Edge(e.source, e.target, e.guard,
                          (*e.clock_guard, ClockConstraint(z, ">=", unit)), (*e.resets, z),
                          e.acceptance | {n}))
    return TBA(tba.locations, tba.initial, (*tba.clocks, z), tba.props, tuple(edges), n + 1,
               (*names, f"{PROGRESS}: {ClockConstraint(z, '>=', unit)}"))
