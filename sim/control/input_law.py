"""The paper's input law, the second level of the PPC: ``u_i = -c_i g_v J_Oi^{-T} a``.

Given ``a = P_v^{-1} R_v eps_v = [a_f; a_t]`` (from the velocity funnel, :mod:`sim.control.funnel`),
each agent ``i`` with load share ``c_i`` (the ``c_i`` sum to 1) applies

* ``u_i = -c_i g_v J_Oi^{-T} a``, dual to ``x_Ei_dot``: rows 1-3 the force ``-c_i g_v a_f`` (N,
  inertial frame), rows 4-6 ``J_Ei^T tau_i`` with the torque
  ``tau_i = -c_i g_v (J_O^{-T} a_t - rho_i x a_f)`` (N m).

Hence ``G^T u = -g_v a``: the net generalized force does not depend on the grasps, and the forces
are exactly proportional to ``c_i``. The grasp geometry at the object orientation ``eta_O``
(:class:`GraspGeometry`) is ``J_O^{-T}``, the levers ``rho_i = R(eta_O) r_i`` and the end-effector
``J_Ei``, with the end-effector angles on the ZYX branch of
:func:`sim.model.kinematics.grasp_state`.

>>> from sim.model.params import paper_rod_system
>>> system = paper_rod_system()
>>> from sim.model.kinematics import PITCH_LIMIT
>>> law = InputLaw(system.grasps, np.asarray(system.load_shares), 2.5, PITCH_LIMIT)
>>> a = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
>>> u, tau = law.inputs(a, law.geometry(np.zeros(3)))
>>> [round(float(v), 6) for v in u[:, 0]], float(u[:, 0].sum())
([-1.25, -0.875, -0.375], -2.5)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.errors import KinematicSingularityError
from sim.model.kinematics import FloatArray, Grasp, check_pitch, cross, rotation

__all__ = [
    "GraspGeometry",
    "InputLaw",
    "euler_nearest",
    "rotations",
    "skews",
]


@dataclass(frozen=True)
class GraspGeometry:
    """Orientation-dependent quantities of the law at one ``eta_O`` (or stacked over samples:
    a leading axis on every field)."""

    jo_inv_t: FloatArray  # J_O^{-T}
    levers: FloatArray  # (N, 3) rho_i
    je: FloatArray  # (N, 3, 3) J_Ei


class InputLaw:
    """``u_i = -c_i g_v J_Oi^{-T} a`` for ``N`` rigid grasps with load shares ``shares``.

    ``pitch_limit`` (rad) guards the object and end-effector Euler angles.
    """

    def __init__(self, grasps: Sequence[Grasp], shares: FloatArray, g_v: float,
                 pitch_limit: float) -> None:
        self.n = len(grasps)
        self.shares = shares
        self.g_v = g_v
        self.pitch_limit = pitch_limit
        self.r = np.array([g.offset for g in grasps])
        self.rbar = np.array([g.rotation for g in grasps])
        self.alpha = np.array([g.angle_offset for g in grasps])

    @property
    def scale(self) -> FloatArray:
        """``-c_i g_v`` per agent (N)."""
        return np.asarray(-self.g_v * self.shares)

    def geometry(self, eta: FloatArray) -> GraspGeometry:
        """The grasp geometry at the object orientation ``eta`` (3); raises
        :class:`~sim.errors.KinematicSingularityError` past the pitch guard."""
        check_pitch(eta, self.pitch_limit, "object")
        ct, st = math.cos(eta[1]), math.sin(eta[1])
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        jo_inv_t = np.array(
            [[cp / ct, -sp, cp * st / ct], [sp / ct, cp, sp * st / ct], [0.0, 0.0, 1.0]]
        )
        rot = rotation(eta)
        levers = self.r @ rot.T
        r_e = np.einsum("ij,njk->nik", rot, self.rbar)
        je = self.end_effector_jacobians(r_e, eta[None, :] + self.alpha)
        return GraspGeometry(jo_inv_t, levers, je)

    def geometry_many(self, eta: FloatArray) -> GraspGeometry:
        """:meth:`geometry` at each row of ``eta`` (n, 3), stacked along a leading axis."""
        if np.any(np.abs(eta[:, 1]) > self.pitch_limit):
            raise KinematicSingularityError("object", float(np.max(np.abs(eta[:, 1]))),
                                            self.pitch_limit)
        ct, st = np.cos(eta[:, 1]), np.sin(eta[:, 1])
        cp, sp = np.cos(eta[:, 2]), np.sin(eta[:, 2])
        n = eta.shape[0]
        jo_inv_t = np.zeros((n, 3, 3))
        jo_inv_t[:, 0, 0], jo_inv_t[:, 0, 1], jo_inv_t[:, 0, 2] = cp / ct, -sp, cp * st / ct
        jo_inv_t[:, 1, 0], jo_inv_t[:, 1, 1], jo_inv_t[:, 1, 2] = sp / ct, cp, sp * st / ct
        jo_inv_t[:, 2, 2] = 1.0
        rot = rotations(eta)
        levers = np.einsum("tij,nj->tni", rot, self.r)
        r_e = np.einsum("tij,njk->tnik", rot, self.rbar)
        je = self.end_effector_jacobians(r_e, eta[:, None, :] + self.alpha[None, :, :])
        return GraspGeometry(jo_inv_t, levers, je)

    def end_effector_jacobians(self, r_e: FloatArray, ref: FloatArray) -> FloatArray:
        """``J_Ei`` for the rotations ``r_e`` (..., 3, 3), on the ZYX branch nearest ``ref``
        (..., 3) ``= eta_O + alpha_i``, the convention of :func:`sim.model.kinematics.grasp_state`;
        raises :class:`~sim.errors.KinematicSingularityError` past the pitch guard."""
        angles = euler_nearest(r_e, ref)
        pitch = angles[..., 1]
        if np.any(np.abs(pitch) > self.pitch_limit):
            worst = float(pitch.flat[int(np.argmax(np.abs(pitch)))])
            raise KinematicSingularityError("end-effector", worst, self.pitch_limit)
        ct, st = np.cos(pitch), np.sin(pitch)
        cp, sp = np.cos(angles[..., 2]), np.sin(angles[..., 2])
        je = np.zeros((*pitch.shape, 3, 3))
        je[..., 0, 0], je[..., 0, 1] = cp * ct, -sp
        je[..., 1, 0], je[..., 1, 1] = sp * ct, cp
        je[..., 2, 0], je[..., 2, 2] = -st, 1.0
        return je

    def poses_ok(self, x: FloatArray) -> np.ndarray:
        """For each state of ``x`` (n, 12): the object and every end effector within the pitch
        guard (end-effector angles on the branch of :func:`sim.model.kinematics.grasp_state`)."""
        eta = x[:, 3:6]
        r_e = np.einsum("tij,njk->tnik", rotations(eta), self.rbar)
        pitch = euler_nearest(r_e, eta[:, None, :] + self.alpha[None, :, :])[..., 1]
        return np.asarray((np.abs(eta[:, 1]) <= self.pitch_limit)
                          & np.all(np.abs(pitch) <= self.pitch_limit, axis=1))

    def inputs(self, a: FloatArray, geo: GraspGeometry) -> tuple[FloatArray, FloatArray]:
        """``u`` (N, 6) and the physical torques ``tau`` (N, 3) for ``a = P_v^-1 R_v eps_v``."""
        scale = self.scale
        base_t = geo.jo_inv_t @ a[3:]
        tau = scale[:, None] * (base_t[None, :] - cross(geo.levers, a[:3]))
        u = np.empty((self.n, 6))
        u[:, :3] = scale[:, None] * a[:3]
        u[:, 3:] = np.einsum("nji,nj->ni", geo.je, tau)
        return u, tau

    def inputs_many(self, a: FloatArray, geo: GraspGeometry) -> tuple[FloatArray, FloatArray]:
        """:meth:`inputs` at many instants: ``a`` (n, 6) and a stacked ``geo``
        (:meth:`geometry_many`); ``u`` (n, N, 6) and ``tau`` (n, N, 3)."""
        scale = self.scale
        base = np.einsum("tij,tj->ti", geo.jo_inv_t, a[:, 3:])
        tau = scale[None, :, None] * (base[:, None, :] - cross(geo.levers, a[:, None, :3]))
        u = np.empty((a.shape[0], self.n, 6))
        u[..., :3] = scale[None, :, None] * a[:, None, :3]
        u[..., 3:] = np.einsum("tnji,tnj->tni", geo.je, tau)
        return u, tau


def rotations(eta: FloatArray) -> FloatArray:
    """ZYX rotation matrices for each row of ``eta`` (n, 3): shape ``(n, 3, 3)``."""
    cf, sf = np.cos(eta[:, 0]), np.sin(eta[:, 0])
    ct, st = np.cos(eta[:, 1]), np.sin(eta[:, 1])
    cp, sp = np.cos(eta[:, 2]), np.sin(eta[:, 2])
    out = np.empty((eta.shape[0], 3, 3))
    out[:, 0, 0], out[:, 1, 0], out[:, 2, 0] = cp * ct, sp * ct, -st
    out[:, 0, 1] = cp * st * sf - sp * cf
    out[:, 1, 1] = sp * st * sf + cp * cf
    out[:, 2, 1] = ct * sf
    out[:, 0, 2] = cp * st * cf + sp * sf
    out[:, 1, 2] = sp * st * cf - cp * sf
    out[:, 2, 2] = ct * cf
    return out


def euler_nearest(rot: FloatArray, ref: FloatArray) -> FloatArray:
    """ZYX angles of each rotation in ``rot`` (..., 3, 3): of the two solutions, each angle
    shifted by multiples of 2 pi, the one nearest ``ref`` (..., 3), as
    :func:`sim.model.kinematics.euler_from_rotation` does (ties keep the principal one)."""
    phi = np.arctan2(rot[..., 2, 1], rot[..., 2, 2])
    theta = np.arctan2(-rot[..., 2, 0], np.hypot(rot[..., 0, 0], rot[..., 1, 0]))
    psi = np.arctan2(rot[..., 1, 0], rot[..., 0, 0])
    first = np.stack([phi, theta, psi], axis=-1)
    second = np.stack([phi + math.pi, math.pi - theta, psi + math.pi], axis=-1)
    two_pi = 2.0 * math.pi
    first = first + two_pi * np.round((ref - first) / two_pi)
    second = second + two_pi * np.round((ref - second) / two_pi)
    d1 = np.linalg.norm(first - ref, axis=-1)
    d2 = np.linalg.norm(second - ref, axis=-1)
    return np.asarray(np.where((d2 < d1)[..., None], second, first))



def skews(v: FloatArray) -> FloatArray:
    """``S(v_n)^T = -S(v_n)`` stacked: ``(N, 3, 3)``."""
    out = np.zeros((v.shape[0], 3, 3))
    out[:, 0, 1], out[:, 0, 2] = v[:, 2], -v[:, 1]
    out[:, 1, 0], out[:, 1, 2] = -v[:, 2], v[:, 0]
    out[:, 2, 0], out[:, 2, 1] = v[:, 1], -v[:, 0]
    return out
