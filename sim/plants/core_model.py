"""The closed loop of one transition, compiled: right-hand side, Jacobian and event function.

The same arithmetic as the reference path (:func:`sim.plants.closed_loop.fused_wrench`,
:meth:`sim.plants.closed_loop.FastDynamics.rhs_lists`,
:func:`sim.control.jacobians.net_wrench_jacobian`, :meth:`sim.plants.closed_loop.ClosedLoop.jac`
and :meth:`~sim.plants.closed_loop.ClosedLoop.gap`) written for numba over flat float arrays, so
that :mod:`sim.run.core_radau` can run a whole transition without returning to Python. Nothing
here allocates: every intermediate lives in a scratch array the caller passes. The arrays
(packed by :func:`sim.run.core.pack`):

* ``fp`` (funnel and segment, :data:`FP_SIZE`): see the ``FP_*`` offsets;
* ``mp`` (plant): pitch limit, ``Ibar`` (6 upper entries), ``1 / diag(M_total)`` (3), the
  object's weight;
* ``ag`` (agents, ``(N, 19)``): translational mass (3), grasp offset (3), linear damping (3),
  force model-error gains (3), speed scale, angular damping, torque gains (3), rate scale,
  weight;
* ``dist`` (``(3, 6 (N + 1))``): amplitude, frequency and phase of the agents' disturbances,
  then the object's.

Return flags: the right-hand side and the wrench return ``False`` outside the funnel or past
the pitch guard (the reference returns ``nan`` there), the Jacobian a nonzero code where the
reference raises.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from sim.model.kinematics import FloatArray

IntArray = npt.NDArray[np.int64]

__all__ = ["FP_SIZE", "IntArray", "disturbance", "dynamics", "gap", "jacobian", "wrench"]

FP_T0F, FP_ST0, FP_DUR, FP_PROF = 0, 1, 2, 3
FP_START, FP_DELTA, FP_ETA = 4, 7, 10
FP_FF, FP_GV, FP_REFRESH = 13, 14, 15
FP_DS, FP_SINF, FP_LS, FP_DV, FP_VINF, FP_LV, FP_GS = 16, 22, 28, 34, 40, 46, 52
FP_SIZE = 58
"""Length of ``fp``; the profile code is 0 (quintic), 1 (cubic) or 2 (linear)."""

JAC_OK, JAC_OUTSIDE, JAC_PITCH = 0, 1, 2


@njit(cache=True)
def desired(t: float, fp: FloatArray, pd: FloatArray, vd: FloatArray) -> None:
    """``x_d`` and ``x_d_dot`` (6 each) of the segment at ``t`` into ``pd``, ``vd``."""
    dur = fp[FP_DUR]
    tau = (t - fp[FP_ST0]) / dur
    if tau < 0.0 or tau > 1.0:
        s = 0.0 if tau < 0.0 else 1.0
        d = 0.0
    elif fp[FP_PROF] == 0.0:
        s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        d = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau)
    elif fp[FP_PROF] == 1.0:
        s = tau * tau * (3.0 - 2.0 * tau)
        d = 6.0 * tau * (1.0 - tau)
    else:
        s = tau
        d = 1.0
    d /= dur
    for k in range(3):
        pd[k] = fp[FP_START + k] + s * fp[FP_DELTA + k]
        vd[k] = d * fp[FP_DELTA + k]
        pd[3 + k] = fp[FP_ETA + k]
        vd[3 + k] = 0.0


@njit(cache=True)
def gap(t: float, x: FloatArray, fp: FloatArray, sc: FloatArray) -> float:
    """``1 - max |xi|`` at ``(t, x)``, ``-inf`` where some ``|xi_s| >= 1``
    (:meth:`sim.plants.closed_loop.ClosedLoop.gap`); ``sc`` scratch of 12."""
    pd, vd = sc[0:6], sc[6:12]
    desired(t, fp, pd, vd)
    dt = t - fp[FP_T0F]
    ff = fp[FP_FF]
    m = 0.0
    ls_, es, lv_, ev = math.nan, 0.0, math.nan, 0.0
    for k in range(6):
        if fp[FP_LS + k] != ls_:  # one exp per distinct rate (the same value as six)
            ls_ = fp[FP_LS + k]
            es = math.exp(-ls_ * dt)
        if fp[FP_LV + k] != lv_:
            lv_ = fp[FP_LV + k]
            ev = math.exp(-lv_ * dt)
        rs = fp[FP_DS + k] * es + fp[FP_SINF + k]
        rv = fp[FP_DV + k] * ev + fp[FP_VINF + k]
        xi = (x[k] - pd[k]) / rs
        if not -1.0 < xi < 1.0:
            return -math.inf
        xd_star = ff * vd[k] - fp[FP_GS + k] * (math.log1p(xi) - math.log1p(-xi))
        m = max(m, abs(xi), abs((x[6 + k] - xd_star) / rv))
    return 1.0 - m if math.isfinite(m) else -math.inf


@njit(cache=True)
def _funnel_a(t: float, x: FloatArray, fp: FloatArray, limit: float, a: FloatArray, dp: FloatArray,
              dv: FloatArray, sc: FloatArray) -> bool:
    """``a`` (and, if ``dp`` has 6 entries, its diagonal derivatives) of the velocity funnel;
    ``False`` outside the funnel or past the pitch guard."""
    pd, vd = sc[0:6], sc[6:12]
    desired(t, fp, pd, vd)
    dt = t - fp[FP_T0F]
    ff = fp[FP_FF]
    deriv = dp.shape[0] == 6
    ls_, es, lv_, ev = math.nan, 0.0, math.nan, 0.0
    for k in range(6):
        if fp[FP_LS + k] != ls_:  # one exp per distinct rate (the same value as six)
            ls_ = fp[FP_LS + k]
            es = math.exp(-ls_ * dt)
        if fp[FP_LV + k] != lv_:
            lv_ = fp[FP_LV + k]
            ev = math.exp(-lv_ * dt)
        rs = fp[FP_DS + k] * es + fp[FP_SINF + k]
        rv = fp[FP_DV + k] * ev + fp[FP_VINF + k]
        xi = (x[k] - pd[k]) / rs
        if not -1.0 < xi < 1.0:
            return False
        gs = fp[FP_GS + k]
        xv = (x[6 + k] - ff * vd[k] + gs * (math.log1p(xi) - math.log1p(-xi))) / rv
        if not -1.0 < xv < 1.0:
            return False
        eps_v = math.log1p(xv) - math.log1p(-xv)
        one = 1.0 - xv * xv
        a[k] = 2.0 * eps_v / (one * rv)
        if deriv:
            dv[k] = 4.0 * (1.0 + xv * eps_v) / (one * one * rv * rv)
            dp[k] = dv[k] * gs * 2.0 / ((1.0 - xi * xi) * rs)
    return bool(abs(x[4]) <= limit)


@njit(cache=True)
def wrench_of(x: FloatArray, a: FloatArray, gv: float, w: FloatArray) -> None:
    """``w = gv [a_f; J_O^{-T} a_t]`` (6) at the pose of ``x`` (ZYX angles ``x[3:6]``): the
    law's signal ``a`` as a wrench; shared by the lumped core and the MuJoCo law."""
    ct, st = math.cos(x[4]), math.sin(x[4])
    cp, sp = math.cos(x[5]), math.sin(x[5])
    a3, a4, a5 = a[3], a[4], a[5]
    w[0], w[1], w[2] = gv * a[0], gv * a[1], gv * a[2]
    w[3] = gv * (cp / ct * a3 - sp * a4 + cp * st / ct * a5)
    w[4] = gv * (sp / ct * a3 + cp * a4 + sp * st / ct * a5)
    w[5] = gv * a5


@njit(cache=True)
def wrench(t: float, x: FloatArray, fp: FloatArray, limit: float, w: FloatArray, sc: FloatArray
       ) -> bool:
    """The agents' net wrench ``-g_v [a_f; J_O^{-T} a_t]`` into ``w`` (6); ``sc`` scratch of
    18. ``False`` outside the funnel or past the pitch guard."""
    a = sc[12:18]
    if not _funnel_a(t, x, fp, limit, a, sc[0:0], sc[0:0], sc):
        return False
    wrench_of(x, a, -fp[FP_GV], w)
    return True


@njit(cache=True)
def disturbance(t: float, dist: FloatArray, out: FloatArray) -> None:
    """``amp sin(freq t + phase)`` of every body into ``out`` (6 (N + 1))."""
    for k in range(out.shape[0]):
        out[k] = dist[0, k] * math.sin(dist[1, k] * t + dist[2, k])


@njit(cache=True)
def dynamics(x: FloatArray, wl: FloatArray, dv: FloatArray, mp: FloatArray, ag: FloatArray,
             out: FloatArray) -> bool:
    """``x_dot`` (12) under the net wrench ``wl`` (6) with the disturbances ``dv`` at the same
    time (:meth:`sim.plants.closed_loop.FastDynamics.rhs_lists`, same operations); ``False`` past
    the pitch guard."""
    th = x[4]
    if not abs(th) <= mp[0]:
        return False
    cf, sf, ct, st = math.cos(x[3]), math.sin(x[3]), math.cos(th), math.sin(th)
    cp, sp = math.cos(x[5]), math.sin(x[5])
    r00, r01, r02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
    r10, r11, r12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
    r20, r21, r22 = -st, ct * sf, ct * cf
    fd, td, yd = x[9], x[10], x[11]
    wx, wy, wz = cp * ct * fd - sp * td, sp * ct * fd + cp * td, -st * fd + yd
    i00, i01, i02, i11, i12, i22 = mp[1], mp[2], mp[3], mp[4], mp[5], mp[6]
    a0 = r00 * i00 + r01 * i01 + r02 * i02
    a1 = r00 * i01 + r01 * i11 + r02 * i12
    a2 = r00 * i02 + r01 * i12 + r02 * i22
    b0 = r10 * i00 + r11 * i01 + r12 * i02
    b1 = r10 * i01 + r11 * i11 + r12 * i12
    b2 = r10 * i02 + r11 * i12 + r12 * i22
    c0 = r20 * i00 + r21 * i01 + r22 * i02
    c1 = r20 * i01 + r21 * i11 + r22 * i12
    c2 = r20 * i02 + r21 * i12 + r22 * i22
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
    vx0, vy0, vz0 = x[6], x[7], x[8]
    for i in range(ag.shape[0]):
        g = ag[i]
        ax, ay, az, r0, r1, r2 = g[0], g[1], g[2], g[3], g[4], g[5]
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
        base = 6 * i
        vx, vy, vz = vx0 + ux, vy0 + uy, vz0 + uz
        vs, br, ws = g[12], g[13], g[17]
        qx = -(g[6] * vx + g[9] * math.tanh(vx / vs) + dv[base] + ax * (wy * uz - wz * uy))
        qy = -(g[7] * vy + g[10] * math.tanh(vy / vs) + dv[base + 1] + ay * (wz * ux - wx * uz))
        qz = -(g[8] * vz + g[11] * math.tanh(vz / vs) + dv[base + 2]
               + az * (wx * uy - wy * ux)) - g[18]
        fx += qx
        fy += qy
        fz += qz
        tx += ry * qz - rz * qy - dv[base + 3] - br * wx - g[14] * math.tanh(wx / ws)
        ty += rz * qx - rx * qz - dv[base + 4] - br * wy - g[15] * math.tanh(wy / ws)
        tz += rx * qy - ry * qx - dv[base + 5] - br * wz - g[16] * math.tanh(wz / ws)
    o = dv.shape[0] - 6
    fx, fy, fz = fx - dv[o], fy - dv[o + 1], fz - dv[o + 2] - mp[10]
    tx, ty, tz = tx - dv[o + 3], ty - dv[o + 4], tz - dv[o + 5]
    mx, my, mz = mp[7], mp[8], mp[9]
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
    e0 = o0 - ((-cp * st * td - sp * ct * yd) * fd - cp * yd * td)
    e1 = o1 - ((-sp * st * td + cp * ct * yd) * fd - sp * yd * td)
    e2 = o2 - -ct * td * fd
    for k in range(6):
        out[k] = x[6 + k]
    out[6] = f0 - (t01 * o1 + t02 * o2) * mx
    out[7] = f1 - (t10 * o0 + t12 * o2) * my
    out[8] = f2 - (t20 * o0 + t21 * o1) * mz
    out[9] = (cp * e0 + sp * e1) / ct
    out[10] = -sp * e0 + cp * e1
    out[11] = (cp * e0 + sp * e1) * st / ct + e2
    return True


@njit(cache=True)
def _mass_inverse(x: FloatArray, mp: FloatArray, ag: FloatArray, big: FloatArray, inv: FloatArray
              ) -> None:
    """``Mb^{-1}`` (6x6) about ``p_O`` into ``inv`` (Gauss-Jordan, partial pivoting); ``big``
    scratch 6x6 (:meth:`sim.plants.closed_loop.FastDynamics.wrench_matrix`)."""
    cf, sf, ct, st = math.cos(x[3]), math.sin(x[3]), math.cos(x[4]), math.sin(x[4])
    cp, sp = math.cos(x[5]), math.sin(x[5])
    rot = ((cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
           (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
           (-st, ct * sf, ct * cf))
    ib = ((mp[1], mp[2], mp[3]), (mp[2], mp[4], mp[5]), (mp[3], mp[5], mp[6]))
    big[:] = 0.0
    for i in range(3):
        big[i, i] = 1.0 / mp[7 + i]
        for j in range(3):
            acc = 0.0
            for k in range(3):
                for m in range(3):
                    acc += rot[i][k] * ib[k][m] * rot[j][m]
            big[3 + i, 3 + j] = acc
    for n in range(ag.shape[0]):
        g = ag[n]
        rho0 = rot[0][0] * g[3] + rot[0][1] * g[4] + rot[0][2] * g[5]
        rho1 = rot[1][0] * g[3] + rot[1][1] * g[4] + rot[1][2] * g[5]
        rho2 = rot[2][0] * g[3] + rot[2][1] * g[4] + rot[2][2] * g[5]
        s = ((0.0, -rho2, rho1), (rho2, 0.0, -rho0), (-rho1, rho0, 0.0))
        for i in range(3):
            for j in range(3):
                big[i, 3 + j] -= g[i] * s[i][j]
                acc = 0.0
                for k in range(3):
                    acc += s[i][k] * g[k] * s[k][j]
                big[3 + i, 3 + j] -= acc
    for i in range(3):
        for j in range(3):
            big[3 + j, i] = big[i, 3 + j]
    inv[:] = 0.0
    for i in range(6):
        inv[i, i] = 1.0
    for c in range(6):
        p = c
        for r in range(c + 1, 6):
            if abs(big[r, c]) > abs(big[p, c]):
                p = r
        if p != c:
            for k in range(6):
                big[c, k], big[p, k] = big[p, k], big[c, k]
                inv[c, k], inv[p, k] = inv[p, k], inv[c, k]
        d = big[c, c]
        for k in range(6):
            big[c, k] /= d
            inv[c, k] /= d
        for r in range(6):
            if r != c and big[r, c] != 0.0:
                m = big[r, c]
                for k in range(6):
                    big[r, k] -= m * big[c, k]
                    inv[r, k] -= m * inv[c, k]


@njit(cache=True)
def jacobian(t: float, x: FloatArray, fp: FloatArray, mp: FloatArray, ag: FloatArray,
             dist: FloatArray, smooth: FloatArray, meta: FloatArray, out: FloatArray,
             sc: FloatArray, dv: FloatArray, big: FloatArray, inv: FloatArray) -> int:
    """The fused closed-loop Jacobian (12x12) into ``out``
    (:meth:`sim.plants.closed_loop.ClosedLoop.jac`): the analytic ``(df/dW) (dW/dx)`` plus forward
    differences of the plant at a frozen ``W``, kept in ``smooth`` and refreshed when ``t``
    moved by more than ``fp[FP_REFRESH]`` from ``meta[1]`` (or ``meta[0] == 0``). Scratch:
    ``sc`` (>= 120), ``dv`` (6 (N + 1)), ``big``, ``inv`` (6x6). A ``JAC_*`` code."""
    limit = mp[0]
    a, dp, dvv = sc[12:18], sc[18:24], sc[24:30]
    if not _funnel_a(t, x, fp, limit, a, dp, dvv, sc):
        return JAC_OUTSIDE if _outside(t, x, fp, sc) else JAC_PITCH
    ct, st = math.cos(x[4]), math.sin(x[4])
    cp, sp = math.cos(x[5]), math.sin(x[5])
    j00, j01, j02, j10, j11, j12 = cp / ct, -sp, cp * st / ct, sp / ct, cp, sp * st / ct
    gv = -fp[FP_GV]
    a3, a4, a5 = a[3], a[4], a[5]
    b0 = j00 * a3 + j01 * a4 + j02 * a5
    b1 = j10 * a3 + j11 * a4 + j12 * a5
    b2 = a5
    w = sc[30:36]
    w[0], w[1], w[2] = gv * a[0], gv * a[1], gv * a[2]
    w[3], w[4], w[5] = gv * b0, gv * b1, gv * b2
    if meta[0] == 0.0 or abs(t - meta[1]) > fp[FP_REFRESH]:
        f0, fk, xk = sc[36:48], sc[48:60], sc[60:72]
        disturbance(t, dist, dv)
        if not dynamics(x, w, dv, mp, ag, f0):
            return JAC_PITCH
        smooth[:] = 0.0
        for k in range(6):
            smooth[k, 6 + k] = 1.0
        for k in range(3, 12):
            h = 1.5e-8 * max(1.0, abs(x[k]))
            xk[:] = x
            xk[k] += h
            if not dynamics(xk, w, dv, mp, ag, fk):
                return JAC_PITCH
            for r in range(6, 12):
                smooth[r, k] = (fk[r] - f0[r]) / h
        meta[0], meta[1] = 1.0, t
    v1 = -cp * st * b0 - sp * st * b1 - ct * b2
    v20, v21 = -sp * ct * b0 + cp * ct * b1, -cp * b0 - sp * b1
    dw = sc[72:144].reshape((6, 12))
    dw[:] = 0.0
    for k in range(3):
        dw[k, k] = gv * dp[k]
        dw[k, k + 6] = gv * dvv[k]
    p3, p4, p5, w3, w4, w5 = dp[3], dp[4], dp[5], dvv[3], dvv[4], dvv[5]
    dw[3, 3], dw[3, 4] = gv * j00 * p3, gv * j01 * p4 - gv * (j00 * v1)
    dw[3, 5] = gv * j02 * p5 - gv * (j00 * v20 + j01 * v21)
    dw[4, 3], dw[4, 4] = gv * j10 * p3, gv * j11 * p4 - gv * (j10 * v1)
    dw[4, 5] = gv * j12 * p5 - gv * (j10 * v20 + j11 * v21)
    dw[5, 5] = gv * p5
    dw[3, 9], dw[3, 10], dw[3, 11] = gv * j00 * w3, gv * j01 * w4, gv * j02 * w5
    dw[4, 9], dw[4, 10], dw[4, 11] = gv * j10 * w3, gv * j11 * w4, gv * j12 * w5
    dw[5, 11] = gv * w5
    _mass_inverse(x, mp, ag, big, inv)
    # wrench matrix rows 6-8: inv[:3]; rows 9-11: J_O^{-1} inv[3:]
    ji = ((cp / ct, sp / ct, 0.0), (-sp, cp, 0.0), (cp * st / ct, sp * st / ct, 1.0))
    out[:] = smooth
    for c in range(12):
        for r in range(3):
            acc = 0.0
            for k in range(6):
                acc += inv[r, k] * dw[k, c]
            out[6 + r, c] += acc
        for r in range(3):
            acc = 0.0
            for m in range(3):
                y = 0.0
                for k in range(6):
                    y += inv[3 + m, k] * dw[k, c]
                acc += ji[r][m] * y
            out[9 + r, c] += acc
    return JAC_OK


@njit(cache=True)
def _outside(t: float, x: FloatArray, fp: FloatArray, sc: FloatArray) -> bool:
    """Whether some ``|xi_s|`` or ``|xi_v|`` is not below 1 at ``(t, x)``."""
    return not gap(t, x, fp, sc) > 0.0
