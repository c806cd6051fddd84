"""N agents: the paper's run with 1, 2, 4 and 6 agents, and the kinematics, plant and control
Jacobians of random N-agent grasps against finite differences.

Each run is the paper's ``fastest`` plan (50 s, ten transitions) with the paper's gains: every
verdict must hold, the MITL task must be satisfied, and the agents' forces must be in the
ratio of their load shares (``f_i = c_i / c_1 f_1``, the paper's decentralized law).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial

import numpy as np
import pytest

from sim.control.controller import PPCController
from sim.model.kinematics import (
    FloatArray,
    Grasp,
    end_effector_frame,
    end_effector_pose,
    euler_rate_jacobian,
    grasp_matrix,
    grasp_state,
    net_wrench,
    object_to_agent_jacobian,
    object_to_agent_jacobian_dot,
)
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.model.params import CoupledSystem, paper_rod_system
from sim.model.trajectory import Segment
from sim.plants.closed_loop import ClosedLoop, FastDynamics
from sim.plants.plant import CoupledPlant
from sim.run.execute import execute

WS = paper_workspace()
H = 1e-6

# Grasps along the 0.4 m rod, with headings all around; shares as given (None: equal).
LAYOUTS: dict[int, tuple[list[tuple[tuple[float, float, float], float]], list[float | None]]] = {
    1: ([((0.0, 0.0, 0.0), 0.0)], [1.0]),
    2: ([((-0.2, 0.0, 0.0), 0.0), ((0.2, 0.0, 0.0), math.pi)], [0.6, 0.4]),
    4: ([((-0.2, 0.0, 0.0), 0.0), ((0.2, 0.0, 0.0), math.pi),
         ((-0.05, 0.0, 0.0), -math.pi / 2), ((0.05, 0.0, 0.0), math.pi / 2)],
        [0.4, 0.3, 0.2, 0.1]),
    6: ([((x, 0.0, 0.0), yaw) for x, yaw in zip((-0.2, -0.12, -0.04, 0.04, 0.12, 0.2),
                                                (0.0, -1.2, 0.4, 2.0, -2.6, math.pi),
                                                strict=True)],
        [None] * 6),
}


def system_of(n: int) -> CoupledSystem:
    grasps, shares = LAYOUTS[n]
    base = paper_rod_system(seed=0, agents=n)
    agents = tuple(replace(a, grasp=Grasp(offset, (0.0, 0.0, yaw)), load_share=share)
                   for a, (offset, yaw), share in zip(base.agents, grasps, shares, strict=True))
    return replace(base, agents=agents)


def random_system(rng: np.random.Generator, n: int) -> CoupledSystem:
    """``n`` agents with random grasps (offsets up to ~0.3 m, tilted frames), random masses
    and random shares."""
    base = paper_rod_system(seed=int(rng.integers(1000)), agents=n)
    shares = rng.dirichlet(np.ones(n))
    shares[-1] = 1.0 - shares[:-1].sum()
    agents = []
    for a, c in zip(base.agents, shares, strict=True):
        grasp = Grasp(tuple(rng.normal(0.0, 0.15, 3)),
                      (rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-3, 3)))
        mass = tuple(rng.uniform(1.0, 6.0, 3))
        agents.append(replace(a, grasp=grasp, translational_mass=mass,
                              rotational_inertia=tuple(rng.uniform(0.01, 0.05, 3)),
                              gravity_mass=mass[2], load_share=float(c)))
    return replace(base, agents=tuple(agents))


def random_state(rng: np.random.Generator) -> FloatArray:
    eta = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3)])
    return np.concatenate([rng.normal(0.0, 1.0, 3), eta, rng.normal(0.0, 0.5, 6)])


def central(f: object, x: FloatArray, d: FloatArray, h: float = H) -> FloatArray:
    assert callable(f)
    return np.asarray((np.asarray(f(x + h * d)) - np.asarray(f(x - h * d))) / (2 * h))


@pytest.mark.parametrize("n", [1, 2, 4, 6])
def test_n_agents_complete_the_paper_run(n: int) -> None:
    system = system_of(n)
    res = execute(paper_run("fastest", WS), WS, system=system,
                  initial_state=paper_initial_state(), formula=PAPER_FORMULA, sample_rate=20)
    failing = [v for v in res.summary["verdicts"] if not v["holds"]]
    assert not failing, failing
    assert res.ok and res.failure is None
    assert res.summary["mitl"]["verdict"] == "satisfied"
    assert res.summary["simulated_time"] == pytest.approx(50.0)
    assert [v["name"] for v in res.summary["verdicts"]] == [
        "initial", "funnel_s", "funnel_v", "tube", "containment", "arrival", "obstacles",
        "completed"]
    assert res.agents == n and res.samples.u.shape[1:] == (n, 6)
    # forces in the ratio of the shares, at every sample where agent 1's is not tiny
    shares = np.array(system.load_shares)
    s = res.samples
    f1 = s.u[:, 0, :3]
    n1 = np.linalg.norm(f1, axis=1)
    big = n1 > 1e-6 * n1.max()
    assert big.mean() > 0.99
    total = s.u[:, :, :3].sum(axis=1)
    for i in range(n):
        dev = np.linalg.norm(s.u[big, i, :3] - shares[i] / shares[0] * f1[big], axis=1)
        assert (dev / n1[big]).max() < 1e-12
        share_dev = np.linalg.norm(s.u[big, i, :3] - shares[i] * total[big], axis=1)
        assert (share_dev / np.linalg.norm(total[big], axis=1)).max() < 1e-12
    ratios = res.summary["force_ratios"]
    assert [r["expected"] for r in ratios] == pytest.approx(list(shares[1:] / shares[0]))
    assert all(r["max_deviation"] < 1e-12 for r in ratios)
    assert res.summary["net_wrench_residual"] < 1e-12
    assert res.settings["system"]["agents"] == n
    assert res.settings["load_shares"] == pytest.approx(list(shares))


def test_default_agents_keep_the_paper_and_others_are_equal() -> None:
    assert paper_rod_system().load_shares == (0.5, 0.35, 0.15)
    five = paper_rod_system(agents=5)
    assert five.load_shares == pytest.approx((0.2,) * 5)
    three = paper_rod_system()
    # the first three agents' disturbances and the payload do not depend on the count
    assert [a.disturbance for a in five.agents[:3]] == [a.disturbance for a in three.agents]
    assert five.payload == three.payload
    assert len({a.disturbance for a in five.agents}) == 5
    with pytest.raises(ValueError, match="1 to 16"):
        paper_rod_system(agents=17)
    with pytest.raises(ValueError, match="1 to 16"):
        paper_rod_system(agents=0)


@pytest.mark.parametrize("n", [1, 2, 5, 16])
def test_random_grasps_jacobians_and_grasp_map(n: int) -> None:
    rng = np.random.default_rng(100 + n)
    system = random_system(rng, n)
    grasps = system.grasps
    for _ in range(3):
        x = random_state(rng)
        pose, rate = x[:6], x[6:]
        big_g = grasp_matrix(pose, grasps)
        assert big_g.shape == (6 * n, 6)
        for i, g in enumerate(grasps):
            jac = object_to_agent_jacobian(pose, g)
            assert np.array_equal(big_g[6 * i : 6 * i + 6], jac)
            fd = central(lambda p, g=g: end_effector_pose(p, g), pose, rate)
            assert np.allclose(jac @ rate, fd, rtol=1e-6, atol=1e-6)
            jd = object_to_agent_jacobian_dot(pose, rate, g)
            fdd = central(lambda p, g=g: object_to_agent_jacobian(p, g), pose, rate)
            assert np.allclose(jd, fdd, rtol=1e-6, atol=1e-5)
        # G^T u is the physical net wrench about p_O (in Euler-rate duals) for any grasps
        forces, torques = rng.normal(0.0, 1.0, (n, 3)), rng.normal(0.0, 1.0, (n, 3))
        u = np.concatenate([
            np.concatenate([f, grasp_state(pose, np.zeros(6), g).euler_jacobian.T @ tau])
            for f, tau, g in zip(forces, torques, grasps, strict=True)])
        levers = [end_effector_frame(pose, g)[0] - pose[:3] for g in grasps]
        torque = sum((tau + np.cross(r, f) for tau, r, f in
                      zip(torques, levers, forces, strict=True)), np.zeros(3))
        want = np.concatenate([forces.sum(axis=0), euler_rate_jacobian(pose[3:]).T @ torque])
        assert np.allclose(net_wrench(pose, grasps, u), want)
        assert np.allclose(big_g.T @ u, want)


@pytest.mark.parametrize("n", [1, 2, 5])
def test_random_grasps_plant_and_closed_loop_jacobians(n: int) -> None:
    rng = np.random.default_rng(200 + n)
    system = random_system(rng, n)
    plant = CoupledPlant(system)
    for t in (0.0, 1.3):
        x, u = random_state(rng), rng.normal(0.0, 3.0, 6 * n)
        fd = np.column_stack([central(partial(plant.rhs, t, u=u), x, e) for e in np.eye(12)])
        jac = plant.jacobian(t, x, u)
        assert np.allclose(jac, fd, rtol=1e-6, atol=1e-6 * float(np.abs(fd).max()))
    # the controller's input Jacobian, and the fused closed loop against the plant's
    ctrl = PPCController(system.grasps, system.load_shares, l0=0.5)
    x0 = np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    seg = Segment((1.6, 2.0, 0.44), (2.0, 6.0, 0.44), 0.0, 5.0, (0.0, 0.0, 0.0), "quintic")
    funnel = ctrl.start(0.0, x0, seg)
    x = x0 + np.concatenate([rng.normal(0.0, 0.002, 6), rng.normal(0.0, 0.002, 6)])
    u0, du = ctrl.jacobian(0.1, x, funnel)
    assert u0.shape == (6 * n,)
    fd = np.zeros_like(du)
    for k in range(12):
        d = np.zeros(12)
        d[k] = 1e-7
        plus, minus = ctrl.evaluate(0.1, x + d, funnel), ctrl.evaluate(0.1, x - d, funnel)
        assert plus is not None and minus is not None
        fd[:, k] = (plus - minus) / 2e-7
    assert np.allclose(du, fd, rtol=1e-5, atol=1e-4 * np.abs(fd).max())
    fast = FastDynamics(plant)
    fused = ClosedLoop(plant, fast, ctrl, funnel, "fused", refresh=0.0)
    ref = ClosedLoop(plant, fast, ctrl, funnel, "plant")
    assert np.allclose(fused.rhs(0.1, x), ref.rhs(0.1, x), rtol=1e-11, atol=1e-9)
    j1, j2 = fused.jac(0.1, x), ref.jac(0.1, x)
    assert np.allclose(j1, j2, rtol=1e-5, atol=1e-6 * np.abs(j2).max())
