"""What an execution means for its user: the outcome and the warnings.

* :func:`outcome`: ``satisfied`` (every verdict holds, the MITL one included), ``violated``
  with the first verdict that failed, when, and why, or ``undetermined`` when the numerics
  cannot decide: a numerical failure (a solver stall, whatever the margin) before any verdict
  failed, or a convergence check (:mod:`sim.run.checked`) whose refined run moved the findings
  beyond its bounds. An undetermined run is never violated and never satisfied. ``numerics``
  says ``"converged"``, ``"not converged"`` or ``"unchecked"`` (``settings.numerics = "fast"``).
* :func:`warnings`: an execution that holds but only just (a funnel margin below
  :data:`MARGIN_WARNING`), naming the fixes. Input bounds are verdicts (``input_limits``), not
  warnings.

The obstacles of a task (the default of the ``obstacles`` verdict) are
:func:`planner.search.objectives.obstacles_of`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sim.verdicts.verify import ExecutionResult

__all__ = ["MARGIN_WARNING", "TIGHTEN", "judge", "outcome", "warnings"]

MARGIN_WARNING = 1e-3
"""A funnel verdict that holds with a margin ``1 - max |xi|`` below this is warned about."""

FIXES = ("slower transitions (a longer transitions.duration), a higher g_s, or "
         "options.feedforward")
"""The remedies named by a warning (feedforward removes the lag behind p_d)."""

TIGHTEN = "tighten the tolerances (solver rtol and atol 10 times smaller) or lower min_step"
"""The advice of an undetermined outcome."""


def _transition_failures(result: ExecutionResult) -> list[tuple[float, float, str, str]]:
    out = []
    for order, tr in enumerate(result.transitions):
        for v in tr["verdicts"]:
            if not v["holds"] and v.get("status") != "undetermined":
                at = next((x for x in (v.get("first_failure"), v["at"]) if x is not None),
                          tr["t0"])
                why = f"{v['name']} fails: '{v['detail']}' does not hold" if v["detail"] \
                    else f"{v['name']} does not hold"
                margin = v.get("margin")
                if margin is not None and v["at"] is not None:
                    why += f" (margin {margin:.3g} {v['unit']} at t = {v['at']:.6g} s)"
                out.append((float(at), float(order), v["name"],
                            f"transition {tr['from']} -> {tr['to']}: {why}"))
    return out


def _numerics(result: ExecutionResult) -> dict[str, Any] | None:
    check = result.summary.get("numerics")
    return check if isinstance(check, dict) else None


def outcome(result: ExecutionResult) -> dict[str, Any]:
    """``{"verdict": "satisfied" | "violated" | "undetermined", "failed_verdict", "time"
    (s), "cause", "numerics", "advice"}``.

    The failed verdict is the earliest one to fail (by its first failing instant; the MITL
    verdict, which has none, last): ``initial``, a per-transition verdict (``funnel_s``, ``tube``,
    ``obstacles``, ``input_limits``, ...), the genuine failure that stopped the run
    (``funnel_s`` / ``funnel_v`` for an error that left its funnel, else ``completed``), or
    ``mitl``. A numerical failure before any of them makes the outcome ``undetermined``
    (``time`` is the stall's, ``advice`` says what to do), and so does a convergence check that
    did not converge (``cause`` says what moved; the run's own verdict is kept in it).
    """
    found = judge(result)
    check = _numerics(result)
    if check is None:
        return {**found, "numerics": None, "advice": found.get("advice")}
    label = check["status"]
    out = {**found, "numerics": label}
    if label == "not converged":
        moved = "; ".join(check["moved"]) or "the outcome changed"
        out = {"verdict": "undetermined", "failed_verdict": None, "time": found["time"],
               "cause": f"not converged ({check['refined']['label']} against "
                        f"{check['run']['label']}): {moved}; at the requested resolution the "
                        f"run is {found['verdict']}"
                        + (f" ({found['cause']})" if found.get("cause") else ""),
               "numerics": label, "advice": TIGHTEN}
    else:
        out.setdefault("advice", None)
    return out


def judge(result: ExecutionResult) -> dict[str, Any]:
    """The outcome of one run at one resolution (no convergence check)."""
    if result.ok:
        return {"verdict": "satisfied", "failed_verdict": None, "time": None, "cause": None,
                "advice": None}
    found = _transition_failures(result)
    summary = result.summary
    for v in summary["verdicts"]:
        if v["name"] == "initial" and not v["holds"]:
            found.append((0.0, -1.0, "initial", "the start is not inside the first region "
                          f"(Definition 1, margin {v['margin']:.3g} m)"))
    fail = result.failure
    if fail is not None and fail.cause == "numerical":
        # judged up to the stall: a verdict that failed on the accepted steps before it (or
        # at its instant) stands; else nothing is decided
        found.append((fail.time, math.inf, "", f"numerical: {fail.message}"))
    elif fail is not None:
        name = "completed"
        if fail.cause == "genuine" and fail.dof is not None and fail.reached_funnel:
            name = "funnel_s" if fail.dof.startswith("e_s") else "funnel_v"
        # at the same instant as the verdict it failed, the failure itself tells more
        found.append((fail.time, -2.0, name, f"{fail.cause}: {fail.message}"))
    if found:
        t, _, name, cause = min(found, key=lambda f: (f[0], f[1]))
        when = t if math.isfinite(t) else None
        if not name:
            advice = fail.advice if fail is not None and fail.advice else TIGHTEN
            return {"verdict": "undetermined", "failed_verdict": None, "time": when,
                    "cause": cause, "advice": advice}
        return {"verdict": "violated", "failed_verdict": name, "time": when, "cause": cause,
                "advice": None}
    mitl = summary.get("mitl") or {}
    if mitl.get("verdict") not in (None, "satisfied", "not checked"):
        why = mitl.get("reason") or "the executed word does not satisfy it"
        at = mitl.get("failed_at")
        return {"verdict": "violated", "failed_verdict": "mitl",
                "time": float(at) if isinstance(at, (int, float)) else None,
                "cause": f"the MITL verdict is {mitl.get('verdict')} for "
                         f"{mitl.get('formula')}: {why}", "advice": None}
    failed = [v for v in summary["verdicts"] if not v["holds"]]
    hard = [v for v in failed if v.get("status") != "undetermined"]
    if failed and not hard:
        return {"verdict": "undetermined", "failed_verdict": None, "time": None,
                "cause": f"{failed[0]['name']}: {failed[0]['detail']}", "advice": TIGHTEN}
    name = hard[0]["name"] if hard else "completed"
    detail = hard[0]["detail"] if hard else "the execution did not hold"
    return {"verdict": "violated", "failed_verdict": name, "time": None, "cause": detail,
            "advice": None}


def warnings(result: ExecutionResult) -> list[str]:
    """Warnings on an execution: funnel margins below :data:`MARGIN_WARNING`, each naming the
    fixes (:data:`FIXES`)."""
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
    return out
