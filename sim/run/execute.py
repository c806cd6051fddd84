"""Execution of a timed run: one integration of the closed loop per transition.

:func:`execute` takes the planner's :class:`~planner.search.run.TimedRun` (its prefix, then
``cycles`` copies of its cycle), the :class:`~planner.search.workspace.Workspace` and the coupled
system, and integrates plant + :class:`~sim.control.controller.PPCController` transition by
transition: at each switch ``t_j`` the desired segment and both funnels restart
(``rho_s`` first, then ``rho_v0 = 2 |e_v(t_j)| + 0.1``), and the solver restarts from the
state reached.

Numerics. With the paper's gains the loop is very stiff near the funnel boundary (the
position error rides within ~1e-8 m of ``rho_s`` at the fastest part of a segment), so the
default is Radau (rtol 1e-6, atol 1e-9) on ``(x_O, x_O_dot)`` with the analytic closed-loop
Jacobian (see :class:`~sim.plants.closed_loop.ClosedLoop`), integrated by the in-project Radau IIA
of :mod:`sim.integrator.radau` (SciPy's method and step control without its per-step overhead;
``SolverSettings(method="scipy-Radau")``, :mod:`sim.integrator.solver`, runs SciPy's own). Outside
the funnel the law is undefined: the right-hand side returns ``nan`` there and the solver retries
with a smaller step.
``1 - max |xi|`` is watched at every accepted step (a terminal event, located by bisection
on the step's interpolant). Causes of a failure:

* *infeasible start*: the errors at a switch are outside the new funnels;
* *genuine*: the crossing is located: ``1 - max |xi|`` reached 0 within an accepted
  (error-controlled) step and the bisection brackets it there, or a pitch reached the
  roll-pitch-yaw guard. With ``numerics="checked"`` (:mod:`sim.run.checked`) a refined run must
  reproduce it for the verdict to stand;
* *numerical*: the solver stalled (a step below ``min_step`` or the spacing of doubles,
  ``max_steps``, SciPy's own failure), **whatever the margin** (a stall with the error pressed
  against its funnel is still a stall: the continuous-time law never leaves its funnel, the
  arithmetic gave up). The outcome is then *undetermined*, never violated, never satisfied,
  with the advice to tighten the tolerances.

Nothing is clipped.

Planar workspaces (2 cell counts): the desired height is the object's initial height (the
paper's example holds ``z = 0.44`` m while the region centres sit at ``z = 2``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import OdeSolution

from grammar import parse
from grammar.ast import Formula
from planner import TimedRun, Visit, Workspace
from sim.control.controller import PPCController
from sim.control.funnel import Funnel, FunnelStartError, Gains
from sim.control.options import ControllerOptions
from sim.errors import ParameterError, SimulationError
from sim.integrator.solver import SolverSettings
from sim.model.kinematics import FloatArray
from sim.model.params import CoupledSystem, paper_rod_system
from sim.model.trajectory import PROFILES, Profile, Segment
from sim.plants.closed_loop import ClosedLoop, FastDynamics
from sim.plants.plant import CoupledPlant
from sim.verdicts.results import DOF_NAMES, Cause, Failure, TransitionRecord
from sim.verdicts.verify import ExecutionResult, build_result

__all__ = [
    "ExecutionResult",
    "Progress",
    "execute",
    "transitions_of",
]

Progress = Callable[[float], None]
"""Called with the fraction (0..1) of the simulated time done."""


def transitions_of(run: TimedRun, cycles: int) -> list[Visit]:
    """The visits executed: the prefix, then ``cycles`` copies of the cycle (``cycles >= 1``)."""
    if cycles < 1:
        raise ParameterError("cycles", f"must be >= 1, got {cycles}")
    visits = list(run.prefix)
    for k in range(cycles):
        visits.extend(
            Visit(v.region, v.time + k * run.period, v.labels, v.center) for v in run.cycle
        )
    return visits


def _failure(loop: ClosedLoop, rec: TransitionRecord, t: float, x: FloatArray, cause: Cause,
             message: str, solver: SolverSettings, advice: str = "") -> Failure:
    xi = loop.ctrl.xi(t, x, loop.funnel)
    rho = np.concatenate([loop.funnel.rho_s(t), loop.funnel.rho_v(t)])
    e = xi * rho
    finite = np.where(np.isfinite(xi), np.abs(xi), -1.0)
    k = int(np.argmax(finite))
    return Failure(
        transition=rec.index, time=t, cause=cause, dof=DOF_NAMES[k],
        xi=tuple(float(v) for v in xi), e=tuple(float(v) for v in e),
        rho=tuple(float(v) for v in rho), message=message,
        solver={**solver.as_dict(), **rec.stats()},
        advice=advice or (TIGHTEN if cause == "numerical" else ""),
    )


def _cause(loop: ClosedLoop, gap: float, solver: SolverSettings,
           x: FloatArray | None = None, t: float | None = None) -> tuple[Cause, str]:
    """Classify a stall (``x``, ``t`` given) or a located crossing (the event: ``1 - max |xi|``
    reached 0 within an accepted step, bracketed there by bisection; ``gap`` is its value at
    the last accepted step before it).

    A crossing is *genuine*: the error-controlled step places it within the tolerances (the
    convergence check of :mod:`sim.run.checked` then asks a refined run to reproduce it). A
    stall (a step below ``min_step`` or the spacing of doubles, ``max_steps``, a solver that
    gives up) is *numerical* whatever the margin: the solver stopped, the closed loop did not
    fail; only a pitch at the roll-pitch-yaw guard (the state really reached the end of the
    angles' range) is genuine.
    """
    if x is None:
        return "genuine", "the error reached its funnel boundary (located within an accepted step)"
    if loop.pitch_margin(x) < 1e-3:
        return "genuine", ("a pitch reached the roll-pitch-yaw guard "
                           f"({math.degrees(loop.fast.limit):g} deg): kinematic singularity")
    demand = loop.demand()
    if demand > EPS_REPRESENTABLE:
        return "numerical", (
            f"following p_d needs |eps_s| ~ {demand:.3g} (peak |x_d_dot| / g_s without "
            f"feedforward), i.e. |xi_s| within exp(-{demand:.3g}) of 1, beyond double "
            "precision: the numerics cannot decide whether the funnel holds; raise g_s, slow "
            "the transition down or use feedforward (tighter tolerances do not help)")
    near = (" with the error close to its funnel (1 - max|xi| below boundary_band = "
            f"{solver.boundary_band:g})" if gap < solver.boundary_band else "")
    return "numerical", f"the solver gave up{near}: the numerics cannot decide this run"


DEMAND_ADVICE = "raise g_s, slow the transition down or use options.feedforward"
"""The advice when following ``p_d`` needs ``|xi_s|`` closer to 1 than a double resolves."""

TIGHTEN = ("tighten the tolerances (solver rtol and atol 10 times smaller) or lower "
           "min_step; a stall says nothing about the controller")
"""The advice of a numerical failure."""


EPS_REPRESENTABLE = 30.0
"""Largest ``|eps|`` a double resolves (``1 - |xi| ~ 2 exp(-|eps|) ~ 2e-13``)."""


def _integrate(
    loop: ClosedLoop, rec: TransitionRecord, x0: FloatArray, solver: SolverSettings,
    on_step: Callable[[float], None], pauses: list[float],
) -> tuple[FloatArray, FloatArray, Any, Failure | None]:
    """Step the solver from ``rec.t0`` to ``rec.t1``: steps, their interpolant (callable on
    times, ``(12, n)``) and any failure; the compiled core (:mod:`sim.run.core`) or the reference
    path (:func:`_step_reference`) does the stepping."""
    stall: tuple[float, FloatArray, str] | None
    exit_: tuple[float, FloatArray, float] | None = None
    dense: Any
    if solver.compiled():
        from sim.run.core import integrate_transition

        run = integrate_transition(loop, rec.t0, rec.t1, x0, solver, pauses, on_step)
        ts, ys, dense, stall = run.ts, run.ys, run.dense, run.stall
        rec.nfev, rec.njev, rec.nlu = run.nfev, run.njev, run.nlu
        loop.outside = run.outside
        if run.event:
            t_exit = _event_time(loop, dense, float(ts[-2]), float(ts[-1]))
            exit_ = (t_exit, np.asarray(dense(t_exit)), loop.gap(float(ts[-2]), ys[-2]))
            ts[-1], ys[-1] = t_exit, exit_[1]
    else:
        ts_l, ys_l, pieces, stall, exit_ = _step_reference(loop, rec, x0, solver, on_step)
        ts, ys = np.array(ts_l), np.array(ys_l).reshape(-1, 12)
        dense = _Reference(ts_l, pieces)
    # The fused dynamics never look at the end-effector frames: check their Euler angles at
    # every accepted step (vectorised, once) and cut the transition at the first bad one.
    ok = loop.ctrl.poses_ok(ys)
    if not np.all(ok):
        k = int(np.argmin(ok))
        ts, ys, dense = ts[: k + 1], ys[: k + 1], dense.head(k)
        stall, exit_ = (float(ts[k]), ys[k], "kinematic singularity: an end effector or the "
                        "object is past the pitch guard"), None
    rec.steps = len(ts) - 1
    rec.nan_evaluations = loop.outside
    failure = None
    if stall is not None:
        t_last, y_last, message = stall
        gap = loop.gap(t_last, y_last)
        cause, why = _cause(loop, gap, solver, y_last, t_last)
        if message.startswith("kinematic singularity"):
            cause, why = "genuine", "the pose left the range of the roll-pitch-yaw angles"
        failure = _failure(loop, rec, t_last, y_last, cause,
                           f"solver stalled at t = {t_last:.9g} s with 1 - max|xi| = {gap:.3g} "
                           f"({message}): {why}", solver,
                           DEMAND_ADVICE if "beyond double precision" in why else "")
    elif exit_ is not None:
        t_exit, y_exit, before = exit_
        cause, why = _cause(loop, before, solver)
        failure = _failure(loop, rec, t_exit, y_exit, cause,
                           f"funnel exit: 1 - max|xi| reached 0 at t = {t_exit:.9g} s (it was "
                           f"{before:.3g} at the last accepted step, t = {ts[-2]:.9g} s): "
                           f"{why}", solver)
    return ts, ys, dense, failure


class _Reference:
    """The reference solver's interpolants of consecutive steps, callable like
    :class:`scipy.integrate.OdeSolution`."""

    def __init__(self, ts: list[float], dense: list[Any]) -> None:
        self.ts, self.dense = ts, dense

    def __len__(self) -> int:
        return len(self.dense)

    def head(self, k: int) -> _Reference:
        return _Reference(self.ts[: k + 1], self.dense[:k])

    def __call__(self, t: Any) -> FloatArray:
        return np.asarray(OdeSolution(self.ts[: len(self.dense) + 1], self.dense)(t))


def _step_reference(
    loop: ClosedLoop, rec: TransitionRecord, x0: FloatArray, solver: SolverSettings,
    on_step: Callable[[float], None],
) -> tuple[list[float], list[FloatArray], list[Any], tuple[float, FloatArray, str] | None,
           tuple[float, FloatArray, float] | None]:
    """The pure-Python stepping: solver objects of :mod:`sim.integrator.solver`, checks in
    Python."""
    cls = solver.integrator()
    kwargs: dict[str, Any] = {"rtol": solver.rtol, "atol": solver.atol,
                              "max_step": solver.max_step}
    if solver.first_step is not None:
        kwargs["first_step"] = min(solver.first_step, rec.t1 - rec.t0)
    if solver.jacobian != "finite-difference":
        kwargs["jac"] = loop.jac
    ode = cls(loop.rhs, rec.t0, x0, rec.t1, **kwargs)
    ts, ys, dense = [rec.t0], [x0.copy()], []
    stall: tuple[float, FloatArray, str] | None = None
    exit_: tuple[float, FloatArray, float] | None = None
    while ode.status == "running":
        message = ode.step()
        if ode.status == "failed":
            stall = (ts[-1], ys[-1], str(message))
            break
        t_new, y_new = float(ode.t), np.array(ode.y)
        dense.append(ode.dense_output())
        if not loop.gap(t_new, y_new) > 0.0:  # terminal event: 1 - max |xi| reached 0
            t_exit = _event_time(loop, dense[-1], ts[-1], t_new)
            exit_ = (t_exit, np.asarray(dense[-1](t_exit)), loop.gap(ts[-1], ys[-1]))
            ts.append(t_exit)
            ys.append(exit_[1])
            break
        ts.append(t_new)
        ys.append(y_new)
        on_step(t_new)
        if ode.status == "running" and ode.step_size is not None and (
                ode.step_size < solver.min_step or len(ts) > solver.max_steps):
            stall = (t_new, y_new, f"step size {ode.step_size:.3g} s below min_step "
                     f"{solver.min_step:g} s" if ode.step_size < solver.min_step
                     else f"more than max_steps = {solver.max_steps} steps")
            break
    rec.nfev, rec.njev, rec.nlu = int(ode.nfev), int(ode.njev), int(ode.nlu)
    return ts, ys, dense, stall, exit_


def _event_time(loop: ClosedLoop, interp: Any, t_a: float, t_b: float) -> float:
    """The first zero of ``1 - max |xi|`` on the step ``[t_a, t_b]`` (bisection, 60 halvings)."""
    lo, hi = t_a, t_b
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if loop.gap(mid, np.asarray(interp(mid))) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


def _centre(
    workspace: Workspace, region: int, height: float | None
) -> tuple[float, float, float]:
    c = workspace.region(region).center
    z = float(c[2]) if height is None else height
    return (float(c[0]), float(c[1]), z)


def execute(
    run: TimedRun,
    workspace: Workspace,
    *,
    system: CoupledSystem | None = None,
    initial_state: FloatArray | None = None,
    gains: Gains | None = None,
    options: ControllerOptions | None = None,
    solver: SolverSettings | None = None,
    cycles: int = 1,
    formula: Formula | str | None = None,
    obstacles: frozenset[str] | set[str] = frozenset({"obs"}),
    profile: Profile = "quintic",
    eta_d: tuple[float, float, float] = (0.0, 0.0, 0.0),
    sample_rate: float = 100.0,
    progress: Progress | None = None,
) -> ExecutionResult:
    """Execute ``run`` (its prefix, then ``cycles`` copies of its cycle) in ``workspace``.

    ``system`` defaults to :func:`~sim.model.params.paper_rod_system` (seed 0), ``initial_state``
    (12: m, rad, m/s, rad/s) to the object at rest at the centre of the first region (at the
    workspace height in 3-D). ``formula`` (MITL text or AST) is checked on the lasso word of
    the execution; ``obstacles`` are the propositions whose regions the system must never
    touch. Samples are taken at ``sample_rate`` (Hz). ``progress`` receives the fraction of
    simulated time done.

    Raises :class:`~sim.control.funnel.FunnelStartError` when the initial pose is outside the
    first funnels (e.g. the paper's ``p_O(0) = (1.6, 2, 0.44)`` against a 3-D centre at
    ``z = 2``); a failure later in the run is reported in the result instead.
    """
    wall0 = time.perf_counter()
    if profile not in PROFILES:
        raise ParameterError("profile", f"must be one of {PROFILES}, got {profile!r}")
    if not (math.isfinite(sample_rate) and sample_rate > 0.0):
        raise ParameterError("sample_rate", f"must be > 0 Hz, got {sample_rate}")
    system = system or paper_rod_system()
    gains, options = gains or Gains(), options or ControllerOptions()
    solver = solver or SolverSettings()
    plant = CoupledPlant(system)
    fast = FastDynamics(plant)
    ctrl = PPCController(system.grasps, system.load_shares, gains, options,
                         l0=float(workspace.l0), pitch_limit=plant.pitch_limit)
    visits = transitions_of(run, cycles)
    if initial_state is None:
        start = _centre(workspace, visits[0].region, None)
        x = np.array([*start, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    else:
        x = np.array(initial_state, dtype=np.float64)
        if x.shape != (12,) or not np.all(np.isfinite(x)):
            raise ParameterError("initial_state", "must be 12 finite numbers")
    height = float(x[2]) if workspace.planar else None
    if isinstance(formula, str):
        formula = parse(formula)
    t_total = float(visits[-1].time)
    records: list[TransitionRecord] = []
    steps: list[tuple[FloatArray, FloatArray, int]] = []
    pieces: list[tuple[FloatArray, Any, int]] = []
    pauses = [k * 0.005 * t_total for k in range(1, 201)]
    failure: Failure | None = None
    last = [0.0]

    def on_step(t: float) -> None:
        if progress is not None and (t - last[0] >= 0.005 * t_total or t >= t_total):
            last[0] = t
            progress(min(1.0, t / t_total))

    for j in range(len(visits) - 1):
        v0, v1 = visits[j], visits[j + 1]
        t0, t1 = float(v0.time), float(v1.time)
        seg = Segment(_centre(workspace, v0.region, height),
                      _centre(workspace, v1.region, height), t0, t1 - t0, eta_d, profile)
        try:
            funnel = ctrl.start(t0, x, seg)
        except FunnelStartError as exc:
            if j == 0:
                raise FunnelStartError(t0, np.array(exc.xi_s), x[:6] - seg(t0)[0],
                                       ctrl.rho_s0, _start_hint(workspace, x)) from None
            dummy = Funnel(t0, seg, ctrl.rho_s0, gains.vector("rho_s_inf"),
                           gains.vector("l_s"), np.ones(6), gains.vector("rho_v_inf"),
                           gains.vector("l_v"), np.array(exc.xi_s), np.zeros(6))
            rec = TransitionRecord(j, v0.region, v1.region, t0, t1, dummy)
            failure = _failure(ClosedLoop(plant, fast, ctrl, dummy, solver.jacobian), rec, t0, x,
                               "infeasible start", str(exc), solver)
            break
        rec = TransitionRecord(j, v0.region, v1.region, t0, t1, funnel)
        records.append(rec)
        loop = ClosedLoop(plant, fast, ctrl, funnel, solver.jacobian)
        tic = time.perf_counter()
        try:
            ts, ys, dense, failure = _integrate(loop, rec, x, solver, on_step, pauses)
        except SimulationError as exc:
            rec.wall_time = time.perf_counter() - tic
            failure = _failure(loop, rec, t0, x, "numerical", f"{type(exc).__name__}: {exc}",
                               solver)
            break
        rec.wall_time = time.perf_counter() - tic
        steps.append((ts, ys, j))
        if len(dense):
            pieces.append((ts[: len(dense) + 1], dense, j))
        rec.t_end, rec.x_end = float(ts[-1]), ys[-1]
        x = ys[-1]
        if failure is not None:
            break
        rec.completed = True
    if progress is not None:
        progress(1.0 if failure is None else min(1.0, (records[-1].t_end if records else 0.0)
                                                 / t_total))
    return build_result(
        run=run, workspace=workspace, system=system, controller=ctrl, solver=solver,
        visits=visits, records=records, steps=steps, pieces=pieces, failure=failure,
        formula=formula, obstacles=frozenset(obstacles), sample_rate=sample_rate,
        cycles=cycles, profile=profile, wall_start=wall0, initial_state=np.asarray(
            initial_state if initial_state is not None else steps[0][1][0] if steps else x),
    )


def _start_hint(workspace: Workspace, x: FloatArray) -> str:
    if workspace.planar:
        return ""
    return (f"; the region centres are at z = {float(workspace.height or 0):g} m in this 3-D "
            f"grid while the object starts at z = {x[2]:g} m: use a planar grid (x-y cells, "
            "height held) or start at the centres' height")
