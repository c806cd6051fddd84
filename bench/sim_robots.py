"""Real-time factor of the ``"mujoco"`` plant (the robots in MuJoCo) beside the lumped one.

Run: ``python bench/sim_robots.py`` (``--repeats N``). Each row is the median over the
repeats of one :func:`sim.run.robots.execute_robots` call (no pictures) on the paper's first
transitions (1 -> 2 -> 3 -> 2, 15 s, from the paper's start, with feedforward: with the
paper's gains the engine leaves the funnel early, docs/robots.md): simulated time over
wall time (and over CPU time, which a loaded machine's preemption does not inflate), and
engine steps per wall second; the ``ref`` rows step the pure-Python
per-step law (``EngineSettings.law = "reference"``), the others the compiled one (the
default). The lumped rows are :func:`sim.run.execute.execute` on the same run, the baseline in
the same process. Goal: >= 10x real time with the paper's robots.
``loop_ratio`` (``--loop-repeats N``): the stepping loop alone (:meth:`MujocoPlant.step` over
the first transition with feedforward, the paper's robots, compiled and reference laws) per
engine step against a bare ``mujoco.mj_step`` Python loop on the same model from the same start
(no law: the robots hang in their welds) for the same number of steps, in the same process,
repeats interleaved, medians of CPU time (warm: the machine code is loaded before); the ratio
is bare / loop (goal >= 0.8). A bare loop of the C ``mj_step`` called from machine code is reported
beside it, and so is the loop's cost without its records and a bare loop of ``mj_step1`` +
``mj_step2`` (the loop's split of the step): the records, the law and the split are where the
loop's cost over ``mj_step`` goes. Writes ``bench/results/sim_robots.json``. Kept apart from
``bench/sim.py`` so that the two benches can change independently; ``mujoco_rows`` is the
function to call from there.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fractions import Fraction

from bench.record import environment
from planner import TimedRun, Visit, Workspace
from sim.control.controller import PPCController
from sim.control.options import ControllerOptions
from sim.model.paper import paper_initial_state, paper_workspace
from sim.model.params import paper_rod_system
from sim.model.trajectory import Segment
from sim.plants import mujoco_fast
from sim.plants.mujoco_plant import EngineSettings, MujocoPlant, StepLog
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
         ("mujoco paper, ff, 0.25 ms, ref", "paper", True, 0.00025, "reference"),
         ("mujoco paper, ff, 0.25 ms", "paper", True, 0.00025, "compiled"),
         ("mujoco paper, ff, 0.5 ms", "paper", True, 0.0005, "compiled"),
         ("mujoco paper, 0.25 ms", "paper", False, 0.00025, "compiled"),
         ("mujoco arm6, ff, 0.25 ms, ref", "arm6", True, 0.00025, "reference"),
         ("mujoco arm6, ff, 0.25 ms", "arm6", True, 0.00025, "compiled")]
"""(name, robots (None: the lumped plant), feedforward, engine timestep, the per-step law:
``"compiled"`` (the default) or ``"reference"`` (the pure-Python loop, the baseline))."""



def mujoco_rows(repeats: int = 3) -> list[dict[str, object]]:
    """One row per case: simulated s, median wall s, x real time, steps per wall second."""
    ws = paper_workspace()
    run = _short_run(ws)
    rows = []
    if any(case[4] == "compiled" for case in CASES):  # compile (or load the cache) first
        execute_robots(run, ws, initial_state=paper_initial_state(),
                       engine=EngineSettings(timestep=0.0005, record_rate=10.0))
    for name, robots, ff, dt, law in CASES:
        walls, cpus, last = [], [], None
        options = ControllerOptions(feedforward=ff)
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            if robots is None:
                last = execute(run, ws, initial_state=paper_initial_state(), options=options)
            else:
                last = execute_robots(run, ws, robots=robots, initial_state=paper_initial_state(),
                                      options=options, engine=EngineSettings(timestep=dt, law=law))
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        assert last is not None
        simulated = float(last.summary["simulated_time"])
        med, cpu = statistics.median(walls), statistics.median(cpus)
        steps = int(last.summary["solver"]["steps"])
        rows.append({"case": name, "simulated_s": simulated, "median_wall_s": med,
                     "x_real_time": simulated / med, "median_cpu_s": cpu,
                     "x_real_time_cpu": simulated / cpu, "steps": steps,
                     "steps_per_wall_s": steps / med, "ok": bool(last.ok),
                     "stopped_at": None if last.failure is None else last.failure.time})
    return rows


def _clock() -> float:
    """The process's CPU time (s): the loop-ratio figures are taken in CPU time, which a
    loaded machine's preemption does not inflate (wall time is what the rows report)."""
    return time.process_time()


LOOP_SECONDS = 3.0
"""Simulated seconds of the loop-ratio case (of a 5 s, 0.4 m move in x from the paper's
start, feedforward; the case of tests/sim/test_mujoco_law.py's count)."""


def _loop(law: str, dt: float, record: bool = True) -> tuple[float, int, MujocoPlant]:
    """CPU s of :meth:`MujocoPlant.step` over :data:`LOOP_SECONDS` (the first transition of
    the paper's run, feedforward), its engine steps and the plant; without ``record``, one
    record only (the cost of the records is the difference)."""
    system = paper_rod_system()
    x = paper_initial_state()
    plant = MujocoPlant(system, "paper", x[:6], EngineSettings(timestep=dt, law=law))
    ctrl = PPCController(system.grasps, system.load_shares, l0=0.5,
                         options=ControllerOptions(feedforward=True))
    segment = Segment((1.6, 2.0, 0.44), (2.0, 2.0, 0.44), 0.0, 5.0)
    funnel = ctrl.start(0.0, plant.object_state(), segment)
    log = StepLog()
    every = max(1, round(0.01 / dt)) if record else 10**9
    t0 = _clock()
    done = plant.step(ctrl, funnel, LOOP_SECONDS, every, log)
    wall = _clock() - t0
    assert done, log.stopped
    return wall, log.steps, plant


def loop_ratio(repeats: int = 5, dt: float | None = None) -> dict[str, object]:
    """The loop's cost per engine step against bare ``mj_step`` loops (see the module)."""
    import mujoco

    dt = EngineSettings().timestep if dt is None else dt
    law = mujoco_fast._law()  # the compiled module, for the bare C loop
    _loop("compiled", dt)  # load the machine code
    per: dict[str, list[float]] = {"compiled": [], "reference": [], "bare_mj_step": [],
                                   "bare_c_mj_step": [], "compiled_no_record": [],
                                   "bare_c_mj_step1_mj_step2": []}
    steps = 0
    for _ in range(repeats):
        for name in ("compiled", "reference"):
            wall, steps, plant = _loop(name, dt)
            per[name].append(wall / steps)
        cpu, _, _ = _loop("compiled", dt, record=False)
        per["compiled_no_record"].append(cpu / steps)
        m = plant.model
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        t0 = _clock()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        per["bare_mj_step"].append((_clock() - t0) / steps)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        t0 = _clock()
        law.bare_steps(m._address, d._address, steps, False)
        per["bare_c_mj_step"].append((_clock() - t0) / steps)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        t0 = _clock()
        law.bare_steps(m._address, d._address, steps, True)
        per["bare_c_mj_step1_mj_step2"].append((_clock() - t0) / steps)
    med = {k: statistics.median(v) * 1e6 for k, v in per.items()}
    return {"timestep": dt, "steps": steps, "repeats": repeats, "us_per_step": med,
            "ratio_compiled": med["bare_mj_step"] / med["compiled"],
            "ratio_reference": med["bare_mj_step"] / med["reference"],
            "ratio_compiled_to_bare_c": med["bare_c_mj_step"] / med["compiled"],
            "goal_ratio": 0.8,
            "all_us_per_step": {k: [x * 1e6 for x in v] for k, v in per.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--loop-repeats", type=int, default=5)
    args = ap.parse_args()
    loop = loop_ratio(args.loop_repeats)
    us = loop["us_per_step"]
    assert isinstance(us, dict)
    print(f"loop per engine step at {loop['timestep']} s ({loop['steps']} steps, medians of "
          f"{args.loop_repeats}): compiled {us['compiled']:.2f} us, reference "
          f"{us['reference']:.2f} us, bare mj_step {us['bare_mj_step']:.2f} us, bare C "
          f"mj_step {us['bare_c_mj_step']:.2f} us, bare C mj_step1+mj_step2 "
          f"{us['bare_c_mj_step1_mj_step2']:.2f} us, compiled without records "
          f"{us['compiled_no_record']:.2f} us; ratio bare/compiled "
          f"{loop['ratio_compiled']:.3f} (goal >= 0.8)")
    rows = mujoco_rows(args.repeats)
    print(f"{'case':<30} {'sim s':>7} {'median wall s':>14} {'x real time':>12} "
          f"{'x (CPU)':>8} {'steps':>7} {'steps/s':>9} {'stopped at':>11}")
    for r in rows:
        print(f"{r['case']:<30} {r['simulated_s']:>7.3f} {r['median_wall_s']:>14.3f} "
              f"{r['x_real_time']:>12.3f} {r['x_real_time_cpu']:>8.2f} {r['steps']:>7} "
              f"{r['steps_per_wall_s']:>9.0f} "
              f"{r['stopped_at'] if r['stopped_at'] is not None else '-':>11}")
    out = Path(__file__).resolve().parent / "results" / "sim_robots.json"
    out.write_text(json.dumps({"bench": "sim_robots", "repeats": args.repeats,
                               **environment(),
                               "goal_x_real_time_paper_robots": 10.0,
                               "loop_ratio": loop, "rows": rows},
                              indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
