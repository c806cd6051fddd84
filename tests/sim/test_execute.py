"""Execution of timed runs end to end: the paper's example with the paper's gains, the refused
3-D reading, and runs that must fail (reported with cause and time, never NaN).

The simulated horizon is the prefix plus one cycle of each plan (50 s and 60 s).
"""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction

import numpy as np
import pytest

from planner.search.run import TimedRun, Visit
from planner.search.workspace import Workspace
from sim.control.funnel import FunnelStartError, Gains
from sim.control.options import ControllerOptions, WrenchLimit
from sim.integrator.solver import SolverSettings
from sim.model.kinematics import net_wrench
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.model.params import paper_rod_system
from sim.run.checked import execute_checked
from sim.run.execute import ExecutionResult, execute, transitions_of
from sim.verdicts.outcome import outcome

WS = paper_workspace()


def short_run(ws: Workspace, regions: list[int], cycle: list[int], dt: str = "5") -> TimedRun:
    step = Fraction(dt)

    def visit(r: int, k: int) -> Visit:
        return Visit(r, k * step, ws.region(r).labels, ws.region(r).center)

    n = len(regions)
    return TimedRun(tuple(visit(r, k) for k, r in enumerate(regions)),
                    tuple(visit(r, n + k) for k, r in enumerate(cycle)), len(cycle) * step)


def assert_plain(value: object) -> None:
    """Only str/int/float/bool/list/dict/None, and no non-finite float."""
    if isinstance(value, dict):
        for k, v in value.items():
            assert isinstance(k, str)
            assert_plain(v)
    elif isinstance(value, list):
        for v in value:
            assert_plain(v)
    elif isinstance(value, float):
        assert math.isfinite(value)
    else:
        assert value is None or isinstance(value, str | int | bool)


def check_paper_result(res: ExecutionResult, horizon: float) -> None:
    summary = res.summary
    failing = [v for v in summary["verdicts"] if not v["holds"]]
    assert not failing, failing
    assert res.ok and res.failure is None
    assert summary["mitl"]["verdict"] == "satisfied"
    assert summary["simulated_time"] == pytest.approx(horizon)
    for v in summary["verdicts"]:
        assert v["margin"] is None or v["margin"] > 0.0
    # samples at 100 Hz over the whole horizon, the last at the horizon
    s = res.samples
    assert s.t[0] == 0.0 and s.t[-1] == pytest.approx(horizon)
    assert np.allclose(np.diff(s.t), 0.01, atol=1e-9)
    # forces of agents 2 and 3 are 0.7 and 0.3 times agent 1's wherever |u_1| is not tiny
    f1 = s.u[:, 0, :3]
    n1 = np.linalg.norm(f1, axis=1)
    big = n1 > 1e-6 * n1.max()
    assert big.mean() > 0.99
    for i, ratio in ((1, 0.7), (2, 0.3)):
        dev = np.linalg.norm(s.u[big, i, :3] - ratio * f1[big], axis=1) / n1[big]
        assert dev.max() < 1e-12
    # torques are not proportional (lever arms), but sum J_Oi^T u_i = -g_v a
    system = paper_rod_system()
    for k in np.linspace(0, len(s) - 1, 60).astype(int):
        xi_v, rho_v = s.xi_v[k], s.rho_v[k]
        a = 2.0 * np.arctanh(xi_v) * 2.0 / ((1.0 - xi_v**2) * rho_v)
        got = net_wrench(s.x[k, :6], system.grasps, s.u[k].reshape(-1))
        assert np.allclose(got, -2.5 * a, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(a).max()))
    assert summary["net_wrench_residual"] < 1e-12
    # peaks come from the solver steps as well: never below the sampled peaks
    for p, i in zip(summary["peak_inputs"], range(3), strict=True):
        assert p["force_norm"] >= np.linalg.norm(s.u[:, i, :3], axis=1).max()
    ratios = summary["force_ratios"]
    assert [r["expected"] for r in ratios] == pytest.approx([0.7, 0.3])
    # the JSON is plain and NaN-free
    data = json.loads(res.to_json())
    assert_plain(data)
    assert data["settings"]["version"]
    assert data["settings"]["gains"]["g_v"] == 2.5


@pytest.fixture(scope="module")
def fastest() -> tuple[ExecutionResult, list[float]]:
    seen: list[float] = []
    res = execute(paper_run("fastest", WS), WS, initial_state=paper_initial_state(),
                  formula=PAPER_FORMULA, progress=seen.append)
    return res, seen


def test_paper_fastest_plan_with_the_paper_gains(
        fastest: tuple[ExecutionResult, list[float]]) -> None:
    res, seen = fastest
    check_paper_result(res, 50.0)
    assert [t["to"] for t in res.transitions] == [8, 9, 16, 15, 14, 11, 12, 5, 12, 5]
    # progress: fractions of the simulated time, increasing, ending at 1
    assert seen and seen[-1] == 1.0
    assert all(b >= a for a, b in itertools.pairwise(seen))
    assert all(0.0 <= f <= 1.0 for f in seen)
    # the word of the execution: reached regions, then the plan's cycle
    mitl = res.summary["mitl"]
    assert mitl["reached"] == [1, 8, 9, 16, 15, 14, 11, 12, 5, 12, 5]
    assert mitl["loop_start"] == 11


@pytest.mark.slow
def test_paper_own_run_closed_by_the_cycle() -> None:
    res = execute(paper_run("paper", WS), WS, initial_state=paper_initial_state(),
                  formula=PAPER_FORMULA)
    check_paper_result(res, 60.0)
    assert [t["to"] for t in res.transitions][-3:] == [5, 12, 5]


def test_the_printed_3d_start_is_refused() -> None:
    ws3 = paper_workspace(planar=False)
    with pytest.raises(FunnelStartError) as info:
        execute(paper_run("fastest", ws3), ws3, initial_state=paper_initial_state())
    text = str(info.value)
    assert "xi_s(0) = (-0.8, 0, -3.12)" in text
    assert "planar" in text
    assert info.value.xi_s[:3] == pytest.approx((-0.8, 0.0, -3.12))


def test_a_3d_start_at_the_centre_height_runs() -> None:
    ws3 = paper_workspace(planar=False)
    run = short_run(ws3, [1], [8, 1])
    res = execute(run, ws3, initial_state=paper_initial_state(z=2.0),
                  formula="G !obs")
    assert res.ok, res.summary["verdicts"]
    assert res.summary["mitl"]["verdict"] == "satisfied"
    assert res.samples.x_d[:, 2] == pytest.approx(2.0)


def test_planar_height_is_held_at_the_initial_z() -> None:
    run = short_run(WS, [1], [8, 1])
    res = execute(run, WS, initial_state=paper_initial_state(z=0.7),
                  options=ControllerOptions(feedforward=True))
    assert res.ok
    assert np.allclose(res.samples.x_d[:, 2], 0.7)
    assert transitions_of(run, 2)[-1].time == 20


def test_a_transition_too_short_is_reported() -> None:
    """Following p_d needs |xi_s| closer to 1 than a double resolves: the solver stalls. A
    stall is numerical whatever the margin (issue 27; it was "genuine" before): the verdicts
    that failed on the accepted steps before it decide. The object lags out of its tube and
    the stated input bounds are exceeded (where, when, by how much): violated, never
    satisfied."""
    run = short_run(WS, [1, 8], [9, 8], dt="1/2")
    limits = (WrenchLimit(200.0, 50.0),) * 3
    res = execute(run, WS, initial_state=paper_initial_state(),
                  options=ControllerOptions(wrench_limits=limits), formula=PAPER_FORMULA)
    assert not res.ok
    fail = res.failure
    assert fail is not None
    assert fail.cause == "numerical" and fail.transition == 0
    assert 0.0 < fail.time < 0.5
    assert "eps_s" in fail.message and fail.dof is not None and "g_s" in fail.advice
    assert fail.solver["method"] == "Radau" and fail.solver["steps"] > 0
    verdicts = {v["name"]: v for v in res.summary["verdicts"]}
    assert verdicts["completed"]["status"] == "undetermined"
    lim = verdicts["input_limits"]
    assert lim["status"] == "fails" and lim["margin"] <= 0.0 and lim["at"] == lim["first_failure"]
    assert "first exceeded its bound 200 N" in lim["detail"] and "times the bound" in lim["detail"]
    assert res.summary["mitl"]["verdict"] == "undetermined"
    found = outcome(res)
    assert found["verdict"] == "violated" and found["failed_verdict"] in ("tube", "input_limits")
    assert found["time"] is not None and found["time"] <= fail.time
    data = json.loads(res.to_json())
    assert_plain(data)
    assert data["failure"]["cause"] == "numerical"


def test_gains_that_lose_the_funnel_are_undetermined_not_violated() -> None:
    """g_s = 0.01 asks for |eps_s| ~ 150: the funnel is beyond double precision, the solver
    stalls (issue 27: that stall was counted a genuine exit). Without bounds the outcome is
    undetermined, naming the fix; the peaks say they run up to the stall."""
    run = short_run(WS, [1, 8], [9, 8])
    res = execute(run, WS, initial_state=paper_initial_state(), gains=Gains(g_s=0.01))
    assert res.failure is not None and res.failure.cause == "numerical"
    assert res.failure.time < 5.0
    found = outcome(res)
    assert found["verdict"] == "undetermined" and found["failed_verdict"] is None
    assert "g_s" in found["advice"]
    assert res.summary["peaks_until"] == res.failure.time
    assert all(p["until"] == res.failure.time for p in res.summary["peak_inputs"])
    assert_plain(json.loads(res.to_json()))


def test_a_loose_solver_is_never_a_checked_violation() -> None:
    """At rtol 1e-3 the funnel exit a single run locates is not reproduced at rtol 1e-4:
    the check says "not converged", the outcome is undetermined and the failure numerical,
    on both cores."""
    run = short_run(WS, [1, 8], [9, 8])
    for core in ("compiled", "reference"):
        fast = execute(run, WS, initial_state=paper_initial_state(),
                       solver=SolverSettings(rtol=1e-3, atol=1e-5, core=core))
        assert fast.failure is not None and fast.failure.solver["rtol"] == 1e-3
        res = execute_checked(run, WS, initial_state=paper_initial_state(),
                              solver=SolverSettings(rtol=1e-3, atol=1e-5, core=core))
        found = outcome(res)
        assert found["verdict"] == "undetermined" and found["numerics"] == "not converged"
        assert "first failure" in found["cause"]
        assert res.failure is not None and res.failure.cause == "numerical"
        assert "not reproduced at rtol 0.0001" in res.failure.message
        assert_plain(json.loads(res.to_json()))


def test_settings_are_validated() -> None:
    with pytest.raises(ValueError):
        SolverSettings(method="RK45")
    with pytest.raises(ValueError):
        execute(paper_run("fastest", WS), WS, cycles=0)
    with pytest.raises(ValueError):
        execute(paper_run("fastest", WS), WS, sample_rate=0.0)


def test_a_pose_past_the_euler_guard_is_a_genuine_failure() -> None:
    run = short_run(WS, [1], [8, 1])
    x0 = paper_initial_state()
    x0[4] = 1.3  # pitch 74.5 deg, driven towards eta_d = 86 deg, past the 80 deg guard
    res = execute(run, WS, initial_state=x0, eta_d=(0.0, 1.5, 0.0))
    assert res.failure is not None and res.failure.cause == "genuine"
    assert "kinematic singularity" in res.failure.message
    assert 0.0 < res.failure.time < 5.0
    assert_plain(json.loads(res.to_json()))


def test_the_fused_loop_reproduces_the_reference_plant() -> None:
    """The same transition integrated on CoupledPlant.rhs(t, x, u_i) with its analytic
    Jacobian ("plant") and on the fused net-wrench dynamics (the default) agree."""
    run = TimedRun((Visit(1, Fraction(0), frozenset(), WS.region(1).center),),
                   (Visit(8, Fraction(5), frozenset(), WS.region(8).center),), Fraction(5))
    opts = ControllerOptions(feedforward=True)
    fused = execute(run, WS, initial_state=paper_initial_state(), options=opts)
    ref = execute(run, WS, initial_state=paper_initial_state(), options=opts,
                  solver=SolverSettings(jacobian="plant"))
    assert fused.ok and ref.ok
    assert np.allclose(fused.samples.x, ref.samples.x, atol=1e-6)
    # u = u(x) has gains ~1e4 N per m here: state differences at the tolerance level
    assert np.allclose(fused.samples.u, ref.samples.u, atol=2e-2)
    steps = fused.summary["solver"]["steps"], ref.summary["solver"]["steps"]
    assert steps[0] == pytest.approx(steps[1], rel=0.05)
