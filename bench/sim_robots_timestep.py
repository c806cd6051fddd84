"""Does a larger engine timestep keep docs/robots.md's findings? (the ``"mujoco"`` plant)

Run: ``python bench/sim_robots_timestep.py`` (``--timesteps 0.0005 0.001 0.002``). Each row
is one :func:`sim.run.robots.execute_robots` call (compiled law, no pictures) of one of the
findings table's four cases on the paper's run (the printed plan
1-2-3-4-5-12-13-14-11-12-5, then the cycle 12-5; 60 s; from the paper's start) at one
timestep: the outcome, the first failure (time, DOF), the funnel margins, the peak force of
each agent and the joint-space verdicts. Writes ``bench/results/sim_robots_timestep.json``.
A timestep keeps the findings when every case has the same outcome, the same failing DOF
(its time within 1 %), the same verdicts, and margins and peaks within 10 % of 0.5 ms's.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.control.options import ControllerOptions
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.plants.mujoco_plant import EngineSettings
from sim.run.robots import execute_robots

CASES = [("paper, the paper's gains", "paper", False, "grasp"),
         ("paper, feedforward", "paper", True, "grasp"),
         ("paper, feedforward, free body", "paper", True, "object"),
         ("arm6, feedforward", "arm6", True, "grasp")]


def row(name: str, robots: str, ff: bool, feedback: str, dt: float) -> dict[str, Any]:
    """One case at one timestep (see the module)."""
    ws = paper_workspace()
    t0 = time.perf_counter()
    r = execute_robots(paper_run("paper", workspace=ws), ws, robots=robots,
                       initial_state=paper_initial_state(), formula=PAPER_FORMULA,
                       options=ControllerOptions(feedforward=ff),
                       engine=EngineSettings(timestep=dt, feedback=feedback))
    s = r.summary
    js = s["joint_space"]
    return {"case": name, "timestep": dt, "wall_s": time.perf_counter() - t0, "ok": r.ok,
            "mitl": s["mitl"].get("verdict"), "simulated_s": s["simulated_time"],
            "failure": None if r.failure is None else {"time": r.failure.time,
                                                       "dof": r.failure.dof},
            "verdicts": {v["name"]: [v["holds"], v["margin"]] for v in s["verdicts"]},
            "peak_force": [p["force_norm"] for p in s["peak_inputs"]],
            "joint_space": {v["name"]: [v["holds"], v["margin"]] for v in js["verdicts"]},
            "first_robot_failure": js["first_failure"]}


def _cell(r: dict[str, Any]) -> str:
    f, v = r["failure"], r["verdicts"]
    out = "holds" if f is None else f"exit {f['dof']} at {f['time']:.3f} s"
    peaks = "/".join(f"{p:.0f}" for p in r["peak_force"])
    joints = all(h for h, _ in r["joint_space"].values())
    return (f"{out}; funnel_s {v['funnel_s'][1]:.5f}; funnel_v {v['funnel_v'][1]:.4f}; "
            f"f {peaks} N; joint-space ok {joints}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=float, nargs="+", default=[0.0005, 0.001, 0.002])
    args = ap.parse_args()
    rows = [row(name, robots, ff, fb, dt) for dt in args.timesteps
            for name, robots, ff, fb in CASES]
    for r in rows:
        print(f"{r['timestep'] * 1000:>4g} ms  {r['case']:<31} {_cell(r)}")
    out = Path(__file__).resolve().parent / "results" / "sim_robots_timestep.json"
    out.write_text(json.dumps({"bench": "sim_robots_timestep",
                               "machine": {"python": platform.python_version(),
                                           "cpus": os.cpu_count(),
                                           "load": os.getloadavg()[0]},
                               "rows": rows}, indent=1, default=str) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
