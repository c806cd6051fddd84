"""Are docs/robots.md's findings properties of the robots, or of the engine's step?

Run: ``python bench/sim_convergence.py`` (``--horizon S``, ``--budget S``, ``--cases ...``).
For each of the findings' four cases (the paper's robots with the paper's gains, with
feedforward, with feedforward and the free-body feedback, and ``arm6`` with feedforward; the
paper's run 1-2-3-4-5-12-13-14-11-12-5 then the cycle 12-5 from the paper's start, cut at
``--horizon`` simulated seconds, 60 s by default: the whole run) it runs
:func:`sim.run.robots.execute_robots` (compiled loop, no pictures) at ``dt = 0.5 ms`` and
halves ``dt`` until successive results agree (below), with the physics unchanged (the welds'
time constant is a setting of the scene, 1 ms, :data:`sim.model.robots.WELD_TIMECONST`, not a
multiple of ``dt``). Two results agree when

* the outcome is the same: ``ok``, the MITL verdict, and the set of failing verdicts (task space
  and joint space);
* the first failure (if any) is in the same transition and DOF and within 1 % of the horizon;
* every agent's peak force ``||f_i||`` is within 2 %. In a failed run the peak is taken up to
  1 % of the horizon before the earlier of the two failures (the record, 100 Hz; the peaks up
  to the failures when that leaves nothing): the law's
  input grows without bound as ``|xi| -> 1``, so the force in the last steps before an exit
  is a property of how close to the boundary the last step lands, not of the closed loop (both
  runs' peaks up to their failures are reported beside it).

A case is *converged at dt* when ``dt`` agrees with ``dt / 2`` and ``dt / 2`` with ``dt / 4``
(``--confirm 1``: one more halving than the issue's two successive results, because a chaotic
case can agree once by chance: the paper's gains agree at 0.125 / 0.0625 ms on one build of the
loop, then leave the funnel seconds later at 31 us); the finding is ``dt``'s result. A case
stops there, at ``--min-dt`` (1 us, the engine's smallest step) or
when the next halving would exceed ``--budget`` wall seconds for the case (its cost doubles
with each halving): then it is reported *not converged* with the finest step reached.
Writes ``bench/results/sim_convergence.json`` (every run, each pair's changes, package
versions) after each case, and prints a table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from planner import TimedRun, Visit
from sim.control.options import ControllerOptions
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.model.robots import WELD_TIMECONST
from sim.plants.mujoco_plant import EngineSettings
from sim.run.robots import execute_robots

CASES = {
    "paper, the paper's gains": ("paper", False, "grasp"),
    "paper, feedforward": ("paper", True, "grasp"),
    "paper, feedforward, free body": ("paper", True, "object"),
    "arm6, feedforward": ("arm6", True, "grasp"),
}
"""name: (robots, feedforward, feedback) -- docs/robots.md's findings table."""

FAILURE_TOL = 0.01
"""First failures agree within this fraction of the horizon."""
PEAK_TOL = 0.02
"""Peak forces agree within this relative change."""
START_DT = 0.0005
MIN_DT = 1e-6



def _cut(run: TimedRun, horizon: float) -> TimedRun:
    """``run``'s visits up to ``horizon`` s (all of them when the run is shorter)."""
    visits = [*run.prefix, *run.cycle]
    kept = [v for v in visits if float(v.time) <= horizon + 1e-9]
    if len(kept) == len(visits):
        return run
    last = kept[-1]
    return TimedRun(prefix=tuple(kept[:-1]), cycle=(last,),
                    period=Fraction(last.time) + Fraction(1))


def one(name: str, dt: float, horizon: float) -> dict[str, Any]:
    """The case ``name`` at step ``dt`` (see the module)."""
    robots, ff, feedback = CASES[name]
    ws = paper_workspace()
    run = paper_run("paper", workspace=ws)
    cut = _cut(run, horizon)
    t0 = time.perf_counter()
    steps = int(horizon / dt) + 100
    r = execute_robots(cut, ws, robots=robots, initial_state=paper_initial_state(),
                       formula=PAPER_FORMULA if cut is run else None,
                       options=ControllerOptions(feedforward=ff),
                       engine=EngineSettings(timestep=dt, feedback=feedback,
                                             max_steps=max(steps, 1000)))
    wall = time.perf_counter() - t0
    rec = r.step_record
    s = r.summary
    js = s["joint_space"]
    failing = sorted([v["name"] for v in s["verdicts"] if not v["holds"]]
                     + [f"joint:{v['name']}" for v in js["verdicts"] if not v["holds"]])
    first = js["first_failure"]
    return {"case": name, "timestep": dt, "wall_s": wall, "ok": bool(r.ok),
            "mitl": s["mitl"].get("verdict") if s.get("mitl") else None,
            "simulated_s": s["simulated_time"], "steps": s["solver"]["steps"],
            "failing": failing,
            "failure": None if r.failure is None else {
                "time": r.failure.time, "dof": r.failure.dof,
                "transition": r.failure.transition, "message": r.failure.message},
            "first_robot_failure": None if first is None else {
                "time": first["time"], "verdict": first["verdict"]},
            "verdicts": {v["name"]: [v["holds"], v["margin"]] for v in s["verdicts"]},
            "joint_space": {v["name"]: [v["holds"], v["margin"]] for v in js["verdicts"]},
            "peak_force": [p["force_norm"] for p in s["peak_inputs"]],
            "max_weld_error": js.get("max_weld_error"),
            "min_singular_value": js.get("min_singular_value"),
            "unrealised_wrench": js.get("unrealised_wrench"),
            "_t": rec.t.copy(), "_force": rec.force_norm.copy()}


def compare(a: dict[str, Any], b: dict[str, Any], horizon: float) -> dict[str, Any]:
    """The changes from ``a`` (coarser) to ``b`` (half its step), and whether they agree."""
    same_outcome = (a["ok"], a["mitl"], a["failing"]) == (b["ok"], b["mitl"], b["failing"])
    fa, fb = a["failure"], b["failure"]
    if fa is None or fb is None:
        failure_ok = fa is None and fb is None
        moved = None
    else:
        moved = abs(fa["time"] - fb["time"])
        failure_ok = (fa["transition"], fa["dof"]) == (fb["transition"], fb["dof"]) and \
            moved <= FAILURE_TOL * horizon
    pa, pb, cut = a["peak_force"], b["peak_force"], None
    if fa is not None and fb is not None and \
            min(fa["time"], fb["time"]) - FAILURE_TOL * horizon > 0.0:
        cut = min(fa["time"], fb["time"]) - FAILURE_TOL * horizon
        pa, pb = _peaks_before(a, cut), _peaks_before(b, cut)
    peaks = [abs(x - y) / max(abs(y), 1e-12) for x, y in zip(pa, pb, strict=True)]
    peaks_ok = max(peaks) <= PEAK_TOL
    return {"from": a["timestep"], "to": b["timestep"], "same_outcome": same_outcome,
            "failure_moved_s": moved, "failure_ok": failure_ok, "peaks_up_to_s": cut,
            "peaks_compared": [pa, pb], "peak_change": peaks, "peaks_ok": peaks_ok,
            "agree": same_outcome and failure_ok and peaks_ok}


def _peaks_before(row: dict[str, Any], cut: float) -> list[float]:
    """Each agent's largest recorded ``||f_i||`` at ``t <= cut`` (0 when there is none)."""
    keep = row["_t"] <= cut
    if not keep.any():
        return [0.0] * row["_force"].shape[1]
    return [float(v) for v in row["_force"][keep].max(axis=0)]


def study(name: str, horizon: float, budget: float, min_dt: float,
          confirm: int = 1) -> dict[str, Any]:
    """Halve ``dt`` from :data:`START_DT` until ``1 + confirm`` successive pairs of runs agree
    (see the module)."""
    runs: list[dict[str, Any]] = []
    pairs: list[dict[str, Any]] = []
    dt, spent = START_DT, 0.0
    verdict = "not converged"
    while True:
        row = one(name, dt, horizon)
        spent += row["wall_s"]
        runs.append(row)
        print(f"  {name:<31} {dt * 1e6:>8.3f} us  {_cell(row)}  ({row['wall_s']:.1f} s)",
              flush=True)
        if len(runs) >= 2:
            pairs.append(compare(runs[-2], runs[-1], horizon))
            if len(pairs) > confirm and all(q["agree"] for q in pairs[-1 - confirm:]):
                verdict = "converged"
                break
        nxt = dt / 2.0
        if nxt < min_dt * (1 - 1e-9) or spent + 2.2 * row["wall_s"] > budget:
            break
        dt = nxt
    converged_at = runs[-2 - confirm]["timestep"] if verdict == "converged" else None
    return {"case": name, "verdict": verdict, "converged_at": converged_at,
            "finest": runs[-1]["timestep"], "runs": runs, "pairs": pairs, "wall_s": spent}


def _public(study: dict[str, Any]) -> dict[str, Any]:
    """``study`` without the runs' force records (kept for the comparisons only)."""
    runs = [{k: v for k, v in r.items() if not k.startswith("_")} for r in study["runs"]]
    return {**study, "runs": runs}


def _cell(r: dict[str, Any]) -> str:
    f = r["failure"]
    out = ("holds" if r["ok"] else "violated") if f is None else \
        f"exit {f['dof']} at {f['time']:.4f} s (transition {f['transition']})"
    if f is None and r["failing"]:
        out += f" [{', '.join(r['failing'])}]"
    peaks = "/".join(f"{p:.1f}" for p in r["peak_force"])
    return f"{out}; mitl {r['mitl']}; f {peaks} N"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=float, default=60.0)
    ap.add_argument("--budget", type=float, default=400.0, help="wall s per case")
    ap.add_argument("--min-dt", type=float, default=MIN_DT)
    ap.add_argument("--confirm", type=int, default=1,
                    help="extra successive agreeing pairs required (0: the issue's two results)")
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results"
                    / "sim_convergence.json")
    args = ap.parse_args()
    ws = paper_workspace()
    c1, c2 = ws.region(1), ws.region(2)
    warm = TimedRun(prefix=(Visit(1, Fraction(0), c1.labels, c1.center),),
                    cycle=(Visit(2, Fraction(1, 10), c2.labels, c2.center),),
                    period=Fraction(1, 5))
    execute_robots(warm, ws, initial_state=paper_initial_state())  # compile or load first
    studies = []
    for name in args.cases:
        studies.append(study(name, args.horizon, args.budget, args.min_dt, args.confirm))
        args.out.write_text(json.dumps({
            "bench": "sim_convergence", "horizon_s": args.horizon, "budget_s": args.budget,
            "confirm": args.confirm,
            "weld_timeconst_s": WELD_TIMECONST, "start_dt_s": START_DT,
            "failure_tol_of_horizon": FAILURE_TOL, "peak_tol": PEAK_TOL,
            **environment(),
            "studies": [_public(st) for st in studies]}, indent=1, default=str) + "\n",
            encoding="utf-8")
    print(f"\n{'case':<31} {'verdict':<14} {'at dt':>10}  finding (at that dt)")
    for s in studies:
        at = s["converged_at"] or s["finest"]
        row = next(r for r in s["runs"] if r["timestep"] == at)
        print(f"{s['case']:<31} {s['verdict']:<14} {at * 1e6:>7.2f} us  {_cell(row)}")


if __name__ == "__main__":
    main()
