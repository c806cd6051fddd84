"""The ``simulation`` runner: plan (when asked), then :func:`sim.run.execute.execute` the run.

Inputs are ``{"request": <SimulationRequest body>, "limits": {...}}``; the settings become
domain objects once, here: the input bounds (``settings.limits``, ``max_input_force``,
``options.wrench_limits``) one :class:`~sim.control.options.WrenchLimit` per agent
(:func:`input_limits`), ``settings.numerics`` a :data:`sim.run.checked.NumericsMode` run by
:func:`sim.run.checked.checked`. The result is
``{"plan": <PlanResponse body> | None, "simulated_time": s, "outcome": {...}, "warnings":
[...], "execution": <ExecutionResult.as_dict()>}`` (``outcome`` from
:func:`sim.verdicts.outcome.outcome`: ``satisfied`` or ``violated`` with the first failed verdict;
the job backends keep it next to the job's status). The plots come from :mod:`sim.figures.plots`
(``workspace``, ``tracking``, ``tube``, ``inputs`` and ``funnels``), as ``.png`` and, when
``settings.plot_formats`` asks, ``.svg``.
"""

from __future__ import annotations

import contextlib
from dataclasses import replace
from fractions import Fraction
from typing import Any

from app.jobs.runner_types import Artifacts, JobFailed, Progress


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
    from planner import TimedRun, Visit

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
    """The coupled system: the paper's rod and agents, with the request's object and agents.

    No ``agents``: the paper's three, load shares 0.5 / 0.35 / 0.15. ``agents`` given (N):
    agent ``i`` starts from the paper's agent ``min(i, 3)`` (its grasp only for ``i <= 3``),
    the request's fields replace its values, and the shares are the request's or equal.
    """
    from sim.errors import ParameterError
    from sim.model.kinematics import Grasp
    from sim.model.params import RigidObject, paper_rod_system

    agents = settings.get("agents")
    seed = int(settings.get("seed", 0))
    system = paper_rod_system(seed=seed, agents=len(agents) if agents else 3)
    obj = settings.get("object")
    if obj:
        try:
            payload = RigidObject(obj["mass"], tuple(obj["inertia"]),
                                  system.payload.disturbance)
        except ParameterError as exc:
            raise ParameterError(f"object.{exc.field}", exc.problem) from None
        system = replace(system, payload=payload)
    if agents:
        changed = []
        for k, (agent, over) in enumerate(zip(system.agents, agents, strict=True)):
            fields: dict[str, Any] = {name: tuple(v) if isinstance(v, list) else v
                                      for name, v in over.items()
                                      if v is not None and name != "grasp"}
            grasp = over.get("grasp")
            try:
                if grasp is not None:
                    fields["grasp"] = Grasp(_triple(grasp["offset"]),
                                            _triple(grasp.get("orientation") or (0.0, 0.0, 0.0)))
                fields.setdefault("load_share", None)
                changed.append(replace(agent, **fields))
            except ParameterError as exc:
                where = "grasp." if exc.field in ("offset", "angle_offset") else ""
                raise ParameterError(f"agents[{k}].{where}{exc.field}", exc.problem) from None
        system = replace(system, agents=tuple(changed))
    return system


def _controller(settings: dict[str, Any], n: int) -> tuple[Any, Any]:
    """The gains and the options of the wire settings, the input bounds of
    ``settings.limits``, ``settings.max_input_force`` and ``options.wrench_limits`` merged
    into one :class:`~sim.control.options.WrenchLimit` per agent (the smallest bound given)."""
    from sim.control.funnel import Gains
    from sim.control.options import ControllerOptions

    g = dict(settings.get("gains") or {})
    fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in g.items()}
    gains = Gains(**fields)
    o = settings.get("options") or {}
    options = ControllerOptions(
        feedforward=bool(o.get("feedforward", False)),
        euclidean_funnel=bool(o.get("euclidean_funnel", False)),
        internal_force=None if o.get("internal_force") is None else tuple(o["internal_force"]),
        wrench_limits=input_limits(settings, n),
    )
    return gains, options


def input_limits(settings: dict[str, Any], n: int) -> Any:
    """The per-agent bounds (``tuple[WrenchLimit, ...]``, ``None`` when no bound is given)
    of ``settings.limits``, ``settings.max_input_force`` and ``options.wrench_limits``."""
    import math

    from sim.control.options import WrenchLimit

    force, torque = [math.inf] * n, [math.inf] * n
    given = False

    def merge(into: list[float], value: Any) -> None:
        nonlocal given
        if value is None:
            return
        values = value if isinstance(value, list) else [value] * n
        for k, v in enumerate(values):
            if v is not None:
                into[k] = min(into[k], float(v))
                given = True

    lim = settings.get("limits") or {}
    merge(force, lim.get("force"))
    merge(torque, lim.get("torque"))
    merge(force, settings.get("max_input_force"))
    per = (settings.get("options") or {}).get("wrench_limits")
    if per is not None:
        merge(force, [w.get("force") for w in per])
        merge(torque, [w.get("torque") for w in per])
    if not given:
        return None
    return tuple(WrenchLimit(f, t) for f, t in zip(force, torque, strict=True))


def _plots(result: Any, make: bool, formats: list[str], progress: Progress,
           start: float, axes: dict[str, list[list[float]]] | None = None) -> Artifacts:
    """The execution's figures (``workspace``, ``tracking``, ``tube``, ``inputs``,
    ``funnels``) in ``formats`` (PNG by default; SVG only when asked), from
    :func:`sim.figures.plots.figure`; progress goes from ``start`` to 1 as they render.
    ``axes`` gets, per figure whose x axis is time, each axes' box in the picture and its
    time range: ``[left, top, right, bottom, t_from, t_to]`` (fractions of the width and
    height from the top left; seconds), where the page draws its time cursor."""
    if not make:
        return {}
    from sim.figures import plots

    names = plots.FIGURES
    out: Artifacts = {}
    done, total = 0, len(names) * len(formats)
    for name in names:
        fig = plots.figure(name, result)
        for fmt in formats:
            out[f"{name}.{fmt}"] = plots.render(fig, fmt)  # type: ignore[arg-type]
            done += 1
            progress(start + (1.0 - start) * done / total)
        if axes is not None and name != "workspace":
            axes[name] = [[round(float(v), 5) for v in (
                box.x0, 1.0 - box.y1, box.x1, 1.0 - box.y0, *ax.get_xlim())]
                for ax in fig.axes if (box := ax.get_position())]
    return out


PLOT_SHARE = 0.2
"""Share of a simulation job's progress given to rendering its plots (the rest: simulated
time)."""


class Infeasible(JobFailed):
    """The simulation's plan found no run: nothing to simulate."""


def simulate(inputs: dict[str, Any], progress: Progress) -> tuple[Any, Artifacts]:
    """Plan if asked, execute the run, and return the result and the plots."""
    import numpy as np

    from app.services.convert import number, parse_task, run_plan, workspace_from
    from planner.search import obstacles_of
    from sim.errors import SimulationError
    from sim.run.checked import execute_checked, numerics_mode
    from sim.verdicts.outcome import outcome, warnings

    request, limits = inputs["request"], inputs["limits"]
    plan_out = None
    if request.get("plan"):
        plan_in = request["plan"]
        plan_out = run_plan(plan_in, limits)
        if plan_out["status"] != "feasible" or plan_out.get("run") is None:
            raise Infeasible(f"the task is infeasible: {plan_out.get('explanation')}")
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
    system = _system(settings)
    gains, options = _controller(settings, len(system.agents))
    numerics = numerics_mode(str(settings.get("numerics", "checked")))
    x0 = None
    if position is not None:
        p = [float(number(v, "initial.position")) for v in position]
        x0 = np.array([*p, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    f = None if formula is None else parse_task(formula, limits)
    obstacles = settings.get("obstacles")
    if obstacles is None:
        obstacles = ["obs"] if f is None else sorted(obstacles_of(f))
    make_plots = bool(settings.get("plots", True))
    share = PLOT_SHARE if make_plots else 0.0

    def sim_progress(fraction: float) -> None:
        progress((1.0 - share) * fraction)

    common: dict[str, Any] = dict(
        system=system, initial_state=x0, gains=gains, options=options,
        cycles=cycles, formula=f, obstacles=frozenset(obstacles),
        profile=settings.get("profile", "quintic"),
        sample_rate=float(settings.get("sample_rate", 20.0)))
    try:
        if settings.get("plant", "lumped") == "mujoco":
            result = _robots(run, ws, settings, common, numerics, sim_progress)
        else:
            result = execute_checked(run, ws, numerics=numerics, progress=sim_progress,
                                     **common)
    except SimulationError as exc:
        raise JobFailed(f"{type(exc).__name__}: {exc}") from None
    execution = result.as_dict(include_samples=bool(settings.get("include_samples", False)))
    if settings.get("plant", "lumped") == "mujoco" and settings.get("include_samples", False):
        # the robots' replay in 3-D comes with the samples (bounded: sim.figures.replay)
        from sim.figures.replay import replay_data

        robots = execution["robots"]
        assert isinstance(robots, dict)
        robots["replay"] = replay_data(result)
    notes = warnings(result)
    artifacts: Artifacts = {}
    if execution.get("samples") is not None:
        from app.jobs.samples import ndjson, values

        data = execution["samples"]
        assert isinstance(data, dict)
        artifacts["samples.ndjson"] = ndjson(data)
        inline = int(limits.get("max_inline_sample_values", 500_000))
        if values(data) > inline:
            execution["samples"] = None
            notes = [*notes, f"samples: {len(data['t'])} rows ({values(data)} numbers, over "
                     f"the {inline} kept in the result): read them as NDJSON from "
                     "GET /v1/jobs/{id}/samples"]
    summary = execution["summary"]
    assert isinstance(summary, dict)
    summary["warnings"] = notes
    out = {
        "plan": plan_out,
        "simulated_time": float(duration),
        "outcome": _with_robots(outcome(result), summary),
        "warnings": notes,
        "execution": execution,
    }
    formats = list(dict.fromkeys(settings.get("plot_formats") or ["png"]))
    axes: dict[str, list[list[float]]] = {}
    artifacts = {**artifacts, **_plots(result, make_plots, formats, progress, 1.0 - share,
                                       axes)}
    out["plot_axes"] = axes
    if make_plots and settings.get("plant", "lumped") == "mujoco":
        artifacts.update(_pictures(result, out))
    return out, artifacts


def _with_robots(found: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    """The outcome, or the joint-space failure (``settings.plant = "mujoco"``) when a robot
    failed first: which robot, when and why (unless the convergence check did not converge:
    the outcome is then undetermined)."""
    first = (summary.get("joint_space") or {}).get("first_failure")
    if first is None or (found["time"] is not None and found["time"] <= first["time"]):
        return found
    if found.get("numerics") == "not converged":  # the refined run did not confirm it
        return found
    return {"verdict": "violated", "failed_verdict": first["verdict"], "time": first["time"],
            "cause": first["why"], "numerics": found.get("numerics"), "advice": None}


def _robots(run: Any, ws: Any, settings: dict[str, Any], common: dict[str, Any],
            numerics: Any, progress: Progress) -> Any:
    """The run executed by robots in MuJoCo (``settings.plant = "mujoco"``), checked (the
    same engine settings with the timestep halved) unless ``numerics`` is ``"fast"``."""
    import numpy as np

    from sim.plants.mujoco_plant import EngineSettings
    from sim.run.checked import checked, refine_timestep, timestep_label
    from sim.run.robots import execute_robots

    if common["initial_state"] is None:
        c = ws.region(run.prefix[0].region).center
        common["initial_state"] = np.array([float(v) for v in c] + [0.0] * 9)
    default = EngineSettings()
    engine = EngineSettings(
        timestep=float(settings.get("timestep", default.timestep)),
        weld_timeconst=float(settings.get("weld_timeconst", default.weld_timeconst)))

    def one(e: Any, p: Any) -> Any:
        return execute_robots(run, ws, robots=settings.get("robots", "paper"), engine=e,
                              progress=p, **common)

    return checked(one, engine, refine=refine_timestep, label=timestep_label,
                   numerics=numerics, progress=progress)


def _pictures(result: Any, out: dict[str, Any]) -> Artifacts:
    """The scene at the start, the switches and the end (``scene_00.png``, ``scene_01.png``
    ...: names that sort), the top view with the trail (``top.png``), the close-up of the
    grasps (``grasps.png``) and the animation (``animation.webp``), when offscreen rendering
    works here (else a warning says why)."""
    from sim.figures import render

    why = render.available()
    if why is not None:
        out["warnings"].append(f"no robot pictures: {why}")
        return {}
    pictures: Artifacts = {f"scene_{k:02d}.png": png
                           for k, png in enumerate(render.stills(result).values())}
    pictures["top.png"] = render.top_view(result)
    pictures["grasps.png"] = render.grasps(result)
    pictures["animation.webp"] = render.animation(result)
    return pictures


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


def _triple(values: Any) -> tuple[float, float, float]:
    """A validated three-vector of the wire model as the domain's float triple."""
    x, y, z = values
    return (float(x), float(y), float(z))
