"""The convergence check of an execution's verdicts (``settings.numerics``).

A numerical result is a claim only once converged. :func:`checked` runs an execution at the
requested resolution and, with ``numerics="checked"``, once more at a refined one (the
*refine hook*: :func:`refine_solver` divides the lumped plant's ``rtol`` and ``atol`` by 10,
:func:`refine_timestep` halves a fixed-step engine's ``timestep`` with everything else, the
physics included, unchanged), then :func:`compare` puts each verdict's status, margin and first
failure and each agent's peak inputs side by side, with the change, in
``summary["numerics"]``. The result returned is the run at the requested resolution (its
traces, plots and figures); the refined run only judges it.

The run is *converged* when, between the two resolutions (:class:`Bounds`):

* the outcome is the same (verdict and failed verdict) and so is every verdict's status;
* every first failure moves by at most 1 % of the run's duration;
* every margin of a verdict that holds at both moves by at most ``1e-3 + 2 %`` of the larger
  of the two (a failed verdict's margin is its value at the first step past its bound, which
  depends on where the steps fall: its first failure is judged instead): ``1e-3`` is the
  margin below which a funnel verdict is warned about (:data:`~sim.verdicts.outcome.
  MARGIN_WARNING`), a thousandth of the funnel's width in its normalised unit and 1 mm on a
  margin in metres (a five-hundredth of the paper's ``l0 = 0.5`` m), less than any change
  that alters what a margin says; the 2 % is the peaks' bound;
* every agent's peak ``||f_i||`` and ``||tau_i||`` moves by at most 2 % of the larger one, when
  both runs completed (a failed run's peaks run up to its failure, where the inputs grow
  without bound: they are reported, not judged).

Anything else is *not converged*: :func:`sim.verdicts.outcome.outcome` then says
``undetermined`` and lists what moved. ``numerics="fast"`` runs once and is labelled
``unchecked``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal, TypeVar

from sim.errors import ParameterError, SimulationError
from sim.integrator.solver import SolverSettings
from sim.verdicts.outcome import TIGHTEN, judge
from sim.verdicts.verify import ExecutionResult

__all__ = ["BOUNDS", "NUMERICS", "Bounds", "NumericsMode", "checked", "compare",
           "execute_checked", "numerics_mode", "refine_solver", "refine_timestep",
           "solver_label", "timestep_label"]

NumericsMode = Literal["checked", "fast"]
NUMERICS: tuple[NumericsMode, ...] = ("checked", "fast")

R = TypeVar("R")
Progress = Callable[[float], None]


@dataclass(frozen=True)
class Bounds:
    """How far the refined run may move a finding (see the module docstring)."""

    first_failure: float = 0.01
    """Share of the run's duration."""
    margin_abs: float = 1e-3
    """In the margin's unit (``1`` or m)."""
    margin_rel: float = 0.02
    """Of the larger of the two margins."""
    peak: float = 0.02
    """Of the larger of the two peaks."""

    def as_dict(self) -> dict[str, float]:
        """Plain-JSON view."""
        return {"first_failure_share_of_duration": self.first_failure,
                "margin_abs": self.margin_abs, "margin_rel": self.margin_rel,
                "peak_rel": self.peak}


BOUNDS = Bounds()


def numerics_mode(value: str) -> NumericsMode:
    """``value`` as a :data:`NumericsMode` (``"checked"`` or ``"fast"``)."""
    for mode in NUMERICS:
        if value == mode:
            return mode
    raise ParameterError("numerics", f"must be one of {NUMERICS}, got {value!r}")


def refine_solver(solver: SolverSettings) -> SolverSettings:
    """The lumped plant's refined resolution: ``rtol`` and ``atol`` divided by 10."""
    return replace(solver, rtol=solver.rtol / 10.0, atol=solver.atol / 10.0)


def solver_label(solver: SolverSettings) -> str:
    """``"rtol 1e-06, atol 1e-09"``."""
    return f"rtol {solver.rtol:g}, atol {solver.atol:g}"


def refine_timestep(engine: R) -> R:
    """A fixed-step engine's refined resolution: the same settings (a dataclass with a
    ``timestep``) with ``timestep`` halved; its physics must not depend on the step."""
    return replace(engine, timestep=engine.timestep / 2.0)  # type: ignore[attr-defined,type-var]


def timestep_label(engine: Any) -> str:
    """``"dt 0.0005 s"``."""
    return f"dt {engine.timestep:g} s"


def checked(run: Callable[[R, Progress | None], ExecutionResult], resolution: R, *,
            refine: Callable[[R], R], label: Callable[[R], str], numerics: NumericsMode,
            progress: Progress | None = None, bounds: Bounds = BOUNDS,
            refined_share: float = 0.6) -> ExecutionResult:
    """``run(resolution, progress)``, checked at ``refine(resolution)`` unless ``numerics``
    is ``"fast"``; ``summary["numerics"]`` says how (see :func:`compare`). ``progress`` gets
    the first run's fraction scaled to ``1 - refined_share``, then the refined run's."""
    if numerics not in NUMERICS:
        raise ParameterError("numerics", f"must be one of {NUMERICS}, got {numerics!r}")
    first = 1.0 if numerics == "fast" else 1.0 - refined_share

    def scaled(lo: float, width: float) -> Progress | None:
        if progress is None:
            return None
        return lambda f: progress(lo + width * f)

    result = run(resolution, scaled(0.0, first))
    if numerics == "fast":
        result.summary["numerics"] = {
            "mode": "fast", "status": "unchecked", "converged": None, "moved": [],
            "run": {"label": label(resolution)}, "refined": None, "verdicts": [],
            "peaks": [], "bounds": bounds.as_dict()}
        return result
    fine_res = refine(resolution)
    tic = time.perf_counter()
    try:
        fine = run(fine_res, scaled(first, 1.0 - first))
    except SimulationError as exc:  # e.g. the refined run needs more steps than allowed
        result.summary["numerics"] = {
            "mode": "checked", "status": "unchecked", "converged": None,
            "moved": [f"the refined run ({label(fine_res)}) could not run: {exc}"],
            "run": {"label": label(resolution)}, "refined": None, "verdicts": [],
            "peaks": [], "bounds": bounds.as_dict()}
        return result
    wall = time.perf_counter() - tic
    check = compare(result, fine, label(resolution), label(fine_res), bounds,
                    refined_wall=wall)
    result.summary["numerics"] = check
    fail = result.failure
    if not check["converged"] and fail is not None and fail.cause == "genuine":
        # a located crossing the refined run does not reproduce is not genuine
        fail = replace(fail, cause="numerical", message=f"{fail.message}; not reproduced at "
                       f"{label(fine_res)}", advice=TIGHTEN)
        result.failure = fail
        result.summary["failure"] = fail.as_dict()
    return result


def _duration(result: ExecutionResult) -> float:
    v = result.visits
    return float(v[-1].time - v[0].time) if len(v) > 1 else 0.0


def _change(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else b - a


def _verdicts(result: ExecutionResult) -> dict[str, dict[str, Any]]:
    out = {v["name"]: v for v in result.summary["verdicts"]}
    for v in (result.summary.get("joint_space") or {}).get("verdicts") or []:
        out[f"joint_space.{v['name']}"] = v
    return out


def _status(v: dict[str, Any] | None) -> str | None:
    if v is None:
        return None
    return str(v.get("status") or ("holds" if v["holds"] else "fails"))


def compare(run: ExecutionResult, fine: ExecutionResult, run_label: str, fine_label: str,
            bounds: Bounds = BOUNDS, *, refined_wall: float | None = None) -> dict[str, Any]:
    """The two resolutions side by side: ``status`` (``"converged"`` / ``"not converged"``),
    ``moved`` (what moved beyond :class:`Bounds`, in words), the outcomes, and per verdict
    and per agent's peak the figures at both resolutions with the change."""
    duration = _duration(run)
    moved: list[str] = []
    o_run, o_fine = judge(run), judge(fine)
    if (o_run["verdict"], o_run["failed_verdict"]) != (o_fine["verdict"],
                                                       o_fine["failed_verdict"]):
        def say(o: dict[str, Any]) -> str:
            return str(o["verdict"]) + (f" ({o['failed_verdict']})" if o["failed_verdict"]
                                        else "")
        moved.append(f"the outcome changed from {say(o_run)} to {say(o_fine)}")
    va, vb = _verdicts(run), _verdicts(fine)
    rows = []
    for name in list(va) + [n for n in vb if n not in va]:
        a, b = va.get(name), vb.get(name)
        sa, sb = _status(a), _status(b)
        ma = None if a is None else a.get("margin")
        mb = None if b is None else b.get("margin")
        fa = None if a is None else a.get("first_failure")
        fb = None if b is None else b.get("first_failure")
        ok = True
        if sa != sb:
            ok = False
            moved.append(f"{name} {sa} -> {sb}")
        if sa == sb == "holds" and (ma is None) != (mb is None):
            ok = False
        elif sa == sb == "holds" and ma is not None and mb is not None:
            allowed = bounds.margin_abs + bounds.margin_rel * max(abs(ma), abs(mb))
            if abs(mb - ma) > allowed:
                ok = False
                unit = "" if a is None else f" {a['unit']}".rstrip()
                moved.append(f"{name} margin {ma:.4g} -> {mb:.4g}{unit} (over {allowed:.3g})")
        if fa is not None and fb is not None:
            allowed = bounds.first_failure * duration
            if abs(fb - fa) > allowed:
                ok = False
                moved.append(f"{name} first failure {fa:.6g} s -> {fb:.6g} s (over 1 % of the "
                             f"{duration:g} s run, {allowed:.3g} s)")
        elif (fa is None) != (fb is None) and sa == sb:
            ok = False
            moved.append(f"{name} first failure {fa} -> {fb}")
        rows.append({"name": name, "status": [sa, sb], "margin": [ma, mb, _change(ma, mb)],
                     "first_failure": [fa, fb, _change(fa, fb)], "converged": ok})
    both_complete = run.failure is None and fine.failure is None
    peaks = []
    pa_list, pb_list = run.summary["peak_inputs"], fine.summary["peak_inputs"]
    for pa, pb in zip(pa_list, pb_list, strict=False):
        entry: dict[str, Any] = {"agent": pa["agent"], "name": pa["name"],
                                 "judged": both_complete,
                                 "until": [pa.get("until"), pb.get("until")]}
        ok = True
        for key in ("force_norm", "torque_norm"):
            x, y = float(pa[key]), float(pb[key])
            top = max(abs(x), abs(y))
            rel = abs(y - x) / top if top > 0 else 0.0
            entry[key] = [x, y, y - x, rel]
            if both_complete and rel > bounds.peak:
                ok = False
                moved.append(f"{pa['name']} peak {key.split('_')[0]} {x:.5g} -> {y:.5g} "
                             f"({100 * rel:.2g} %, over {100 * bounds.peak:g} %)")
        entry["converged"] = ok
        peaks.append(entry)
    converged = not moved
    return {
        "mode": "checked", "status": "converged" if converged else "not converged",
        "converged": converged, "moved": moved,
        "run": {"label": run_label, "outcome": o_run["verdict"],
                "failed_verdict": o_run["failed_verdict"], "time": o_run["time"],
                "steps": _steps(run), "wall_time": run.summary.get("wall_time")},
        "refined": {"label": fine_label, "outcome": o_fine["verdict"],
                    "failed_verdict": o_fine["failed_verdict"], "time": o_fine["time"],
                    "steps": _steps(fine), "wall_time": refined_wall,
                    "failure": None if fine.failure is None else {
                        "cause": fine.failure.cause, "time": fine.failure.time,
                        "message": fine.failure.message}},
        "verdicts": rows, "peaks": peaks, "bounds": bounds.as_dict(),
        "duration": duration,
    }


def _steps(result: ExecutionResult) -> int | None:
    solver = result.summary.get("solver")
    steps = solver.get("steps") if isinstance(solver, dict) else None
    return int(steps) if isinstance(steps, int | float) and math.isfinite(steps) else None


def execute_checked(run: Any, workspace: Any, *, numerics: NumericsMode = "checked",
                    solver: SolverSettings | None = None, progress: Progress | None = None,
                    **kwargs: Any) -> ExecutionResult:
    """:func:`sim.run.execute.execute` on the lumped plant under :func:`checked` (the refined
    run: ``rtol`` and ``atol`` divided by 10); ``kwargs`` go to ``execute``."""
    from sim.run.execute import execute

    def one(s: SolverSettings, p: Progress | None) -> ExecutionResult:
        return execute(run, workspace, solver=s, progress=p, **kwargs)

    return checked(one, solver or SolverSettings(), refine=refine_solver, label=solver_label,
                   numerics=numerics, progress=progress)
