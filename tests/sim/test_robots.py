"""The ``"mujoco"`` plant: the robots' scene, the torque mapping, the joint-space verdicts and
the pictures (short runs: fractions of a second of simulated time)."""

from __future__ import annotations

import io
import math
from fractions import Fraction

import numpy as np
import pytest

from planner import TimedRun, Visit
from sim.control.controller import PPCController
from sim.errors import ParameterError
from sim.model.paper import paper_initial_state, paper_workspace
from sim.model.params import paper_rod_system
from sim.model.robots import (
    MODELS,
    SOLIMP,
    WELD_DAMPRATIO,
    WELD_TIMECONST,
    build_scene,
    engine,
)
from sim.model.trajectory import Segment
from sim.plants.mujoco_plant import EngineSettings, MujocoPlant, StepLog, velocity_gains
from sim.run.robots import execute_robots
from sim.verdicts.joint_space import JointRecord, _segment_distance, joint_verdicts

POSE = np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0])


def test_the_paper_robots_stand_where_section_v_puts_them() -> None:
    scene = build_scene(paper_rod_system(), "paper", POSE)
    mujoco = engine()
    m = mujoco.MjModel.from_xml_string(scene.xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert [list(np.round(r.platform[:2], 9)) for r in scene.robots] == [
        [1.06, 2.0], [2.14, 2.0], [1.6, 2.34]]
    assert [round(float(r.platform[2]), 9) for r in scene.robots] == [
        0.0, round(math.pi, 9), round(-math.pi / 2, 9)]
    for r in scene.robots:
        assert np.allclose(r.q0[3:], [math.pi / 4, math.pi / 4], atol=1e-9)
    grasps = [(1.4, 2.0, 0.44), (1.8, 2.0, 0.44), (1.6, 2.0, 0.44)]
    for i, g in enumerate(grasps):
        assert np.allclose(d.site_xpos[m.site(f"r{i + 1}_ee").id], g, atol=1e-9)
    assert m.neq == 3 and m.nu == 18  # a weld and six grasp actuators per robot
    assert MODELS["paper"].dof == 5 and MODELS["arm6"].dof == 9


def test_the_welds_time_constant_is_the_setting_at_every_timestep() -> None:
    """The physics does not change with the step: each weld's solref in the compiled model is
    ``(weld_timeconst, weld_dampratio)`` at 0.5 and 0.25 ms, and the two scenes differ in
    nothing but the ``timestep`` option (on main the weld was ``2 * timestep``)."""
    system = paper_rod_system()
    xmls, refs = [], []
    for dt in (0.0005, 0.00025):
        plant = MujocoPlant(system, "paper", POSE, EngineSettings(timestep=dt))
        m = plant.model
        assert m.opt.timestep == dt
        refs.append(m.eq_solref.copy())
        assert np.array_equal(m.eq_solimp, np.tile(SOLIMP, (3, 1)))
        xmls.append(plant.scene.xml.replace(f'timestep="{dt:.9g}"', 'timestep=""'))
    assert np.array_equal(refs[0], refs[1])
    assert np.array_equal(refs[0], np.tile([WELD_TIMECONST, WELD_DAMPRATIO], (3, 1)))
    assert xmls[0] == xmls[1]
    soft = MujocoPlant(system, "paper", POSE, EngineSettings(timestep=0.001,
                                                               weld_timeconst=0.004))
    assert np.array_equal(soft.model.eq_solref[:, 0], [0.004] * 3)
    assert EngineSettings().as_dict()["weld_timeconst"] == WELD_TIMECONST


def test_a_timestep_too_coarse_for_the_welds_is_refused_naming_both() -> None:
    """MuJoCo clamps ``solref[0]`` to ``2 * timestep`` (its ``refsafe`` flag): a step-dependent
    model, so the pair is refused rather than silently changed."""
    with pytest.raises(ParameterError, match=r"timestep 0.001 s .*weld_timeconst 0.001 s"):
        EngineSettings(timestep=0.001)
    with pytest.raises(ParameterError, match=r"timestep 0.0005 s .*weld_timeconst 0.0008 s"):
        EngineSettings(timestep=0.0005, weld_timeconst=0.0008)
    with pytest.raises(ParameterError, match="weld_timeconst"):
        build_scene(paper_rod_system(), "paper", POSE, timestep=0.002, weld_timeconst=0.003)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ParameterError, match="weld_timeconst"):
            EngineSettings(weld_timeconst=bad)
    with pytest.raises(ParameterError, match="weld_dampratio"):
        EngineSettings(weld_dampratio=0.0)
    EngineSettings(timestep=0.0005, weld_timeconst=0.001)  # exactly 2 steps: MuJoCo's bound


def test_an_unreachable_grasp_is_refused_with_the_agent_named() -> None:
    with pytest.raises(ParameterError, match=r"agents\[0\].grasp.*cannot reach"):
        build_scene(paper_rod_system(), "paper", np.array([1.6, 2.0, 3.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ParameterError, match="robots"):
        build_scene(paper_rod_system(), "puma", POSE)


def test_the_engine_applies_j_transpose_u_at_each_grasp() -> None:
    """The grasp actuators are the engine's own Jacobian: the torques are J_i^T u_i."""
    system = paper_rod_system()
    plant = MujocoPlant(system, "arm6", POSE)
    mujoco = engine()
    m, d = plant.model, plant.data
    moment = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr,
                            d.moment_colind)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for i in range(3):
        mujoco.mj_jac(m, d, jp, jr, d.site_xpos[plant.ee_site[i]], plant.ee[i])
        assert np.allclose(moment[6 * i:6 * i + 6], np.vstack([jp, jr]), atol=1e-12)
        assert len(plant.dofs[i]) == 9


def test_velocity_gains_are_the_laws_slope() -> None:
    system = paper_rod_system()
    ctrl = PPCController(system.grasps, system.load_shares, l0=0.5)
    seg = Segment((2.0, 2.0, 0.44), (6.0, 2.0, 0.44), 0.0, 5.0)
    x = np.array([1.8, 2.0, 0.44, 0, 0, 0, 0.05, 0, 0, 0, 0, 0], dtype=float)
    funnel = ctrl.start(0.0, x, seg)
    t, h = 0.3, 1e-7
    k = velocity_gains(ctrl, funnel, t, x)
    for dof in range(3):
        up, dn = x.copy(), x.copy()
        up[6 + dof] += h
        dn[6 + dof] -= h
        w_up, w_dn = ctrl.net_wrench_list(t, up.tolist(), funnel), \
            ctrl.net_wrench_list(t, dn.tolist(), funnel)
        assert w_up is not None and w_dn is not None
        slope = -(w_up[dof] - w_dn[dof]) / (2 * h)
        assert slope == pytest.approx(k[dof], rel=1e-5)


def _run(robots: str, seconds: str, *, start: tuple[float, float]) -> object:
    ws = paper_workspace()
    c1, c2 = ws.region(1), ws.region(2)
    dur = Fraction(seconds)
    run = TimedRun(prefix=(Visit(1, Fraction(0), c1.labels, c1.center),),
                   cycle=(Visit(2, dur, c2.labels, c2.center),), period=2 * dur)
    x0 = np.array([start[0], start[1], 0.44, *[0.0] * 9])
    return execute_robots(run, ws, robots=robots, initial_state=x0, sample_rate=20,
                          obstacles={"obs"})


def test_a_short_run_reports_the_verdicts_and_the_joints() -> None:
    """The paper's gains from the paper's 0.4 m start error: the funnel is held for a while,
    then lost at the fixed step (docs/robots.md), a genuine failure; the joint trajectories
    and the joint-space verdicts are there either way."""
    result = _run("paper", "1/2", start=(1.6, 2.0))
    data = result.as_dict(include_samples=False)
    robots = data["robots"]
    assert robots["model"] == "paper" and robots["dof"] == 5
    assert len(robots["q"]) == 3 and len(robots["q"][0]) == 5
    assert robots["t"][0] == 0.0 and len(robots["q"][0][0]) == len(robots["t"])
    names = [v["name"] for v in data["summary"]["joint_space"]["verdicts"]]
    assert names == ["joint_limits", "manipulability", "robot_collisions",
                     "obstacle_collisions", "within_L_hat"]
    assert data["settings"]["plant"] == "mujoco"
    assert data["settings"]["solver"]["engine"] == "mujoco"
    assert data["summary"]["solver"]["steps"] > 0
    task = {v["name"] for v in data["summary"]["verdicts"]}
    assert {"initial", "funnel_s", "tube", "containment", "obstacles"} <= task
    fail = result.failure
    assert fail is not None and fail.cause == "genuine" and 0.0 < fail.time < 0.5
    assert result.frames is not None and len(result.frames[0]) >= 5


def test_joint_verdicts_fail_on_a_collision_and_name_the_robot() -> None:
    t = np.array([0.0, 1.0, 2.0])
    seg = np.zeros((3, 2, 2, 3))
    seg[:, 0, 1] = [0.0, 0.0, 0.1]  # robot 1 at the origin
    seg[:, 1, 0] = seg[:, 1, 1] = [[1.0, 0, 0], [0.5, 0, 0], [0.05, 0, 0]]  # robot 2 comes in
    rec = JointRecord(t, np.zeros((3, 2, 5)), np.full((3, 2), 0.2), seg, np.array([0.1, 0.1]),
                      np.array([0, 1]), np.zeros((3, 3)), np.array([[-1.0, 1.0], [-2, 2]]),
                      ("x", "y", "yaw", "q1", "q2"))
    verdicts, first = joint_verdicts(rec, obstacles=[], planar=True, l_hat=1.5)
    by = {v.name: v for v in verdicts}
    assert not by["robot_collisions"].holds and by["robot_collisions"].first_failure == 2.0
    assert by["joint_limits"].holds and by["manipulability"].holds
    assert first is not None and first["time"] == 2.0 and first["verdict"] == "robot_collisions"
    assert "robot 1 failed first" in str(first["why"])


def test_segment_distance() -> None:
    a0 = np.array([[0.0, 0, 0], [0, 0, 0]])
    a1 = np.array([[1.0, 0, 0], [0, 0, 0]])
    b0 = np.array([[0.5, 1, 0], [3, 4, 0]])
    b1 = np.array([[0.5, 2, 0], [3, 4, 0]])
    assert np.allclose(_segment_distance(a0, a1, b0, b1), [1.0, 5.0])


def test_engine_settings_are_checked() -> None:
    with pytest.raises(ParameterError, match="timestep"):
        EngineSettings(timestep=0.1)
    log = StepLog()
    assert log.exit is None and log.steps == 0


def _render_reason() -> str | None:
    from sim.figures import render

    return render.available()


def _image(data: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.float64)


def test_pictures_show_the_workspace_and_the_robots_in_full_colour() -> None:
    """Rendering runs here: .ci/run installs libegl1 and libegl-mesa0 (MUJOCO_GL=egl). The
    overview frames the whole grid (its blocks, its light floor, no black sky), the robots
    keep their colours (the paper's blue is blue, not teal), the animation is an animated
    WebP of several frames."""
    why = _render_reason()
    if why is not None:
        pytest.skip(why)
    from PIL import Image

    from sim.figures import render

    result = _run("paper", "1/4", start=(2.0, 2.0))
    stills = render.stills(result, [0.0, 0.1], width=320, height=240)
    assert len(stills) == 2 and all(v.startswith(b"\x89PNG") for v in stills.values())
    img = _image(next(iter(stills.values())))
    assert img.shape == (240, 320, 3)
    dark = (img.sum(axis=2) < 60).mean()
    assert dark < 0.05, dark  # a light background: no black sky
    # the obstacle blocks (dark red) and the green and blue cells are in view
    assert ((img[..., 0] > 110) & (img[..., 1] < 80) & (img[..., 2] < 80)).mean() > 0.01
    # the close-up in the corner shows the blue robot as blue
    corner = img[150:, 200:]
    blue = (corner[..., 2] > 150) & (corner[..., 0] < 90) & (corner[..., 1] < 130)
    assert blue.mean() > 0.002, blue.mean()
    top = _image(render.top_view(result, width=200, height=200))
    assert top.shape == (200, 200, 3) and top.std() > 10
    close = _image(render.grasps(result, width=200, height=150))
    assert ((close[..., 0] > 150) & (close[..., 1] < 90)).mean() > 0.01  # the red robot, big
    webp = render.animation(result, frames=4, width=160, height=120)
    assert webp[:4] == b"RIFF" and webp[8:12] == b"WEBP" and len(webp) < 200_000
    anim = Image.open(io.BytesIO(webp))
    assert anim.n_frames == 4 and anim.size == (160, 120)
    with pytest.raises(ParameterError):
        render.animation(result, frames=1000)
    with pytest.raises(ParameterError):
        render.stills(result, [0.0], width=5000, height=100)


def test_paper_initial_state_is_the_default_start() -> None:
    assert np.allclose(paper_initial_state()[:3], POSE[:3])


def test_the_simulation_job_runs_the_mujoco_plant_with_pictures() -> None:
    """settings.plant 'mujoco' through the job runner: joint-space verdicts, joints, stills
    and the animation among the artifacts (a 0.3 s run)."""
    from app.jobs.simulation import simulate

    request = {
        "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": 0.3}],
                "period": 0.6},
        "workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
                      "labels": {"6": ["obs"], "10": ["obs"]}},
        "initial": {"position": [2.0, 2.0, 0.44]},
        "formula": "G[0,inf) !obs", "cycles": 1,
        "settings": {"sample_rate": 10, "plant": "mujoco", "robots": "paper", "plots": True},
    }
    limits = {"max_formula_length": 10_000, "max_formula_depth": 200, "max_grid_cells": 100,
              "plan_max_states": 1000, "plan_time_budget_s": 10.0,
              "max_simulation_seconds": 10.0}
    out, artifacts = simulate({"request": request, "limits": limits}, lambda f: None)
    execution = out["execution"]
    assert execution["robots"]["model"] == "paper"
    assert execution["summary"]["joint_space"]["verdicts"]
    if _render_reason() is None:
        assert {"animation.webp", "scene_00.png", "scene_01.png", "top.png",
                "grasps.png"} <= set(artifacts)
        stills = sorted(n for n in artifacts if n.startswith("scene_"))
        assert stills == sorted(stills, key=lambda n: int(n[6:8]))  # names that sort
    else:
        assert any("no robot pictures" in w for w in out["warnings"])


def test_the_paper_robots_hold_the_funnels_on_a_transition_with_feedforward() -> None:
    """The paper's first transition (pi_1 -> pi_2, 5 s) from the paper's start, by the
    paper's robots with feedforward (not in the paper): every task-space and joint-space
    verdict holds (as in the converged runs of docs/robots.md); without feedforward, at this
    0.5 ms step, the same transition leaves the funnel early (a failure case for the
    result's shape: with the paper's gains the exit is not converged in the step, so its time
    is no finding)."""
    from sim.control.options import ControllerOptions

    ws = paper_workspace()
    c1, c2 = ws.region(1), ws.region(2)
    run = TimedRun(prefix=(Visit(1, Fraction(0), c1.labels, c1.center),),
                   cycle=(Visit(2, Fraction(5), c2.labels, c2.center),), period=Fraction(10))
    engine_settings = EngineSettings(timestep=0.0005)
    ok = execute_robots(run, ws, robots="paper", initial_state=paper_initial_state(),
                        options=ControllerOptions(feedforward=True), engine=engine_settings,
                        sample_rate=10)
    assert ok.failure is None, ok.failure
    assert all(v["holds"] for v in ok.summary["verdicts"]), ok.summary["verdicts"]
    assert all(v["holds"] for v in ok.summary["joint_space"]["verdicts"])
    assert ok.summary["joint_space"]["first_failure"] is None and ok.ok
    assert ok.summary["solver"]["steps"] == 10000  # fixed step: exactly 5 s / 0.5 ms
    bad = execute_robots(run, ws, robots="paper", initial_state=paper_initial_state(),
                         engine=engine_settings, sample_rate=10)
    assert bad.failure is not None and bad.failure.cause == "genuine"
    assert bad.failure.time < 1.0 and not bad.ok


def test_the_joint_trajectories_are_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    import sim.run.robots as robots_run

    monkeypatch.setattr(robots_run, "MAX_JOINT_ROWS", 8)
    ws = paper_workspace()
    c1, c2 = ws.region(1), ws.region(2)
    run = TimedRun(prefix=(Visit(1, Fraction(0), c1.labels, c1.center),),
                   cycle=(Visit(2, Fraction(1, 5), c2.labels, c2.center),),
                   period=Fraction(2, 5))
    out = execute_robots(run, ws, initial_state=paper_initial_state(), sample_rate=1000)
    rows = out.as_dict(include_samples=False)["robots"]
    assert len(rows["t"]) == 8 and len(rows["q"][0][0]) == 8


def test_the_replay_is_the_recorded_run_bounded() -> None:
    from sim.figures.replay import MAX_REPLAY_FRAMES, replay_data

    result = _run("paper", "1/4", start=(2.0, 2.0))
    data = replay_data(result, frames=5)
    assert len(data["t"]) == 5 and data["t"][0] == 0.0
    assert len(data["geoms"]) == 13  # the rod and four geoms a robot
    assert np.array(data["pos"]).shape == (5, 13, 3)
    quat = np.array(data["quat"])
    assert quat.shape == (5, 13, 4) and np.allclose(np.linalg.norm(quat, axis=2), 1, atol=1e-3)
    # the rod (the first geom) starts where the object starts
    assert np.allclose(data["pos"][0][0], result.samples.x[0, :3], atol=1e-3)
    assert {c["id"] for c in data["cells"] if c["obstacle"]} == {6, 10}
    assert sum(s["size"][2] > 0.2 for s in data["static"]) == 2  # the two blocks
    assert len(replay_data(result)["t"]) <= MAX_REPLAY_FRAMES
    with pytest.raises(ParameterError):
        replay_data(result, frames=MAX_REPLAY_FRAMES + 1)
