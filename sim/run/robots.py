"""Execution of a timed run by robots in MuJoCo: :func:`execute_robots`, the ``"mujoco"``
plant's counterpart of :func:`sim.run.execute.execute`.

Transition by transition, as :func:`~sim.run.execute.execute` does (the same
:class:`~sim.control.controller.PPCController`, funnels restarting at each switch), but the plant is
:class:`~sim.plants.mujoco_plant.MujocoPlant` stepped at its fixed timestep. The result is an
:class:`~sim.verdicts.verify.ExecutionResult` built by :func:`sim.verdicts.verify.build_result`
from the same records (the object's state at the record times, linearly interpolated between them
for the samples), so the funnel, tube, containment, arrival, obstacle and MITL verdicts read it
unchanged; it adds ``robots``: the joint trajectories and torques (``J_i^T u_i``, N or N m
per joint) at the samples with the joints' ranges (at most
:data:`MAX_JOINT_ROWS` rows, evenly thinned beyond), the joint-space verdicts
(:mod:`sim.verdicts.joint_space`) and which robot failed first.

The funnel is checked at every engine step (the run stops at the first step outside it, a
``"genuine"`` failure: the law is undefined there); the funnel verdicts' margins are the
smallest at the record times, so they can be a little larger than the true smallest.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grammar import parse
from grammar.ast import Formula
from planner import TimedRun, Workspace
from sim.control.controller import PPCController
from sim.control.funnel import FunnelStartError, Gains
from sim.control.options import ControllerOptions
from sim.errors import KinematicSingularityError, ParameterError
from sim.integrator.solver import SolverSettings
from sim.model.kinematics import FloatArray
from sim.model.params import CoupledSystem, paper_rod_system
from sim.model.trajectory import PROFILES, Profile, Segment
from sim.plants.mujoco_plant import EngineSettings, MujocoPlant, StepLog
from sim.verdicts.joint_space import JointRecord, joint_verdicts
from sim.verdicts.results import DOF_NAMES, Failure, TransitionRecord, plain
from sim.verdicts.verify import ExecutionResult, Geometry, build_result, sample_times

__all__ = ["MAX_JOINT_ROWS", "RobotExecution", "execute_robots"]

MAX_JOINT_ROWS = 5000
"""Most rows of the joint trajectories in a result (beyond: evenly thinned samples)."""


@dataclass
class RobotExecution(ExecutionResult):
    """An :class:`~sim.verdicts.verify.ExecutionResult` with the robots: ``robots`` (plain data: the
    model, joint names, joint trajectories at the samples, the joint-space verdicts and the
    first robot failure) and, for the pictures, the engine's plant and its recorded
    ``frames`` (times and ``qpos``)."""

    robots: dict[str, Any] = field(default_factory=dict)
    plant: MujocoPlant | None = field(default=None, repr=False)
    frames: tuple[FloatArray, FloatArray] | None = field(default=None, repr=False)

    def as_dict(self, *, include_samples: bool = True) -> dict[str, object]:
        """:meth:`ExecutionResult.as_dict` plus ``robots``."""
        out = super().as_dict(include_samples=include_samples)
        out["robots"] = plain(self.robots)
        return out


class _Linear:
    """The state between the record times of one transition, linearly interpolated: callable
    on times like the solvers' interpolants (``(12, n)`` for ``n`` times)."""

    def __init__(self, t: FloatArray, x: FloatArray) -> None:
        self.t, self.x = t, x

    def __call__(self, times: Any) -> FloatArray:
        tt = np.atleast_1d(np.asarray(times, dtype=np.float64))
        out = np.stack([np.interp(tt, self.t, self.x[:, k]) for k in range(self.x.shape[1])])
        return out if np.ndim(times) else out[:, 0]


def _failure(ctrl: PPCController, rec: TransitionRecord, t: float, x: FloatArray,
             message: str, settings: EngineSettings) -> Failure:
    xi = ctrl.xi(t, x, rec.funnel)
    rho = np.concatenate([rec.funnel.rho_s(t), rec.funnel.rho_v(t)])
    finite = np.where(np.isfinite(xi), np.abs(xi), -1.0)
    return Failure(transition=rec.index, time=t, cause="genuine",
                   dof=DOF_NAMES[int(np.argmax(finite))], xi=tuple(float(v) for v in xi),
                   e=tuple(float(v) for v in xi * rho), rho=tuple(float(v) for v in rho),
                   message=message, solver={**settings.as_dict(), **rec.stats()})


def execute_robots(
    run: TimedRun, workspace: Workspace, *, robots: str = "paper",
    system: CoupledSystem | None = None, initial_state: FloatArray | None = None,
    gains: Gains | None = None, options: ControllerOptions | None = None,
    engine: EngineSettings | None = None, cycles: int = 1, formula: Formula | str | None = None,
    obstacles: frozenset[str] | set[str] = frozenset({"obs"}), profile: Profile = "quintic",
    eta_d: tuple[float, float, float] = (0.0, 0.0, 0.0), sample_rate: float = 100.0,
    progress: Any = None,
) -> RobotExecution:
    """Execute ``run`` with robots of model ``robots`` holding the object (see the module).

    Arguments as :func:`sim.run.execute.execute`; ``engine`` the engine's settings. The object
    starts at rest at ``initial_state``'s pose (its velocity must be zero: the robots start
    at rest), by default the centre of the first region.
    """
    from sim.run.execute import transitions_of

    wall0 = time.perf_counter()
    if profile not in PROFILES:
        raise ParameterError("profile", f"must be one of {PROFILES}, got {profile!r}")
    if not (math.isfinite(sample_rate) and sample_rate > 0.0):
        raise ParameterError("sample_rate", f"must be > 0 Hz, got {sample_rate}")
    system = system or paper_rod_system()
    gains, options = gains or Gains(), options or ControllerOptions()
    engine = engine or EngineSettings()
    visits = transitions_of(run, cycles)
    if initial_state is None:
        c = workspace.region(visits[0].region).center
        x = np.array([float(c[0]), float(c[1]), float(c[2]), *([0.0] * 9)])
    else:
        x = np.array(initial_state, dtype=np.float64)
        if x.shape != (12,) or not np.all(np.isfinite(x)):
            raise ParameterError("initial_state", "must be 12 finite numbers")
        if np.any(x[6:] != 0.0):
            raise ParameterError("initial_state", "the robots start at rest: the velocity "
                                 "must be zero")
    t_total = float(visits[-1].time)
    if t_total / engine.timestep > engine.max_steps:
        raise ParameterError("engine.max_steps", f"the run needs {t_total / engine.timestep:.0f}"
                             f" engine steps, over max_steps = {engine.max_steps}")
    plant = MujocoPlant(system, robots, x[:6], engine, _floor(workspace, obstacles))
    ctrl = PPCController(system.grasps, system.load_shares, gains, options,
                         l0=float(workspace.l0))
    height = float(x[2]) if workspace.planar else None
    if isinstance(formula, str):
        formula = parse(formula)
    record_every = max(1, round(1.0 / (engine.record_rate * engine.timestep)))
    records: list[TransitionRecord] = []
    logs: list[StepLog] = []
    failure: Failure | None = None
    x = plant.object_state()
    x0 = x.copy()

    def centre(region: int) -> tuple[float, float, float]:
        c = workspace.region(region).center
        return (float(c[0]), float(c[1]), float(c[2]) if height is None else height)

    for j in range(len(visits) - 1):
        v0, v1 = visits[j], visits[j + 1]
        t0, t1 = float(v0.time), float(v1.time)
        seg = Segment(centre(v0.region), centre(v1.region), t0, t1 - t0, eta_d, profile)
        try:
            funnel = ctrl.start(t0, x, seg)
        except FunnelStartError as exc:
            if j == 0:
                raise
            failure = Failure(j, t0, "infeasible start", None, exc.xi_s + (math.nan,) * 6,
                              (), (), str(exc), engine.as_dict())
            break
        rec = TransitionRecord(j, v0.region, v1.region, t0, t1, funnel)
        records.append(rec)
        log = StepLog()
        logs.append(log)
        tic = time.perf_counter()
        try:
            done = plant.step(ctrl, funnel, t1, record_every, log)
        except KinematicSingularityError as exc:
            done, log.stopped = False, f"kinematic singularity: {exc}"
        rec.wall_time = time.perf_counter() - tic
        rec.steps = rec.nfev = log.steps
        x = plant.object_state()
        log.t.append(plant.time)
        log.x.append(x)
        rec.t_end, rec.x_end = plant.time, x
        if progress is not None:
            progress(min(1.0, plant.time / t_total))
        if not done:
            te, xe = log.exit if log.exit is not None else (plant.time, x)
            why = ("funnel exit: the law is undefined at this engine step (dt = "
                   f"{engine.timestep:g} s)" if log.exit is not None else log.stopped)
            failure = _failure(ctrl, rec, te, xe, f"{why} at t = {te:.6g} s", engine)
            break
        rec.completed = True
    steps: list[tuple[FloatArray, FloatArray, int]] = []
    pieces: list[tuple[FloatArray, Any, int]] = []
    for rec, lg in zip(records, logs, strict=True):
        if not len(lg.t):
            continue
        t, x = np.asarray(lg.t, dtype=np.float64), np.asarray(lg.x, dtype=np.float64)
        steps.append((t, x.reshape(len(t), 12), rec.index))
        if len(t) >= 2:
            pieces.append((t, _Linear(t, x.reshape(len(t), 12)), rec.index))
    result = build_result(
        run=run, workspace=workspace, system=system, controller=ctrl, solver=SolverSettings(),
        visits=visits, records=records, steps=steps, pieces=pieces, failure=failure,
        formula=formula, obstacles=frozenset(obstacles), sample_rate=sample_rate,
        cycles=cycles, profile=profile, wall_start=wall0, initial_state=x0)
    result.settings["solver"] = engine.as_dict()
    result.settings["plant"], result.settings["robots"] = "mujoco", robots
    robots_out = _robots_part(plant, logs, workspace, obstacles, result, sample_rate)
    result.summary["joint_space"] = robots_out["summary"]
    wall = time.perf_counter() - wall0
    result.summary["wall_time"] = wall
    simulated = result.summary["simulated_time"]
    result.summary["real_time_factor"] = simulated / wall if wall > 0 else None
    if robots_out["summary"]["first_failure"] is not None:
        result.summary["ok"] = result.ok = False
    frames = (np.array([t for lg in logs for t in lg.t[:-1]]),
              np.array([q for lg in logs for q in lg.qpos]))
    return RobotExecution(**{f: getattr(result, f) for f in ExecutionResult.__dataclass_fields__},
                          robots=robots_out["data"], plant=plant, frames=frames)


def _floor(workspace: Workspace, obstacles: frozenset[str] | set[str],
           ) -> tuple[tuple[FloatArray, FloatArray, str], ...]:
    """The regions as floor tiles for the pictures: obstacles red, other labelled regions
    blue or green, the rest two greys (at most 400 tiles; none for larger grids)."""
    if len(workspace.regions) > 400:
        return ()
    geo = Geometry.of(workspace)
    out = []
    for r in workspace.regions:
        lo, hi = geo.lower[r.id - 1], geo.upper[r.id - 1]
        c = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, -0.005])
        h = np.array([(hi[0] - lo[0]) / 2 * 0.98, (hi[1] - lo[1]) / 2 * 0.98, 0.005])
        if r.labels & frozenset(obstacles):
            rgba = "0.85 0.25 0.25 1"
        elif "green" in r.labels:
            rgba = "0.3 0.75 0.35 1"
        elif r.labels:
            rgba = "0.35 0.5 0.9 1"
        else:
            rgba = "0.82 0.82 0.82 1" if sum(r.index) % 2 else "0.72 0.72 0.72 1"
        out.append((c, h, rgba))
    return tuple(out)


def _robots_part(plant: MujocoPlant, logs: list[StepLog], workspace: Workspace,
                 obstacles: frozenset[str] | set[str], result: ExecutionResult,
                 sample_rate: float) -> dict[str, Any]:
    """The joint-space verdicts and the joint trajectories at the sample rate."""
    n_i = plant.scene.model.dof
    rows = [(t, q, qd, s, lo, sl, sg, x, tau) for lg in logs
            for t, q, qd, s, lo, sl, sg, x, tau in zip(lg.t, lg.q, lg.qd, lg.sigma, lg.lost,
                                                        lg.slip, lg.segments, lg.x, lg.tau,
                                                        strict=False)]
    t = np.array([r[0] for r in rows])
    shape = (0, plant.n)
    q = np.array([r[1] for r in rows]).reshape(-1, plant.n, n_i)
    tau = np.array([r[8] for r in rows]).reshape(-1, plant.n, n_i)
    sigma = np.array([r[3] for r in rows]).reshape(shape if not rows else (-1, plant.n))
    lost = np.array([r[4] for r in rows]).reshape(-1, plant.n, 2)
    slip = np.array([r[5] for r in rows]).reshape(-1, plant.n)
    segs = np.array([r[6] for r in rows]).reshape(-1, len(plant.geoms), 2, 3)
    p_o = np.array([r[7][:3] for r in rows]).reshape(-1, 3)
    geo = Geometry.of(workspace)
    boxes = [(geo.lower[r.id - 1], geo.upper[r.id - 1]) for r in workspace.regions
             if r.labels & frozenset(obstacles)]
    model = plant.scene.model
    jrec = JointRecord(t, q, sigma, segs, plant.radii(), plant.geom_robot, p_o, model.limits,
                       model.joint_names)
    verdicts, first = joint_verdicts(jrec, obstacles=boxes, planar=workspace.planar,
                                     l_hat=float(workspace.l_hat))
    times = sample_times(float(t[0]), float(t[-1]), sample_rate, include_end=True) \
        if len(t) else np.zeros(0)
    if len(times) > MAX_JOINT_ROWS:  # bound the result: evenly thinned
        times = times[np.linspace(0, len(times) - 1, MAX_JOINT_ROWS).astype(int)]
    traj = [[np.interp(times, t, q[:, i, k]) for k in range(n_i)] for i in range(plant.n)] \
        if len(t) else []
    torques = [[np.interp(times, t, tau[:, i, k]) for k in range(n_i)] for i in range(plant.n)] \
        if len(t) else []
    # the platform's x, y and yaw have no range; the arm joints have the model's
    ranges = [None, None, None, *([float(lo), float(hi)] for lo, hi in model.limits)]
    summary = {
        "ok": first is None, "verdicts": [v.as_dict() for v in verdicts],
        "first_failure": first,
        "min_singular_value": float(sigma.min()) if sigma.size else None,
        "unrealised_wrench": [{"robot": i + 1,
                               "force": float(lost[:, i, 0].max()) if len(lost) else None,
                               "moment": float(lost[:, i, 1].max()) if len(lost) else None}
                              for i in range(plant.n)],
        "max_weld_error": float(slip.max()) if slip.size else None,
    }
    data = {"model": model.name, "dof": n_i, "joint_names": list(model.joint_names),
            "t": times, "q": traj, "tau": torques, "limits": ranges,
            "verdicts": summary["verdicts"],
            "first_failure": first, "initial": [p.q0 for p in plant.scene.robots]}
    del result
    return {"summary": summary, "data": data}
