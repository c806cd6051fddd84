"""The PPC law: the paper's formulas, the funnel restart, the Jacobians, the options, and the
fast closed-loop evaluation against the reference plant.

The reference values below are computed independently from the paper's formulas
(``arctanh`` instead of ``log1p``, ``numpy.linalg.solve`` with the kinematics module's
``J_Oi`` instead of the controller's closed forms).
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

import sim.control.controller
import sim.control.funnel
import sim.control.input_law
import sim.control.jacobians
import sim.control.options
import sim.integrator.solver
import sim.model.paper
import sim.model.trajectory
import sim.plants.closed_loop
from sim.control.controller import PPCController
from sim.control.funnel import Funnel, FunnelStartError, Gains, transformed_error
from sim.control.options import ControllerOptions, WrenchLimit
from sim.errors import ParameterError
from sim.model.kinematics import FloatArray, grasp_state, net_wrench
from sim.model.params import paper_rod_system
from sim.model.trajectory import Segment, timing_law
from sim.plants.closed_loop import FastDynamics
from sim.plants.plant import CoupledPlant

SYSTEM = paper_rod_system(seed=5)
X0 = np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
SEG = Segment((2.0, 2.0, 0.44), (2.0, 6.0, 0.44), 0.0, 5.0)


def controller(**options: object) -> PPCController:
    return PPCController(SYSTEM.grasps, SYSTEM.load_shares,
                         options=ControllerOptions(**options), l0=0.5)  # type: ignore[arg-type]


def inside_state(ctrl: PPCController, funnel: Funnel, t: float, seed: int) -> FloatArray:
    """A state with a tilted object and velocity errors at random fractions of the funnel."""
    rng = np.random.default_rng(seed)
    x = X0.copy()
    x[3:6] = rng.uniform(-0.15, 0.15, 3)
    xi = ctrl.xi(t, x, funnel)
    rho_v = funnel.rho_v(t)
    x[6:] = x[6:] - xi[6:] * rho_v + rng.uniform(-0.9, 0.9, 6) * rho_v
    return x


def test_doctests() -> None:
    for mod in (sim.control.controller, sim.control.funnel, sim.control.input_law,
                sim.control.jacobians, sim.control.options, sim.integrator.solver,
                sim.model.trajectory, sim.model.paper):
        assert doctest.testmod(mod).failed == 0


def test_transformed_error_is_the_paper_log_ratio() -> None:
    xi = np.array([-0.999999, -0.5, 0.0, 1e-12, 0.3, 0.9999999])
    ref = np.log((1 + xi) / (1 - xi))
    assert np.allclose(transformed_error(xi), ref, rtol=1e-12, atol=1e-15)
    assert transformed_error(np.array([1e-17]))[0] == pytest.approx(2e-17)


def test_funnel_restart_rho_s_then_rho_v() -> None:
    ctrl = controller()
    f = ctrl.start(0.0, X0, SEG)
    assert np.allclose(f.rho_s0, 0.5)  # rho_s0 = l0 on positions, 0.5 rad on orientations
    assert np.allclose(f.xi_s0[:3], [-0.8, 0.0, 0.0])
    # e_v(0) = 0 - x*_d_dot = g_s eps_s(xi_s(0)) on x; rho_v0 = 2 |e_v| + 0.1
    ev_x = 0.1 * math.log((1 - 0.8) / (1 + 0.8))
    assert f.rho_v0[0] == pytest.approx(2 * abs(ev_x) + 0.1)
    assert np.allclose(f.rho_v0[1:], 0.1)
    assert f.rho_s(0.0)[0] == pytest.approx(0.5)
    assert f.rho_s(1.0)[0] == pytest.approx(0.49 * math.exp(-1.0) + 0.01)
    assert f.rho_v(50.0)[0] == pytest.approx(0.01)
    # a later switch: rho_s restarts at l0 and rho_v0 is recomputed from the new funnel
    x = X0.copy()
    x[:3] = [2.003, 5.99, 0.44]
    x[7] = 0.02
    seg2 = Segment((2.0, 6.0, 0.44), (6.0, 6.0, 0.44), 5.0, 5.0)
    g = ctrl.start(5.0, x, seg2)
    xi_s = (x[:6] - seg2(5.0)[0]) / 0.5
    e_v = x[6:] + 0.1 * np.log((1 + xi_s) / (1 - xi_s))
    assert np.allclose(g.rho_v0, 2 * np.abs(e_v) + 0.1)
    assert g.rho_s(5.0)[0] == pytest.approx(0.5)


def test_law_matches_the_paper_formula() -> None:
    ctrl = controller()
    f = ctrl.start(0.0, X0, SEG)
    t = 0.1
    x = inside_state(ctrl, f, t, 1)
    sig = ctrl.signals(t, x, f)
    assert sig is not None
    a = 2.0 * np.arctanh(sig.xi_v) * 2.0 / ((1.0 - sig.xi_v**2) * sig.rho_v)
    for i, (grasp, c) in enumerate(zip(SYSTEM.grasps, SYSTEM.load_shares, strict=True)):
        j_oi = grasp_state(x[:6], x[6:], grasp).jacobian
        want = -c * 2.5 * np.linalg.solve(j_oi.T, a)
        assert np.allclose(sig.u[i], want, rtol=1e-12, atol=1e-9)
        j_e = grasp_state(x[:6], x[6:], grasp).euler_jacobian
        assert np.allclose(j_e.T @ sig.torque[i], sig.u[i, 3:], atol=1e-9)
    # G^T u = -g_v a: independent of the grasps, and what the fast loop uses
    assert np.allclose(net_wrench(x[:6], SYSTEM.grasps, sig.u.reshape(-1)), -2.5 * a, atol=1e-9)
    w = ctrl.net_wrench(t, x, f)
    assert w is not None
    total = np.zeros(6)
    for i, grasp in enumerate(SYSTEM.grasps):
        gs = grasp_state(x[:6], x[6:], grasp)
        total[:3] += sig.u[i, :3]
        total[3:] += sig.torque[i] + np.cross(gs.lever, sig.u[i, :3])
    assert np.allclose(w, total, atol=1e-9)


def test_forces_follow_the_load_shares() -> None:
    ctrl = controller()
    f = ctrl.start(0.0, X0, SEG)
    x = inside_state(ctrl, f, 0.2, 2)
    u = ctrl.evaluate(0.2, x, f)
    assert u is not None
    forces = u.reshape(3, 6)[:, :3]
    assert np.allclose(forces[1], 0.7 * forces[0], rtol=1e-13)
    assert np.allclose(forces[2], 0.3 * forces[0], rtol=1e-13)


def test_outside_the_funnel_the_law_is_undefined() -> None:
    ctrl = controller()
    f = ctrl.start(0.0, X0, SEG)
    x = X0.copy()
    x[0] = 2.0 - 0.5  # |e_s,x| = rho_s0
    assert ctrl.evaluate(0.0, x, f) is None
    assert ctrl.net_wrench(0.0, x, f) is None


def test_infeasible_start_names_xi() -> None:
    ctrl = controller()
    seg = Segment((2.0, 2.0, 2.0), (2.0, 6.0, 2.0), 0.0, 5.0)
    with pytest.raises(FunnelStartError) as info:
        ctrl.start(0.0, X0, seg)
    assert info.value.xi_s[:3] == pytest.approx((-0.8, 0.0, -3.12))
    assert info.value.dofs == (2,)
    assert "xi_s(0) = (-0.8, 0, -3.12)" in str(info.value)


@pytest.mark.parametrize("options", [{}, {"feedforward": True},
                                     {"internal_force": tuple(np.linspace(-2, 2, 18))}])
def test_input_jacobian_matches_finite_differences(options: dict[str, object]) -> None:
    ctrl = controller(**options)
    f = ctrl.start(0.0, X0, SEG)
    for seed in range(3):
        x = inside_state(ctrl, f, 0.1, seed)
        _u, jac = ctrl.jacobian(0.1, x, f)
        fd = np.zeros_like(jac)
        for k in range(12):
            h = 1e-7
            d = np.zeros(12)
            d[k] = h
            plus, minus = ctrl.evaluate(0.1, x + d, f), ctrl.evaluate(0.1, x - d, f)
            assert plus is not None and minus is not None
            fd[:, k] = (plus - minus) / (2 * h)
        assert np.allclose(jac, fd, rtol=1e-5, atol=1e-4 * np.abs(fd).max())
        _w, dw = ctrl.net_wrench_jacobian(0.1, x, f)
        fdw = np.zeros_like(dw)
        for k in range(12):
            d = np.zeros(12)
            d[k] = 1e-7
            wp, wm = ctrl.net_wrench(0.1, x + d, f), ctrl.net_wrench(0.1, x - d, f)
            assert wp is not None and wm is not None
            fdw[:, k] = (wp - wm) / 2e-7
        assert np.allclose(dw, fdw, rtol=1e-5, atol=1e-4 * np.abs(fdw).max())


def test_internal_force_leaves_the_net_wrench_alone() -> None:
    plain_ctrl = controller()
    ctrl = controller(internal_force=tuple(np.linspace(-3, 3, 18)))
    f = ctrl.start(0.0, X0, SEG)
    x = inside_state(ctrl, f, 0.1, 4)
    u0, u1 = plain_ctrl.evaluate(0.1, x, f), ctrl.evaluate(0.1, x, f)
    assert u0 is not None and u1 is not None
    assert not np.allclose(u0, u1)
    assert np.allclose(net_wrench(x[:6], SYSTEM.grasps, u0),
                       net_wrench(x[:6], SYSTEM.grasps, u1), atol=1e-9)


def test_feedforward_and_euclidean_options() -> None:
    ff = controller(feedforward=True)
    f = ff.start(0.0, X0, SEG)
    sig = ff.signals(2.5, X0 + np.r_[0.4, 2.0, 0, 0, 0, 0, 0, 1.5, 0, 0, 0, 0], f)
    assert sig is not None
    assert sig.xd_star[1] == pytest.approx(1.5)  # x_d_dot at mid-segment, e_s = 0
    assert sig.e_v[1] == pytest.approx(0.0, abs=1e-12)
    eu = controller(euclidean_funnel=True)
    assert eu.rho_s0[:3] == pytest.approx([0.5 / math.sqrt(3)] * 3)
    with pytest.raises(FunnelStartError):
        eu.start(0.0, X0, SEG)  # |e_x| = 0.4 > l0 / sqrt(3)
    assert ControllerOptions(feedforward=True).as_dict()["not_in_paper"]


def test_parameters_are_validated() -> None:
    with pytest.raises(ParameterError):
        Gains(g_v=0.0)
    with pytest.raises(ParameterError):
        Gains(rho_v0_factor=1.0)
    with pytest.raises(ParameterError):
        Gains(l_s=(1.0, 1.0))  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        PPCController(SYSTEM.grasps, (0.5, 0.5, 0.5))
    with pytest.raises(ParameterError):
        WrenchLimit(force=-1.0)
    with pytest.raises(ParameterError):
        Segment((0, 0, 0), (1, 0, 0), 0.0, 0.0)
    with pytest.raises(ParameterError):
        Segment((0, 0, 0), (1, 0, 0), 0.0, 1.0, profile="spline")  # type: ignore[arg-type]
    assert Gains().as_dict()["g_s"] == [0.1] * 6


@pytest.mark.parametrize("profile", ["quintic", "cubic", "linear"])
def test_timing_laws(profile: str) -> None:
    tau = np.linspace(0.0, 1.0, 2001)
    s, ds, dds = timing_law(profile, tau)  # type: ignore[arg-type]
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0)
    assert np.all(np.diff(s) >= -1e-15)  # monotone: p_d stays on the segment
    assert np.allclose(np.gradient(s, tau)[5:-5], ds[5:-5], atol=1e-3)
    if profile != "linear":
        assert np.allclose(np.gradient(ds, tau)[5:-5], dds[5:-5], atol=2e-2)
    seg = Segment((0.0, 0.0, 0.0), (4.0, 0.0, 0.0), 1.0, 5.0, profile=profile)  # type: ignore
    pos, vel, _ = seg.sample(np.array([0.0, 1.0, 6.0, 9.0]))
    assert pos[:, 0].tolist() == pytest.approx([0.0, 0.0, 4.0, 4.0])
    assert vel[[0, 3], 0].tolist() == [0.0, 0.0]
    one = seg(3.5)
    assert np.allclose(one[0], seg.sample(np.array([3.5]))[0][0])


def test_fast_dynamics_match_the_plant() -> None:
    plant = CoupledPlant(SYSTEM)
    fast = FastDynamics(plant)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = np.concatenate([rng.normal(size=3), rng.uniform(-0.7, 0.7, 3), rng.normal(size=6)])
        u = rng.normal(size=18) * 20.0
        t = float(rng.uniform(0.0, 50.0))
        ref = plant.rhs(t, x, u)
        assert np.allclose(fast.rhs(t, x, u), ref, rtol=1e-12, atol=1e-11)
        # d x_dot / d W: the plant's input matrix maps u to x_dot, W(u) is linear in u
        b_u = plant.input_matrix(x)
        b_w = fast.wrench_matrix(x)
        du = rng.normal(size=18)
        assert np.allclose(b_u @ du, b_w @ (fast.wrench_of(x, du)), rtol=1e-10, atol=1e-10)


def test_closed_loop_jacobian_against_the_plant() -> None:
    plant = CoupledPlant(SYSTEM)
    fast = FastDynamics(plant)
    ctrl = controller()
    f = ctrl.start(0.0, X0, SEG)
    x = inside_state(ctrl, f, 0.1, 7)
    fused = sim.plants.closed_loop.ClosedLoop(plant, fast, ctrl, f, "fused", refresh=0.0)
    ref = sim.plants.closed_loop.ClosedLoop(plant, fast, ctrl, f, "plant")
    assert np.allclose(fused.rhs(0.1, x), ref.rhs(0.1, x), rtol=1e-11, atol=1e-9)
    j1, j2 = fused.jac(0.1, x), ref.jac(0.1, x)
    assert np.allclose(j1, j2, rtol=1e-5, atol=1e-6 * np.abs(j2).max())


def test_end_effector_branch_follows_the_kinematics() -> None:
    """Grasps with roll and pitch offsets: J_Ei on the branch of grasp_state, so that the
    Euler-rate moments u_i(4..6) mean the same torques to the plant."""
    from sim.model.kinematics import Grasp

    grasps = (Grasp((-0.2, 0.0, 0.0), (0.4, -0.3, 2.5)), Grasp((0.2, 0.0, 0.0), (-1.0, 0.5, -2.9)))
    ctrl = PPCController(grasps, (0.6, 0.4), l0=0.5)
    f = ctrl.start(0.0, X0, SEG)
    for seed in range(5):
        x = inside_state(ctrl, f, 0.1, seed)
        u = ctrl.evaluate(0.1, x, f)
        sig = ctrl.signals_many(np.array([0.1]), x[None, :], f)
        assert u is not None
        a = ctrl._a_jacobian(0.1, x, f)[1]
        for i, (g, c) in enumerate(zip(grasps, (0.6, 0.4), strict=True)):
            want = -c * 2.5 * np.linalg.solve(grasp_state(x[:6], x[6:], g).jacobian.T, a)
            assert np.allclose(u[6 * i: 6 * i + 6], want, atol=1e-9)
            assert np.allclose(sig["u"][0, i], want, atol=1e-9)
        assert ctrl.poses_ok(x[None, :]).tolist() == [True]


def test_signals_many_with_the_internal_force_match_each_instant() -> None:
    ctrl = controller(internal_force=tuple(np.linspace(-3, 3, 18)))
    f = ctrl.start(0.0, X0, SEG)
    times = np.array([0.02, 0.05, 0.08, 0.1])
    xs = np.array([inside_state(ctrl, f, float(t), seed) for seed, t in enumerate(times)])
    many = ctrl.signals_many(times, xs, f)
    for k, t in enumerate(times):
        one = ctrl.signals(float(t), xs[k], f)
        assert one is not None
        assert np.allclose(many["u"][k], one.u, rtol=1e-12, atol=1e-12)
        assert np.allclose(many["torque"][k], one.torque, rtol=1e-12, atol=1e-12)
