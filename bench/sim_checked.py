"""The cost of the convergence check (``settings.numerics``) on the paper's job, and the paper's
run across tolerances.

Run: ``python bench/sim_checked.py`` (``--repeats N``, ``--no-sweep``). Writes
``bench/results/sim_checked.json``. Two parts:

* **checked against fast**: the whole simulation job of ``POST /v1/simulations`` with the body
  of ``GET /v1/examples/paper`` ``"simulation"`` (plan, simulate, verify, the five PNG plots),
  in process, with ``settings.numerics`` ``"fast"`` (one run) and ``"checked"`` (the run
  again at ``rtol`` and ``atol`` / 10), alternated run by run after one warm run of each
  (warm: the compiled core loaded, the process's one-time costs paid); medians of wall and
  CPU time, the ratio checked / fast measured in the same process, and the convergence
  check's figures;
* **the tolerance sweep**: the paper's run (paper gains, the fastest plan, 50 s) at ``rtol``
  1e-5 to 1e-9 (``atol = rtol / 1000``), each once with ``numerics="fast"`` and once
  ``"checked"``: the outcome (never a genuine violation: satisfied, or undetermined where the
  solver stalls), the failure's class and time, the funnel margin, the steps.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from bench.record import environment

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))



def job_cost(repeats: int) -> dict[str, Any]:
    from app.api.routes.plans import limits_of
    from app.core.config import Settings
    from app.jobs import simulation
    from app.models.simulations import PAPER_SIMULATION_REQUEST, SimulationRequest

    settings = Settings()
    limits = {**limits_of(settings), "max_simulation_seconds": settings.max_simulation_seconds,
              "max_result_bytes": settings.max_result_bytes,
              "max_inline_sample_values": settings.max_inline_sample_values}
    walls: dict[str, list[float]] = {"fast": [], "checked": []}
    cpus: dict[str, list[float]] = {"fast": [], "checked": []}
    last: dict[str, Any] = {}
    for k in range(repeats + 1):
        for mode in ("fast", "checked"):
            raw = json.loads(json.dumps(PAPER_SIMULATION_REQUEST))
            raw["settings"]["numerics"] = mode
            body = SimulationRequest.model_validate(raw).model_dump(mode="json")
            t0, c0 = time.perf_counter(), time.process_time()
            out, _ = simulation.simulate({"request": body, "limits": limits},
                                         lambda fraction: None)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if k:
                walls[mode].append(wall)
                cpus[mode].append(cpu)
            last[mode] = out
    med = {m: statistics.median(v) for m, v in walls.items()}
    check = last["checked"]["execution"]["summary"]["numerics"]
    return {
        "repeats": repeats, "median_wall_s": med,
        "median_cpu_s": {m: statistics.median(v) for m, v in cpus.items()},
        "ratio_checked_over_fast": med["checked"] / med["fast"],
        "outcome": {m: last[m]["outcome"] for m in last},
        "check": {"status": check["status"], "moved": check["moved"],
                  "run": check["run"], "refined": check["refined"],
                  "verdicts": check["verdicts"], "peaks": check["peaks"],
                  "bounds": check["bounds"]},
    }


def sweep() -> list[dict[str, Any]]:
    from sim.integrator.solver import SolverSettings
    from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
    from sim.run.checked import execute_checked
    from sim.verdicts.outcome import outcome

    ws = paper_workspace()
    rows = []
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
        for mode in ("fast", "checked"):
            solver = SolverSettings(rtol=rtol, atol=rtol * 1e-3)
            t0 = time.perf_counter()
            res = execute_checked(paper_run("fastest", ws), ws, numerics=mode,
                                  solver=solver, formula=PAPER_FORMULA,
                                  initial_state=paper_initial_state())
            wall = time.perf_counter() - t0
            found = outcome(res)
            funnel_s = next(v for v in res.summary["verdicts"] if v["name"] == "funnel_s")
            row = {"rtol": rtol, "atol": rtol * 1e-3, "numerics": mode,
                   "outcome": found["verdict"], "failed_verdict": found["failed_verdict"],
                   "convergence": found["numerics"], "time": found["time"],
                   "failure": None if res.failure is None else {
                       "cause": res.failure.cause, "time": res.failure.time},
                   "funnel_s_margin": funnel_s["margin"],
                   "steps": res.summary["solver"]["steps"], "wall_s": wall,
                   "moved": res.summary["numerics"]["moved"]}
            rows.append(row)
            fail = row["failure"]
            what = "" if fail is None else f"{fail['cause']} at {fail['time']:.4g} s"
            print(f"rtol {rtol:<6g} {mode:<8} {found['verdict']:<13} "
                  f"{found['numerics'] or '':<14} {what:<26}"
                  f" margin {funnel_s['margin']:.4g} steps {row['steps']:>6} "
                  f"wall {wall:6.2f} s")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("--output", default="sim_checked.json")
    args = ap.parse_args()
    from sim.run.core import warm_up

    warm_up()
    cost = job_cost(args.repeats)
    fast, checked = cost["median_wall_s"]["fast"], cost["median_wall_s"]["checked"]
    print(f"paper job, warm, median of {args.repeats}: fast {fast:.3f} s, checked "
          f"{checked:.3f} s ({cost['ratio_checked_over_fast']:.2f}x); CPU fast "
          f"{cost['median_cpu_s']['fast']:.3f} s, checked {cost['median_cpu_s']['checked']:.3f} s;"
          f" check {cost['check']['status']}, moved {cost['check']['moved']}")
    rows = [] if args.no_sweep else sweep()
    out = Path(__file__).resolve().parent / "results" / args.output
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    out.write_text(json.dumps({
        "benchmark": "sim_checked", **environment(), "load_average": load, "paper_job": cost,
        "sweep": rows}, indent=2) + "\n")
    print(f"load average {load}; wrote {out}")


if __name__ == "__main__":
    main()
