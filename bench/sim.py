"""Wall time and real-time factor of the paper's example, with the paper's gains and with the
feedforward option (not in the paper).

Run: ``python bench/sim.py`` (``--repeats N``, ``--plan fastest|paper``, ``--method
Radau|scipy-Radau`` for the in-project or SciPy's integrator, ``--output NAME``). Prints a
table and writes ``bench/results/sim.json``. Each figure is the median over the repeats of one full
:func:`sim.execute.execute` call (integration, traces at 100 Hz, verdicts, summary; no
plots), for the prefix plus one cycle of the plan; the real-time factor is simulated time
over the median wall time (the CPU-time factor is printed too: on a shared machine the wall
time includes waiting for a core). Targets: 10x real time with the paper's gains, 50x with
feedforward.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.execute import execute
from sim.options import ControllerOptions
from sim.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.solver import SolverSettings

CASES = {"paper gains": ControllerOptions(), "feedforward": ControllerOptions(feedforward=True)}
TARGETS = {"paper gains": 10.0, "feedforward": 50.0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--plan", choices=("fastest", "paper"), default="fastest")
    ap.add_argument("--method", default="Radau",
                    help="SolverSettings.method: Radau (in-project, default) or scipy-Radau")
    ap.add_argument("--output", default="sim.json", help="file name in bench/results")
    args = ap.parse_args()
    solver_settings = SolverSettings(method=args.method)
    ws = paper_workspace()
    run = paper_run(args.plan, ws)
    rows = []
    print(f"{'case':<12} {'sim s':>6} {'median wall s':>14} {'min wall s':>11} {'x real time':>12}"
          f" {'x (cpu)':>8} {'target':>7} {'steps':>6} {'nfev':>7} {'njev':>5} {'ok':>3}")
    for name, options in CASES.items():
        walls, cpus, last = [], [], None
        for _ in range(args.repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            last = execute(run, ws, initial_state=paper_initial_state(), formula=PAPER_FORMULA,
                           options=options, solver=solver_settings)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        assert last is not None
        simulated = float(last.summary["simulated_time"])
        med = statistics.median(walls)
        solver = last.summary["solver"]
        row = {
            "case": name, "plan": args.plan, "method": args.method, "simulated_s": simulated,
            "repeats": len(walls),
            "median_wall_s": med, "min_wall_s": min(walls),
            "median_cpu_s": statistics.median(cpus),
            "real_time_factor": simulated / med,
            "cpu_real_time_factor": simulated / statistics.median(cpus),
            "target": TARGETS[name],
            "meets_target": simulated / med >= TARGETS[name], "ok": last.ok,
            "solver": solver,
            "peak_force_N": [p["force_norm"] for p in last.summary["peak_inputs"]],
        }
        rows.append(row)
        print(f"{name:<12} {simulated:>6.0f} {med:>14.2f} {min(walls):>11.2f} "
              f"{row['real_time_factor']:>12.1f} {row['cpu_real_time_factor']:>8.1f} "
              f"{TARGETS[name]:>7.0f} {solver['steps']:>6} "
              f"{solver['nfev']:>7} {solver['njev']:>5} {'yes' if last.ok else 'no':>3}")
    out = Path(__file__).resolve().parent / "results" / args.output
    out.parent.mkdir(exist_ok=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    out.write_text(json.dumps({"benchmark": "sim", "python": platform.python_version(),
                               "machine": platform.machine(), "cpus": os.cpu_count(),
                               "load_average_1min": load, "rows": rows}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
