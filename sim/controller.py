"""The paper's prescribed-performance controller (PPC) for one transition, and its options.

Per transition ``pi_j -> pi_j'`` starting at ``t0`` (all vectors per DOF ``k = 1..6``, with
positions in m, angles in rad, times in s):

* ``rho_s(t) = (rho_s0 - rho_s_inf) exp(-l_s (t - t0)) + rho_s_inf`` with ``rho_s0 = l0`` on
  positions (Step I-a) and a given value above ``|e_s(t0)|`` on orientations;
* ``e_s = x_O - x_d``, ``xi_s = e_s / rho_s``, ``eps_s = ln((1 + xi_s) / (1 - xi_s))``;
* ``x*_d_dot = -g_s eps_s`` (reference velocity);
* ``e_v = x_O_dot - x*_d_dot``, ``rho_v`` like ``rho_s`` with ``rho_v0 = 2 |e_v(t0)| + 0.1``
  (the paper's simulation choice), ``xi_v = e_v / rho_v``, ``eps_v`` as ``eps_s``,
  ``R_v = diag(2 / (1 - xi_v^2))``;
* ``u_i = -c_i g_v J_Oi^{-T} P_v^{-1} R_v eps_v`` with load shares ``c_i`` summing to 1.

``u_i`` is dual to ``x_Ei_dot``: rows 1-3 a force (N, inertial frame) ``-c_i g_v a_f``, rows 4-6
``J_Ei^T tau_i`` with the torque ``tau_i = -c_i g_v (J_O^{-T} a_t - rho_i x a_f)`` (N m), where
``a = P_v^{-1} R_v eps_v = [a_f; a_t]``. Hence ``G^T u = -g_v a``: the net generalized force does
not depend on the grasps, and the forces are exactly proportional to ``c_i``.

The controller reads only the object's state ``(x_O, x_O_dot)`` and the grasp geometry; it
never touches the plant. The ``eps`` are computed as ``log1p(xi) - log1p(-xi)``; outside the
funnel (``|xi| >= 1``) the law is undefined and :meth:`PPCController.evaluate` returns ``None``.

Options (:class:`ControllerOptions`), all off by default and **not in the paper**:

* ``feedforward``: ``x*_d_dot = x_d_dot - g_s eps_s`` (the paper has no ``x_d_dot`` term);
* ``internal_force``: adds ``(I - G* G^T / N) f_int_d`` (the paper's remark on internal
  forces), which leaves ``G^T u`` unchanged;
* ``euclidean_funnel``: ``rho_s0 = l0 / sqrt(3)`` on positions, so that the per-axis funnel
  really keeps ``||e|| < l0`` (with ``rho_s0 = l0`` it only gives ``sqrt(3) l0``);
* ``wrench_limits``: per-agent bounds on ``||force||`` (N) and ``||tau||`` (N m), only checked
  (a verdict), never applied.

>>> from sim.params import paper_rod_system
>>> from sim.trajectory import Segment
>>> system = paper_rod_system()
>>> ctrl = PPCController(system.grasps, system.load_shares, l0=0.5)
>>> seg = Segment((2.0, 2.0, 0.44), (2.0, 6.0, 0.44), 0.0, 5.0)
>>> x0 = np.array([1.6, 2.0, 0.44, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=float)
>>> funnel = ctrl.start(0.0, x0, seg)
>>> [round(float(v), 4) for v in funnel.xi_s0[:3]], [round(float(v), 4) for v in funnel.rho_v0[:2]]
([-0.8, 0.0, 0.0], [0.5394, 0.1])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.errors import KinematicSingularityError, ParameterError, SimulationError
from sim.funnel import (
    ControllerOptions,
    Funnel,
    FunnelStartError,
    Gains,
    WrenchLimit,
    transformed_error,
)
from sim.kinematics import (
    PITCH_LIMIT,
    FloatArray,
    Grasp,
    check_pitch,
    rotation,
    rotation_partials,
)
from sim.trajectory import Segment

__all__ = [
    "ControlSignals",
    "ControllerOptions",
    "Funnel",
    "FunnelStartError",
    "Gains",
    "PPCController",
    "WrenchLimit",
    "transformed_error",
]

@dataclass(frozen=True)
class ControlSignals:
    """Every signal of the law at one instant (6-vectors; ``u`` is ``(N, 6)``)."""

    x_d: FloatArray
    xd_dot: FloatArray
    e_s: FloatArray
    rho_s: FloatArray
    xi_s: FloatArray
    xd_star: FloatArray
    e_v: FloatArray
    rho_v: FloatArray
    xi_v: FloatArray
    u: FloatArray
    torque: FloatArray
    """Physical torques ``tau_i`` (N m, inertial frame), ``(N, 3)``."""


@dataclass(frozen=True)
class _Geometry:
    """Orientation-dependent quantities of the law at one ``eta_O``."""

    jo_inv_t: FloatArray  # J_O^{-T}
    levers: FloatArray  # (N, 3) rho_i
    je: FloatArray  # (N, 3, 3) J_Ei


def _euler_jacobian(ct: float, st: float, cp: float, sp: float) -> FloatArray:
    return np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])


def _euler_jacobian_partials(ct: float, st: float, cp: float, sp: float) -> FloatArray:
    out = np.zeros((3, 3, 3))
    out[1] = [[-cp * st, 0.0, 0.0], [-sp * st, 0.0, 0.0], [-ct, 0.0, 0.0]]
    out[2] = [[-sp * ct, -cp, 0.0], [cp * ct, -sp, 0.0], [0.0, 0.0, 0.0]]
    return out


class PPCController:
    """The decentralized law of the paper for ``N`` rigid grasps with load shares ``c_i``.

    ``l0`` (m) gives ``rho_s0`` on positions unless :attr:`Gains.rho_s0_position` is set;
    ``pitch_limit`` (rad) guards the object and end-effector Euler angles.
    """

    def __init__(
        self,
        grasps: Sequence[Grasp],
        load_shares: Sequence[float],
        gains: Gains | None = None,
        options: ControllerOptions | None = None,
        *,
        l0: float = 0.5,
        pitch_limit: float = PITCH_LIMIT,
    ) -> None:
        self.gains = gains or Gains()
        self.options = options or ControllerOptions()
        self.grasps = tuple(grasps)
        self.n = len(self.grasps)
        shares = np.asarray(load_shares, dtype=np.float64)
        if shares.shape != (self.n,) or self.n == 0:
            raise ParameterError("load_shares", f"need one share per grasp ({self.n})")
        if np.any(shares < 0.0) or np.any(shares > 1.0) or abs(shares.sum() - 1.0) > 1e-9:
            raise ParameterError("load_shares", f"must be in [0, 1] and sum to 1, got {shares}")
        self.shares = shares
        if not (math.isfinite(l0) and l0 > 0.0):
            raise ParameterError("l0", f"must be finite and > 0 m, got {l0}")
        self.l0 = float(l0)
        self.pitch_limit = pitch_limit
        self._r = np.array([g.offset for g in self.grasps])
        self._rbar = np.array([g.rotation for g in self.grasps])
        self._alpha = np.array([g.angle_offset for g in self.grasps])
        self._cos_limit = math.cos(pitch_limit)
        opt = self.options
        if opt.internal_force is not None:
            f_int = np.asarray(opt.internal_force, dtype=np.float64)
            if f_int.shape != (6 * self.n,) or not np.all(np.isfinite(f_int)):
                raise ParameterError("internal_force", f"must be {6 * self.n} finite numbers")
        if opt.wrench_limits is not None and len(opt.wrench_limits) != self.n:
            raise ParameterError("wrench_limits", f"need one limit per agent ({self.n})")
        g = self.gains
        pos = self.l0 if g.rho_s0_position is None else g.rho_s0_position
        if opt.euclidean_funnel:
            pos = self.l0 / math.sqrt(3.0)
        self.rho_s0 = np.array([pos] * 3 + [g.rho_s0_orientation] * 3)
        if np.any(self.rho_s0 <= g.vector("rho_s_inf")):
            raise ParameterError("rho_s_inf", "must be below rho_s0 on every DOF")
        self._g_s = g.vector("g_s")
        self._g_s_list = self._g_s.tolist()
        self._ff = 1.0 if opt.feedforward else 0.0

    # ------------------------------------------------------------------ funnels

    def start(self, t0: float, x: FloatArray, segment: Segment) -> Funnel:
        """The funnels of the transition starting at ``t0`` from the state ``x`` (12).

        ``rho_s`` restarts at ``rho_s0``; then ``rho_v0 = 2 |e_v(t0)| + 0.1`` uses the
        ``x*_d_dot`` of the restarted ``rho_s``. Raises :class:`FunnelStartError` when
        ``|xi_s(t0)| >= 1`` on some DOF.
        """
        g = self.gains
        x_d, xd_dot, _ = segment(t0)
        e_s = x[:6] - x_d
        xi_s = e_s / self.rho_s0
        if np.any(np.abs(xi_s) >= 1.0):
            raise FunnelStartError(t0, xi_s, e_s, self.rho_s0)
        xd_star = self._ff * xd_dot - self._g_s * transformed_error(xi_s)
        e_v = x[6:] - xd_star
        rho_v0 = g.rho_v0_factor * np.abs(e_v) + g.rho_v0_offset
        return Funnel(
            t0=t0, segment=segment, rho_s0=self.rho_s0.copy(), rho_s_inf=g.vector("rho_s_inf"),
            l_s=g.vector("l_s"), rho_v0=rho_v0, rho_v_inf=g.vector("rho_v_inf"),
            l_v=g.vector("l_v"), xi_s0=xi_s, e_v0=e_v,
        )

    # ------------------------------------------------------------------ the law

    def _geometry(self, eta: FloatArray) -> _Geometry:
        check_pitch(eta, self.pitch_limit, "object")
        ct, st = math.cos(eta[1]), math.sin(eta[1])
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        jo_inv_t = np.array(
            [[cp / ct, -sp, cp * st / ct], [sp / ct, cp, sp * st / ct], [0.0, 0.0, 1.0]]
        )
        rot = rotation(eta)
        levers = self._r @ rot.T
        r_e = np.einsum("ij,njk->nik", rot, self._rbar)
        je = self._end_effector_jacobians(r_e, eta[None, :] + self._alpha)
        return _Geometry(jo_inv_t, levers, je)

    def _end_effector_jacobians(self, r_e: FloatArray, ref: FloatArray) -> FloatArray:
        """``J_Ei`` for the rotations ``r_e`` (..., 3, 3), on the ZYX branch nearest ``ref``
        (..., 3) ``= eta_O + alpha_i``, the convention of :func:`sim.kinematics.grasp_state`;
        raises :class:`~sim.errors.KinematicSingularityError` past the pitch guard."""
        angles = _euler_nearest(r_e, ref)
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
        guard (end-effector angles on the branch of :func:`sim.kinematics.grasp_state`)."""
        eta = x[:, 3:6]
        r_e = np.einsum("tij,njk->tnik", _rotations(eta), self._rbar)
        pitch = _euler_nearest(r_e, eta[:, None, :] + self._alpha[None, :, :])[..., 1]
        return np.asarray((np.abs(eta[:, 1]) <= self.pitch_limit)
                          & np.all(np.abs(pitch) <= self.pitch_limit, axis=1))

    def _errors(
        self, t: float, x: FloatArray, funnel: Funnel
    ) -> tuple[FloatArray, ...] | None:
        """``x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, a``; ``None`` outside."""
        x_d, xd_dot, _ = funnel.segment(t)
        rho_s = funnel.rho_s(t)
        e_s = x[:6] - x_d
        xi_s = e_s / rho_s
        if not np.abs(xi_s).max() < 1.0:
            return None
        xd_star = self._ff * xd_dot - self._g_s * (np.log1p(xi_s) - np.log1p(-xi_s))
        rho_v = funnel.rho_v(t)
        e_v = x[6:] - xd_star
        xi_v = e_v / rho_v
        if not np.abs(xi_v).max() < 1.0:
            return None
        a = 2.0 * (np.log1p(xi_v) - np.log1p(-xi_v)) / ((1.0 - xi_v * xi_v) * rho_v)
        return x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, a

    def _inputs(self, a: FloatArray, geo: _Geometry) -> tuple[FloatArray, FloatArray]:
        """``u`` (N, 6) and the physical torques ``tau`` (N, 3) for ``a = P_v^-1 R_v eps_v``."""
        scale = -self.gains.g_v * self.shares
        base_t = geo.jo_inv_t @ a[3:]
        tau = scale[:, None] * (base_t[None, :] - _cross(geo.levers, a[:3]))
        u = np.empty((self.n, 6))
        u[:, :3] = scale[:, None] * a[:3]
        u[:, 3:] = np.einsum("nji,nj->ni", geo.je, tau)
        if self.options.internal_force is not None:
            du = self._internal(geo)
            u += du
            tau = tau + np.einsum("nij,nj->ni", np.linalg.inv(np.transpose(geo.je, (0, 2, 1))),
                                  du[:, 3:])
        return u, tau

    def _internal(self, geo: _Geometry) -> FloatArray:
        """``(I - G* G^T / N) f_int_d`` as ``(N, 6)``."""
        assert self.options.internal_force is not None
        f = np.asarray(self.options.internal_force, dtype=np.float64).reshape(self.n, 6)
        jo_t = np.linalg.inv(geo.jo_inv_t)  # J_O^T
        # G^T f = sum_i J_Oi^T f_i = [sum f_F; J_O^T sum (rho_i x f_F + J_Ei^{-T} f_M)]
        torque = _cross(geo.levers, f[:, :3]) + np.linalg.solve(
            np.transpose(geo.je, (0, 2, 1)), f[:, 3:, None])[:, :, 0]
        w = np.concatenate([f[:, :3].sum(axis=0), jo_t @ torque.sum(axis=0)])
        # J_Oi^{-T} w = [w_F; J_Ei^T (J_O^{-T} w_T - rho_i x w_F)]
        proj = np.empty((self.n, 6))
        proj[:, :3] = w[:3]
        t_i = (geo.jo_inv_t @ w[3:])[None, :] - _cross(geo.levers, w[:3])
        proj[:, 3:] = np.einsum("nji,nj->ni", geo.je, t_i)
        return np.asarray(f - proj / self.n)

    def evaluate(self, t: float, x: FloatArray, funnel: Funnel) -> FloatArray | None:
        """The stacked input ``u`` (6N) at time ``t`` (s) and object state ``x``; ``None``
        when some ``|xi| >= 1`` (outside the funnel, where the law is not defined)."""
        err = self._errors(t, x, funnel)
        if err is None:
            return None
        u, _ = self._inputs(err[-1], self._geometry(x[3:6]))
        return u.reshape(-1)

    def signals(self, t: float, x: FloatArray, funnel: Funnel) -> ControlSignals | None:
        """Every signal of the law (``None`` outside the funnel)."""
        err = self._errors(t, x, funnel)
        if err is None:
            return None
        x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, a = err
        u, tau = self._inputs(a, self._geometry(x[3:6]))
        return ControlSignals(x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, u, tau)

    def signals_many(self, t: FloatArray, x: FloatArray, funnel: Funnel) -> dict[str, FloatArray]:
        """The signals at many instants of one transition, vectorised: ``t`` (n), ``x`` (n, 12).

        Keys ``x_d``, ``e_s``, ``rho_s``, ``xi_s``, ``e_v``, ``rho_v``, ``xi_v`` (n, 6), ``u``
        (n, N, 6), ``torque`` (n, N, 3). Outside the funnel the inputs are ``nan`` (the caller
        reports that as a failure, never as data).
        """
        x_d, xd_dot, _ = funnel.segment.sample(t)
        rho_s, rho_v = funnel.rho_s_many(t), funnel.rho_v_many(t)
        e_s = x[:, :6] - x_d
        xi_s = e_s / rho_s
        with np.errstate(invalid="ignore", divide="ignore"):
            xd_star = self._ff * xd_dot - self._g_s * transformed_error(xi_s)
            e_v = x[:, 6:] - xd_star
            xi_v = e_v / rho_v
            a = 2.0 * transformed_error(xi_v) / ((1.0 - xi_v * xi_v) * rho_v)
        eta = x[:, 3:6]
        if np.any(np.abs(eta[:, 1]) > self.pitch_limit):
            raise KinematicSingularityError("object", float(np.max(np.abs(eta[:, 1]))),
                                            self.pitch_limit)
        ct, st = np.cos(eta[:, 1]), np.sin(eta[:, 1])
        cp, sp = np.cos(eta[:, 2]), np.sin(eta[:, 2])
        n = t.shape[0]
        jo_inv_t = np.zeros((n, 3, 3))
        jo_inv_t[:, 0, 0], jo_inv_t[:, 0, 1], jo_inv_t[:, 0, 2] = cp / ct, -sp, cp * st / ct
        jo_inv_t[:, 1, 0], jo_inv_t[:, 1, 1], jo_inv_t[:, 1, 2] = sp / ct, cp, sp * st / ct
        jo_inv_t[:, 2, 2] = 1.0
        rot = _rotations(eta)
        levers = np.einsum("tij,nj->tni", rot, self._r)
        r_e = np.einsum("tij,njk->tnik", rot, self._rbar)
        je = self._end_effector_jacobians(r_e, eta[:, None, :] + self._alpha[None, :, :])
        scale = -self.gains.g_v * self.shares
        base = np.einsum("tij,tj->ti", jo_inv_t, a[:, 3:])
        tau = scale[None, :, None] * (base[:, None, :] - _cross(levers, a[:, None, :3]))
        u = np.empty((n, self.n, 6))
        u[..., :3] = scale[None, :, None] * a[:, None, :3]
        u[..., 3:] = np.einsum("tnji,tnj->tni", je, tau)
        if self.options.internal_force is not None:
            for k in range(n):
                geo = _Geometry(jo_inv_t[k], levers[k], je[k])
                du = self._internal(geo)
                u[k] += du
                tau[k] += np.linalg.solve(np.transpose(je[k], (0, 2, 1)), du[:, 3:, None])[..., 0]
        return {"x_d": x_d, "e_s": e_s, "rho_s": rho_s, "xi_s": xi_s, "e_v": e_v,
                "rho_v": rho_v, "xi_v": xi_v, "u": u, "torque": tau}

    def xi(self, t: float, x: FloatArray, funnel: Funnel) -> FloatArray:
        """``[xi_s; xi_v]`` (12); entries of ``xi_v`` are ``nan`` when ``|xi_s| >= 1``."""
        x_d, xd_dot, _ = funnel.segment(t)
        xi_s = (x[:6] - x_d) / funnel.rho_s(t)
        with np.errstate(invalid="ignore", divide="ignore"):
            xd_star = self._ff * xd_dot - self._g_s * transformed_error(xi_s)
        xi_v = (x[6:] - xd_star) / funnel.rho_v(t)
        return np.concatenate([xi_s, xi_v])

    def net_wrench(self, t: float, x: FloatArray, funnel: Funnel) -> FloatArray | None:
        """``sum_i [f_i; tau_i + rho_i x f_i] = -g_v [a_f; J_O^{-T} a_t]`` (N, N m): the
        physical wrench of all agents about ``p_O``, the same for any load shares and grasps
        (and unchanged by the internal-force term); ``None`` outside the funnel."""
        w = self.net_wrench_list(t, x.tolist(), funnel)
        return None if w is None else np.array(w)

    def net_wrench_list(self, t: float, xl: list[float], funnel: Funnel) -> list[float] | None:
        """:meth:`net_wrench` on a plain list state, returning a list (the fast path)."""
        # Scalar code on purpose: this is the innermost call of the integration.
        pd, vd = funnel.segment.scalar(t)
        rs, rv = funnel.scalars(t)
        ff, gs = self._ff, self._g_s_list
        log1p = math.log1p
        a = [0.0] * 6
        for k in range(6):
            xi = (xl[k] - pd[k]) / rs[k]
            if not -1.0 < xi < 1.0:
                return None
            xv = (xl[6 + k] - ff * vd[k] + gs[k] * (log1p(xi) - log1p(-xi))) / rv[k]
            if not -1.0 < xv < 1.0:
                return None
            a[k] = 2.0 * (log1p(xv) - log1p(-xv)) / ((1.0 - xv * xv) * rv[k])
        pitch = xl[4]
        if not abs(pitch) <= self.pitch_limit:
            raise KinematicSingularityError("object", pitch, self.pitch_limit)
        ct, st = math.cos(pitch), math.sin(pitch)
        cp, sp = math.cos(xl[5]), math.sin(xl[5])
        a3, a4, a5 = a[3], a[4], a[5]
        gv = -self.gains.g_v
        return [gv * a[0], gv * a[1], gv * a[2],
                gv * (cp / ct * a3 - sp * a4 + cp * st / ct * a5),
                gv * (sp / ct * a3 + cp * a4 + sp * st / ct * a5),
                gv * a5]

    def _a_jacobian(
        self, t: float, x: FloatArray, funnel: Funnel
    ) -> tuple[tuple[FloatArray, ...], FloatArray, FloatArray, FloatArray]:
        """``a`` and its diagonal derivatives along ``x_O`` and ``x_O_dot``."""
        err = self._errors(t, x, funnel)
        if err is None:
            raise SimulationError(f"du/dx requested outside the funnel at t = {t} s")
        xi_s, rho_s, xi_v, rho_v, a = err[4], err[3], err[8], err[7], err[9]
        eps_v = transformed_error(xi_v)
        one = 1.0 - xi_v * xi_v
        da_dv = 4.0 * (1.0 + xi_v * eps_v) / (one * one * rho_v * rho_v)
        da_dp = da_dv * self._g_s * 2.0 / ((1.0 - xi_s * xi_s) * rho_s)
        return err, a, da_dp, da_dv

    def net_wrench_jacobian(self, t: float, x: FloatArray,
                            funnel: Funnel) -> tuple[FloatArray, FloatArray]:
        """:meth:`net_wrench` and its analytic derivative along ``x`` (6 x 12).

        ``a_k`` depends on ``x_O,k`` and ``x_O_dot,k`` only; ``J_O^{-T}`` on the pitch and
        yaw. Scalar code (called at every Jacobian refresh of the integration).
        """
        xl = x.tolist()
        pd, vd = funnel.segment.scalar(t)
        rs, rv = funnel.scalars(t)
        ff, gs = self._ff, self._g_s_list
        log1p = math.log1p
        a, dp, dv = [0.0] * 6, [0.0] * 6, [0.0] * 6
        for k in range(6):
            xi = (xl[k] - pd[k]) / rs[k]
            xv = math.nan
            if -1.0 < xi < 1.0:
                xv = (xl[6 + k] - ff * vd[k] + gs[k] * (log1p(xi) - log1p(-xi))) / rv[k]
            if not -1.0 < xv < 1.0:
                raise SimulationError(f"du/dx requested outside the funnel at t = {t} s")
            eps_v = log1p(xv) - log1p(-xv)
            one = 1.0 - xv * xv
            a[k] = 2.0 * eps_v / (one * rv[k])
            dv[k] = 4.0 * (1.0 + xv * eps_v) / (one * one * rv[k] * rv[k])
            dp[k] = dv[k] * gs[k] * 2.0 / ((1.0 - xi * xi) * rs[k])
        ct, st = math.cos(xl[4]), math.sin(xl[4])
        cp, sp = math.cos(xl[5]), math.sin(xl[5])
        j00, j01, j02, j10, j11, j12 = cp / ct, -sp, cp * st / ct, sp / ct, cp, sp * st / ct
        gv = -self.gains.g_v
        a3, a4, a5 = a[3], a[4], a[5]
        b0 = j00 * a3 + j01 * a4 + j02 * a5
        b1 = j10 * a3 + j11 * a4 + j12 * a5
        b2 = a5
        # d(J_O^{-T} base)/d(pitch, yaw) = -J_O^{-T} (dJ_O/d eta_k)^T base
        v1 = -cp * st * b0 - sp * st * b1 - ct * b2
        v20, v21 = -sp * ct * b0 + cp * ct * b1, -cp * b0 - sp * b1
        out = np.zeros((6, 12))
        for k in range(3):
            out[k, k] = gv * dp[k]
            out[k, k + 6] = gv * dv[k]
        p3, p4, p5, w3, w4, w5 = dp[3], dp[4], dp[5], dv[3], dv[4], dv[5]
        out[3, 3:6] = (gv * j00 * p3, gv * j01 * p4 - gv * (j00 * v1),
                       gv * j02 * p5 - gv * (j00 * v20 + j01 * v21))
        out[4, 3:6] = (gv * j10 * p3, gv * j11 * p4 - gv * (j10 * v1),
                       gv * j12 * p5 - gv * (j10 * v20 + j11 * v21))
        out[5, 5] = gv * p5
        out[3, 9:] = (gv * j00 * w3, gv * j01 * w4, gv * j02 * w5)
        out[4, 9:] = (gv * j10 * w3, gv * j11 * w4, gv * j12 * w5)
        out[5, 11] = gv * w5
        wrench = np.array([gv * a[0], gv * a[1], gv * a[2], gv * b0, gv * b1, gv * b2])
        return wrench, out

    def jacobian(self, t: float, x: FloatArray, funnel: Funnel) -> tuple[FloatArray, FloatArray]:
        """``u`` (6N) and the analytic ``du/dx`` (6N x 12) inside the funnel.

        ``a_k`` depends on ``x_O,k`` and ``x_O_dot,k`` only (diagonal blocks); ``J_Oi^{-T}``
        on ``eta_O`` (through ``J_O``, ``rho_i`` and ``J_Ei``). The internal-force term's
        ``eta`` derivative is taken by central differences.
        """
        _, a, da_dp, da_dv = self._a_jacobian(t, x, funnel)
        eta = x[3:6]
        geo = self._geometry(eta)
        u, tau = self._inputs(a, geo)
        if self.options.internal_force is not None:
            tau = tau - np.einsum(
                "nij,nj->ni", np.linalg.inv(np.transpose(geo.je, (0, 2, 1))),
                self._internal(geo)[:, 3:])
        da = np.zeros((6, 12))
        da[:, :6] = np.diag(da_dp)
        da[:, 6:] = np.diag(da_dv)
        scale = -self.gains.g_v * self.shares
        out = np.zeros((self.n, 6, 12))
        out[:, :3, :] = scale[:, None, None] * da[None, :3, :]
        dtau = scale[:, None, None] * (
            (geo.jo_inv_t @ da[3:])[None] + np.einsum("nij,jk->nik", _skews(geo.levers), da[:3])
        )  # -rho x da_f = S(da_f) rho ... written as -S(rho) da_f = S(rho)^T da_f
        out[:, 3:, :] = np.einsum("nji,njk->nik", geo.je, dtau)
        out[:, 3:, 3:6] += self._eta_terms(eta, geo, a, tau)
        if self.options.internal_force is not None:
            h = 1e-7
            for k in range(3):
                d = np.zeros(3)
                d[k] = h
                plus = self._internal(self._geometry(eta + d))
                minus = self._internal(self._geometry(eta - d))
                out[:, :, 3 + k] += (plus - minus) / (2.0 * h)
        return u.reshape(-1), out.reshape(6 * self.n, 12)

    def _eta_terms(self, eta: FloatArray, geo: _Geometry, a: FloatArray,
                   tau: FloatArray) -> FloatArray:
        """``d m_i / d eta_O`` at fixed ``a``: ``(N, 3, 3)``, from ``m_i = J_Ei^T tau_i``."""
        ct, st = math.cos(eta[1]), math.sin(eta[1])
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        jo = _euler_jacobian(ct, st, cp, sp)
        d_jo = _euler_jacobian_partials(ct, st, cp, sp)
        d_rot = rotation_partials(eta)
        scale = -self.gains.g_v * self.shares
        a_f, base = a[:3], geo.jo_inv_t @ a[3:]
        out = np.empty((self.n, 3, 3))
        for i in range(self.n):
            je = geo.je[i]
            # eta_Ei_dot = J_Ei^{-1} J_O eta_O_dot, so d eta_Ei / d eta_O = J_Ei^{-1} J_O.
            chain = np.linalg.solve(je, jo)
            cte, ste = je[0, 0] ** 2 + je[1, 0] ** 2, -je[2, 0]
            cte = math.sqrt(cte)
            d_je_e = _euler_jacobian_partials(cte, ste, je[1, 1], -je[0, 1])
            d_je = np.einsum("lij,lk->kij", d_je_e, chain)
            for k in range(3):
                d_rho = d_rot[k] @ self._r[i]
                d_base = -geo.jo_inv_t @ d_jo[k].T @ base
                d_tau = scale[i] * (d_base - _cross(d_rho, a_f))
                out[i, :, k] = d_je[k].T @ tau[i] + je.T @ d_tau
        return out


def _rotations(eta: FloatArray) -> FloatArray:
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


def _euler_nearest(rot: FloatArray, ref: FloatArray) -> FloatArray:
    """ZYX angles of each rotation in ``rot`` (..., 3, 3): of the two solutions, each angle
    shifted by multiples of 2 pi, the one nearest ``ref`` (..., 3), as
    :func:`sim.kinematics.euler_from_rotation` does (ties keep the principal one)."""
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


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` along the last axis (broadcasting), without :func:`numpy.cross`'s overhead."""
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _skews(v: FloatArray) -> FloatArray:
    """``S(v_n)^T = -S(v_n)`` stacked: ``(N, 3, 3)``."""
    out = np.zeros((v.shape[0], 3, 3))
    out[:, 0, 1], out[:, 0, 2] = v[:, 2], -v[:, 1]
    out[:, 1, 0], out[:, 1, 2] = -v[:, 2], v[:, 0]
    out[:, 2, 0], out[:, 2, 1] = v[:, 1], -v[:, 0]
    return out
