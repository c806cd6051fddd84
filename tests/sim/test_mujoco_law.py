"""The ``"mujoco"`` plant's compiled loop (:mod:`sim.plants.mujoco_law`: one call per record
interval, MuJoCo's C step called from machine code) against its pure-Python reference
(``EngineSettings(law="reference")``), and a count of the Python work per record interval
(machine-independent: calls, not seconds)."""

from __future__ import annotations

import sys
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from planner import TimedRun, Visit
from sim.control.controller import PPCController
from sim.control.options import ControllerOptions
from sim.errors import ParameterError
from sim.model.paper import paper_initial_state, paper_workspace
from sim.model.params import paper_rod_system
from sim.model.trajectory import Segment
from sim.plants.mujoco_plant import EngineSettings, MujocoPlant, StepLog
from sim.run.robots import execute_robots

REL, ABS = 1e-6, 1e-9
"""Tolerance of every margin, peak and joint figure between the two laws (relative to the
figure, plus an absolute floor): the same arithmetic, up to the order of floating-point
operations (measured: agreement to about 1e-11 on these cases)."""

CASES = {
    # robots, feedforward, feedback, transition (s), timestep (s)
    "paper, feedforward": ("paper", True, "grasp", "2", 0.0005),
    "paper, the paper's gains (funnel exit)": ("paper", False, "grasp", "5", 0.0005),
    "arm6, feedforward (null-space torques)": ("arm6", True, "grasp", "1", 0.0005),
    "paper, feedforward, the free body (funnel exit)": ("paper", True, "object", "5", 0.0005),
}


def _execute(case: tuple[str, bool, str, str, float], law: str) -> Any:
    robots, ff, feedback, seconds, dt = case
    ws = paper_workspace()
    c1, c2 = ws.region(1), ws.region(2)
    dur = Fraction(seconds)
    run = TimedRun(prefix=(Visit(1, Fraction(0), c1.labels, c1.center),),
                   cycle=(Visit(2, dur, c2.labels, c2.center),), period=2 * dur)
    return execute_robots(run, ws, robots=robots, initial_state=paper_initial_state(),
                          options=ControllerOptions(feedforward=ff), sample_rate=20,
                          engine=EngineSettings(timestep=dt, feedback=feedback, law=law))


def _close(a: Any, b: Any, where: str) -> None:
    if a is None or b is None:
        assert a is None and b is None, where
    else:
        assert float(a) == pytest.approx(float(b), rel=REL, abs=ABS), where


def _same_verdicts(a: list[dict[str, Any]], b: list[dict[str, Any]], where: str) -> None:
    assert [(v["name"], v["holds"]) for v in a] == [(v["name"], v["holds"]) for v in b], where
    for va, vb in zip(a, b, strict=True):
        if va["holds"] or va["margin"] is None or vb["margin"] is None:
            _close(va["margin"], vb["margin"], f"{where}: {va['name']} margin")
        else:
            # a failed verdict's margin is its value at the first step past its bound
            # (issue 27), where the error grows without bound and amplifies the rounding
            # (measured: 6e-5 relative on the free body's funnel exit)
            assert va["margin"] == pytest.approx(vb["margin"], rel=1e-3, abs=ABS), where
        _close(va["at"], vb["at"], f"{where}: {va['name']} at")


@pytest.mark.parametrize("name", list(CASES))
def test_the_compiled_law_gives_the_reference_result(name: str) -> None:
    fast, ref = _execute(CASES[name], "compiled"), _execute(CASES[name], "reference")
    assert fast.settings["solver"]["law"] == "compiled"
    assert ref.settings["solver"]["law"] == "reference"
    sf, sr = fast.summary, ref.summary
    assert (fast.ok, sf["ok"]) == (ref.ok, sr["ok"])
    assert sf["solver"]["steps"] == sr["solver"]["steps"]
    assert sf["mitl"] == sr["mitl"]
    if ref.failure is None:
        assert fast.failure is None
    else:
        assert fast.failure is not None
        fa, fr = fast.failure, ref.failure
        assert (fa.transition, fa.cause, fa.dof, fa.message) == \
            (fr.transition, fr.cause, fr.dof, fr.message)
        _close(fa.time, fr.time, "failure time")
    _same_verdicts(sf["verdicts"], sr["verdicts"], "task space")
    for pa, pr in zip(sf["peak_inputs"], sr["peak_inputs"], strict=True):
        for key in ("force_norm", "moment_norm", "force_at"):
            _close(pa[key], pr[key], f"agent {pa['agent']} {key}")
    ja, jr = sf["joint_space"], sr["joint_space"]
    _same_verdicts(ja["verdicts"], jr["verdicts"], "joint space")
    assert ja["first_failure"] == jr["first_failure"]
    _close(ja["min_singular_value"], jr["min_singular_value"], "min singular value")
    _close(ja["max_weld_error"], jr["max_weld_error"], "weld error")
    for ua, ur in zip(ja["unrealised_wrench"], jr["unrealised_wrench"], strict=True):
        _close(ua["force"], ur["force"], "unrealised force")
        _close(ua["moment"], ur["moment"], "unrealised moment")
    qa, qr = np.asarray(fast.robots["q"]), np.asarray(ref.robots["q"])
    assert qa.shape == qr.shape and np.allclose(qa, qr, rtol=REL, atol=ABS)
    # the joint torques J_i^T u_i the page plots, recorded by each loop in its own way
    tq, tqr = np.asarray(fast.robots["tau"]), np.asarray(ref.robots["tau"])
    assert tq.shape == tqr.shape == qa.shape and np.abs(tqr).max() > 0.1
    assert np.allclose(tq, tqr, rtol=REL, atol=ABS * max(1.0, float(np.abs(tqr).max())))
    ta, tr = fast.frames, ref.frames
    assert ta is not None and tr is not None
    assert np.array_equal(ta[0], tr[0]) and np.allclose(ta[1], tr[1], rtol=REL, atol=ABS)


def test_the_law_setting_is_checked() -> None:
    with pytest.raises(ParameterError, match="law"):
        EngineSettings(law="fast")
    assert EngineSettings().law == "compiled"


STEPS = 400
"""Engine steps of the counted case (0.2 s at 0.5 ms, recorded at 100 Hz: 20 records, so 20
record intervals)."""
INTERVALS = STEPS // 20
PY_CALLS_PER_INTERVAL = 2.0
"""Most Python-level function calls per record interval in the compiled loop (committed bound;
measured 1.65: the one compiled call per interval, which the profiler sees as one Python call,
and the transition's set-up; the per-step loop before it made 1.18 per step, 23.6 per interval;
the reference makes over ten per step)."""
C_CALLS_PER_INTERVAL = 25.0
"""Most calls of built-in functions per record interval (the record's copies and appends; no
``mj_step1`` / ``mj_step2`` / ``mj_jac`` from Python any more: measured 19.6)."""
def _count(law: str) -> tuple[int, int, int]:
    system = paper_rod_system()
    x = paper_initial_state()
    plant = MujocoPlant(system, "paper", x[:6], EngineSettings(timestep=0.0005, law=law))
    ctrl = PPCController(system.grasps, system.load_shares, l0=0.5,
                         options=ControllerOptions(feedforward=True))
    funnel = ctrl.start(0.0, plant.object_state(), Segment(
        (1.6, 2.0, 0.44), (2.0, 2.0, 0.44), 0.0, 5.0))
    plant.step(ctrl, funnel, 0.0005, 20, StepLog())  # compile or load before counting
    counts = {"call": 0, "c_call": 0}

    def prof(frame: Any, event: str, arg: Any) -> None:
        if event in counts:
            counts[event] += 1

    log = StepLog()
    sys.setprofile(prof)
    try:
        done = plant.step(ctrl, funnel, 0.0005 * (STEPS + 1), 20, log)
    finally:
        sys.setprofile(None)
    assert done and len(log.t) == STEPS // 20
    return log.steps, counts["call"], counts["c_call"]


def test_the_compiled_loop_makes_one_call_per_record_interval() -> None:
    steps, py_calls, c_calls = _count("compiled")
    assert steps == STEPS
    assert py_calls <= PY_CALLS_PER_INTERVAL * INTERVALS, py_calls / INTERVALS
    assert c_calls <= C_CALLS_PER_INTERVAL * INTERVALS, c_calls / INTERVALS
    ref_steps, ref_py, _ = _count("reference")
    assert ref_steps == STEPS and ref_py > 10 * STEPS  # the bound would catch the old loop


def test_the_compiled_loop_keeps_the_engine_time_and_the_step_cap() -> None:
    """The compiled loop adds ``dt`` to its time as MuJoCo does (the record times are the
    engine's, exactly) and stops at ``max_steps`` at the same step as the reference."""
    system = paper_rod_system()
    x = paper_initial_state()
    out = {}
    for law in ("compiled", "reference"):
        plant = MujocoPlant(system, "paper", x[:6], EngineSettings(timestep=0.0005, law=law,
                                                                 max_steps=130))
        ctrl = PPCController(system.grasps, system.load_shares, l0=0.5,
                             options=ControllerOptions(feedforward=True))
        funnel = ctrl.start(0.0, plant.object_state(), Segment(
            (1.6, 2.0, 0.44), (2.0, 2.0, 0.44), 0.0, 5.0))
        log = StepLog()
        done = plant.step(ctrl, funnel, 0.1, 20, log)
        out[law] = (done, log.steps, log.t, log.stopped, float(plant.data.time),
                    np.array(log.x))
    fast, ref = out["compiled"], out["reference"]
    assert fast[:4] == ref[:4] and not fast[0] and fast[1] == 130 and "max_steps" in fast[3]
    assert fast[4] == ref[4] == pytest.approx(130 * 0.0005)
    assert len(fast[2]) == 7 and np.allclose(fast[5], ref[5], rtol=REL, atol=ABS)
