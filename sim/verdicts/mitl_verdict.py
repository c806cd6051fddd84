"""The MITL verdict on an executed run: the formula evaluated exactly on the lasso word of
the regions reached at the switch times (Definition 1), followed by the plan's cycle.

``"satisfied"``, ``"violated"`` (with the top-level conjunct that fails, when and in which
region: ``failed``, ``failed_at`` (s), ``failed_region``, ``reason``), ``"undetermined"`` when
the run stopped early or a switch found the system in no region, or ``"not checked"``.

>>> from grammar import parse
>>> w = LassoWord([{"a"}, {"obs"}], [0, 5], loop_start=1, period=5)
>>> out = failed_conjunct(parse("F[0,20] a & G !obs"), w, [1, 6])
>>> out["failed"], out["failed_at"], out["failed_region"]
('G !obs', 5.0, 6)
>>> failed_conjunct(parse("F[2,3] a"), w, [1, 6])["reason"]
'F[2,3] a fails: no position satisfies a by t = 3 s'
"""

from __future__ import annotations

from fractions import Fraction

from grammar.ast import Always, And, Eventually, Formula
from grammar.printers import to_ascii
from planner import LassoWord, TimedRun, Visit, Workspace, holds
from planner.logic import truth_vector

__all__ = ["failed_conjunct", "mitl_verdict"]


def mitl_verdict(formula: Formula | None, run: TimedRun, visits: list[Visit],
                 reached: list[int | None], ws: Workspace, cycles: int,
                 complete: bool) -> dict[str, object]:
    """The MITL verdict on the executed word: the regions ``reached`` at the switches
    (Definition 1; ``None``: none), then the plan's cycle, as a lasso word. A violated one
    names the conjunct that fails, when and where (:func:`failed_conjunct`)."""
    if formula is None:
        return {"verdict": "not checked", "formula": None}
    text = to_ascii(formula)
    if not complete or any(r is None for r in reached):
        why = "the run stopped early" if not complete else "a switch found no region"
        return {"verdict": "undetermined", "formula": text, "reason": why}
    letters: list[frozenset[str]] = [ws.region(r).labels for r in reached if r is not None]
    times: list[Fraction] = [v.time for v in visits]
    for v in run.cycle:
        letters.append(v.labels)
        times.append(v.time + cycles * run.period)
    word = LassoWord(letters, times, loop_start=len(visits), period=run.period)
    verdict = "satisfied" if holds(formula, word) else "violated"
    out: dict[str, object] = {
        "verdict": verdict, "formula": text, "reached": list(reached),
        "word": [[sorted(a), str(b)] for a, b in zip(letters, times, strict=True)],
        "loop_start": len(visits), "period": str(run.period)}
    if verdict == "violated":
        regions = [*reached, *(v.region for v in run.cycle)]
        out.update(failed_conjunct(formula, word, regions))
    return out


def _conjuncts(f: Formula) -> list[Formula]:
    return [*_conjuncts(f.left), *_conjuncts(f.right)] if isinstance(f, And) else [f]


def failed_conjunct(formula: Formula, word: LassoWord,
                  regions: list[int | None]) -> dict[str, object]:
    """Which top-level conjunct the executed word violates first, when and where: ``G_I chi``
    at the first position in ``I`` where ``chi`` is false; ``F_I chi`` at the end of ``I``
    (no witness by then); any other conjunct at the start."""
    for c in _conjuncts(formula):
        if holds(c, word):
            continue
        at: float | None = 0.0
        region = regions[0]
        how = "false at the start"
        if isinstance(c, Always):
            vec = truth_vector(c.arg, word)
            bad = [k for k, ok in enumerate(vec)
                   if not ok and c.interval.contains(word.times[k])]
            if bad:
                at, region = float(word.times[bad[0]]), regions[bad[0]]
                how = f"{to_ascii(c.arg)} is false at t = {at:.6g} s (region {region})"
            else:
                at, region, how = None, None, f"{to_ascii(c.arg)} is false in a later cycle"
        elif isinstance(c, Eventually) and c.interval.hi is not None:
            at, region = float(c.interval.hi), None
            how = f"no position satisfies {to_ascii(c.arg)} by t = {at:.6g} s"
        return {"failed": to_ascii(c), "failed_at": at, "failed_region": region,
                "reason": f"{to_ascii(c)} fails: {how}"}
    return {"failed": to_ascii(formula), "failed_at": 0.0, "failed_region": regions[0],
            "reason": "the formula is false at the start"}
