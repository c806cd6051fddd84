"""Rigid-grasp kinematics of the object and the end effectors.

Poses are ``x = [p; eta]`` in R^6: a position ``p`` (m, inertial frame) and roll-pitch-yaw
Euler angles ``eta = (phi, theta, psi)`` (rad), composed as ``R = Rz(psi) Ry(theta) Rx(phi)``
(ZYX). ZYX is singular at ``theta = +/-pi/2``, away from the paper's start ``eta = 0``
(ZYZ would be singular exactly there). Every function that inverts ``J(eta)`` checks the
pitch against :data:`PITCH_LIMIT` and raises
:class:`~sim.errors.KinematicSingularityError` beyond it.

Angular velocity in the inertial frame is ``omega = J(eta) eta_dot``.

A grasp is rigid: the end effector ``E_i`` sits at ``p_Ei = p_O + R_O r_i`` with
``R_Ei = R_O Rbar_i``, ``r_i`` the grasp point in the object frame and ``Rbar_i = R(alpha_i)``
a constant rotation. The paper writes ``eta_Ei = eta_O + alpha_i``; that is the same only
when ``R(eta_O + alpha_i) = R(eta_O) R(alpha_i)``, which fails in general (for example a
rolled object and a yaw offset), so here ``eta_Ei`` is read back from ``R_Ei`` on the branch
nearest ``eta_O + alpha_i``.

>>> import numpy as np
>>> g = Grasp(offset=(0.2, 0.0, 0.0), angle_offset=(0.0, 0.0, np.pi))
>>> x_e = end_effector_pose(np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0]), g)
>>> np.round(x_e, 6).tolist()
[1.8, 2.0, 0.44, 0.0, 0.0, 3.141593]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from sim.errors import KinematicSingularityError, ParameterError, StateError

__all__ = [
    "PITCH_LIMIT",
    "FloatArray",
    "Grasp",
    "GraspState",
    "check_pitch",
    "cross",
    "end_effector_frame",
    "end_effector_pose",
    "euler_from_rotation",
    "euler_rate_jacobian",
    "euler_rate_jacobian_dot",
    "euler_rate_jacobian_inv",
    "euler_rate_jacobian_partials",
    "euler_rate_jacobian_second_partials",
    "grasp_matrix",
    "grasp_state",
    "net_wrench",
    "object_to_agent_jacobian",
    "object_to_agent_jacobian_dot",
    "rotation",
    "rotation_partials",
    "skew",
]

FloatArray = NDArray[np.float64]
"""Alias for a float64 numpy array."""

PITCH_LIMIT: float = math.radians(80.0)
"""Largest accepted ``|pitch|`` (rad), 80 deg: ``cos(theta) >= 0.17`` keeps ``J^{-1}`` tame."""

_TWO_PI = 2.0 * math.pi


def _vec(a: object, n: int, what: str) -> FloatArray:
    """``a`` as a finite float64 vector of length ``n``, or :class:`StateError`."""
    v = np.asarray(a, dtype=np.float64)
    if v.shape != (n,):
        raise StateError(f"{what} must have shape ({n},), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise StateError(f"{what} has non-finite entries: {v.tolist()}")
    return v


def skew(a: FloatArray) -> FloatArray:
    """The skew-symmetric ``S(a)`` with ``S(a) b = a x b``.

    >>> skew(np.array([1.0, 2.0, 3.0])) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    """
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]], dtype=np.float64)


def rotation(eta: FloatArray) -> FloatArray:
    """``R = Rz(psi) Ry(theta) Rx(phi)`` for ``eta = (phi, theta, psi)`` (rad).

    >>> np.round(rotation(np.array([0.0, 0.0, np.pi / 2])) @ [1.0, 0.0, 0.0], 12) + 0.0
    array([0., 1., 0.])
    """
    cf, sf = math.cos(eta[0]), math.sin(eta[0])
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    return np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ],
        dtype=np.float64,
    )


def _axis_rotations(eta: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    cf, sf = math.cos(eta[0]), math.sin(eta[0])
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    return rx, ry, rz


_EX = skew(np.array([1.0, 0.0, 0.0]))
_EY = skew(np.array([0.0, 1.0, 0.0]))
_EZ = skew(np.array([0.0, 0.0, 1.0]))


def rotation_partials(eta: FloatArray) -> FloatArray:
    """``dR/d eta_k`` stacked along the first axis, shape ``(3, 3, 3)`` (per rad)."""
    rx, ry, rz = _axis_rotations(eta)
    return np.stack([rz @ ry @ _EX @ rx, rz @ _EY @ ry @ rx, _EZ @ rz @ ry @ rx])


def euler_rate_jacobian(eta: FloatArray) -> FloatArray:
    """``J(eta)`` with ``omega = J(eta) eta_dot`` (inertial-frame angular velocity, rad/s).

    Its columns are the inertial-frame roll, pitch and yaw axes; ``det J = cos(theta)``.

    >>> euler_rate_jacobian(np.zeros(3)) + 0.0
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    return np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]], dtype=np.float64)


def check_pitch(eta: FloatArray, limit: float = PITCH_LIMIT, frame: str = "object") -> None:
    """Raise :class:`KinematicSingularityError` unless ``|pitch| <= limit`` (rad).

    The pitch is taken as given (no wrapping): a continuously integrated pitch cannot pass
    the guard without first crossing it.

    >>> check_pitch(np.array([0.0, math.radians(79.0), 0.0]))
    >>> check_pitch(np.array([0.0, math.radians(81.0), 0.0]))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    sim.errors.KinematicSingularityError: object pitch 81.000 deg is beyond ...
    """
    pitch = float(eta[1])
    if not abs(pitch) <= limit:
        raise KinematicSingularityError(frame, pitch, limit)


def euler_rate_jacobian_inv(
    eta: FloatArray, limit: float = PITCH_LIMIT, frame: str = "object"
) -> FloatArray:
    """``J(eta)^{-1}`` in closed form, after :func:`check_pitch`."""
    check_pitch(eta, limit, frame)
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    return np.array(
        [[cp / ct, sp / ct, 0.0], [-sp, cp, 0.0], [cp * st / ct, sp * st / ct, 1.0]],
        dtype=np.float64,
    )


def euler_rate_jacobian_partials(eta: FloatArray) -> FloatArray:
    """``dJ/d eta_k`` stacked along the first axis, shape ``(3, 3, 3)``; ``dJ/d phi = 0``."""
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    out = np.zeros((3, 3, 3))
    out[1] = [[-cp * st, 0.0, 0.0], [-sp * st, 0.0, 0.0], [-ct, 0.0, 0.0]]
    out[2] = [[-sp * ct, -cp, 0.0], [cp * ct, -sp, 0.0], [0.0, 0.0, 0.0]]
    return out


def euler_rate_jacobian_second_partials(eta: FloatArray) -> FloatArray:
    """``d^2 J / d eta_k d eta_l`` as an array indexed ``[k, l, :, :]``, shape ``(3, 3, 3, 3)``."""
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    out = np.zeros((3, 3, 3, 3))
    out[1, 1] = [[-cp * ct, 0.0, 0.0], [-sp * ct, 0.0, 0.0], [st, 0.0, 0.0]]
    out[1, 2] = [[sp * st, 0.0, 0.0], [-cp * st, 0.0, 0.0], [0.0, 0.0, 0.0]]
    out[2, 1] = out[1, 2]
    out[2, 2] = [[-cp * ct, sp, 0.0], [-sp * ct, -cp, 0.0], [0.0, 0.0, 0.0]]
    return out


def euler_rate_jacobian_dot(eta: FloatArray, eta_dot: FloatArray) -> FloatArray:
    """``dJ/dt = sum_k (dJ/d eta_k) eta_dot_k`` (1/s)."""
    return np.asarray(np.einsum("kij,k->ij", euler_rate_jacobian_partials(eta), eta_dot))


def _wrap_near(angle: float, reference: float) -> float:
    """``angle + 2 pi k`` nearest ``reference``."""
    return angle + _TWO_PI * round((reference - angle) / _TWO_PI)


def euler_from_rotation(rot: FloatArray, reference: FloatArray | None = None) -> FloatArray:
    """ZYX Euler angles ``(phi, theta, psi)`` (rad) of the rotation matrix ``rot``.

    Without ``reference`` the principal values are returned: ``theta`` in ``[-pi/2, pi/2]``,
    ``phi`` and ``psi`` in ``(-pi, pi]``. With ``reference`` the result is, of the two ZYX
    solutions ``(phi, theta, psi)`` and ``(phi + pi, pi - theta, psi + pi)`` with each angle
    shifted by a multiple of ``2 pi``, the one nearest ``reference`` (Euclidean distance).
    This keeps a yaw of ``pi`` at ``pi`` even where rounding puts ``atan2`` on ``-pi``.
    At gimbal lock (``cos(theta) = 0``) roll and yaw are not unique; callers guard first.

    >>> r = rotation(np.array([0.0, 0.0, np.pi]))
    >>> float(euler_from_rotation(r, np.array([0.0, 0.0, np.pi]))[2]) == math.pi
    True
    >>> float(euler_from_rotation(r, np.array([0.0, 0.0, -3.0]))[2]) == -math.pi
    True
    """
    phi = math.atan2(rot[2, 1], rot[2, 2])
    theta = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    psi = math.atan2(rot[1, 0], rot[0, 0])
    if reference is None:
        return np.array([phi, theta, psi])
    ref = (float(reference[0]), float(reference[1]), float(reference[2]))
    best: tuple[float, ...] = ()
    best_dist = math.inf
    for cand in ((phi, theta, psi), (phi + math.pi, math.pi - theta, psi + math.pi)):
        shifted = tuple(_wrap_near(c, r) for c, r in zip(cand, ref, strict=True))
        dist = math.dist(shifted, ref)
        if dist < best_dist:
            best, best_dist = shifted, dist
    return np.array(best)


def _finite_triple(values: Sequence[float], field: str) -> tuple[float, float, float]:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != (3,):
        raise ParameterError(field, f"must have 3 entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(field, f"must be finite, got {arr.tolist()}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class Grasp:
    """A rigid grasp: where and how end effector ``E_i`` holds the object.

    ``offset`` is ``r_i = p^O_{Ei/O}``, the grasp point in the object frame (m);
    ``angle_offset`` is ``alpha_i``, ZYX Euler angles (rad) of the constant relative rotation
    ``Rbar_i = R(alpha_i)``, so that ``R_Ei = R_O Rbar_i``.
    """

    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angle_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", _finite_triple(self.offset, "offset"))
        object.__setattr__(self, "angle_offset", _finite_triple(self.angle_offset, "angle_offset"))

    @property
    def rotation(self) -> FloatArray:
        """``Rbar_i = R(alpha_i)``, the end-effector frame in the object frame."""
        return rotation(np.array(self.angle_offset))


def end_effector_frame(pose: FloatArray, grasp: Grasp) -> tuple[FloatArray, FloatArray]:
    """``(p_Ei, R_Ei) = (p_O + R_O r_i, R_O Rbar_i)`` for the object pose ``[p_O; eta_O]``."""
    x = _vec(pose, 6, "object pose")
    r_o = rotation(x[3:])
    return x[:3] + r_o @ np.array(grasp.offset), r_o @ grasp.rotation


def end_effector_pose(pose: FloatArray, grasp: Grasp) -> FloatArray:
    """``x_Ei = [p_Ei; eta_Ei]`` (m, rad): ``eta_Ei`` from ``R_Ei`` nearest ``eta_O + alpha_i``."""
    p_e, r_e = end_effector_frame(pose, grasp)
    ref = np.asarray(pose, dtype=np.float64)[3:] + np.array(grasp.angle_offset)
    return np.concatenate([p_e, euler_from_rotation(r_e, ref)])


@dataclass(frozen=True)
class GraspState:
    """Kinematics of one rigid grasp at an object state (see :func:`grasp_state`)."""

    lever: FloatArray
    """``rho_i = R_O r_i = p_Ei - p_O`` (m, inertial frame)."""
    rotation: FloatArray
    """``R_Ei = R_O Rbar_i``."""
    pose: FloatArray
    """``x_Ei = [p_Ei; eta_Ei]`` (m, rad), ``eta_Ei`` nearest ``eta_O + alpha_i``."""
    velocity: FloatArray
    """``x_Ei_dot = J_Oi x_O_dot`` (m/s, rad/s)."""
    euler_jacobian: FloatArray
    """``J_Ei = J(eta_Ei)``."""
    euler_jacobian_inv: FloatArray
    """``J_Ei^{-1}`` (pitch-guarded)."""
    jacobian: FloatArray
    """The paper's ``J_Oi`` (6x6)."""
    jacobian_dot: FloatArray
    """``d J_Oi / dt`` (6x6, 1/s)."""


def grasp_state(
    pose: FloatArray,
    velocity: FloatArray,
    grasp: Grasp,
    limit: float = PITCH_LIMIT,
) -> GraspState:
    """Everything about grasp ``i`` at the object state ``(x_O, x_O_dot)``, computed once.

    ``J_Oi = [[I, S(p_O - p_Ei) J_O], [0, J_Ei^{-1} J_O]]`` and its time derivative
    ``[[0, S(-omega x rho) J_O + S(-rho) J_O_dot], [0, J_Ei^{-1} (J_O_dot - J_Ei_dot
    J_Ei^{-1} J_O)]]`` with ``omega = J_O eta_O_dot`` and ``eta_Ei_dot = J_Ei^{-1} omega``
    (the grasp is rigid, so ``omega_Ei = omega_O``). Both pitches are guarded.
    """
    x = _vec(pose, 6, "object pose")
    v = _vec(velocity, 6, "object velocity")
    eta = x[3:]
    check_pitch(eta, limit, "object")
    r_o = rotation(eta)
    rho = r_o @ np.array(grasp.offset)
    r_e = r_o @ grasp.rotation
    eta_e = euler_from_rotation(r_e, eta + np.array(grasp.angle_offset))
    j_e_inv = euler_rate_jacobian_inv(eta_e, limit, "end-effector")
    j_o = euler_rate_jacobian(eta)
    omega = j_o @ v[3:]
    j_o_dot = euler_rate_jacobian_dot(eta, v[3:])
    j_e_dot = euler_rate_jacobian_dot(eta_e, j_e_inv @ omega)
    jac = np.zeros((6, 6))
    jac[:3, :3] = np.eye(3)
    jac[:3, 3:] = skew(-rho) @ j_o
    jac[3:, 3:] = j_e_inv @ j_o
    jac_dot = np.zeros((6, 6))
    jac_dot[:3, 3:] = skew(-np.cross(omega, rho)) @ j_o + skew(-rho) @ j_o_dot
    jac_dot[3:, 3:] = j_e_inv @ (j_o_dot - j_e_dot @ j_e_inv @ j_o)
    return GraspState(
        lever=rho,
        rotation=r_e,
        pose=np.concatenate([x[:3] + rho, eta_e]),
        velocity=jac @ v,
        euler_jacobian=euler_rate_jacobian(eta_e),
        euler_jacobian_inv=j_e_inv,
        jacobian=jac,
        jacobian_dot=jac_dot,
    )


_ZERO6 = np.zeros(6)


def object_to_agent_jacobian(
    pose: FloatArray, grasp: Grasp, limit: float = PITCH_LIMIT
) -> FloatArray:
    """The paper's ``J_Oi`` (6x6), ``x_Ei_dot = J_Oi(x_O) x_O_dot``.

    ``J_Oi = [[I, S(p_O - p_Ei) J_O], [0, J_Ei^{-1} J_O]]``; invertible whenever both frames
    pass the pitch guard (its determinant is ``cos(theta_O) / cos(theta_Ei)``).

    >>> x_o = np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0])
    >>> object_to_agent_jacobian(x_o, Grasp((0.2, 0.0, 0.0)))[:3, 3:]
    array([[ 0. ,  0. ,  0. ],
           [ 0. ,  0. ,  0.2],
           [ 0. , -0.2,  0. ]])
    """
    return grasp_state(pose, _ZERO6, grasp, limit).jacobian


def object_to_agent_jacobian_dot(
    pose: FloatArray, pose_rate: FloatArray, grasp: Grasp, limit: float = PITCH_LIMIT
) -> FloatArray:
    """``d J_Oi / dt`` (6x6, 1/s) along the object velocity ``x_O_dot``; see :func:`grasp_state`."""
    return grasp_state(pose, pose_rate, grasp, limit).jacobian_dot


def grasp_matrix(
    pose: FloatArray, grasps: Sequence[Grasp], limit: float = PITCH_LIMIT
) -> FloatArray:
    """The paper's grasp matrix ``G = [J_O1; ...; J_ON]`` (6N x 6)."""
    return np.vstack([object_to_agent_jacobian(pose, g, limit) for g in grasps])


def net_wrench(
    pose: FloatArray, grasps: Sequence[Grasp], inputs: FloatArray, limit: float = PITCH_LIMIT
) -> FloatArray:
    """``G^T u = sum_i J_Oi^T u_i``: the generalized force on ``x_O`` from the stacked inputs.

    Each ``u_i = [f_i; m_i]`` is dual to ``x_Ei_dot``: ``f_i`` a force (N, inertial frame)
    and ``m_i = J_Ei^T tau_i`` the Euler-rate dual of a torque ``tau_i`` (N m). The result
    is ``[sum f_i; J_O^T sum (tau_i + (p_Ei - p_O) x f_i)]``.
    """
    u = _vec(inputs, 6 * len(grasps), "stacked inputs")
    return np.asarray(grasp_matrix(pose, grasps, limit).T @ u)


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` along the last axis (broadcasting), without :func:`numpy.cross`'s overhead."""
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out
