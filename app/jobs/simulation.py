"""The ``simulation`` runner: plan (when asked), then :func:`sim.execute.execute` the run.

Inputs are ``{"request": <SimulationRequest body>, "limits": {...}}``. The result is
``{"plan": <PlanResponse body> | None, "simulated_time": s, "execution":
<ExecutionResult.as_dict()>}``; the plots come from :mod:`sim.plots` when that module exists
(:func:`sim.plots.render_all`: ``workspace``, ``tracking``, ``inputs`` and ``funnels``, each
as ``.png`` and ``.svg``).
"""

from __future__ import annotations

import contextlib
from dataclasses import replace
from fractions import Fraction
from typing import Any

from app.jobs.runners import Artifacts, JobFailed, Progress


def _exact(visit: dict[str, Any]) -> object:
    return visit.get("time_exact") or visit["time"]


def run_duration(run: dict[str, Any], cycles: int) -> Fraction:
    """Simulated time (s) of ``run`` executed with ``cycles`` copies of its cycle."""
    from app.services.convert import number

    last = number(_exact(run["cycle"][-1]), "run.cycle.time")
    period = number(run.get("period_exact") or run["period"], "run.period")
    return last + (cycles - 1) * period


def too_long(duration: Fraction, cycles: int, cap: float) -> str | None:
    """Why a run of ``duration`` simulated seconds is refused under ``cap``, or ``None``."""
    if duration <= Fraction(cap):
        return None
    shown = f"{float(duration):g}" if duration < 10**300 else "over 1e300"
    return (f"the run lasts {shown} s of simulated time with {cycles} cycle(s), over the "
            f"limit of {cap:g} s")


def _timed_run(ws: Any, run: dict[str, Any]) -> Any:
    from app.services.convert import number
    from planner.run import TimedRun, Visit

    def visit(v: dict[str, Any], where: str) -> Visit:
        region = ws.region(v["region"])
        return Visit(region.id, number(_exact(v), f"{where}.time"), region.labels,
                     region.center)

    return TimedRun(
        prefix=tuple(visit(v, "run.prefix") for v in run["prefix"]),
        cycle=tuple(visit(v, "run.cycle") for v in run["cycle"]),
        period=number(run.get("period_exact") or run["period"], "run.period"),
    )


def _system(settings: dict[str, Any]) -> Any:
    from sim.params import RigidObject, paper_rod_system

    system = paper_rod_system(seed=int(settings.get("seed", 0)))
    obj = settings.get("object")
    if obj:
        payload = RigidObject(obj["mass"], tuple(obj["inertia"]), system.payload.disturbance)
        system = replace(system, payload=payload)
    agents = settings.get("agents")
    if agents:
        changed = []
        for agent, over in zip(system.agents, agents, strict=True):
            fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                                      for k, v in over.items() if v is not None}
            changed.append(replace(agent, **fields))
        system = replace(system, agents=tuple(changed))
    return system


def _controller(settings: dict[str, Any]) -> tuple[Any, Any]:
    import math

    from sim.controller import ControllerOptions, Gains, WrenchLimit

    g = dict(settings.get("gains") or {})
    fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in g.items()}
    gains = Gains(**fields)
    o = settings.get("options") or {}
    limits = o.get("wrench_limits")
    options = ControllerOptions(
        feedforward=bool(o.get("feedforward", False)),
        euclidean_funnel=bool(o.get("euclidean_funnel", False)),
        internal_force=None if o.get("internal_force") is None else tuple(o["internal_force"]),
        wrench_limits=None if limits is None else tuple(
            WrenchLimit(w.get("force") or math.inf, w.get("torque") or math.inf)
            for w in limits),
    )
    return gains, options


def _plots(result: Any, make: bool) -> Artifacts:
    """The execution's figures, PNG and SVG (``workspace``, ``tracking``, ``inputs``,
    ``funnels``), from :func:`sim.plots.render_all`."""
    if not make:
        return {}
    from sim import plots

    return {**plots.render_all(result, "png"), **plots.render_all(result, "svg")}


def simulate(inputs: dict[str, Any], progress: Progress) -> tuple[Any, Artifacts]:
    """Plan if asked, execute the run, and return the result and the plots."""
    import numpy as np

    from app.services.convert import number, parse_task, run_plan, workspace_from
    from sim.errors import SimulationError
    from sim.execute import execute

    request, limits = inputs["request"], inputs["limits"]
    plan_out = None
    if request.get("plan"):
        plan_in = request["plan"]
        plan_out = run_plan(plan_in, limits)
        if plan_out["status"] != "feasible" or plan_out.get("run") is None:
            raise JobFailed(f"the task is infeasible: {plan_out.get('explanation')}")
        run_data, ws_data = plan_out["run"], plan_in["workspace"]
        initial, formula = plan_in.get("initial"), plan_in["formula"]
    else:
        run_data, ws_data = request["run"], request["workspace"]
        initial, formula = request.get("initial"), request.get("formula")
    cycles = int(request.get("cycles", 1))
    duration = run_duration(run_data, cycles)
    cap = float(limits["max_simulation_seconds"])
    if request.get("max_duration_s") is not None:
        cap = min(cap, float(request["max_duration_s"]))
    reason = too_long(duration, cycles, cap)
    if reason is not None:
        raise JobFailed(f"simulation-too-long: {reason}")
    position = (initial or {}).get("position")
    ws = workspace_from(ws_data, limits["max_grid_cells"], position,
                        limits.get("max_label_cells", 1_000_000))
    run = _timed_run(ws, run_data)
    settings = request.get("settings") or {}
    gains, options = _controller(settings)
    x0 = None
    if position is not None:
        p = [float(number(v, "initial.position")) for v in position]
        x0 = np.array([*p, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    f = None if formula is None else parse_task(formula, limits)
    try:
        result = execute(
            run, ws, system=_system(settings), initial_state=x0, gains=gains, options=options,
            cycles=cycles, formula=f, obstacles=frozenset(settings.get("obstacles", ["obs"])),
            profile=settings.get("profile", "quintic"),
            sample_rate=float(settings.get("sample_rate", 20.0)), progress=progress,
        )
    except SimulationError as exc:
        raise JobFailed(f"{type(exc).__name__}: {exc}") from None
    out = {
        "plan": plan_out,
        "simulated_time": float(duration),
        "execution": result.as_dict(include_samples=bool(settings.get("include_samples", True))),
    }
    return out, _plots(result, bool(settings.get("plots", True)))


_WARM_UP = {
    "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": 3}],
            "period": 6},
    "workspace": {"cells": [2, 1], "l_hat": "0.1", "l0": "0.5"},
    "formula": "F[0,5] true", "cycles": 1,
    "settings": {"sample_rate": 5, "include_samples": False, "plots": False},
}


def warm_up() -> None:
    """Run one tiny simulation: the one-time costs of a process (the grammar, solver and
    numpy set-ups) are paid here rather than by the first job, or, in RQ, by every job's
    freshly forked work horse."""
    limits = {"max_formula_length": 10_000, "max_formula_depth": 200,
              "max_grid_cells": 100, "plan_max_states": 1000, "plan_time_budget_s": 10.0,
              "max_simulation_seconds": 10.0}
    with contextlib.suppress(Exception):  # a warm-up that fails costs only its time
        simulate({"request": _WARM_UP, "limits": limits}, lambda fraction: None)
