"""The coupled plant: parameters, coupled terms, physics identities, energy, Jacobian.

Physics is checked against quantities computed independently of the plant's coupled terms:
the bodies' kinetic and potential energy (direct formulas), the Euler-Lagrange equations
by finite differences of those energies, and physical power/wrench balances.
"""

from __future__ import annotations

import doctest
import math
from collections.abc import Callable
from dataclasses import replace
from functools import partial

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sim.model.params
import sim.plants.plant
from sim.errors import KinematicSingularityError, ParameterError, StateError
from sim.model.kinematics import FloatArray, Grasp, euler_rate_jacobian, grasp_state, net_wrench
from sim.model.params import (
    Agent,
    CoupledSystem,
    RigidObject,
    SinusoidalDisturbance,
    SmoothUncertainty,
    paper_rod_initial_state,
    paper_rod_system,
)
from sim.plants.plant import CoupledPlant

H = 1e-6
RTOL = 1e-6

SYSTEM = paper_rod_system(seed=11)
PLANT = CoupledPlant(SYSTEM)
CONSERVATIVE = CoupledPlant(SYSTEM.conservative())

# The paper's platform positions (m) and headings (rad), for the geometry check.
PLATFORMS = (((1.06, 2.0), 0.0), ((2.14, 2.0), math.pi), ((1.6, 2.34), -math.pi / 2))


def random_state(rng: np.random.Generator, speed: float = 0.5) -> FloatArray:
    """A state near the paper's start: any yaw, roll and pitch within +/-0.5 rad."""
    position = paper_rod_initial_state()[:3] + rng.normal(0.0, 0.3, 3)
    angles = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)])
    return np.concatenate([position, angles, rng.normal(0.0, speed, 6)])


def central(
    f: Callable[[FloatArray], object], x: FloatArray, d: FloatArray, h: float = H
) -> FloatArray:
    return np.asarray((np.asarray(f(x + h * d)) - np.asarray(f(x - h * d))) / (2 * h))


def gradient(f: Callable[[FloatArray], float], x: FloatArray, idx: range) -> FloatArray:
    return np.array([float(central(f, x, np.eye(x.size)[k])) for k in idx])


def test_doctests() -> None:
    assert doctest.testmod(sim.plants.plant, optionflags=doctest.ELLIPSIS).failed == 0
    assert doctest.testmod(sim.model.params, optionflags=doctest.ELLIPSIS).failed == 0


# --- parameters ------------------------------------------------------------------------


def test_paper_rod_values() -> None:
    rod, agents = SYSTEM.payload, SYSTEM.agents
    assert rod.mass == 1.0
    assert [a.translational_mass for a in agents] == [(6, 6, 2), (5, 5, 1.5), (4, 4, 1.2)]
    assert SYSTEM.load_shares == (0.5, 0.35, 0.15)
    assert [a.grasp.offset for a in agents] == [(-0.2, 0, 0), (0.2, 0, 0), (0, 0, 0)]
    assert [a.grasp.angle_offset[2] for a in agents] == [0.0, math.pi, -math.pi / 2]
    # Each grasp lies between its platform and the rod centre, and the end-effector x axis
    # points from the platform towards the grasp, as the platform headings say.
    x0 = paper_rod_initial_state()
    centre = x0[:2]
    for agent, (platform, heading) in zip(agents, PLATFORMS, strict=True):
        gs = grasp_state(x0[:6], x0[6:], agent.grasp)
        to_grasp = gs.pose[:2] - np.array(platform)
        assert np.linalg.norm(to_grasp) <= np.linalg.norm(centre - np.array(platform)) + 1e-12
        axis = gs.rotation[:2, 0]
        assert np.allclose(axis, [math.cos(heading), math.sin(heading)], atol=1e-12)
        assert axis @ to_grasp > 0.0


def test_mass_matrix_at_the_start() -> None:
    tm = PLANT.terms(0.0, paper_rod_initial_state())
    assert np.allclose(tm.mass[:3, :3], np.diag([16.0, 16.0, 5.7]))
    assert np.allclose(tm.mass, tm.mass.T)
    assert np.all(np.linalg.eigvalsh(tm.mass) > 0.0)


def test_disturbances_are_seeded() -> None:
    assert paper_rod_system(5) == paper_rod_system(5)
    assert paper_rod_system(5) != paper_rod_system(6)
    assert paper_rod_system(np.random.SeedSequence(3)) == paper_rod_system(3)
    for w in [SYSTEM.payload.disturbance] + [a.disturbance for a in SYSTEM.agents]:
        amp, freq = np.array(w.amplitude), np.array(w.frequency)
        assert np.all((amp[:3] >= 0.3) & (amp[:3] <= 1.0))
        assert np.all((amp[3:] >= 0.02) & (amp[3:] <= 0.05))
        assert np.all((freq >= 0.5) & (freq <= 2.0))
        ts = np.linspace(0.0, 20.0, 201)
        values = np.array([w(t) for t in ts])
        assert np.all(np.abs(values) <= amp + 1e-15)
    w = SinusoidalDisturbance((1, 0, 0, 0, 0, 0), (2.0, 0, 0, 0, 0, 0), (0.5, 0, 0, 0, 0, 0))
    assert w(0.3)[0] == pytest.approx(math.sin(2.0 * 0.3 + 0.5))


def agent(**changes: object) -> Agent:
    base = {
        "grasp": Grasp(),
        "translational_mass": (1.0, 1.0, 1.0),
        "rotational_inertia": (0.1, 0.1, 0.1),
        "gravity_mass": 1.0,
    }
    base.update(changes)
    return Agent(**base)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: RigidObject(-1.0, (1, 1, 1)), "mass"),
        (lambda: RigidObject("heavy", (1, 1, 1)), "mass"),  # type: ignore[arg-type]
        (lambda: RigidObject(1.0, (1, 1)), "inertia"),
        (lambda: RigidObject(1.0, (1, 1, 0)), "inertia"),
        (lambda: RigidObject(1.0, (0.1, 0.1, 1.0)), "inertia"),  # triangle inequality
        (lambda: agent(translational_mass=(1.0, 0.0, 1.0)), "translational_mass"),
        (lambda: agent(translational_mass="heavy"), "translational_mass"),
        (lambda: CoupledPlant(SYSTEM, pitch_limit=math.pi / 2), "pitch_limit"),
        (lambda: agent(rotational_inertia=(1.0, 1.0, float("nan"))), "rotational_inertia"),
        (lambda: agent(gravity_mass=-0.1), "gravity_mass"),
        (lambda: agent(linear_damping=(1.0, -1.0, 0.0)), "linear_damping"),
        (lambda: agent(angular_damping=float("inf")), "angular_damping"),
        (lambda: agent(load_share=1.5), "load_share"),
        (lambda: agent(grasp=(0.0, 0.0, 0.0)), "grasp"),
        (lambda: SmoothUncertainty(speed_scale=0.0), "speed_scale"),
        (lambda: SmoothUncertainty(force_gain=(1.0, 2.0)), "force_gain"),
        (lambda: SinusoidalDisturbance(amplitude=(-1, 0, 0, 0, 0, 0)), "amplitude"),
        (lambda: SinusoidalDisturbance(frequency=(0, 0, 0)), "frequency"),
        (lambda: SinusoidalDisturbance.from_seed(0, force_amplitude=(1.0, 0.5)), "force_amplitude"),
        (lambda: CoupledSystem(RigidObject(1, (1, 1, 1)), ()), "agents"),
        (lambda: CoupledSystem(RigidObject(1, (1, 1, 1)), (agent(),), gravity=-9.81), "gravity"),
        (
            lambda: CoupledSystem(
                RigidObject(1, (1, 1, 1)), (agent(load_share=0.5), agent(load_share=0.4))
            ),
            "agents.load_share",
        ),
        (
            lambda: CoupledSystem(RigidObject(1, (1, 1, 1)), (agent(load_share=1.0), agent())),
            "agents.load_share",
        ),
    ],
)
def test_parameter_validation_names_the_field(build: Callable[[], object], field: str) -> None:
    with pytest.raises(ParameterError) as info:
        build()
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")


def test_equal_load_shares_by_default_and_conversion() -> None:
    agents = [agent(), agent(), agent(), agent()]
    system = CoupledSystem(RigidObject(2, [1, 1, 1]), agents)  # type: ignore[arg-type]
    assert system.load_shares == (0.25,) * 4
    assert isinstance(system.agents, tuple)
    assert system.payload.inertia == (1.0, 1.0, 1.0)


# --- coupled terms -----------------------------------------------------------------------


def test_kinetic_energy_matches_the_coupled_mass_matrix() -> None:
    rng = np.random.default_rng(0)
    for _ in range(10):
        x = random_state(rng)
        tm = PLANT.terms(0.0, x)
        assert np.allclose(tm.mass, tm.mass.T, atol=1e-13)
        assert np.all(np.linalg.eigvalsh(tm.mass) > 0.0)
        assert 0.5 * x[6:] @ tm.mass @ x[6:] == pytest.approx(PLANT.kinetic_energy(x), rel=1e-12)


def test_mass_derivative_minus_twice_coriolis_is_skew() -> None:
    rng = np.random.default_rng(1)
    for _ in range(8):
        x = random_state(rng)
        direction = np.concatenate([x[6:], np.zeros(6)])  # M~ depends on the pose only
        m_dot = central(lambda s: PLANT.terms(0.0, s).mass, x, direction)
        n = m_dot - 2.0 * PLANT.terms(0.0, x).coriolis
        assert np.allclose(n, -n.T, atol=RTOL * max(1.0, float(np.abs(m_dot).max())))


def mass_form(v: FloatArray) -> Callable[[FloatArray], float]:
    """``x -> v^T M~(x) v``."""
    return lambda s: float(v @ PLANT.terms(0.0, s).mass @ v)


def test_coriolis_matches_christoffel_form() -> None:
    # C~ x_dot = M~_dot x_dot - 1/2 grad_x (x_dot^T M~(x) x_dot), all by finite differences.
    rng = np.random.default_rng(2)
    for _ in range(6):
        x = random_state(rng)
        v = x[6:]
        m_dot = central(lambda s: PLANT.terms(0.0, s).mass, x, np.concatenate([v, np.zeros(6)]))
        grad = gradient(mass_form(v), x, range(6))
        expected = m_dot @ v - 0.5 * grad
        assert np.allclose(PLANT.terms(0.0, x).coriolis @ v, expected, rtol=RTOL, atol=RTOL)


def test_gravity_is_the_potential_gradient() -> None:
    rng = np.random.default_rng(3)
    for _ in range(6):
        x = random_state(rng)
        grad = gradient(PLANT.potential_energy, x, range(6))
        assert np.allclose(PLANT.terms(0.0, x).gravity, grad, rtol=RTOL, atol=RTOL)
        rest = np.concatenate([x[:6], np.zeros(6)])
        assert np.allclose(CONSERVATIVE.terms(0.0, rest).bias, grad, rtol=RTOL, atol=RTOL)


def test_friction_and_disturbance_map_physical_wrenches() -> None:
    rng = np.random.default_rng(4)
    x, t = random_state(rng), 1.3
    tm = PLANT.terms(t, x)
    omega = euler_rate_jacobian(x[3:6]) @ x[9:]
    power = 0.0
    w_o = SYSTEM.payload.disturbance(t)
    force, torque = w_o[:3].copy(), w_o[3:].copy()
    for a in SYSTEM.agents:
        gs = grasp_state(x[:6], x[6:], a.grasp)
        v, unc = gs.velocity[:3], a.uncertainty
        f_fr = np.array(a.linear_damping) * v + np.array(unc.force_gain) * np.tanh(v / 0.1)
        t_fr = a.angular_damping * omega + np.array(unc.torque_gain) * np.tanh(omega / 0.2)
        power += v @ f_fr + omega @ t_fr
        w_i = a.disturbance(t)
        force += w_i[:3]
        torque += w_i[3:] + np.cross(gs.lever, w_i[:3])
    assert x[6:] @ tm.friction == pytest.approx(power, rel=1e-12)
    assert power > 0.0  # dissipative
    expected = np.concatenate([force, euler_rate_jacobian(x[3:6]).T @ torque])
    assert np.allclose(tm.disturbance, expected)
    assert np.allclose(tm.bias, tm.gravity + tm.friction)


def test_conservative_system_has_no_dissipation() -> None:
    x = random_state(np.random.default_rng(5))
    tm = CONSERVATIVE.terms(2.0, x)
    assert np.array_equal(tm.friction, np.zeros(6))
    assert np.array_equal(tm.disturbance, np.zeros(6))
    assert CONSERVATIVE.system.load_shares == SYSTEM.load_shares


def test_net_wrench_is_g_transpose_u() -> None:
    rng = np.random.default_rng(6)
    x, u = random_state(rng), rng.normal(0.0, 3.0, 18)
    expected = PLANT.grasp_matrix(x).T @ u
    assert np.allclose(PLANT.net_wrench(x, u), expected)
    assert np.allclose(PLANT.net_wrench(x, u), net_wrench(x[:6], SYSTEM.grasps, u))
    assert np.allclose(PLANT.terms(0.0, x).grasp.T @ u, expected)


# --- the dynamics ---------------------------------------------------------------------------


def test_rhs_equals_the_paper_form() -> None:
    # rhs runs the Newton-Euler form; it must equal M~^{-1} (G^T u - C~ x_dot - h~ - w~).
    rng = np.random.default_rng(12)
    for t in (0.0, 1.7, 4.2):
        x, u = random_state(rng), rng.normal(0.0, 3.0, 18)
        tm = PLANT.terms(t, x)
        force = tm.grasp.T @ u - tm.coriolis @ x[6:] - tm.bias - tm.disturbance
        expected = np.concatenate([x[6:], np.linalg.solve(tm.mass, force)])
        assert np.allclose(PLANT.rhs(t, x, u), expected, rtol=1e-11, atol=1e-11)


def test_rhs_satisfies_euler_lagrange_of_the_body_energies() -> None:
    # d/dt dT/dq_dot - dT/dq + dU/dq = G^T u, with T and U from the direct body formulas.
    rng = np.random.default_rng(7)
    plant = CONSERVATIVE
    for _ in range(4):
        x, u = random_state(rng), rng.normal(0.0, 3.0, 18)
        xdot = plant.rhs(0.0, x, u)

        def momentum(s: FloatArray) -> FloatArray:
            # T is quadratic in the velocities: a unit central difference is exact.
            return np.array(
                [float(central(plant.kinetic_energy, s, e, h=1.0)) for e in np.eye(12)[6:]]
            )

        dp_dt = central(momentum, x, xdot, h=1e-4)
        d_t = gradient(plant.kinetic_energy, x, range(6))
        d_u = gradient(plant.potential_energy, x, range(6))
        residual = dp_dt - d_t + d_u - plant.net_wrench(x, u)
        assert np.allclose(residual, 0.0, atol=1e-7 * max(1.0, float(np.abs(d_u).max())))


def test_power_balance_with_every_term() -> None:
    # dE/dt along the flow = x_dot^T (G^T u - G^T f - w~): gravity is conservative and
    # C~ does no work.
    rng = np.random.default_rng(8)
    for t in (0.0, 2.7):
        x, u = random_state(rng), rng.normal(0.0, 3.0, 18)
        xdot = PLANT.rhs(t, x, u)
        de_dt = float(central(PLANT.energy, x, xdot, h=1e-5))
        tm = PLANT.terms(t, x)
        power = x[6:] @ (tm.grasp.T @ u - tm.friction - tm.disturbance)
        assert de_dt == pytest.approx(power, rel=1e-6, abs=1e-7)


def test_free_fall_is_uniform() -> None:
    # Every weight is proportional to its vertical mass, so at rest everything drops at g.
    x = paper_rod_initial_state()
    assert np.allclose(CONSERVATIVE.rhs(0.0, x)[6:], [0, 0, -9.81, 0, 0, 0], atol=1e-12)


def test_energy_is_conserved_in_free_motion() -> None:
    x0 = paper_rod_initial_state() + np.array(
        [0, 0, 0, 0.1, -0.05, 0.2, 0.3, -0.2, 1.0, 0.6, -0.4, 0.9]
    )
    sol = solve_ivp(
        lambda t, x: CONSERVATIVE.rhs(t, x),
        (0.0, 2.0),
        x0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
        dense_output=False,
        t_eval=np.linspace(0.0, 2.0, 21),
    )
    assert sol.success
    assert np.abs(sol.y[4]).max() < 1.0  # the pitch stays well inside the guard
    assert np.ptp(sol.y[3:6], axis=1).max() > 0.5  # and the rod really tumbles
    energies = np.array([CONSERVATIVE.energy(x) for x in sol.y.T])
    kinetic = CONSERVATIVE.kinetic_energy(x0)
    assert np.abs(energies - energies[0]).max() < 1e-9 * kinetic


def test_energy_decays_with_friction() -> None:
    quiet = replace(
        SYSTEM,
        payload=replace(SYSTEM.payload, disturbance=SinusoidalDisturbance()),
        agents=tuple(replace(a, disturbance=SinusoidalDisturbance()) for a in SYSTEM.agents),
    )
    plant = CoupledPlant(quiet)
    x0 = random_state(np.random.default_rng(9), speed=0.4)
    sol = solve_ivp(
        lambda t, x: plant.rhs(t, x),
        (0.0, 1.0),
        x0,
        method="DOP853",
        rtol=1e-9,
        atol=1e-9,
        t_eval=np.linspace(0.0, 1.0, 11),
    )
    energies = np.array([plant.energy(x) for x in sol.y.T])
    assert np.all(np.diff(energies) < 0.0)


def test_analytic_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(10)
    for t in (0.0, 0.8, 3.1):
        x, u = random_state(rng), rng.normal(0.0, 3.0, 18)
        fd = np.column_stack([central(partial(PLANT.rhs, t, u=u), x, e) for e in np.eye(12)])
        jac = PLANT.jacobian(t, x, u)
        assert np.allclose(jac, fd, rtol=RTOL, atol=RTOL * float(np.abs(fd).max()))
        assert np.array_equal(jac[:, :3], np.zeros((12, 3)))


def test_input_matrix() -> None:
    rng = np.random.default_rng(11)
    x, u = random_state(rng), rng.normal(0.0, 3.0, 18)
    b = PLANT.input_matrix(x)
    fd = np.column_stack([central(lambda s: PLANT.rhs(0.4, x, s), u, e) for e in np.eye(18)])
    assert np.allclose(b, fd, rtol=RTOL, atol=RTOL)
    assert np.allclose(PLANT.rhs(0.4, x, u) - PLANT.rhs(0.4, x), b @ u)


def test_guards_and_bad_shapes() -> None:
    tilted = paper_rod_initial_state()
    tilted[4] = math.radians(85.0)
    for call in (PLANT.rhs, PLANT.jacobian):
        with pytest.raises(KinematicSingularityError):
            call(0.0, tilted)
    rolled = paper_rod_initial_state()
    rolled[3] = math.radians(83.0)  # fine for the rod, gimbal lock for agent 3's frame
    with pytest.raises(KinematicSingularityError) as info:
        PLANT.rhs(0.0, rolled)
    assert info.value.frame == "end-effector"
    assert math.isfinite(PLANT.energy(tilted))  # energy needs no inversion
    with pytest.raises(StateError, match="12 finite"):
        PLANT.rhs(0.0, np.zeros(11))
    with pytest.raises(StateError, match="18 finite"):
        PLANT.rhs(0.0, paper_rod_initial_state(), np.zeros(6))
    with pytest.raises(StateError):
        PLANT.rhs(0.0, np.full(12, np.nan))
