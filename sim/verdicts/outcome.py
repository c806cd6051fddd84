"""What an execution means for its user: the outcome and the warnings.

* :func:`outcome`: ``satisfied`` (every verdict holds, the MITL one included) or ``violated``
  with the first verdict that failed, when, and why.
* :func:`warnings`: an execution that holds but only just (a funnel margin below
  :data:`MARGIN_WARNING`) or with a peak force over a bound, each naming the fixes.

The obstacles of a task (the default of the ``obstacles`` verdict) are
:func:`planner.search.objectives.obstacles_of`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sim.verdicts.verify import ExecutionResult

__all__ = ["DEFAULT_MAX_FORCE", "MARGIN_WARNING", "outcome", "warnings"]

MARGIN_WARNING = 1e-3
"""A funnel verdict that holds with a margin ``1 - max |xi|`` below this is warned about."""

DEFAULT_MAX_FORCE = 100.0
"""Default bound (N) on an agent's peak ``||f_i||`` above which a warning is given."""

FIXES = ("slower transitions (a longer transitions.duration), a higher g_s, or "
         "options.feedforward")
"""The remedies named by a warning (feedforward removes the lag behind p_d)."""


def _transition_failures(result: ExecutionResult) -> list[tuple[float, int, str, str]]:
    out = []
    for order, tr in enumerate(result.transitions):
        for v in tr["verdicts"]:
            if not v["holds"]:
                at = next((x for x in (v.get("first_failure"), v["at"]) if x is not None),
                          tr["t0"])
                why = f"{v['name']} fails: '{v['detail']}' does not hold" if v["detail"] \
                    else f"{v['name']} does not hold"
                margin = v.get("margin")
                if margin is not None:
                    why += f" (worst margin {margin:.3g} {v['unit']} at t = {v['at']:.6g} s)"
                out.append((float(at), order, v["name"],
                            f"transition {tr['from']} -> {tr['to']}: {why}"))
    return out


def outcome(result: ExecutionResult) -> dict[str, Any]:
    """``{"verdict": "satisfied" | "violated", "failed_verdict", "time" (s), "cause"}``.

    The failed verdict is the earliest one to fail (by its first failing instant; the MITL
    verdict, which has none, last): ``initial``, a per-transition verdict (``funnel_s``, ``tube``,
    ``obstacles``, ...), the funnel or solver failure that stopped the run (``funnel_s`` /
    ``funnel_v`` for an error that left its funnel, else ``completed``), or ``mitl``.
    """
    if result.ok:
        return {"verdict": "satisfied", "failed_verdict": None, "time": None, "cause": None}
    found = _transition_failures(result)
    summary = result.summary
    for v in summary["verdicts"]:
        if v["name"] == "initial" and not v["holds"]:
            found.append((0.0, -1, "initial", "the start is not inside the first region "
                          f"(Definition 1, margin {v['margin']:.3g} m)"))
    fail = result.failure
    if fail is not None:
        name = "completed"
        if fail.cause == "genuine" and fail.dof is not None:
            name = "funnel_s" if fail.dof.startswith("e_s") else "funnel_v"
        # at the same instant as the verdict it failed, the failure itself tells more
        found.append((fail.time, -2, name,
                      f"{fail.cause}: {fail.message}"))
    if found:
        t, _, name, cause = min(found, key=lambda f: (f[0], f[1]))
        return {"verdict": "violated", "failed_verdict": name,
                "time": t if math.isfinite(t) else None, "cause": cause}
    mitl = summary.get("mitl") or {}
    if mitl.get("verdict") not in (None, "satisfied", "not checked"):
        why = mitl.get("reason") or "the executed word does not satisfy it"
        at = mitl.get("failed_at")
        return {"verdict": "violated", "failed_verdict": "mitl",
                "time": float(at) if isinstance(at, (int, float)) else None,
                "cause": f"the MITL verdict is {mitl.get('verdict')} for "
                         f"{mitl.get('formula')}: {why}"}
    failed = [v for v in summary["verdicts"] if not v["holds"]]
    name = failed[0]["name"] if failed else "completed"
    detail = failed[0]["detail"] if failed else "the execution did not hold"
    return {"verdict": "violated", "failed_verdict": name, "time": None, "cause": detail}


def warnings(result: ExecutionResult, max_force: float = DEFAULT_MAX_FORCE) -> list[str]:
    """Warnings on an execution: funnel margins below :data:`MARGIN_WARNING` and peak forces
    over ``max_force`` (N), each naming the fixes (:data:`FIXES`)."""
    out = []
    for v in result.summary["verdicts"]:
        if v["name"] in ("funnel_s", "funnel_v") and v["holds"] and v["margin"] is not None \
                and v["margin"] < MARGIN_WARNING:
            kind = "position/orientation" if v["name"] == "funnel_s" else "velocity"
            at = "" if v["at"] is None else f" at t = {v['at']:.4g} s"
            out.append(f"{v['name']}: the {kind} error rides its funnel boundary (margin "
                       f"1 - max|xi| = {v['margin']:.3g}{at}, {v['detail']}; below "
                       f"{MARGIN_WARNING:g}): a little more disturbance and it leaves the "
                       f"funnel; fix: {FIXES}")
    over = [p for p in result.summary["peak_inputs"] if float(p["force_norm"]) > max_force]
    if over:
        top = max(over, key=lambda p: float(p["force_norm"]))
        at = top.get("force_at")
        when = "" if at is None else f" at t = {at:.4g} s"
        others = f" ({len(over) - 1} more agent(s) over it)" if len(over) > 1 else ""
        out.append(f"peak input: {top['name']} needs ||f|| = {float(top['force_norm']):.4g} N"
                   f"{when}, over max_input_force = {max_force:g} N{others}; fix: {FIXES}")
    return out
