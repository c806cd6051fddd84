"""Failure classes that mean what they say, the convergence check, limits as verdicts (issue 27).

* *genuine*: located (a crossing within an accepted step, or a pitch at the guard) and, under
  the check, reproduced by the refined run;
* *numerical*: a stall, whatever the margin (also inside ``boundary_band``): the outcome is
  *undetermined*, never violated, never satisfied, on both cores;
* ``numerics="checked"`` repeats the run with ``rtol`` and ``atol`` / 10 and says
  ``converged`` or ``not converged`` with what moved; ``"fast"`` says ``unchecked``;
* ``input_limits``: a run over a stated bound is violated there, never satisfied;
* a failed verdict's figures are taken at its failure.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from planner.search.run import TimedRun, Visit
from sim.control.options import ControllerOptions, WrenchLimit
from sim.integrator.solver import SolverSettings
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.run.checked import BOUNDS, execute_checked, refine_solver, refine_timestep
from sim.run.execute import execute
from sim.verdicts.outcome import outcome
from sim.verdicts.results import Failure, Verdict
from sim.verdicts.verify import _with_failure

WS = paper_workspace()
CORES = ("compiled", "reference")


def one_transition(dt: int = 5) -> TimedRun:
    return TimedRun((Visit(1, Fraction(0), frozenset(), WS.region(1).center),),
                    (Visit(8, Fraction(dt), frozenset(), WS.region(8).center),),
                    Fraction(dt))


def two_transitions() -> TimedRun:
    """1 -> 8 -> 9 at 0, 5, 10 s (the paper's fastest plan's start), cycle 9 -> 8."""
    visits = [Visit(r, Fraction(5 * k), WS.region(r).labels, WS.region(r).center)
              for k, r in enumerate((1, 8, 9))]
    back = Visit(8, Fraction(15), WS.region(8).labels, WS.region(8).center)
    return TimedRun(tuple(visits[:2]), (visits[2], back), Fraction(10))


@pytest.mark.parametrize("core", CORES)
def test_a_stall_inside_the_boundary_band_is_numerical_and_undetermined(core: str) -> None:
    """The linear profile with the paper's gains: after the switch at 5 s the solver stalls
    with ``1 - max |xi|`` about 5e-8, inside ``boundary_band`` (1e-6). That stall counted as
    a genuine funnel exit (issue 27); it is numerical, whatever the margin, and the outcome
    undetermined, with the advice to tighten the tolerances."""
    solver = SolverSettings(core=core)
    res = execute(two_transitions(), WS, initial_state=paper_initial_state(),
                  profile="linear", solver=solver)
    fail = res.failure
    assert fail is not None and fail.cause == "numerical"
    assert 5.0 < fail.time < 10.0
    assert "below min_step" in fail.message and "boundary_band" in fail.message
    xi = np.abs(np.array(fail.xi))
    assert 0.0 < 1.0 - xi.max() < solver.boundary_band
    found = outcome(res)
    assert found["verdict"] == "undetermined" and found["failed_verdict"] is None
    assert "tighten the tolerances" in found["advice"]
    verdicts = {v["name"]: v for v in res.summary["verdicts"]}
    assert verdicts["completed"]["status"] == "undetermined"
    assert verdicts["funnel_s"]["status"] != "fails" and verdicts["funnel_v"]["status"] != "fails"
    assert res.summary["mitl"]["verdict"] in ("undetermined", "not checked")


@pytest.mark.parametrize("core", CORES)
def test_linear_with_feedforward_starts(core: str) -> None:
    """The linear profile's speed jumps at a segment's start: the funnel started with the
    speed before the jump (0) while the law saw the speed after it, so both cores stalled at
    t = 0 (issue 27). The segment's ends now take the profile's one-sided values."""
    res = execute(one_transition(), WS, initial_state=paper_initial_state(), profile="linear",
                  options=ControllerOptions(feedforward=True), solver=SolverSettings(core=core))
    assert res.failure is None or res.failure.time > 1.0, res.failure
    assert res.summary["solver"]["steps"] > 10


def test_scipy_bdf_does_not_crash_the_verdicts() -> None:
    """SciPy's BDF asks for the Jacobian outside the funnel (here at about 1.2 s); the
    transition ends without an accepted step and its verdicts crashed on an empty ``argmin``
    (issue 27). It is a numerical failure: undetermined."""
    res = execute(one_transition(), WS, initial_state=paper_initial_state(),
                  solver=SolverSettings(method="BDF", rtol=1e-4, atol=1e-7))
    assert res.failure is not None and res.failure.cause == "numerical"
    assert outcome(res)["verdict"] == "undetermined"
    last = res.transitions[-1]["verdicts"]
    assert any(v["status"] == "undetermined" for v in last)


def test_the_paper_run_is_checked_and_converged() -> None:
    res = execute_checked(paper_run("fastest", WS), WS, initial_state=paper_initial_state(),
                          formula=PAPER_FORMULA)
    found = outcome(res)
    assert found["verdict"] == "satisfied" and found["numerics"] == "converged"
    check = res.summary["numerics"]
    assert check["converged"] and check["moved"] == []
    assert check["run"]["label"] == "rtol 1e-06, atol 1e-09"
    assert check["refined"]["label"] == "rtol 1e-07, atol 1e-10"
    rows = {r["name"]: r for r in check["verdicts"]}
    ma, mb, change = rows["funnel_s"]["margin"]
    assert 0.0 < ma < 1e-6 and 0.0 < mb < 1e-6 and change == pytest.approx(mb - ma)
    assert all(r["converged"] for r in check["verdicts"])
    for p in check["peaks"]:
        assert p["judged"] and p["force_norm"][3] <= BOUNDS.peak


def test_fast_is_unchecked() -> None:
    res = execute_checked(one_transition(), WS, initial_state=paper_initial_state(),
                          numerics="fast", options=ControllerOptions(feedforward=True))
    found = outcome(res)
    assert found["verdict"] == "satisfied" and found["numerics"] == "unchecked"
    assert res.summary["numerics"]["refined"] is None


def test_the_refine_hooks() -> None:
    s = refine_solver(SolverSettings(rtol=1e-6, atol=1e-9, min_step=1e-10))
    assert (s.rtol, s.atol, s.min_step) == (pytest.approx(1e-7), pytest.approx(1e-10), 1e-10)

    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Engine:
        timestep: float
        weld_time_constant: float

    e = refine_timestep(Engine(5e-4, 0.02))
    assert (e.timestep, e.weld_time_constant) == (2.5e-4, 0.02)


def short_moves() -> tuple[TimedRun, object]:
    """The issue's task: a 6 x 6 planar grid of 4 m cells, 18 moves of 4 s (72 s)."""
    from planner.search.workspace import Workspace

    ws = Workspace(cells=(6, 6), l_hat=Fraction(3, 2), l0=Fraction(1, 2))
    by_index = {r.index: r for r in ws.regions}
    snake = [(i if j % 2 == 0 else 5 - i, j) for j in range(6) for i in range(6)]
    cells = [by_index[k] for k in snake[:17]]
    visits = [Visit(r.id, 4 * k, r.labels, r.center) for k, r in enumerate(cells)]
    last, back = by_index[snake[17]], by_index[snake[16]]
    cycle = (Visit(last.id, Fraction(68), last.labels, last.center),
             Visit(back.id, Fraction(72), back.labels, back.center))
    return TimedRun(tuple(visits), cycle, Fraction(8)), ws


def test_short_moves_over_100_newtons_violate_input_limits() -> None:
    """It peaks at thousands of newtons for agent 1: with a bound of 100 N it is violated, naming
    ``input_limits`` with where, when and by how much (it was "satisfied with warnings")."""
    run, ws = short_moves()
    x0 = paper_initial_state()
    c = ws.regions[0].center  # type: ignore[attr-defined]
    x0[:2] = float(c[0]), float(c[1])
    limits = (WrenchLimit(100.0),) * 3
    res = execute_checked(run, ws, initial_state=x0, numerics="fast",  # type: ignore[arg-type]
                          options=ControllerOptions(wrench_limits=limits))
    found = outcome(res)
    assert found["verdict"] == "violated" and found["failed_verdict"] == "input_limits"
    lim = next(v for v in res.summary["verdicts"] if v["name"] == "input_limits")
    assert lim["status"] == "fails" and lim["margin"] <= 0.0
    assert lim["at"] == lim["first_failure"] == found["time"]
    assert "agent 1 force" in lim["detail"] and "over it by" in lim["detail"]
    peak = max(float(p["force_norm"]) for p in res.summary["peak_inputs"])
    assert peak > 1e3


def test_a_failed_funnel_verdict_takes_its_figures_at_the_failure() -> None:
    """The issue's robots: funnel_v fails at 1.0215 s with |xi| = 2.57 but was listed with
    margin 0.259, "worst at 0.32 s". Its margin is its value at the failure (<= 0) and its
    time the failure's."""
    held = [Verdict("funnel_s", True, 0.5, "1", 0.1, "worst DOF x"),
            Verdict("funnel_v", True, 0.259, "1", 0.32, "worst DOF yaw")]
    xi = (0.1,) * 6 + (0.2, 0.1, 0.1, 0.1, 0.1, 2.57)
    fail = Failure(0, 1.0215, "genuine", "e_v.yaw", xi, xi, (1.0,) * 12, "funnel exit")
    out = {v.name: v for v in _with_failure(held, fail)}
    assert out["funnel_s"] == held[0]
    v = out["funnel_v"]
    assert (v.holds, v.status, v.first_failure, v.at) == (False, "fails", 1.0215, 1.0215)
    assert v.margin == pytest.approx(1.0 - 2.57)
