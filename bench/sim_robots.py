"""Real-time factor of the ``"mujoco"`` plant (the robots in MuJoCo) beside the lumped one.

Run: ``python bench/sim_robots.py`` (``--repeats N``). Each row is the median over the
repeats of one :func:`sim.run.robots.execute_robots` call (no pictures) on the paper's first
transitions (1 -> 2 -> 3 -> 2, 15 s, from the paper's start, with feedforward: with the
paper's gains the engine leaves the funnel at 0.28 s, docs/robots.md): simulated time over
wall time, and engine steps per wall second; the ``ref`` rows step the pure-Python
per-step law (``EngineSettings.law = "reference"``), the others the compiled one (the
default). The lumped rows are :func:`sim.run.execute.execute` on the same run, the baseline in
the same process. Goal: >= 10x real time with the paper's robots.
Writes ``bench/results/sim_robots.json``. Kept apart from ``bench/sim.py`` so that the two
benches can change independently; ``mujoco_rows`` is the function to call from there.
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

from fractions import Fraction

from planner import TimedRun, Visit, Workspace
from sim.control.options import ControllerOptions
from sim.model.paper import paper_initial_state, paper_workspace
from sim.plants.mujoco_plant import EngineSettings
from sim.run.execute import execute
from sim.run.robots import execute_robots


def _short_run(ws: Workspace) -> TimedRun:
    """The paper's first transitions, 1 -> 2 -> 3 -> 2 at 0, 5, 10, 15 s."""
    def visit(region: int, t: int) -> Visit:
        reg = ws.region(region)
        return Visit(region, Fraction(t), reg.labels, reg.center)

    return TimedRun(prefix=(visit(1, 0), visit(2, 5)), cycle=(visit(3, 10), visit(2, 15)),
                    period=Fraction(10))


CASES = [("lumped, paper gains", None, False, 0.0, ""),
         ("lumped, feedforward", None, True, 0.0, ""),
         ("mujoco paper, ff, 0.5 ms, ref", "paper", True, 0.0005, "reference"),
         ("mujoco paper, ff, 0.5 ms", "paper", True, 0.0005, "compiled"),
         ("mujoco paper, ff, 1 ms", "paper", True, 0.001, "compiled"),
         ("mujoco paper, 0.5 ms", "paper", False, 0.0005, "compiled"),
         ("mujoco arm6, ff, 1 ms, ref", "arm6", True, 0.001, "reference"),
         ("mujoco arm6, ff, 1 ms", "arm6", True, 0.001, "compiled")]
"""(name, robots (None: the lumped plant), feedforward, engine timestep, the per-step law:
``"compiled"`` (the default) or ``"reference"`` (the pure-Python loop, the baseline))."""


def mujoco_rows(repeats: int = 3) -> list[dict[str, object]]:
    """One row per case: simulated s, median wall s, x real time, steps per wall second."""
    ws = paper_workspace()
    run = _short_run(ws)
    rows = []
    if any(case[4] == "compiled" for case in CASES):  # compile (or load the cache) first
        execute_robots(run, ws, initial_state=paper_initial_state(),
                       engine=EngineSettings(timestep=0.01, record_rate=10.0))
    for name, robots, ff, dt, law in CASES:
        walls, last = [], None
        options = ControllerOptions(feedforward=ff)
        for _ in range(repeats):
            t0 = time.perf_counter()
            if robots is None:
                last = execute(run, ws, initial_state=paper_initial_state(), options=options)
            else:
                last = execute_robots(run, ws, robots=robots, initial_state=paper_initial_state(),
                                      options=options, engine=EngineSettings(timestep=dt, law=law))
            walls.append(time.perf_counter() - t0)
        assert last is not None
        simulated = float(last.summary["simulated_time"])
        med = statistics.median(walls)
        steps = int(last.summary["solver"]["steps"])
        rows.append({"case": name, "simulated_s": simulated, "median_wall_s": med,
                     "x_real_time": simulated / med, "steps": steps,
                     "steps_per_wall_s": steps / med, "ok": bool(last.ok),
                     "stopped_at": None if last.failure is None else last.failure.time})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rows = mujoco_rows(args.repeats)
    print(f"{'case':<30} {'sim s':>7} {'median wall s':>14} {'x real time':>12} {'steps':>7}"
          f" {'steps/s':>9} {'stopped at':>11}")
    for r in rows:
        print(f"{r['case']:<30} {r['simulated_s']:>7.3f} {r['median_wall_s']:>14.3f} "
              f"{r['x_real_time']:>12.3f} {r['steps']:>7} {r['steps_per_wall_s']:>9.0f} "
              f"{r['stopped_at'] if r['stopped_at'] is not None else '-':>11}")
    out = Path(__file__).resolve().parent / "results" / "sim_robots.json"
    out.write_text(json.dumps({"bench": "sim_robots", "repeats": args.repeats,
                               "machine": {"python": platform.python_version(),
                                           "cpus": os.cpu_count(),
                                           "load": os.getloadavg()[0]},
                               "goal_x_real_time_paper_robots": 10.0, "rows": rows},
                              indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
