"""The closed loop of one transition, evaluated fast: plant dynamics under the agents' net wrench.

The grasps are rigid, so the agents' inputs act on the coupled body only through their
wrench about ``p_O``; for the paper's law that wrench is ``-g_v [a_f; J_O^{-T} a_t]``
(:meth:`~sim.control.controller.PPCController.net_wrench`), whatever the load shares.
:class:`FastDynamics` evaluates :class:`~sim.plants.plant.CoupledPlant`'s Newton-Euler equations
(same parameters, same model) under that wrench in scalar Python (about 11 us per call
against 500 us for ``CoupledPlant.rhs(t, x, u)`` here); the tests check both agree to
rounding.
The per-agent ``u_i`` are recomputed by the controller for the outputs.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.linalg import lapack

from sim.control.controller import PPCController
from sim.control.funnel import Funnel
from sim.errors import KinematicSingularityError
from sim.model.kinematics import FloatArray, cross, grasp_state, rotation
from sim.plants.plant import CoupledPlant

__all__ = ["ClosedLoop", "FastDynamics"]


_SKEW_INDEX = np.array([[0, 2, 1], [2, 0, 0], [1, 0, 0]])
_SKEW_SIGN = np.array([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]])
"""``S(v) = v[_SKEW_INDEX] * _SKEW_SIGN`` (also row-wise for ``(N, 3)`` arrays)."""


class FastDynamics:
    """The dynamics of :meth:`CoupledPlant.rhs <sim.plants.plant.CoupledPlant.rhs>`, driven by the
    net wrench of the agents and vectorised over them.

    The grasps are rigid, so the inputs act on the coupled body only through their wrench
    about ``p_O``, ``W = sum_i [f_i; J_Ei^{-T} m_i + rho_i x f_i]`` (N, N m). This class
    evaluates the plant's Newton-Euler form (same parameters, same equations) with ``W`` in
    place of ``u``; the tests check it against :class:`~sim.plants.plant.CoupledPlant` to rounding.
    """

    def __init__(self, plant: CoupledPlant) -> None:
        sys_ = plant.system
        agents = sys_.agents
        self.plant = plant
        self.n = len(agents)
        self.cos_limit = math.cos(plant.pitch_limit)
        self.limit = plant.pitch_limit
        self.weight_o = sys_.payload.mass * sys_.gravity
        rbar = np.array([a.grasp.rotation for a in agents])
        ie = np.array([np.diag(a.rotational_inertia) for a in agents])
        self.ibar = np.diag(sys_.payload.inertia) + np.einsum("nij,njk,nlk->il", rbar, ie, rbar)
        self.a = np.array([a.translational_mass for a in agents])
        self.total = sys_.payload.mass * np.eye(3) + np.diag(self.a.sum(axis=0))
        self.r = np.array([a.grasp.offset for a in agents])
        self.rbar = rbar
        self.weight = np.array([a.gravity_mass * sys_.gravity for a in agents])
        self.b = np.array([a.linear_damping for a in agents])
        self.br = np.array([a.angular_damping for a in agents])[:, None]
        self.kf = np.array([a.uncertainty.force_gain for a in agents])
        self.kt = np.array([a.uncertainty.torque_gain for a in agents])
        self.vs = np.array([a.uncertainty.speed_scale for a in agents])[:, None]
        self.ws = np.array([a.uncertainty.rate_scale for a in agents])[:, None]
        d_o = sys_.payload.disturbance
        self.dist_o = (np.array(d_o.amplitude), np.array(d_o.frequency), np.array(d_o.phase))
        self.dist_a = tuple(
            np.array([getattr(a.disturbance, k) for a in agents])
            for k in ("amplitude", "frequency", "phase")
        )
        self._ibar = self.ibar.tolist()
        (i00, i01, i02), (_, i11, i12), (_, _, i22) = self._ibar
        self._ibar6 = (i00, i01, i02, i11, i12, i22)
        self._inv_total = tuple(1.0 / float(v) for v in np.diag(self.total))
        self._agents = [
            (tuple(self.a[i].tolist()), tuple(self.r[i].tolist()), tuple(self.b[i].tolist()),
             tuple(self.kf[i].tolist()), float(self.vs[i, 0]),
             (float(self.br[i, 0]), tuple(self.kt[i].tolist()), float(self.ws[i, 0])),
             float(self.weight[i]), 6 * i)
            for i in range(self.n)
        ]
        self._flat_agents = [
            (base, (*a, *r, *b, *kf, vs, br, *kt, ws, weight))
            for a, r, b, kf, vs, (br, kt, ws), weight, base in self._agents
        ]
        bodies = [*(tuple(d[i].tolist() for d in self.dist_a) for i in range(self.n)),
                  tuple(d.tolist() for d in self.dist_o)]
        self._dist_cache: dict[float, list[float]] = {}
        self._dist_flat = [(amp[k], freq[k], phase[k]) for amp, freq, phase in bodies
                           for k in range(6)]
        self._dist_arrays = tuple(np.array(v) for v in zip(*self._dist_flat, strict=True))

    def _frame(self, x: FloatArray) -> tuple[FloatArray, ...]:
        eta = x[3:6]
        if not abs(eta[1]) <= self.limit:
            raise KinematicSingularityError("object", float(eta[1]), self.limit)
        cf, sf = math.cos(eta[0]), math.sin(eta[0])
        ct, st = math.cos(eta[1]), math.sin(eta[1])
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        rot = np.array([
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ])
        jac = np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])
        jac_inv = np.array(
            [[cp / ct, sp / ct, 0.0], [-sp, cp, 0.0], [cp * st / ct, sp * st / ct, 1.0]]
        )
        td, pd = x[10], x[11]
        jac_dot = np.array([
            [-cp * st * td - sp * ct * pd, -cp * pd, 0.0],
            [-sp * st * td + cp * ct * pd, -sp * pd, 0.0],
            [-ct * td, 0.0, 0.0],
        ])
        return rot, jac, jac_inv, jac_dot, self.r @ rot.T

    def _mass(self, rot: FloatArray, s_r: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``Mb`` (6x6) about ``p_O`` and the world inertia ``I_w`` (3x3); ``s_r = S(rho_i)``."""
        top = -np.einsum("ni,nij->ij", self.a, s_r)
        i_w = rot @ self.ibar @ rot.T
        big = np.empty((6, 6))
        big[:3, :3], big[:3, 3:], big[3:, :3] = self.total, top, top.T
        big[3:, 3:] = i_w - np.einsum("nij,nj,njk->ik", s_r, self.a, s_r)
        return big, i_w

    def rhs_wrench(self, t: float, x: FloatArray, wrench: FloatArray) -> FloatArray:
        """``x_dot`` (12) at time ``t`` (s) and state ``x`` under the net wrench (6).

        Scalar code on purpose (the innermost call of the integration): the same
        Newton-Euler equations as the plant, ``Mb [p_ddot; omega_dot] = res``, solved by the
        Schur complement of the diagonal translational block.
        """
        return np.array(self.rhs_lists(t, x.tolist(), wrench.tolist()))

    def rhs_lists(self, t: float, xl: list[float], wl: list[float]) -> list[float]:
        """:meth:`rhs_wrench` on plain lists (state 12, wrench 6), returning a list."""
        th = xl[4]
        if not abs(th) <= self.limit:
            raise KinematicSingularityError("object", th, self.limit)
        cf, sf, ct, st = math.cos(xl[3]), math.sin(xl[3]), math.cos(th), math.sin(th)
        cp, sp = math.cos(xl[5]), math.sin(xl[5])
        r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
        r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
        r20, r21, r22 = -st, ct * sf, ct * cf
        fd, td, yd = xl[9], xl[10], xl[11]
        wx, wy, wz = cp * ct * fd - sp * td, sp * ct * fd + cp * td, -st * fd + yd
        # I_w = R Ibar R^T, Ibar symmetric
        i00, i01, i02, i11, i12, i22 = self._ibar6
        a0, a1, a2 = r00 * i00 + r01 * i01 + r02 * i02, r00 * i01 + r01 * i11 + r02 * i12, \
            r00 * i02 + r01 * i12 + r02 * i22
        b0, b1, b2 = r10 * i00 + r11 * i01 + r12 * i02, r10 * i01 + r11 * i11 + r12 * i12, \
            r10 * i02 + r11 * i12 + r12 * i22
        c0, c1, c2 = r20 * i00 + r21 * i01 + r22 * i02, r20 * i01 + r21 * i11 + r22 * i12, \
            r20 * i02 + r21 * i12 + r22 * i22
        l00, l01, l02 = a0 * r00 + a1 * r01 + a2 * r02, a0 * r10 + a1 * r11 + a2 * r12, \
            a0 * r20 + a1 * r21 + a2 * r22
        l11, l12 = b0 * r10 + b1 * r11 + b2 * r12, b0 * r20 + b1 * r21 + b2 * r22
        l22 = c0 * r20 + c1 * r21 + c2 * r22
        hx = l00 * wx + l01 * wy + l02 * wz
        hy = l01 * wx + l11 * wy + l12 * wz
        hz = l02 * wx + l12 * wy + l22 * wz
        t01 = t02 = t10 = t12 = t20 = t21 = 0.0
        fx, fy, fz = wl[0], wl[1], wl[2]
        tx = wl[3] - (wy * hz - wz * hy)
        ty = wl[4] - (wz * hx - wx * hz)
        tz = wl[5] - (wx * hy - wy * hx)
        tanh = math.tanh
        dist = self._dist_cache.get(t)
        if dist is None:  # Radau's Newton iterations revisit the same stage times
            if len(self._dist_cache) > 16:
                self._dist_cache.clear()
            amp, freq, phase = self._dist_arrays
            dist = (amp * np.sin(freq * t + phase)).tolist()
            self._dist_cache[t] = dist
        vx0, vy0, vz0 = xl[6], xl[7], xl[8]
        for base, (ax, ay, az, r0, r1, r2, bx, by, bz, kx, ky, kz, vs, br, kr0, kr1, kr2, ws,
                   weight) in self._flat_agents:
            rx = r00 * r0 + r01 * r1 + r02 * r2
            ry = r10 * r0 + r11 * r1 + r12 * r2
            rz = r20 * r0 + r21 * r1 + r22 * r2
            t01 += ax * rz
            t02 -= ax * ry
            t10 -= ay * rz
            t12 += ay * rx
            t20 += az * ry
            t21 -= az * rx
            l00 += ay * rz * rz + az * ry * ry
            l11 += ax * rz * rz + az * rx * rx
            l22 += ax * ry * ry + ay * rx * rx
            l01 -= az * rx * ry
            l02 -= ay * rx * rz
            l12 -= ax * ry * rz
            ux, uy, uz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
            d0, d1, d2, d3, d4, d5 = dist[base: base + 6]
            vx, vy, vz = vx0 + ux, vy0 + uy, vz0 + uz
            qx = -(bx * vx + kx * tanh(vx / vs) + d0 + ax * (wy * uz - wz * uy))
            qy = -(by * vy + ky * tanh(vy / vs) + d1 + ay * (wz * ux - wx * uz))
            qz = -(bz * vz + kz * tanh(vz / vs) + d2 + az * (wx * uy - wy * ux)) - weight
            fx += qx
            fy += qy
            fz += qz
            tx += ry * qz - rz * qy - d3 - br * wx - kr0 * tanh(wx / ws)
            ty += rz * qx - rx * qz - d4 - br * wy - kr1 * tanh(wy / ws)
            tz += rx * qy - ry * qx - d5 - br * wz - kr2 * tanh(wz / ws)
        d0, d1, d2, d3, d4, d5 = dist[-6:]
        fx, fy, fz = fx - d0, fy - d1, fz - d2 - self.weight_o
        tx, ty, tz = tx - d3, ty - d4, tz - d5
        mx, my, mz = self._inv_total
        # Schur complement of diag(m) in Mb = [[diag(m), T], [T^T, L]], T with zero diagonal:
        # S = L - T^T diag(1/m) T, c = r_t - T^T diag(1/m) r_f
        s00 = l00 - (t10 * t10 * my + t20 * t20 * mz)
        s11 = l11 - (t01 * t01 * mx + t21 * t21 * mz)
        s22 = l22 - (t02 * t02 * mx + t12 * t12 * my)
        s01 = l01 - t20 * t21 * mz
        s02 = l02 - t10 * t12 * my
        s12 = l12 - t01 * t02 * mx
        f0, f1, f2 = fx * mx, fy * my, fz * mz
        c0 = tx - (t10 * f1 + t20 * f2)
        c1 = ty - (t01 * f0 + t21 * f2)
        c2 = tz - (t02 * f0 + t12 * f1)
        m00, m01, m02 = s11 * s22 - s12 * s12, s02 * s12 - s01 * s22, s01 * s12 - s02 * s11
        m11, m12 = s00 * s22 - s02 * s02, s02 * s01 - s00 * s12
        m22 = s00 * s11 - s01 * s01
        det = s00 * m00 + s01 * m01 + s02 * m02
        o0 = (m00 * c0 + m01 * c1 + m02 * c2) / det
        o1 = (m01 * c0 + m11 * c1 + m12 * c2) / det
        o2 = (m02 * c0 + m12 * c1 + m22 * c2) / det
        a0 = f0 - (t01 * o1 + t02 * o2) * mx
        a1 = f1 - (t10 * o0 + t12 * o2) * my
        a2 = f2 - (t20 * o0 + t21 * o1) * mz
        e0 = o0 - ((-cp * st * td - sp * ct * yd) * fd - cp * yd * td)
        e1 = o1 - ((-sp * st * td + cp * ct * yd) * fd - sp * yd * td)
        e2 = o2 - -ct * td * fd
        return [xl[6], xl[7], xl[8], fd, td, yd, a0, a1, a2,
                (cp * e0 + sp * e1) / ct, -sp * e0 + cp * e1, (cp * e0 + sp * e1) * st / ct + e2]

    def wrench_matrix(self, x: FloatArray) -> FloatArray:
        """``d x_dot / d W`` (12 x 6) ``= [0; diag(I, J_O^{-1}) Mb^{-1}]``."""
        rot, _, jac_inv, _, rho = self._frame(x)
        big, _ = self._mass(rot, rho[:, _SKEW_INDEX] * _SKEW_SIGN)
        y = lapack.dgesv(big, np.eye(6))[2]
        out = np.zeros((12, 6))
        out[6:9] = y[:3]
        out[9:] = jac_inv @ y[3:]
        return out

    def wrench_of(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """``W = sum_i [f_i; J_Ei^{-T} m_i + rho_i x f_i]`` for the stacked inputs ``u``."""
        pose = x[:6]
        out = np.zeros(6)
        for i, g in enumerate(self.plant.system.grasps):
            gs = grasp_state(pose, np.zeros(6), g, self.limit)
            f, m = u[6 * i: 6 * i + 3], u[6 * i + 3: 6 * i + 6]
            out[:3] += f
            out[3:] += gs.euler_jacobian_inv.T @ m + cross(gs.lever, f)
        return out

    def rhs(self, t: float, x: FloatArray, u: FloatArray) -> FloatArray:
        """:meth:`rhs_wrench` of :meth:`wrench_of`: the plant's ``f(t, x, u)``."""
        return self.rhs_wrench(t, x, self.wrench_of(x, u))


WrenchFn = Callable[[float, list[float]], "list[float] | None"]


def fused_wrench(ctrl: PPCController, funnel: Funnel) -> WrenchFn:
    """:meth:`PPCController.net_wrench_list` for one funnel as a closure over its constants
    (the same arithmetic, without the per-call lookups and intermediate lists): the
    innermost call of the integration. Falls back to the method itself for per-DOF rates."""
    seg = funnel.segment
    us: float | None = funnel.__dict__["_uniform_s"]
    uv: float | None = funnel.__dict__["_uniform_v"]
    if us is None or uv is None:
        return lambda t, xl: ctrl.net_wrench_list(t, xl, funnel)
    us_, uv_ = us, uv
    ds, s_inf, _, dv, v_inf, _ = funnel.__dict__["_lists"]
    consts = tuple(zip(ds, s_inf, dv, v_inf, ctrl.gains.vector("g_s").tolist(), strict=True))
    t0f, st0, dur, profile = funnel.t0, seg.t0, seg.duration, seg.profile
    (x0, y0, z0), (dx, dy, dz) = seg.start, seg.__dict__["_delta_t"]
    eta = tuple(seg.eta)
    ff, gv, limit = ctrl.options.feedforward, -ctrl.gains.g_v, ctrl.pitch_limit
    log1p, exp, cos, sin = math.log1p, math.exp, math.cos, math.sin

    def wrench(t: float, xl: list[float]) -> list[float] | None:
        tau = (t - st0) / dur
        if tau < 0.0 or tau > 1.0:
            s, d = (0.0 if tau < 0.0 else 1.0), 0.0
        elif profile == "quintic":
            s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
            d = 30.0 * tau * tau * (1.0 - tau) ** 2
        elif profile == "cubic":
            s, d = tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)
        else:
            s, d = tau, 1.0
        d /= dur
        pd = (x0 + s * dx, y0 + s * dy, z0 + s * dz, *eta)
        vd = (d * dx, d * dy, d * dz, 0.0, 0.0, 0.0) if ff else (0.0,) * 6
        dt = t - t0f
        es, ev = exp(-us_ * dt), exp(-uv_ * dt)
        a = []
        for xk, vk, pk, qk, (dsk, sik, dvk, vik, gk) in zip(xl[:6], xl[6:], pd, vd, consts,
                                                              strict=True):
            rv = dvk * ev + vik
            xi = (xk - pk) / (dsk * es + sik)
            if not -1.0 < xi < 1.0:
                return None
            xv = (vk - qk + gk * (log1p(xi) - log1p(-xi))) / rv
            if not -1.0 < xv < 1.0:
                return None
            a.append(2.0 * (log1p(xv) - log1p(-xv)) / ((1.0 - xv * xv) * rv))
        pitch = xl[4]
        if not abs(pitch) <= limit:
            raise KinematicSingularityError("object", pitch, limit)
        ct, st = cos(pitch), sin(pitch)
        cp, sp = cos(xl[5]), sin(xl[5])
        a0, a1, a2, a3, a4, a5 = a
        return [gv * a0, gv * a1, gv * a2,
                gv * (cp / ct * a3 - sp * a4 + cp * st / ct * a5),
                gv * (sp / ct * a3 + cp * a4 + sp * st / ct * a5),
                gv * a5]

    return wrench


class ClosedLoop:
    """Plant + controller of one transition, as ``f(t, x)``, its Jacobian and the event.

    ``jacobian`` = ``"fused"``: the right-hand side is :class:`FastDynamics` under the
    controller's net wrench, its Jacobian the analytic ``(df/dW) (dW/dx)`` (the stiff part)
    plus forward differences of the plant's own dynamics at a frozen ``W``;
    ``"plant"``: ``CoupledPlant.rhs(t, x, u(x))`` with ``CoupledPlant.jacobian +
    CoupledPlant.input_matrix @ du/dx`` (all analytic, slower); ``"finite-difference"``:
    the fused right-hand side and the solver's own difference quotients.
    """

    def __init__(self, plant: CoupledPlant, fast: FastDynamics, ctrl: PPCController,
                 funnel: Funnel, mode: str, refresh: float = 0.5) -> None:
        self.plant, self.fast, self.ctrl, self.funnel, self.mode = plant, fast, ctrl, funnel, mode
        self.outside = 0
        self._nan = np.full(12, np.nan)
        self._smooth: FloatArray | None = None
        self._smooth_t = -math.inf
        self.refresh = refresh
        self._gs: list[float] = ctrl.gains.vector("g_s").tolist()
        self._wrench = fused_wrench(ctrl, funnel)
        self._dynamics = fast.rhs_lists

    def rhs(self, t: float, x: FloatArray) -> FloatArray:
        try:
            if self.mode == "plant":
                u = self.ctrl.evaluate(t, x, self.funnel)
                if u is not None:
                    return self.plant.rhs(t, x, u)
            else:
                xl = x.tolist()
                w = self._wrench(t, xl)
                if w is not None:
                    return np.array(self._dynamics(t, xl, w))
        except KinematicSingularityError:
            pass
        self.outside += 1
        return self._nan

    def jac(self, t: float, x: FloatArray) -> FloatArray:
        if self.mode == "plant":
            u, du = self.ctrl.jacobian(t, x, self.funnel)
            return np.asarray(self.plant.jacobian(t, x, u) + self.plant.input_matrix(x) @ du)
        w, dw = self.ctrl.net_wrench_jacobian(t, x, self.funnel)
        if self._smooth is None or abs(t - self._smooth_t) > self.refresh:
            # The plant's own dynamics at a frozen W: smooth and slow next to the
            # controller's part, so forward differences refreshed every `refresh` (0.5) s suffice.
            # Nothing depends on p_O (columns 0-2 stay zero).
            f0 = self.fast.rhs_wrench(t, x, w)
            smooth = np.zeros((12, 12))
            smooth[:6, 6:] = np.eye(6)
            for k in range(3, 12):
                h = 1.5e-8 * max(1.0, abs(x[k]))
                xk = x.copy()
                xk[k] += h
                smooth[6:, k] = (self.fast.rhs_wrench(t, xk, w)[6:] - f0[6:]) / h
            self._smooth, self._smooth_t = smooth, t
        return np.asarray(self._smooth + self.fast.wrench_matrix(x) @ dw)

    def demand(self) -> float:
        """``max |x_d_dot| / g_s`` over the segment without feedforward (else 0): the
        ``|eps_s|`` the law needs to follow ``p_d``."""
        if self.ctrl.options.feedforward:
            return 0.0
        seg = self.funnel.segment
        times = seg.t0 + seg.duration * np.linspace(0.0, 1.0, 201)
        speed = np.abs(seg.sample(times)[1]).max(axis=0)
        return float(np.max(speed / self.ctrl.gains.vector("g_s")))

    def pitch_margin(self, x: FloatArray) -> float:
        """``limit - max |pitch|`` (rad) over the object and the end effectors at ``x``."""
        eta = x[3:6]
        rot = rotation(eta)
        r_e = np.einsum("ij,njk->nik", rot, self.fast.rbar)
        pitches = np.arctan2(-r_e[:, 2, 0], np.hypot(r_e[:, 0, 0], r_e[:, 1, 0]))
        worst = max(abs(float(eta[1])), float(np.max(np.abs(pitches))))
        return float(self.fast.limit - worst)

    def gap(self, t: float, x: FloatArray) -> float:
        """``1 - max |xi|`` (the event function, checked at every step; ``-inf`` when
        undefined, i.e. when some ``|xi_s| >= 1``). Scalar code, like the right-hand side."""
        xl = x.tolist()
        pd, vd = self.funnel.segment.scalar(t)
        rs, rv = self.funnel.scalars(t)
        ff, gs = self.ctrl.options.feedforward, self._gs
        log1p = math.log1p
        m = 0.0
        for k in range(6):
            xi = (xl[k] - pd[k]) / rs[k]
            if not -1.0 < xi < 1.0:
                return -math.inf
            xd_star = (vd[k] if ff else 0.0) - gs[k] * (log1p(xi) - log1p(-xi))
            m = max(m, abs(xi), abs((xl[6 + k] - xd_star) / rv[k]))
        return 1.0 - m if math.isfinite(m) else -math.inf
