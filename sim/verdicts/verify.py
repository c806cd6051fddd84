"""Verdicts on an execution, per transition and for the whole run, with margins.

For transition ``j: pi_j -> pi_j'`` over ``[t_j, t_j + dt]`` (checked at the solver's steps and
at the samples, so the 10-30 ms spikes after a switch are not missed):

* ``funnel_s`` / ``funnel_v``: ``|e_k| < rho_k`` on every DOF; margin ``1 - max |xi|``;
* ``tube``: the distance ``||p_O - p_d|| < l0`` itself (a per-axis funnel only bounds it by
  ``sqrt(3) l0``); margin in m; measured in x-y on a planar grid, like Definition 1;
* ``containment``: the ball ``B(p_O, L_hat)`` inside ``pi_j u pi_j'`` (x-y when planar);
  margin = distance from ``p_O`` to the boundary of the union minus ``L_hat`` (m);
* ``arrival``: Definition 1 for ``pi_j'`` at ``t_j + dt``: ``min(l0 - d(p_O, p_c), ball
  margin)`` (m);
* ``obstacles``: the ball never touches a region labelled with an obstacle proposition;
  margin = distance to the nearest such cell minus ``L_hat`` (m);
* ``input_limits`` (when limits are given, see :class:`~sim.control.options.WrenchLimit`):
  every ``||f_i||`` and ``||tau_i||`` within its agent's bounds; margin ``1 - norm / bound``;
  the detail says which agent and input, when it was first exceeded and by how much.

A failed verdict's figures are taken at its failure: its margin is the value where it first
fails (<= 0) and ``at`` that time, not the smallest value of an earlier, healthier moment.
A verdict that cannot be judged (no accepted step, a transition a numerical failure left
unfinished) says ``undetermined``.

The MITL verdict (:mod:`sim.verdicts.mitl_verdict`) reads the regions reached at the switch times
(Definition 1), followed by the plan's cycle, as a lasso word, and evaluates the formula
exactly on it: ``"satisfied"``, ``"violated"`` (naming the conjunct that fails and when), or
``"undetermined"`` when the run stopped early or a switch found the
system in no region.
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from grammar.ast import Formula
from grammar.printers import to_ascii
from planner import TimedRun, Visit, Workspace
from sim.control.controller import PPCController
from sim.control.options import WrenchLimit
from sim.integrator.solver import SolverSettings
from sim.model.kinematics import FloatArray
from sim.model.params import CoupledSystem
from sim.verdicts.geometry import Geometry
from sim.verdicts.mitl_verdict import mitl_verdict
from sim.verdicts.peaks import force_ratios, net_wrench_check, peaks
from sim.verdicts.results import (
    Failure,
    StepRecord,
    Trace,
    TransitionRecord,
    Verdict,
    plain,
    project_version,
)

__all__ = ["ExecutionResult", "Geometry", "build_result", "sample_times"]


def sample_times(t0: float, t1: float, rate: float, *, include_end: bool) -> FloatArray:
    """Multiples of ``1 / rate`` (s) in ``[t0, t1)`` (and ``t1`` itself if ``include_end``)."""
    k0, k1 = math.ceil(t0 * rate - 1e-9), math.floor(t1 * rate + 1e-9)
    t = np.arange(k0, k1 + 1) / rate
    keep = (t >= t0 - 1e-12) & (t < t1 - 1e-12)
    t = t[keep]
    if include_end and (t.size == 0 or t[-1] < t1):
        t = np.append(t, t1)
    return np.clip(t, t0, t1)


def _trace(ctrl: PPCController, geo: Geometry, records: list[TransitionRecord],
           t: FloatArray, x: FloatArray, j: np.ndarray) -> Trace:
    n_a = ctrl.n
    parts = []
    for rec in records:
        m = j == rec.index
        if not np.any(m):
            continue
        sig = ctrl.signals_many(t[m], x[m], rec.funnel)
        parts.append(Trace(
            t=t[m], transition=j[m], x=x[m], x_d=sig["x_d"], e_s=sig["e_s"],
            rho_s=sig["rho_s"], xi_s=sig["xi_s"], e_v=sig["e_v"], rho_v=sig["rho_v"],
            xi_v=sig["xi_v"], u=sig["u"], torque=sig["torque"],
            region=geo.region_ids(x[m, :3]),
        ))
    if parts:
        # Rows outside the funnel (where the law is undefined) can only come from the
        # interpolant of a failing step; the failure itself reports that exit.
        out = Trace.concat(parts)
        inside = np.asarray(np.isfinite(out.u).all(axis=(1, 2)))
        return out if inside.all() else out.select(inside)
    z6 = np.zeros((0, 6))
    return Trace(np.zeros(0), np.zeros(0, int), np.zeros((0, 12)), z6, z6, z6, z6, z6, z6,
                 z6, np.zeros((0, n_a, 6)), np.zeros((0, n_a, 3)), np.zeros(0, int))


def _worst(values: FloatArray, t: FloatArray) -> tuple[float | None, float | None]:
    """The verdict's figure: where it fails first (rows in any order), its value there
    (<= 0) and its time; else its smallest value and when. ``(None, None)`` with no rows
    (a transition that stopped at its first step)."""
    k = _index(values, t)
    return (None, None) if k is None else (float(values[k]), float(t[k]))


def _index(values: FloatArray, t: FloatArray) -> int | None:
    """The row of :func:`_worst`."""
    if values.size == 0:
        return None
    bad = np.flatnonzero(~(values > 0.0))
    if bad.size:
        return int(bad[np.argmin(t[bad])])
    return int(np.argmin(values))


def _holds(m: float | None) -> bool:
    return m is not None and m > 0.0


def _first(values: FloatArray, t: FloatArray) -> float | None:
    """The earliest time (s) where ``values`` is not positive (rows in any order)."""
    bad = ~(values > 0.0)
    return float(t[bad].min()) if np.any(bad) else None


def _transition_verdicts(
    tr: Trace, rec: TransitionRecord, geo: Geometry, obstacle_ids: list[int],
    ctrl: PPCController,
) -> list[Verdict]:
    out = []
    for name, xi in (("funnel_s", tr.xi_s), ("funnel_v", tr.xi_v)):
        gap = 1.0 - np.abs(xi).max(axis=1)
        m, at = _worst(gap, tr.t)
        row = _index(gap, tr.t)
        k = 0 if row is None else int(np.argmax(np.abs(xi[row])))
        out.append(Verdict(name, _holds(m), m, "1", at,
                           f"worst DOF {('x', 'y', 'z', 'roll', 'pitch', 'yaw')[k]}"
                           if row is not None else "no accepted step",
                           _first(gap, tr.t), undetermined=row is None))
    dim = geo.dim
    dist = np.linalg.norm(tr.x[:, :dim] - tr.x_d[:, :dim], axis=1)
    m, at = _worst(geo.l0 - dist, tr.t)
    out.append(Verdict("tube", _holds(m), m, "m", at,
                       f"max ||p_O - p_d|| = {float(dist.max()):.6g} m"
                       + (" in x-y" if dim == 2 else "") if len(dist) else "no accepted step",
                       _first(geo.l0 - dist, tr.t), undetermined=not len(dist)))
    lo, hi = geo.union(rec.source, rec.target)
    box = geo.box_margin(tr.x[:, :3], lo, hi)
    m, at = _worst(box, tr.t)
    out.append(Verdict("containment", _holds(m), m, "m", at,
                       f"B(p_O, L_hat) in pi_{rec.source} u pi_{rec.target}",
                       _first(box, tr.t), undetermined=not len(box)))
    if rec.completed:
        m = geo.definition1(rec.x_end[:3], rec.target)
        out.append(Verdict("arrival", m > 0.0, m, "m", rec.t1,
                           f"Definition 1 for pi_{rec.target} at t = {rec.t1:g} s",
                           None if m > 0.0 else rec.t1))
    else:
        out.append(Verdict("arrival", False, None, "m", rec.t1, "transition not completed",
                           rec.t1, undetermined=True))
    if obstacle_ids:
        d = np.min([geo.distance(tr.x[:, :3], r) for r in obstacle_ids], axis=0) - geo.l_hat
        m, at = _worst(d, tr.t)
        out.append(Verdict("obstacles", _holds(m), m, "m", at,
                           f"cells {sorted(obstacle_ids)} never touched by B(p_O, L_hat)",
                           _first(d, tr.t), undetermined=not len(d)))
    else:
        out.append(Verdict("obstacles", True, None, "m", None, "no obstacle cells"))
    limits = ctrl.options.wrench_limits
    if limits is not None:
        out.append(_limits_verdict(tr, limits))
    return out


def _limits_verdict(tr: Trace, limits: tuple[WrenchLimit, ...]) -> Verdict:
    """``input_limits``: every agent's ``||f_i||`` and ``||tau_i||`` within its bounds; margin
    ``1 - norm / bound`` (the smallest, or its value where a bound is first exceeded); the
    detail says which agent and input, when, and by how much (the peak over the bound)."""
    if not len(tr):
        return Verdict("input_limits", False, None, "1", None, "no accepted step",
                       undetermined=True)
    norms = {"force": (np.linalg.norm(tr.u[..., :3], axis=2), "||f||", "N"),
             "torque": (np.linalg.norm(tr.torque, axis=2), "||tau||", "N m")}
    rows, names = [], []
    for i, lim in enumerate(limits):
        for kind, bound in (("force", lim.force), ("torque", lim.torque)):
            rows.append(1.0 - norms[kind][0][:, i] / bound)
            names.append((i, kind, bound))
    stack = np.vstack(rows)
    flat = stack.min(axis=0)
    m, at = _worst(flat, tr.t)
    row = _index(flat, tr.t)
    assert row is not None
    k = int(np.argmin(stack[:, row]))
    i, kind, bound = names[k]
    norm, sym, unit = norms[kind]
    peak_row = int(np.argmax(norm[:, i]))
    peak = float(norm[peak_row, i])
    first = _first(flat, tr.t)
    if first is None:
        detail = (f"agent {i + 1} {kind} is the tightest: peak {sym} = {peak:.6g} {unit} at "
                  f"t = {float(tr.t[peak_row]):.6g} s against its bound {bound:g} {unit}")
    else:
        detail = (f"agent {i + 1} {kind} {sym} first exceeded its bound {bound:g} {unit} at "
                  f"t = {first:.6g} s; its peak {peak:.6g} {unit} at "
                  f"t = {float(tr.t[peak_row]):.6g} s is over it by {peak - bound:.6g} {unit} "
                  f"({peak / bound:.3g} times the bound)")
    return Verdict("input_limits", _holds(m), m, "1", at, detail, first)


def _combine(per: list[list[Verdict]], records: list[TransitionRecord]) -> list[Verdict]:
    """The run's verdicts: the worst margin over the transitions; a failed one says where it
    failed first (its earliest failing instant and transition) and takes its figures there
    (margin <= 0, ``at`` = that instant); one left undetermined by a transition that could not
    be judged, and failed nowhere, is undetermined."""
    out = []
    names = [v.name for v in per[0]] if per else []
    for k, name in enumerate(names):
        vs = [p[k] for p in per]
        with_margin = [v for v in vs if v.margin is not None]
        worst = min(with_margin, key=lambda v: v.margin or 0.0) if with_margin else vs[0]
        failed = [(v, rec) for v, rec in zip(vs, records, strict=True)
                  if not v.holds and not v.undetermined]
        first: float | None = None
        detail, margin, at = worst.detail, worst.margin, worst.at
        if failed:
            v0, r0 = min(failed, key=lambda f: (math.inf if f[0].first_failure is None
                                                 else f[0].first_failure))
            first = v0.first_failure if v0.first_failure is not None else v0.at
            margin, at = v0.margin, v0.at if v0.at is not None else first
            when = "" if first is None else f" at t = {first:.6g} s"
            detail = (f"fails first{when} in transition {r0.source} -> {r0.target}"
                      + (f"; {v0.detail}" if v0.detail else ""))
            out.append(Verdict(name, False, margin, worst.unit, at, detail, first))
            continue
        open_ = [v for v in vs if v.undetermined]
        if open_:
            out.append(Verdict(name, False, margin, worst.unit, at,
                               f"undetermined: {open_[0].detail}", open_[0].first_failure,
                               undetermined=True))
            continue
        out.append(Verdict(name, True, margin, worst.unit, at, detail, None))
    return out


def _with_failure(verdicts: list[Verdict], failure: Failure | None) -> list[Verdict]:
    """The verdicts agreeing with the failure that stopped the run: an error that reached its
    funnel (a ``genuine`` failure or an ``infeasible start`` on ``e_s``/``e_v``) fails that
    funnel's verdict at the failure's time, even where the last accepted step still held."""
    if failure is None or failure.dof is None or failure.cause == "numerical" \
            or not failure.reached_funnel:
        return verdicts
    name = "funnel_s" if failure.dof.startswith("e_s") else "funnel_v"
    part = failure.xi[:6] if name == "funnel_s" else failure.xi[6:]
    finite = [abs(x) for x in part if math.isfinite(x)]
    at_failure = min(0.0, 1.0 - max(finite)) if finite else 0.0
    out = []
    for v in verdicts:
        if v.name == name and (v.holds or v.undetermined):
            v = replace(v, holds=False, undetermined=False, first_failure=failure.time,
                        margin=at_failure, at=failure.time,
                        detail=f"{failure.dof} reached its funnel at t = {failure.time:.6g} s "
                               f"({failure.cause}; the run stopped there)")
        out.append(v)
    return out


@dataclass
class ExecutionResult:
    """What :func:`~sim.run.execute.execute` returns: verdicts, failure, traces and settings.

    ``samples`` is the trace at the sample rate, ``steps`` at the solver's steps; both are
    kept as arrays for plotting and turned into plain lists by :meth:`as_dict`;
    :attr:`step_record` has the input norms and funnel ratios at every solver step.
    """

    ok: bool
    summary: dict[str, Any]
    transitions: list[dict[str, Any]]
    failure: Failure | None
    samples: Trace
    steps: Trace
    settings: dict[str, Any]
    workspace: Workspace = field(repr=False)
    visits: list[Visit] = field(repr=False)
    agents: int = 0

    @functools.cached_property
    def step_record(self) -> StepRecord:
        """``||f_i||``, ``||tau_i||`` and the funnel ratios at each solver step
        (:class:`~sim.verdicts.results.StepRecord`: ``t`` (n), ``transition`` (n),
        ``force_norm`` and ``torque_norm`` (n, N), ``xi_s`` and ``xi_v`` (n, 6), ``ratio``
        (n)), where the peaks of :attr:`summary` are found."""
        return StepRecord.of(self.steps)

    def as_dict(self, *, include_samples: bool = True) -> dict[str, object]:
        """Plain JSON data: only str/int/float/bool/list/dict/None, never NaN."""
        out = plain({
            "ok": self.ok, "summary": self.summary, "transitions": self.transitions,
            "failure": None if self.failure is None else self.failure.as_dict(),
            "settings": self.settings,
        })
        assert isinstance(out, dict)
        # already plain (Trace.as_dict): not walked again, sample by sample
        out["samples"] = self.samples.as_dict(self.agents) if include_samples else None
        return out

    def to_json(self, *, include_samples: bool = True) -> str:
        """:meth:`as_dict` as JSON text (compact, ``allow_nan=False``, like
        :func:`~sim.verdicts.results.dumps`)."""
        return json.dumps(self.as_dict(include_samples=include_samples), allow_nan=False,
                          separators=(",", ":"))


def build_result(
    *, run: TimedRun, workspace: Workspace, system: CoupledSystem, controller: PPCController,
    solver: SolverSettings, visits: list[Visit], records: list[TransitionRecord],
    steps: list[tuple[FloatArray, FloatArray, int]], pieces: list[tuple[FloatArray, Any, int]],
    failure: Failure | None, formula: Formula | None, obstacles: frozenset[str],
    sample_rate: float, cycles: int, profile: str, wall_start: float, initial_state: FloatArray,
) -> ExecutionResult:
    """Assemble the traces, verdicts and summary of an execution (see :func:`execute`)."""
    geo = Geometry.of(workspace)
    ctrl = controller
    st_t = np.concatenate([s[0] for s in steps]) if steps else np.zeros(0)
    st_x = np.vstack([s[1] for s in steps]) if steps else np.zeros((0, 12))
    st_j = (np.concatenate([np.full(len(s[0]), s[2]) for s in steps]) if steps
            else np.zeros(0, int))
    step_trace = _trace(ctrl, geo, records, st_t, st_x, st_j)
    s_t, s_x, s_j = [], [], []
    for ts, dense, j in pieces:
        last = j == records[-1].index
        times = sample_times(float(ts[0]), float(ts[-1]), sample_rate, include_end=last)
        sol = dense  # callable on times: (12, n), like scipy's OdeSolution
        s_t.append(times)
        s_x.append(np.asarray(sol(times)).T.reshape(len(times), 12))
        s_j.append(np.full(len(times), j))
    samples = _trace(ctrl, geo, records, np.concatenate(s_t) if s_t else np.zeros(0),
                     np.vstack(s_x) if s_x else np.zeros((0, 12)),
                     np.concatenate(s_j) if s_j else np.zeros(0, int))
    both = Trace.concat([step_trace, samples])
    obstacle_ids = [r.id for r in workspace.regions if r.labels & obstacles]
    per: list[list[Verdict]] = []
    transitions = []
    for rec in records:
        tr = both.select(both.transition == rec.index)
        vs = _transition_verdicts(tr, rec, geo, obstacle_ids, ctrl)
        if failure is not None and failure.transition == rec.index:
            vs = _with_failure(vs, failure)
        per.append(vs)
        transitions.append({
            "index": rec.index, "from": rec.source, "to": rec.target, "t0": rec.t0,
            "t1": rec.t1, "completed": rec.completed, "rho_s0": rec.funnel.rho_s0,
            "rho_v0": rec.funnel.rho_v0, "solver": rec.stats(),
            "verdicts": [v.as_dict() for v in vs],
        })
    run_verdicts = _combine(per, records)
    x0 = np.asarray(initial_state)
    r0 = geo.region_ids(x0[None, :3])[0]
    m0 = geo.definition1(x0[:3], visits[0].region)
    run_verdicts.insert(0, Verdict("initial", m0 > 0.0 and r0 == visits[0].region, m0, "m", 0.0,
                                   f"Definition 1 for pi_{visits[0].region} at t = 0"))
    complete = failure is None and len(records) == len(visits) - 1 and all(
        r.completed for r in records)
    run_verdicts.append(Verdict("completed", complete, None, "", None,
                                "" if failure is None else f"{failure.cause}: {failure.message}",
                                None if complete else (failure.time if failure is not None
                                                       else records[-1].t1 if records else 0.0),
                                undetermined=failure is not None
                                and failure.cause == "numerical"))
    reached: list[int | None] = []
    for k in range(len(visits)):
        p = x0[:3] if k == 0 else (records[k - 1].x_end[:3] if k - 1 < len(records) else None)
        if p is None or not np.all(np.isfinite(p)):
            reached.append(None)
            continue
        rid = int(geo.region_ids(p[None, :])[0])
        reached.append(rid if rid and geo.definition1(p, rid) > 0.0 else None)
    mitl = mitl_verdict(formula, run, visits, reached, workspace, cycles, complete)
    mitl_ok = mitl["verdict"] in ("satisfied", "not checked")
    names = [a.name or f"agent {i + 1}" for i, a in enumerate(system.agents)]
    check = net_wrench_check(ctrl, system, samples)
    wall = time.perf_counter() - wall_start
    simulated = float(records[-1].t_end - records[0].t0) if records else 0.0
    ok = all(v.holds for v in run_verdicts) and mitl_ok
    summary = {
        "ok": ok,
        "verdicts": [v.as_dict() for v in run_verdicts],
        "mitl": mitl,
        "peak_inputs": [{**p, "until": None if failure is None else failure.time}
                        for p in peaks(both, names)],
        "peaks_until": None if failure is None else failure.time,
        "force_ratios": force_ratios(samples, ctrl.shares, 1e-6),
        "net_wrench_residual": check,
        "max_abs_ez": float(np.abs(both.e_s[:, 2]).max()) if len(both) else None,
        "solver": {k: sum(int(r.stats()[k]) for r in records)  # type: ignore[call-overload]
                   for k in ("steps", "nfev", "njev", "nlu", "outside_evaluations")},
        "simulated_time": simulated,
        "wall_time": wall,
        "real_time_factor": simulated / wall if wall > 0 else None,
        "failure": None if failure is None else failure.as_dict(),
    }
    settings = {
        "version": project_version(),
        "gains": ctrl.gains.as_dict(), "options": ctrl.options.as_dict(),
        "solver": solver.as_dict(), "cycles": cycles, "sample_rate": sample_rate,
        "profile": profile, "eta_d": list(records[0].funnel.segment.eta) if records else None,
        "obstacles": sorted(obstacles),
        "formula": None if formula is None else to_ascii(formula),
        "plan": [[v.region, str(v.time)] for v in visits],
        "workspace": {"cells": list(workspace.cells), "l_hat": geo.l_hat, "l0": geo.l0,
                      "planar": workspace.planar, "side": geo.side},
        "load_shares": list(ctrl.shares), "initial_state": x0,
        "system": {"payload_mass": system.payload.mass, "agents": len(system.agents),
                   "gravity": system.gravity},
        "rho_s0": ctrl.rho_s0,
    }
    return ExecutionResult(ok, summary, transitions, failure, samples, step_trace, settings,
                           workspace, visits, ctrl.n)
