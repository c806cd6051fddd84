"""Verdicts: the geometry checks on hand-made traces, and on short executions that pass or
must fail (an obstacle crossed, the MITL formula violated)."""

from __future__ import annotations

import doctest
import json
from fractions import Fraction

import numpy as np
import pytest

import sim.verdicts.mitl_verdict
import sim.verdicts.results
import sim.verdicts.verify
from planner.search.run import TimedRun, Visit
from planner.search.workspace import Workspace
from sim.control.controller import PPCController
from sim.control.options import ControllerOptions, WrenchLimit
from sim.model.paper import paper_initial_state, paper_workspace
from sim.model.params import paper_rod_system
from sim.model.trajectory import Segment
from sim.run.execute import execute
from sim.verdicts.results import Trace, TransitionRecord, plain
from sim.verdicts.verify import Geometry, _transition_verdicts, sample_times

WS = paper_workspace()
GEO = Geometry.of(WS)
FF = ControllerOptions(feedforward=True)


def run_of(ws: Workspace, regions: list[int], cycle: list[int]) -> TimedRun:
    def visit(r: int, k: int) -> Visit:
        return Visit(r, Fraction(5 * k), ws.region(r).labels, ws.region(r).center)

    n = len(regions)
    return TimedRun(tuple(visit(r, k) for k, r in enumerate(regions)),
                    tuple(visit(r, n + k) for k, r in enumerate(cycle)), Fraction(5 * len(cycle)))


def test_doctests() -> None:
    assert doctest.testmod(sim.verdicts.results).failed == 0
    assert doctest.testmod(sim.verdicts.verify).failed == 0
    assert doctest.testmod(sim.verdicts.mitl_verdict).failed == 0


def test_geometry_of_the_paper_grid() -> None:
    assert GEO.dim == 2 and GEO.side == 4.0 and GEO.l_hat == 1.5
    pts = np.array([[2.0, 2.0, 0.4], [14.0, 6.0, 0.4], [1.0, 13.0, 9.0], [-0.1, 2.0, 0.0]])
    assert GEO.region_ids(pts).tolist() == [1, 5, 16, 0]
    # the ball of radius 1.5 around the centre of region 1 leaves 0.5 m to the cell's sides
    lo, hi = GEO.lower[0], GEO.upper[0]
    assert GEO.box_margin(pts[:1], lo, hi)[0] == pytest.approx(0.5)
    lo, hi = GEO.union(1, 8)  # regions 1 and 8 are stacked in y
    assert lo.tolist() == [0.0, 0.0] and hi.tolist() == [4.0, 8.0]
    assert GEO.box_margin(np.array([[2.0, 4.0, 0.0]]), lo, hi)[0] == pytest.approx(0.5)
    assert GEO.distance(np.array([[2.0, 2.0, 0.0]]), 6)[0] == pytest.approx(
        np.hypot(8.0 - 2.0, 4.0 - 2.0))
    assert GEO.definition1(np.array([1.6, 2.0, 0.44]), 1) == pytest.approx(0.1)
    assert GEO.definition1(np.array([2.0, 2.6, 0.44]), 1) == pytest.approx(-0.1)


def test_sample_times() -> None:
    t = sample_times(5.0, 10.0, 100.0, include_end=False)
    assert t[0] == 5.0 and t[-1] == pytest.approx(9.99) and len(t) == 500
    t = sample_times(0.0, 0.123, 100.0, include_end=True)
    assert t.tolist() == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08,
                                        0.09, 0.1, 0.11, 0.12, 0.123])


def _trace(e_xy: tuple[float, float], rho: float) -> tuple[Trace, TransitionRecord,
                                                            PPCController]:
    system = paper_rod_system()
    ctrl = PPCController(system.grasps, system.load_shares, l0=0.5)
    seg = Segment((2.0, 2.0, 0.44), (2.0, 6.0, 0.44), 0.0, 5.0)
    x0 = np.array([2.0, 2.0, 0.44, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=float)
    funnel = ctrl.start(0.0, x0, seg)
    t = np.array([0.0, 1.0])
    x = np.tile(x0, (2, 1))
    x[1, :2] = [2.0 + e_xy[0], seg(1.0)[0][1] + e_xy[1]]
    x_d = np.vstack([seg(0.0)[0], seg(1.0)[0]])
    e = x[:, :6] - x_d
    rho_s = np.full((2, 6), rho)
    z = np.zeros((2, 6))
    tr = Trace(t=t, transition=np.zeros(2, int), x=x, x_d=x_d, e_s=e, rho_s=rho_s,
               xi_s=e / rho_s, e_v=z, rho_v=np.ones((2, 6)), xi_v=z, u=np.zeros((2, 3, 6)),
               torque=np.zeros((2, 3, 3)), region=GEO.region_ids(x[:, :3]))
    rec = TransitionRecord(0, 1, 8, 0.0, 5.0, funnel)
    rec.completed, rec.x_end = True, np.r_[2.0, 6.0, 0.44, np.zeros(9)]
    return tr, rec, ctrl


def test_the_tube_is_checked_as_a_distance_not_per_axis() -> None:
    # |e_x|, |e_y| = 0.4 < rho = 0.5 on each axis, but ||e|| = 0.566 > l0 = 0.5
    tr, rec, ctrl = _trace((0.4, 0.4), 0.5)
    verdicts = {v.name: v for v in _transition_verdicts(tr, rec, GEO, [6, 10], ctrl)}
    assert verdicts["funnel_s"].holds
    assert not verdicts["tube"].holds
    assert verdicts["tube"].margin == pytest.approx(0.5 - 0.4 * np.sqrt(2.0))
    assert verdicts["tube"].at == 1.0
    assert verdicts["containment"].holds  # 2.4 - 1.5 = 0.9 m from the cell's side
    assert verdicts["arrival"].holds and verdicts["arrival"].margin == pytest.approx(0.5)
    assert verdicts["obstacles"].holds
    tr, rec, ctrl = _trace((0.3, 0.0), 0.25)
    verdicts = {v.name: v for v in _transition_verdicts(tr, rec, GEO, [], ctrl)}
    assert not verdicts["funnel_s"].holds
    assert verdicts["funnel_s"].margin == pytest.approx(1.0 - 0.3 / 0.25)
    assert verdicts["obstacles"].margin is None


def test_a_passing_run_and_its_json() -> None:
    res = execute(run_of(WS, [1], [8, 1]), WS, initial_state=paper_initial_state(),
                  options=ControllerOptions(feedforward=True,
                                            wrench_limits=(WrenchLimit(500.0, 100.0),) * 3),
                  formula="G[0,inf) !obs & F[0,10] (green | x | true)")
    assert res.ok
    names = [v["name"] for v in res.summary["verdicts"]]
    assert names == ["initial", "funnel_s", "funnel_v", "tube", "containment", "arrival",
                     "obstacles", "input_limits", "completed"]
    assert len(res.transitions) == 2
    for tr in res.transitions:
        assert all(v["holds"] for v in tr["verdicts"])
        assert tr["solver"]["steps"] > 0
    data = json.loads(res.to_json(include_samples=False))
    assert data["samples"] is None
    assert data["settings"]["options"]["feedforward"] is True
    assert set(data["summary"]) >= {"verdicts", "mitl", "peak_inputs", "force_ratios", "solver",
                                    "wall_time", "real_time_factor"}
    full = res.as_dict()
    samples = full["samples"]
    assert isinstance(samples, dict)
    assert set(samples) >= {"t", "p_O", "eta_O", "p_d", "eta_d", "e_s", "rho_s", "xi_s", "xi_v",
                            "e_v", "rho_v", "u", "region"}
    assert len(samples["u"]) == 3 and samples["region"][0] == 1


def test_crossing_an_obstacle_fails_and_violates_the_formula() -> None:
    res = execute(run_of(WS, [1, 2, 3], [6, 3]), WS, initial_state=paper_initial_state(),
                  options=FF, formula="G[0,inf) !obs")
    verdicts = {v["name"]: v for v in res.summary["verdicts"]}
    assert not verdicts["obstacles"]["holds"]
    assert verdicts["obstacles"]["margin"] < 0.0
    assert verdicts["funnel_s"]["holds"] and verdicts["tube"]["holds"]
    assert res.summary["mitl"]["verdict"] == "violated"
    assert not res.ok
    # transitions into and out of region 6 touch it; the first two do not
    hold = [next(v["holds"] for v in t["verdicts"] if v["name"] == "obstacles")
            for t in res.transitions]
    assert hold == [True, True, False, False]
    # the run's verdict says where it failed first, not its worst (issue 19, case 6), and
    # takes its figures there (issue 27): its margin at that instant (<= 0), "at" its time
    firsts = [next(v["first_failure"] for v in t["verdicts"] if v["name"] == "obstacles")
              for t in res.transitions[2:]]
    obstacles = verdicts["obstacles"]
    assert obstacles["first_failure"] == min(firsts) == obstacles["at"]
    assert obstacles["status"] == "fails" and obstacles["margin"] <= 0.0
    assert obstacles["detail"].startswith(f"fails first at t = {min(firsts):.6g} s in "
                                          "transition 3 -> 6; cells ")
    # and the MITL verdict says which conjunct failed, when and where
    mitl = res.summary["mitl"]
    assert (mitl["failed"], mitl["failed_at"], mitl["failed_region"]) == ("G !obs", 15.0, 6)
    assert mitl["reason"] == "G !obs fails: !obs is false at t = 15 s (region 6)"


def test_plain_refuses_unknown_objects() -> None:
    assert plain({"a": (1, 2.0, None, "x", True)}) == {"a": [1, 2.0, None, "x", True]}
    assert plain(np.array([[1.0, np.nan]])) == [[1.0, None]]
    with pytest.raises(TypeError):
        plain(object())
