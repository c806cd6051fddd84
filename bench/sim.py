"""Wall time and real-time factor of whole simulations, compiled core against the reference.

Run: ``python bench/sim.py`` (``--repeats N`` for the compiled runs, ``--reference-repeats``,
``--plan fastest|paper``, ``--case NAME``, ``--no-cold``, ``--output NAME``). Prints a table
and writes ``bench/results/sim.json``. Each figure is the median over the repeats of one full
:func:`sim.run.execute.execute` call (integration, traces at 100 Hz, verdicts, summary; no plots).
Cases:

* ``paper gains``, ``feedforward``: the paper's example (prefix plus one cycle, 50 s);
* ``N=1``, ``N=16``: the same run with 1 and 16 agents (paper gains);
* ``short moves``: a 6 x 6 planar grid of 4 m cells, 18 moves of 4 s each along a
  boustrophedon (72 s, paper gains);
* ``paper job``: the whole simulation job of ``POST /v1/simulations`` with the body of
  ``GET /v1/examples/paper`` ``"simulation"``, in process (:func:`app.jobs.simulation.simulate`:
  plan, simulate, verify, the five PNG plots; then the result's JSON text as the job store
  encodes it), with the plots' and the JSON's shares; its target is 2 s (``--job-repeats``);
* ``cold process``: a fresh interpreter importing the package and running the paper case
  once, against the compiled core's warm disk cache (total from process start, and the part
  after the imports); ``cold process, no cache`` builds the core into an empty cache dir
  (once per install and version).

For each case the reference path (``SolverSettings(core="reference")``, pure Python) runs in
the same process and its ratio is printed. Targets on an idle machine: paper gains 100x real
time, feedforward 300x, N=16 50x, short moves 30x, each at least 7x the reference. On a
shared machine the wall time includes waiting for a core: the load average is recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.record import environment
from planner import TimedRun, Visit, Workspace
from sim.control.options import ControllerOptions
from sim.integrator.solver import SolverSettings
from sim.model.paper import PAPER_FORMULA, PlanName, paper_initial_state, paper_run, paper_workspace
from sim.model.params import paper_rod_system
from sim.run.execute import ExecutionResult, execute

TARGETS = {"paper gains": 100.0, "feedforward": 300.0, "N=1": None, "N=16": 50.0,
           "short moves": 30.0}
MIN_SPEEDUP = 7.0


def short_moves() -> tuple[TimedRun, Workspace]:
    """18 moves of 4 s over a 6 x 6 grid of 4 m cells (16 in the prefix, 2 in the cycle)."""
    ws = Workspace(cells=(6, 6), l_hat=Fraction(3, 2), l0=Fraction(1, 2))
    by_index = {r.index: r for r in ws.regions}
    snake = [(i if j % 2 == 0 else 5 - i, j) for j in range(6) for i in range(6)]
    cells = [by_index[k] for k in snake[:17]]
    step = Fraction(4)
    visits = [Visit(r.id, k * step, r.labels, r.center) for k, r in enumerate(cells)]
    last, back = by_index[snake[17]], by_index[snake[16]]
    cycle = (Visit(last.id, 17 * step, last.labels, last.center),
             Visit(back.id, 18 * step, back.labels, back.center))
    return TimedRun(tuple(visits[:17]), cycle, 2 * step), ws


def cases(plan: PlanName) -> dict[str, dict[str, Any]]:
    ws = paper_workspace()
    paper = {"run": paper_run(plan, ws), "workspace": ws, "formula": PAPER_FORMULA,
             "initial_state": paper_initial_state()}
    run, grid = short_moves()
    c = grid.regions[0].center
    x0 = paper_initial_state()
    x0[:2] = float(c[0]), float(c[1])
    return {
        "paper gains": paper,
        "feedforward": {**paper, "options": ControllerOptions(feedforward=True)},
        "N=1": {**paper, "system": paper_rod_system(agents=1)},
        "N=16": {**paper, "system": paper_rod_system(agents=16)},
        "short moves": {"run": run, "workspace": grid, "initial_state": x0},
    }


def timed(kw: dict[str, Any], core: str, repeats: int) -> tuple[list[float], list[float],
                                                                   ExecutionResult]:
    walls, cpus, last = [], [], None
    args = dict(kw)
    run, ws = args.pop("run"), args.pop("workspace")
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        last = execute(run, ws, solver=SolverSettings(core=core), **args)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    assert last is not None
    return walls, cpus, last


COLD = """
import time
t0 = time.perf_counter()
from sim.run.execute import execute
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
t1 = time.perf_counter()
ws = paper_workspace()
res = execute(paper_run("fastest", ws), ws, initial_state=paper_initial_state(),
              formula=PAPER_FORMULA)
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, res.ok)
"""


def cold(env: dict[str, str] | None = None) -> tuple[float, float, float]:
    """Process wall time, imports, first simulation (s) of a fresh interpreter."""
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True,
                         check=True, cwd=Path(__file__).resolve().parent.parent,
                         env={**os.environ, **(env or {})})
    total = time.perf_counter() - t0
    imports, first, ok = out.stdout.split()
    assert ok == "True", out
    return total, float(imports), float(first)


JOB_TARGET_S = 2.0


def paper_job(repeats: int) -> dict[str, Any]:
    """The paper's simulation job in process: median wall and CPU time of the whole job, of its
    plots and of its result's JSON text, over ``repeats`` runs after one warm run."""
    from app.api.routes.plans import limits_of
    from app.core.config import Settings
    from app.jobs import simulation
    from app.models.simulations import PAPER_SIMULATION_REQUEST, SimulationRequest

    settings = Settings()
    limits = {**limits_of(settings), "max_simulation_seconds": settings.max_simulation_seconds,
              "max_result_bytes": settings.max_result_bytes,
              "max_inline_sample_values": settings.max_inline_sample_values}
    body = SimulationRequest.model_validate(PAPER_SIMULATION_REQUEST).model_dump(mode="json")
    inputs = {"request": body, "limits": limits}
    plots = simulation._plots
    spent: dict[str, float] = {}

    def timed_plots(*a: Any, **k: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return plots(*a, **k)
        finally:
            spent["plots"] = time.perf_counter() - t0

    walls, cpus, plot_walls, json_walls = [], [], [], []
    simulation._plots = timed_plots
    try:
        for k in range(repeats + 1):
            t0, c0 = time.perf_counter(), time.process_time()
            out, artifacts = simulation.simulate(inputs, lambda fraction: None)
            t1 = time.perf_counter()
            text = json.dumps(out, allow_nan=False, separators=(",", ":"))
            t2 = time.perf_counter()
            if k:  # the first run pays the process's one-time costs (the warm-up's)
                walls.append(t2 - t0)
                cpus.append(time.process_time() - c0)
                plot_walls.append(spent["plots"])
                json_walls.append(t2 - t1)
    finally:
        simulation._plots = plots
    med = statistics.median(walls)
    return {"case": "paper job", "repeats": repeats, "median_wall_s": med,
            "min_wall_s": min(walls), "median_cpu_s": statistics.median(cpus),
            "median_plots_s": statistics.median(plot_walls),
            "plots_share": statistics.median(plot_walls) / med,
            "median_json_s": statistics.median(json_walls), "result_bytes": len(text),
            "plot_bytes": {name: len(data) for name, data in artifacts.items()},
            "outcome": out["outcome"]["verdict"], "target": JOB_TARGET_S,
            "meets_target": med <= JOB_TARGET_S}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--reference-repeats", type=int, default=1)
    ap.add_argument("--plan", choices=("fastest", "paper"), default="fastest")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-process rows")
    ap.add_argument("--job-repeats", type=int, default=5)
    ap.add_argument("--no-job", action="store_true", help="skip the paper job row")
    ap.add_argument("--case", action="append", choices=[*TARGETS, "none"],
                    help="run only this case (repeatable; default: all)")
    ap.add_argument("--output", default="sim.json", help="file name in bench/results")
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []
    print(f"{'case':<28} {'sim s':>6} {'wall s':>8} {'x real':>8} {'x cpu':>7} {'target':>7}"
          f" {'ref s':>7} {'speedup':>8} {'steps':>6} {'nfev':>7} {'ok':>3}")
    for name, kw in cases(args.plan).items():
        if args.case and name not in args.case:
            continue
        timed(kw, "compiled", 1)  # load the core before timing
        walls, cpus, res = timed(kw, "compiled", args.repeats)
        ref_walls, _, ref = timed(kw, "reference", args.reference_repeats)
        simulated = float(res.summary["simulated_time"])
        med, ref_med = statistics.median(walls), statistics.median(ref_walls)
        target = TARGETS[name]
        row = {
            "case": name, "plan": args.plan, "simulated_s": simulated, "repeats": len(walls),
            "median_wall_s": med, "min_wall_s": min(walls),
            "median_cpu_s": statistics.median(cpus), "real_time_factor": simulated / med,
            "cpu_real_time_factor": simulated / statistics.median(cpus), "target": target,
            "meets_target": None if target is None else simulated / med >= target,
            "reference_median_wall_s": ref_med, "reference_repeats": len(ref_walls),
            "speedup": ref_med / med, "meets_speedup": ref_med / med >= MIN_SPEEDUP,
            "ok": res.ok, "reference_ok": ref.ok, "solver": res.summary["solver"],
            "reference_solver": ref.summary["solver"],
        }
        rows.append(row)
        print(f"{name:<28} {simulated:>6.0f} {med:>8.3f} {row['real_time_factor']:>8.1f} "
              f"{row['cpu_real_time_factor']:>7.1f} {target or 0:>7.0f} {ref_med:>7.2f} "
              f"{row['speedup']:>8.1f} {res.summary['solver']['steps']:>6} "
              f"{res.summary['solver']['nfev']:>7} {'yes' if res.ok else 'no':>3}")
    if not args.no_job:
        job = paper_job(args.job_repeats)
        rows.append(job)
        print(f"{'paper job':<28} wall {job['median_wall_s']:.3f} s (cpu "
              f"{job['median_cpu_s']:.3f} s, target {JOB_TARGET_S:g} s): plots "
              f"{job['median_plots_s']:.3f} s ({100 * job['plots_share']:.0f}%), JSON "
              f"{job['median_json_s']:.4f} s for {job['result_bytes']} bytes, "
              f"{job['outcome']}")
    if not args.no_cold:
        with tempfile.TemporaryDirectory() as empty:
            for name, env in (("cold process", None),
                              ("cold process, no cache", {"MITL_SIM_CACHE_DIR": empty})):
                total, imports, first = cold(env)
                rows.append({"case": name, "process_wall_s": total, "imports_s": imports,
                             "first_simulation_s": first,
                             "meets_target": first < 3.0 if env is None else None})
                print(f"{name:<28} process {total:.2f} s: imports {imports:.2f} s, "
                      f"first simulation {first:.2f} s")
    out = Path(__file__).resolve().parent / "results" / args.output
    out.parent.mkdir(exist_ok=True)
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    out.write_text(json.dumps({"benchmark": "sim", **environment(),
                               "machine": platform.machine(), "cpus": os.cpu_count(),
                               "load_average": load, "rows": rows}, indent=2) + "\n")
    print(f"load average {load}; wrote {out}")


if __name__ == "__main__":
    main()
