"""The paper's prescribed-performance controller (PPC) for one transition: both levels together.

:class:`PPCController` is the decentralized law of the paper for ``N`` rigid grasps with load
shares ``c_i`` summing to 1, per transition ``pi_j -> pi_j'`` starting at ``t0``:

* the first level, the position and velocity funnels (:mod:`sim.control.funnel`): ``rho_s``
  (``rho_s0 = l0`` on positions, Step I-a), ``xi_s = e_s / rho_s``, the reference velocity
  ``x*_d_dot = -g_s eps_s``, ``rho_v`` with ``rho_v0 = 2 |e_v(t0)| + 0.1``, ``xi_v``, and
  ``a = P_v^{-1} R_v eps_v``;
* the second level, the input law (:mod:`sim.control.input_law`): ``u_i = -c_i g_v J_Oi^{-T} a``,
  hence ``G^T u = -g_v a`` whatever the grasps.

The controller reads only the object's state ``(x_O, x_O_dot)`` and the grasp geometry; it
never touches the plant. Outside the funnel (``|xi| >= 1``) the law is undefined and
:meth:`PPCController.evaluate` returns ``None``. The options that are not in the paper
(:class:`~sim.control.options.ControllerOptions`: feedforward, internal force, euclidean funnel,
wrench limits, all off by default) are in :mod:`sim.control.options`; the analytic Jacobians the
implicit solver needs in :mod:`sim.control.jacobians`.

>>> from sim.model.params import paper_rod_system
>>> from sim.model.trajectory import Segment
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

from sim.control.funnel import Funnel, FunnelErrors, FunnelLaw, Gains
from sim.control.input_law import InputLaw
from sim.control.jacobians import a_jacobian, input_jacobian, net_wrench_jacobian
from sim.control.options import (
    ControllerOptions,
    add_internal_force,
    check_options,
    feedforward_factor,
    internal_force_many,
    position_rho_s0,
)
from sim.errors import KinematicSingularityError, ParameterError
from sim.model.kinematics import PITCH_LIMIT, FloatArray, Grasp
from sim.model.trajectory import Segment

__all__ = ["ControlSignals", "PPCController"]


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


class PPCController:
    """The decentralized law of the paper for ``N`` rigid grasps with load shares ``c_i``.

    ``l0`` (m) gives ``rho_s0`` on positions unless :attr:`Gains.rho_s0_position` is set;
    ``pitch_limit`` (rad) guards the object and end-effector Euler angles. ``funnels`` is the
    first level (:class:`~sim.control.funnel.FunnelLaw`), ``law`` the second
    (:class:`~sim.control.input_law.InputLaw`).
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
        opt = self.options
        check_options(opt, self.n)
        g = self.gains
        pos = position_rho_s0(self.l0, g.rho_s0_position, opt)
        self.rho_s0 = np.array([pos] * 3 + [g.rho_s0_orientation] * 3)
        self.funnels = FunnelLaw(g, self.rho_s0, feedforward_factor(opt))
        self.law = InputLaw(self.grasps, shares, g.g_v, pitch_limit)

    # ------------------------------------------------------------------ funnels

    def start(self, t0: float, x: FloatArray, segment: Segment) -> Funnel:
        """The funnels of the transition starting at ``t0`` from the state ``x`` (12)
        (:meth:`sim.control.funnel.FunnelLaw.start`); raises
        :class:`~sim.control.funnel.FunnelStartError` when ``|xi_s(t0)| >= 1`` on some DOF."""
        return self.funnels.start(t0, x, segment)

    def xi(self, t: float, x: FloatArray, funnel: Funnel) -> FloatArray:
        """``[xi_s; xi_v]`` (12); entries of ``xi_v`` are ``nan`` when ``|xi_s| >= 1``."""
        return self.funnels.xi(t, x, funnel)

    # ------------------------------------------------------------------ the law

    def poses_ok(self, x: FloatArray) -> np.ndarray:
        """For each state of ``x`` (n, 12): the object and every end effector within the pitch
        guard (:meth:`sim.control.input_law.InputLaw.poses_ok`)."""
        return self.law.poses_ok(x)

    def _inputs(self, a: FloatArray, eta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``u`` (N, 6) and the torques ``tau`` (N, 3) at ``a`` and the orientation ``eta``,
        with the internal-force term when that option is on."""
        geo = self.law.geometry(eta)
        u, tau = self.law.inputs(a, geo)
        if self.options.internal_force is not None:
            u, tau = add_internal_force(u, tau, geo, self.options.internal_force)
        return u, tau

    def evaluate(self, t: float, x: FloatArray, funnel: Funnel) -> FloatArray | None:
        """The stacked input ``u`` (6N) at time ``t`` (s) and object state ``x``; ``None``
        when some ``|xi| >= 1`` (outside the funnel, where the law is not defined)."""
        err = self.funnels.errors(t, x, funnel)
        if err is None:
            return None
        u, _ = self._inputs(err[-1], x[3:6])
        return u.reshape(-1)

    def signals(self, t: float, x: FloatArray, funnel: Funnel) -> ControlSignals | None:
        """Every signal of the law (``None`` outside the funnel)."""
        err = self.funnels.errors(t, x, funnel)
        if err is None:
            return None
        x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, a = err
        u, tau = self._inputs(a, x[3:6])
        return ControlSignals(x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, u, tau)

    def signals_many(self, t: FloatArray, x: FloatArray, funnel: Funnel) -> dict[str, FloatArray]:
        """The signals at many instants of one transition, vectorised: ``t`` (n), ``x`` (n, 12).

        Keys ``x_d``, ``e_s``, ``rho_s``, ``xi_s``, ``e_v``, ``rho_v``, ``xi_v`` (n, 6), ``u``
        (n, N, 6), ``torque`` (n, N, 3). Outside the funnel the inputs are ``nan`` (the caller
        reports that as a failure, never as data).
        """
        err = self.funnels.errors_many(t, x, funnel)
        geo = self.law.geometry_many(x[:, 3:6])
        u, tau = self.law.inputs_many(err.a, geo)
        f_int = self.options.internal_force
        if f_int is not None:
            du, dtau = internal_force_many(f_int, geo, self.n)
            u += du
            tau += dtau
        return {"x_d": err.x_d, "e_s": err.e_s, "rho_s": err.rho_s, "xi_s": err.xi_s,
                "e_v": err.e_v, "rho_v": err.rho_v, "xi_v": err.xi_v, "u": u, "torque": tau}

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
        ff, gs = self.funnels.ff, self.funnels.g_s_list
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

    # ------------------------------------------------------------------ linearised

    def _a_jacobian(
        self, t: float, x: FloatArray, funnel: Funnel
    ) -> tuple[FunnelErrors, FloatArray, FloatArray, FloatArray]:
        """``a`` and its diagonal derivatives along ``x_O`` and ``x_O_dot``
        (:func:`sim.control.jacobians.a_jacobian`)."""
        return a_jacobian(self.funnels, t, x, funnel)

    def net_wrench_jacobian(self, t: float, x: FloatArray,
                            funnel: Funnel) -> tuple[FloatArray, FloatArray]:
        """:meth:`net_wrench` and its analytic derivative along ``x`` (6 x 12)
        (:func:`sim.control.jacobians.net_wrench_jacobian`)."""
        return net_wrench_jacobian(self.funnels, t, x, funnel)

    def jacobian(self, t: float, x: FloatArray, funnel: Funnel) -> tuple[FloatArray, FloatArray]:
        """``u`` (6N) and the analytic ``du/dx`` (6N x 12) inside the funnel
        (:func:`sim.control.jacobians.input_jacobian`)."""
        _, a, da_dp, da_dv = self._a_jacobian(t, x, funnel)
        return input_jacobian(self.law, a, da_dp, da_dv, x[3:6], self.options.internal_force)
