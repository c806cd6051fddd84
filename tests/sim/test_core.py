"""The compiled core (:mod:`sim.run.core`) against the pure-Python reference path, on 24 runs.

Both integrate the same closed loop with the same Radau IIA decisions; their arithmetic differs
in rounding only (compiled LU and Gauss-Jordan against LAPACK, loops against BLAS), and near a
funnel boundary the step-size control amplifies that into a few steps more or fewer. So:

* verdicts (each one, run-level and per transition), ``ok``, the MITL verdict and the first
  failure's cause, transition and DOF are equal;
* the first failure's time agrees to the solver's tolerance (genuine failures; a numerical
  failure is a matter of rounding by definition, only its cause is compared);
* margins in metres agree to 1e-6 m (measured: 1.4e-7 m), funnel margins
  (``1 - max |xi|``, dimensionless) to 5e-5 and peak force norms to 5e-4 relative on
  completed runs: both are maxima over the
  solver's own step grid, which differs by those few steps between the two paths (measured:
  at most 1.3e-5 and 1.3e-4, both on the 4-agent run);
* solver counts agree to 10 % (measured: 3 %).

The simulated spans are short where length proves nothing: one 5 s transition for N = 1..16
agents (odd N with the paper's gains, even N with feedforward), the paper's whole run once
with each setting.
"""

from __future__ import annotations

from collections.abc import Iterator
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from planner.search.run import TimedRun, Visit
from sim.control.funnel import Gains
from sim.control.options import ControllerOptions, WrenchLimit
from sim.integrator.solver import SolverSettings
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.model.params import paper_rod_system
from sim.run.checked import compare, execute_checked
from sim.run.execute import ExecutionResult, execute
from sim.verdicts.outcome import outcome

WS = paper_workspace()
FF = ControllerOptions(feedforward=True)
pytestmark = pytest.mark.slow


def run_of(regions: list[int], cycle: list[int], dt: str = "5") -> TimedRun:
    step = Fraction(dt)

    def visit(r: int, k: int) -> Visit:
        return Visit(r, k * step, WS.region(r).labels, WS.region(r).center)

    n = len(regions)
    return TimedRun(tuple(visit(r, k) for k, r in enumerate(regions)),
                    tuple(visit(r, n + k) for k, r in enumerate(cycle)), len(cycle) * step)


def one_transition() -> TimedRun:
    return TimedRun((Visit(1, Fraction(0), frozenset(), WS.region(1).center),),
                    (Visit(8, Fraction(5), frozenset(), WS.region(8).center),), Fraction(5))


def configurations() -> Iterator[tuple[str, dict[str, Any]]]:
    yield "paper gains", {"run": paper_run("fastest", WS), "formula": PAPER_FORMULA}
    yield "feedforward, the paper's plan", {"run": paper_run("paper", WS),
                                            "formula": PAPER_FORMULA, "options": FF}
    for n in range(1, 17):
        kw: dict[str, Any] = {"run": one_transition(), "system": paper_rod_system(agents=n),
                              "sample_rate": 20.0}
        if n % 2 == 0:
            kw["options"] = FF
        yield f"N={n}", kw
    limits = (WrenchLimit(200.0, 50.0),) * 3
    yield "too short (eps_s), wrench limits", {
        "run": run_of([1, 8], [9, 8], dt="1/2"), "formula": PAPER_FORMULA,
        "options": ControllerOptions(wrench_limits=limits)}
    yield "funnel lost (g_s = 0.01)", {"run": run_of([1, 8], [9, 8]), "gains": Gains(g_s=0.01)}
    yield "loose solver (not reproduced)", {"run": run_of([1, 8], [9, 8]),
                                            "solver": {"rtol": 1e-3, "atol": 1e-5}}
    x0 = paper_initial_state()
    x0[4] = 1.3
    yield "past the Euler guard", {"run": run_of([1], [8, 1]), "initial_state": x0,
                                   "eta_d": (0.0, 1.5, 0.0)}
    c5 = WS.region(5).center
    at5 = np.array([float(c5[0]), float(c5[1]), 0.44, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=float)
    yield "through an obstacle (MITL violated)", {"run": run_of([5, 6], [7, 6]),
                                                  "formula": PAPER_FORMULA, "options": FF,
                                                  "initial_state": at5}
    yield "cubic profile, two cycles", {"run": run_of([1, 8], [9, 8]), "options": FF,
                                        "profile": "cubic", "cycles": 2}


CONFIGS = list(configurations())
UNREPRODUCED = {"loose solver (not reproduced)"}
"""Runs whose located funnel exit a refined run does not reproduce: where each core puts it
is a matter of rounding (1.84 s and 2.06 s); the convergence check rejects both."""


def simulate(kw: dict[str, Any], core: str) -> ExecutionResult:
    kw = dict(kw)
    solver = SolverSettings(core=core, **kw.pop("solver", {}))
    kw.setdefault("initial_state", paper_initial_state())
    return execute(kw.pop("run"), WS, solver=solver, **kw)


def test_there_are_at_least_twenty_configurations() -> None:
    assert len(CONFIGS) >= 20


def verdicts(res: ExecutionResult) -> list[dict[str, Any]]:
    out = list(res.summary["verdicts"])
    for tr in res.transitions:
        out.extend(tr["verdicts"])
    return out


@pytest.mark.parametrize(("name", "kw"), CONFIGS, ids=[c[0] for c in CONFIGS])
def test_compiled_matches_the_reference(name: str, kw: dict[str, Any]) -> None:
    fast, ref = simulate(kw, "compiled"), simulate(kw, "reference")
    assert fast.settings["solver"]["core"] == "compiled"
    assert ref.settings["solver"]["core"] == "reference"
    assert fast.ok == ref.ok
    assert fast.summary["mitl"]["verdict"] == ref.summary["mitl"]["verdict"]
    va, vb = verdicts(fast), verdicts(ref)
    assert [(v["name"], v["holds"]) for v in va] == [(v["name"], v["holds"]) for v in vb]
    fa, fb = fast.failure, ref.failure
    assert (fa is None) == (fb is None)
    if fa is not None and fb is not None:
        assert (fa.cause, fa.transition, fa.dof) == (fb.cause, fb.transition, fb.dof)
        if fa.cause != "numerical" and name not in UNREPRODUCED:
            assert fa.time == pytest.approx(fb.time, rel=1e-6, abs=1e-6)
        assert [v["first_failure"] is None for v in va] == [
            v["first_failure"] is None for v in vb]
        return
    for a, b in zip(va, vb, strict=True):
        if a["margin"] is None or b["margin"] is None:
            assert a["margin"] == b["margin"]
        elif a["unit"] == "m":
            assert a["margin"] == pytest.approx(b["margin"], abs=1e-6), a["name"]
        else:
            assert a["margin"] == pytest.approx(b["margin"], abs=5e-5), a["name"]
    for pa, pb in zip(fast.summary["peak_inputs"], ref.summary["peak_inputs"], strict=True):
        assert pa["force_norm"] == pytest.approx(pb["force_norm"], rel=5e-4)
        assert pa["torque_norm"] == pytest.approx(pb["torque_norm"], rel=5e-4)
    sa, sb = fast.summary["solver"], ref.summary["solver"]
    for key in ("steps", "nfev", "njev"):
        assert sa[key] == pytest.approx(sb[key], rel=0.1), key
    # the samples at 100 Hz (or 20 Hz) agree to the solver's tolerance
    assert np.array_equal(fast.samples.t, ref.samples.t)
    assert np.allclose(fast.samples.x, ref.samples.x, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(("name", "kw"), CONFIGS, ids=[c[0] for c in CONFIGS])
def test_the_cores_agree_within_the_checks_bounds(name: str, kw: dict[str, Any]) -> None:
    """The compiled core and the reference, compared like two resolutions by the convergence
    check (:func:`sim.run.checked.compare`: same outcome and statuses, first failures within
    1 % of the run, margins within 1e-3 + 2 %, a completed run's peaks within 2 %), agree;
    where the check itself rejects the run, both cores are undetermined alike."""
    if name in UNREPRODUCED:
        outs = []
        for core in ("compiled", "reference"):
            kw2 = dict(kw)
            solver = SolverSettings(core=core, **kw2.pop("solver", {}))
            res = execute_checked(kw2.pop("run"), WS, solver=solver,
                                  initial_state=paper_initial_state(), **kw2)
            outs.append(outcome(res))
        assert [(o["verdict"], o["numerics"]) for o in outs] == [
            ("undetermined", "not converged")] * 2
        return
    fast, ref = simulate(kw, "compiled"), simulate(kw, "reference")
    check = compare(fast, ref, "compiled", "reference")
    assert check["converged"], check["moved"]
    assert outcome(fast)["verdict"] == outcome(ref)["verdict"]
