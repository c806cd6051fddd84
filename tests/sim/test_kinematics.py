"""Rigid-grasp kinematics: rotations, J_O and its inverse/derivatives, grasps, J_Oi and G.

Every derivative is checked against central finite differences.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import sim.errors
import sim.model.kinematics
from sim.errors import KinematicSingularityError, ParameterError, StateError
from sim.model.kinematics import (
    PITCH_LIMIT,
    FloatArray,
    Grasp,
    check_pitch,
    end_effector_frame,
    end_effector_pose,
    euler_from_rotation,
    euler_rate_jacobian,
    euler_rate_jacobian_dot,
    euler_rate_jacobian_inv,
    euler_rate_jacobian_partials,
    euler_rate_jacobian_second_partials,
    grasp_matrix,
    grasp_state,
    net_wrench,
    object_to_agent_jacobian,
    object_to_agent_jacobian_dot,
    rotation,
    rotation_partials,
    skew,
)

H = 1e-6
RTOL = 1e-6

# The paper's rod grasps: ends and centre, yaw offsets 0, pi, -pi/2.
PAPER_GRASPS = (
    Grasp((-0.2, 0.0, 0.0), (0.0, 0.0, 0.0)),
    Grasp((0.2, 0.0, 0.0), (0.0, 0.0, math.pi)),
    Grasp((0.0, 0.0, 0.0), (0.0, 0.0, -math.pi / 2)),
)
# A grasp with every kind of offset, to exercise the general case.
ODD_GRASP = Grasp((0.1, -0.05, 0.03), (0.3, -0.2, 2.5))
ALL_GRASPS = (*PAPER_GRASPS, ODD_GRASP)
PAPER_POSE = np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0])


def random_angles(rng: np.random.Generator, pitch: float = 0.9) -> FloatArray:
    return np.array([rng.uniform(-3, 3), rng.uniform(-pitch, pitch), rng.uniform(-3, 3)])


def random_pose(rng: np.random.Generator) -> FloatArray:
    # Roll and pitch small enough that every end-effector frame passes the guard too.
    eta = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)])
    return np.concatenate([rng.normal(0.0, 1.0, 3), eta])


def central(f: object, x: FloatArray, d: FloatArray) -> FloatArray:
    """Central difference of ``f`` at ``x`` along ``d``."""
    assert callable(f)
    return np.asarray((f(x + H * d) - f(x - H * d)) / (2 * H))


def close(a: FloatArray, b: FloatArray, scale: float = 1.0) -> bool:
    return bool(np.allclose(a, b, rtol=RTOL, atol=RTOL * scale))


def test_doctests() -> None:
    for module in (sim.model.kinematics, sim.errors):
        assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


def test_skew_is_cross_product() -> None:
    a, b = np.array([0.3, -1.2, 2.0]), np.array([1.5, 0.2, -0.7])
    assert np.allclose(skew(a) @ b, np.cross(a, b))
    assert np.allclose(skew(a), -skew(a).T)


def test_rotation_is_zyx_roll_pitch_yaw() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        eta = random_angles(rng, pitch=1.5)
        r = rotation(eta)
        expected = Rotation.from_euler("ZYX", [eta[2], eta[1], eta[0]]).as_matrix()
        assert np.allclose(r, expected, atol=1e-14)
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_rotation_partials_match_finite_differences() -> None:
    rng = np.random.default_rng(1)
    for _ in range(10):
        eta = random_angles(rng)
        d = rotation_partials(eta)
        for k in range(3):
            assert close(d[k], central(rotation, eta, np.eye(3)[k]))


def test_j_o_maps_euler_rates_to_angular_velocity() -> None:
    # S(omega) = R_dot R^T, R_dot by central differences along eta_dot.
    rng = np.random.default_rng(2)
    for _ in range(20):
        eta, eta_dot = random_angles(rng), rng.normal(0.0, 1.0, 3)
        r_dot = central(rotation, eta, eta_dot)
        omega = euler_rate_jacobian(eta) @ eta_dot
        assert close(r_dot @ rotation(eta).T, skew(omega))


def test_j_o_inverse_and_determinant() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        eta = random_angles(rng, pitch=PITCH_LIMIT)
        j = euler_rate_jacobian(eta)
        assert np.allclose(euler_rate_jacobian_inv(eta) @ j, np.eye(3), atol=1e-12)
        assert np.linalg.det(j) == pytest.approx(math.cos(eta[1]))


def test_j_o_inverse_matches_finite_differences_of_rotation() -> None:
    # eta_dot = J^{-1} omega reproduces the rotation rate S(omega) R.
    rng = np.random.default_rng(4)
    eta, omega = random_angles(rng), rng.normal(0.0, 1.0, 3)
    eta_dot = euler_rate_jacobian_inv(eta) @ omega
    assert close(central(rotation, eta, eta_dot), skew(omega) @ rotation(eta))


def test_j_o_partials_second_partials_and_time_derivative() -> None:
    rng = np.random.default_rng(5)
    for _ in range(10):
        eta, eta_dot = random_angles(rng), rng.normal(0.0, 1.0, 3)
        d1, d2 = euler_rate_jacobian_partials(eta), euler_rate_jacobian_second_partials(eta)
        for k in range(3):
            e = np.eye(3)[k]
            assert close(d1[k], central(euler_rate_jacobian, eta, e))
            assert close(d2[:, k], central(euler_rate_jacobian_partials, eta, e))
        assert np.allclose(d2, d2.transpose(1, 0, 2, 3))
        assert close(
            euler_rate_jacobian_dot(eta, eta_dot), central(euler_rate_jacobian, eta, eta_dot)
        )


def test_pitch_guard() -> None:
    check_pitch(np.array([0.0, PITCH_LIMIT, 0.0]))
    check_pitch(np.array([2.0, -PITCH_LIMIT, -3.0]))
    euler_rate_jacobian_inv(np.array([0.0, math.radians(79.99), 0.0]))
    for pitch in (math.radians(80.01), -math.radians(85.0), math.pi, float("nan")):
        with pytest.raises(KinematicSingularityError, match="pitch") as info:
            euler_rate_jacobian_inv(np.array([0.0, pitch, 0.0]))
        assert info.value.frame == "object"
    with pytest.raises(KinematicSingularityError):
        check_pitch(np.array([0.0, 0.5, 0.0]), limit=0.4)
    # The guard is a SimulationError and names the limit.
    with pytest.raises(sim.errors.SimulationError, match=r"80\.0 deg"):
        check_pitch(np.array([0.0, 1.5, 0.0]))


@settings(max_examples=60, deadline=None)
@given(
    phi=st.floats(-math.pi + 1e-6, math.pi),
    theta=st.floats(-1.5, 1.5),
    psi=st.floats(-math.pi + 1e-6, math.pi),
)
def test_euler_round_trip(phi: float, theta: float, psi: float) -> None:
    eta = np.array([phi, theta, psi])
    assert np.allclose(euler_from_rotation(rotation(eta)), eta, atol=1e-9)
    assert np.allclose(euler_from_rotation(rotation(eta), eta), eta, atol=1e-9)


def test_euler_branch_nearest_reference() -> None:
    r = rotation(np.array([0.2, 0.3, 0.4]))
    shifted = euler_from_rotation(r, np.array([0.2 + 2 * math.pi, 0.3, 0.4 - 4 * math.pi]))
    assert np.allclose(shifted, [0.2 + 2 * math.pi, 0.3, 0.4 - 4 * math.pi])
    # The other ZYX solution, chosen when the reference sits on it.
    other = euler_from_rotation(r, np.array([0.2 + math.pi, math.pi - 0.3, 0.4 + math.pi]))
    assert np.allclose(other, [0.2 + math.pi, math.pi - 0.3, 0.4 + math.pi])
    assert np.allclose(rotation(other), r)


def test_agent_two_yaw_stays_at_pi_at_the_paper_pose() -> None:
    # Yaw offset pi sits on atan2's cut: the end-effector yaw must read pi, not -pi,
    # and must not jump when the object yaws slightly either way.
    g2 = PAPER_GRASPS[1]
    assert end_effector_pose(PAPER_POSE, g2)[5] == pytest.approx(math.pi, abs=1e-15)
    for yaw in (-1e-9, -1e-15, 0.0, 1e-15, 1e-9):
        pose = PAPER_POSE + np.array([0, 0, 0, 0, 0, yaw])
        assert end_effector_pose(pose, g2)[5] == pytest.approx(math.pi + yaw, abs=1e-14)
    # Far from the reference the shift follows the object: 2 pi + pi after a full turn.
    pose = PAPER_POSE + np.array([0, 0, 0, 0, 0, 2 * math.pi])
    assert end_effector_pose(pose, g2)[5] == pytest.approx(3 * math.pi)


def test_grasp_frames_at_the_paper_pose() -> None:
    points = [end_effector_frame(PAPER_POSE, g)[0] for g in PAPER_GRASPS]
    assert np.allclose(points, [[1.4, 2.0, 0.44], [1.8, 2.0, 0.44], [1.6, 2.0, 0.44]])
    for g in PAPER_GRASPS:
        assert np.allclose(end_effector_frame(PAPER_POSE, g)[1], g.rotation)
        assert np.allclose(end_effector_pose(PAPER_POSE, g)[3:], g.angle_offset)


def test_grasp_is_rigid_not_additive() -> None:
    # R_Ei = R_O Rbar_i; the paper's eta_O + alpha_i is a different frame once the object
    # rolls, so the end-effector angles are read back from the rotation instead.
    pose = np.array([0.0, 0.0, 0.0, 0.3, 0.0, 0.0])
    g3 = PAPER_GRASPS[2]
    p_e, r_e = end_effector_frame(pose, g3)
    assert np.allclose(r_e, rotation(pose[3:]) @ rotation(np.array(g3.angle_offset)))
    additive = pose[3:] + np.array(g3.angle_offset)
    assert not np.allclose(rotation(additive), r_e, atol=1e-3)
    eta_e = end_effector_pose(pose, g3)[3:]
    assert np.allclose(rotation(eta_e), r_e)
    assert eta_e[1] == pytest.approx(0.3)  # the object's roll is agent 3's pitch
    # Offsets: p_E = p_O + R_O r, constant distance from the centre.
    pose = random_pose(np.random.default_rng(6))
    p_e, _ = end_effector_frame(pose, ODD_GRASP)
    assert np.linalg.norm(p_e - pose[:3]) == pytest.approx(np.linalg.norm(ODD_GRASP.offset))


def test_grasp_validation() -> None:
    with pytest.raises(ParameterError, match="offset") as info:
        Grasp((0.1, 0.2), (0.0, 0.0, 0.0))  # type: ignore[arg-type]
    assert info.value.field == "offset"
    with pytest.raises(ParameterError) as info:
        Grasp((0.0, 0.0, 0.0), (0.0, float("inf"), 0.0))
    assert info.value.field == "angle_offset"
    with pytest.raises(StateError, match="shape"):
        end_effector_pose(np.zeros(5), ODD_GRASP)
    with pytest.raises(StateError, match="non-finite"):
        end_effector_pose(np.array([0, 0, np.nan, 0, 0, 0]), ODD_GRASP)


@pytest.mark.parametrize("grasp", ALL_GRASPS, ids=["agent1", "agent2", "agent3", "odd"])
def test_j_oi_matches_finite_differences(grasp: Grasp) -> None:
    rng = np.random.default_rng(7)
    for _ in range(8):
        pose, rate = random_pose(rng), rng.normal(0.0, 1.0, 6)
        jac = object_to_agent_jacobian(pose, grasp)
        assert close(jac @ rate, central(lambda x: end_effector_pose(x, grasp), pose, rate), 5.0)
        jac_dot = object_to_agent_jacobian_dot(pose, rate, grasp)
        fd = central(lambda x: object_to_agent_jacobian(x, grasp), pose, rate)
        assert close(jac_dot, fd, 5.0)


@pytest.mark.parametrize("grasp", ALL_GRASPS, ids=["agent1", "agent2", "agent3", "odd"])
def test_grasp_state_is_consistent(grasp: Grasp) -> None:
    rng = np.random.default_rng(8)
    pose, rate = random_pose(rng), rng.normal(0.0, 1.0, 6)
    gs = grasp_state(pose, rate, grasp)
    assert np.allclose(gs.velocity, gs.jacobian @ rate)
    # Rigid grasp: same angular velocity for the end effector and the object.
    omega = euler_rate_jacobian(pose[3:]) @ rate[3:]
    assert np.allclose(gs.euler_jacobian @ gs.velocity[3:], omega)
    assert np.allclose(gs.euler_jacobian_inv @ gs.euler_jacobian, np.eye(3))
    assert np.allclose(gs.pose, end_effector_pose(pose, grasp))
    # Translational part: p_E_dot = p_O_dot + omega x rho.
    assert np.allclose(gs.velocity[:3], rate[:3] + np.cross(omega, gs.lever))
    det = math.cos(pose[4]) / math.cos(gs.pose[4])
    assert np.linalg.det(gs.jacobian) == pytest.approx(det)


def test_grasp_matrix_and_net_wrench() -> None:
    rng = np.random.default_rng(9)
    pose = random_pose(rng)
    big_g = grasp_matrix(pose, ALL_GRASPS)
    assert big_g.shape == (24, 6)
    for i, g in enumerate(ALL_GRASPS):
        assert np.array_equal(big_g[6 * i : 6 * i + 6], object_to_agent_jacobian(pose, g))
    # u_i = [f_i; J_Ei^T tau_i] gives the physical net wrench about p_O in Euler duals.
    forces, torques = rng.normal(0.0, 1.0, (4, 3)), rng.normal(0.0, 1.0, (4, 3))
    u = np.concatenate(
        [
            np.concatenate([f, grasp_state(pose, np.zeros(6), g).euler_jacobian.T @ tau])
            for f, tau, g in zip(forces, torques, ALL_GRASPS, strict=True)
        ]
    )
    levers = [end_effector_frame(pose, g)[0] - pose[:3] for g in ALL_GRASPS]
    torque = sum(tau + np.cross(r, f) for tau, r, f in zip(torques, levers, forces, strict=True))
    expected = np.concatenate([forces.sum(axis=0), euler_rate_jacobian(pose[3:]).T @ torque])
    assert np.allclose(net_wrench(pose, ALL_GRASPS, u), expected)
    assert np.allclose(net_wrench(pose, ALL_GRASPS, u), big_g.T @ u)
    with pytest.raises(StateError):
        net_wrench(pose, ALL_GRASPS, u[:-1])


def test_end_effector_guard_fires_before_the_object_guard() -> None:
    # Agent 3 (yaw offset -pi/2) sees the object's roll as pitch: at 83 deg roll the object
    # is fine but agent 3's frame is near gimbal lock.
    pose = np.array([0.0, 0.0, 0.0, math.radians(83.0), 0.0, 0.0])
    object_to_agent_jacobian(pose, PAPER_GRASPS[0])
    with pytest.raises(KinematicSingularityError) as info:
        object_to_agent_jacobian(pose, PAPER_GRASPS[2])
    assert info.value.frame == "end-effector"
    with pytest.raises(KinematicSingularityError) as info:
        object_to_agent_jacobian(np.array([0, 0, 0, 0, 1.5, 0.0]), PAPER_GRASPS[0])
    assert info.value.frame == "object"
