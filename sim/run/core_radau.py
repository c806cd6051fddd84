"""The Radau IIA integration of one transition, compiled: every step, without Python.

:func:`integrate` runs the method of :class:`sim.integrator.radau.RadauIIA` (same decisions, same
order of operations: simplified Newton in the eigenbasis of ``A^{-1}`` with the Jacobian frozen
over steps and the factorisations reused until ``h`` changes by 20 %, the filtered error
estimate, the predictive step-size controller) on the compiled closed loop of
:mod:`sim.plants.core_model`, and checks the event ``1 - max |xi|`` and the stall limits of
:func:`sim.run.execute._integrate` after each accepted step. It writes each accepted step's time,
state and collocation polynomial into the caller's buffers and returns when the transition
ends or fails, when the buffers are full or when ``t`` passes ``t_pause`` (progress reports);
the solver state lives in the arrays it is given, so a second call resumes. Scratch arrays are
allocated once per call, never per step. The real ``n x n`` and complex (real form
``2n x 2n``) systems are factored separately (the reference factors their block-diagonal
``3n x 3n`` at once: the same pivots, since partial pivoting never leaves a block).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sim.integrator.radau import (
    MAX_FACTOR,
    MIN_FACTOR,
    MU_COMPLEX,
    MU_REAL,
    NEWTON_MAXITER,
    TI,
    C,
    E,
    P,
    T,
)
from sim.model.kinematics import FloatArray
from sim.plants.core_model import JAC_OK, IntArray, disturbance, dynamics, gap, jacobian, wrench

__all__ = ["S_SIZE", "integrate"]

# the scalar state S
S_T, S_TB, S_H, S_HOLD, S_EOLD, S_LU, S_CURJAC, S_NFEV, S_NJEV, S_NLU = range(10)
S_TOL, S_RTOL, S_ATOL, S_MAXSTEP, S_OUT, S_STEP, S_MINSTEP, S_MAXSTEPS, S_JT, S_META = \
    range(10, 20)
S_STARTED = 21
S_SIZE = 22

FINISHED, FAILED, EVENT, STALL_MIN, STALL_MAX, PAUSE, JAC_FAILED = range(7)
""":func:`integrate`'s status codes (FAILED: step size below the spacing of doubles)."""
PAUSE_STEPS = 2000
"""Steps after which a call returns anyway, so that Python sees progress, cancellations and
signals (Ctrl-C) at least every few milliseconds, however slowly the solver advances."""

_MU_R, _MU_CR, _MU_CI = MU_REAL, MU_COMPLEX.real, MU_COMPLEX.imag
_C, _E, _P, _T, _TI = C.copy(), E.copy(), P.copy(), T.copy(), TI.copy()
_NM = NEWTON_MAXITER


@njit(cache=True)
def _lu(a: FloatArray, piv: IntArray) -> None:
    """In-place LU with partial pivoting (LAPACK's ``getf2``: first largest pivot; a zero
    pivot leaves its column, and the solve then gives non-finite values)."""
    n = a.shape[0]
    for c in range(n):
        p = c
        best = abs(a[c, c])
        for r in range(c + 1, n):
            v = abs(a[r, c])
            if v > best:
                best, p = v, r
        piv[c] = p
        if p != c:
            for k in range(n):
                a[c, k], a[p, k] = a[p, k], a[c, k]
        d = a[c, c]
        if d != 0.0:
            for r in range(c + 1, n):
                a[r, c] /= d
        for r in range(c + 1, n):
            m = a[r, c]
            if m != 0.0:
                for k in range(c + 1, n):
                    a[r, k] -= m * a[c, k]


@njit(cache=True)
def _solve(a: FloatArray, piv: IntArray, b: FloatArray) -> None:
    """``b <- A^{-1} b`` from :func:`_lu`'s factors."""
    n = a.shape[0]
    for c in range(n):
        p = piv[c]
        if p != c:
            b[c], b[p] = b[p], b[c]
    for r in range(n):
        acc = b[r]
        for k in range(r):
            acc -= a[r, k] * b[k]
        b[r] = acc
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for k in range(r + 1, n):
            acc -= a[r, k] * b[k]
        b[r] = acc / a[r, r]


@njit(cache=True)
def _factor_step(h_abs: float, h_abs_old: float, error_norm: float, error_norm_old: float) -> float:
    """:func:`sim.integrator.radau._factor` (``nan`` for an unknown previous step)."""
    if error_norm == 0.0:
        return math.inf
    mult = 1.0
    if not math.isnan(error_norm_old) and not math.isnan(h_abs_old):
        mult = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    return float(min(1.0, mult) * error_norm ** -0.25)


@njit(cache=True)
def _call(t: float, y: FloatArray, fp: FloatArray, mp: FloatArray, ag: FloatArray,
          dist: FloatArray, dv: FloatArray, sc: FloatArray, out: FloatArray, st: FloatArray
      ) -> None:
    """One counted right-hand side; ``nan`` (and one more outside evaluation) where the law
    is undefined."""
    st[S_NFEV] += 1.0
    w = sc[144:150]
    if wrench(t, y, fp, mp[0], w, sc):
        disturbance(t, dist, dv)
        if dynamics(y, w, dv, mp, ag, out):
            return
    out[:] = np.nan
    st[S_OUT] += 1.0


@njit(cache=True)
def _jac(t: float, y: FloatArray, fp: FloatArray, mp: FloatArray, ag: FloatArray, dist: FloatArray,
         st: FloatArray, smooth: FloatArray, jm: FloatArray, sc: FloatArray, dv: FloatArray,
         big: FloatArray, inv: FloatArray, yj: FloatArray) -> bool:
    st[S_NJEV] += 1.0
    code = jacobian(t, y, fp, mp, ag, dist, smooth, st[S_META:S_META + 2], jm, sc, dv, big, inv)
    if code != JAC_OK:
        st[S_JT] = t
        yj[:] = y
        return False
    return True


@njit(cache=True)
def _factor(jm: FloatArray, h: float, lur: FloatArray, pivr: IntArray, luc: FloatArray,
            pivc: IntArray) -> None:
    n = jm.shape[0]
    a, b = _MU_CR / h, _MU_CI / h
    for i in range(n):
        for k in range(n):
            lur[i, k] = -jm[i, k]
            luc[i, k] = -jm[i, k]
            luc[n + i, n + k] = -jm[i, k]
            luc[i, n + k] = 0.0
            luc[n + i, k] = 0.0
        lur[i, i] += _MU_R / h
        luc[i, i] += a
        luc[n + i, n + i] += a
        luc[i, n + i] = -b
        luc[n + i, i] = b
    _lu(lur, pivr)
    _lu(luc, pivc)


@njit(cache=True)
def integrate(fp: FloatArray, mp: FloatArray, ag: FloatArray, dist: FloatArray, st: FloatArray,
              y: FloatArray, f: FloatArray, jm: FloatArray, smooth: FloatArray, lur: FloatArray,
              pivr: IntArray, luc: FloatArray, pivc: IntArray, ts: FloatArray, ys: FloatArray,
              qs: FloatArray, count: int, t_pause: float, yj: FloatArray) -> tuple[int, int]:
    """Step from ``st[S_T]`` towards ``st[S_TB]``: ``(status, count)`` with the accepted
    steps ``1 .. count`` in ``ts``, ``ys`` and the polynomials of steps ``0 .. count - 1`` in
    ``qs`` (``y(t) = ys[k] + qs[k] [x, x^2, x^3]``, ``x = (t - ts[k]) / (ts[k+1] - ts[k])``);
    it returns ``PAUSE`` at ``t_pause``, with full buffers or after :data:`PAUSE_STEPS`.
    ``jm`` is the frozen Jacobian, ``smooth`` its plant part, ``lur``/``pivr`` and
    ``luc``/``pivc`` the factors of the real and complex systems (kept between calls); ``yj``
    receives the state where a Jacobian could not be evaluated (``JAC_FAILED``).
    """
    n = y.shape[0]
    cap = ts.shape[0] - 1
    entry = count
    nd = dist.shape[1]
    sc = np.empty(160)
    dv = np.empty(nd)
    dvs = np.empty((3, nd))
    big, inv = np.empty((6, 6)), np.empty((6, 6))
    z, z0, w, fz, g = (np.empty((3, n)), np.empty((3, n)), np.empty((3, n)),
                       np.empty((3, n)), np.empty((3, n)))
    ytmp, err, fnew, inv_scale, gc = (np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                      np.empty(2 * n))
    wsc = sc[144:150]
    if st[S_STARTED] == 0.0:
        st[S_STARTED] = 1.0
        _call(st[S_T], y, fp, mp, ag, dist, dv, sc, f, st)
        if not _jac(st[S_T], y, fp, mp, ag, dist, st, smooth, jm, sc, dv, big, inv, yj):
            return JAC_FAILED, count
        st[S_CURJAC] = 1.0
        st[S_LU] = 0.0
    while True:
        t = st[S_T]
        rtol, atol, tb = st[S_RTOL], st[S_ATOL], st[S_TB]
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h_abs, h_abs_old, err_old = st[S_H], st[S_HOLD], st[S_EOLD]
        if h_abs > st[S_MAXSTEP] or h_abs < min_step:
            h_abs = st[S_MAXSTEP] if h_abs > st[S_MAXSTEP] else min_step
            h_abs_old, err_old = math.nan, math.nan
        rejected = False
        converged = False
        n_iter = 0
        rate = -1.0
        h = 0.0
        t_new = t
        error_norm = 0.0
        safety = 0.0
        while True:
            if h_abs < min_step:
                return FAILED, count
            t_new = min(t + h_abs, tb)
            h = t_new - t
            h_abs = abs(h)
            if count == 0:
                z0[:] = 0.0
            else:
                t_o, h_o = ts[count - 1], ts[count] - ts[count - 1]
                for s in range(3):
                    xs = (t + h * _C[s] - t_o) / h_o
                    x2 = xs * xs
                    for i in range(n):
                        q = qs[count - 1, i]
                        z0[s, i] = (q[0] * xs + q[1] * x2 + q[2] * x2 * xs
                                    + (ys[count - 1, i] - y[i]))
            for i in range(n):
                inv_scale[i] = 1.0 / (atol + abs(y[i]) * rtol)
            while True:
                if st[S_LU] == 0.0:
                    _factor(jm, h, lur, pivr, luc, pivc)
                    st[S_NLU] += 2.0
                    st[S_LU] = 1.0
                # --- simplified Newton (sim.integrator.radau.RadauIIA._newton)
                a, b = _MU_CR / h, _MU_CI / h
                for s in range(3):
                    for i in range(n):
                        w[s, i] = _TI[s, 0] * z0[0, i] + _TI[s, 1] * z0[1, i] \
                            + _TI[s, 2] * z0[2, i]
                z[:] = z0
                for s in range(3):
                    disturbance(t + _C[s] * h, dist, dvs[s])
                norm_old = -1.0
                rate = -1.0
                converged = False
                tol = st[S_TOL]
                for k in range(_NM):
                    n_iter = k + 1
                    finite = True
                    for s in range(3):
                        ts_ = t + _C[s] * h
                        for i in range(n):
                            ytmp[i] = y[i] + z[s, i]
                        ok = wrench(ts_, ytmp, fp, mp[0], wsc, sc) and \
                            dynamics(ytmp, wsc, dvs[s], mp, ag, fz[s])
                        if not ok:
                            fz[s, :] = np.nan
                            st[S_OUT] += 1.0
                    st[S_NFEV] += 3.0
                    for s in range(3):
                        for i in range(n):
                            if not math.isfinite(fz[s, i]):
                                finite = False
                    if not finite:
                        break
                    for i in range(n):
                        f0, f1, f2 = fz[0, i], fz[1, i], fz[2, i]
                        g[0, i] = _TI[0, 0] * f0 + _TI[0, 1] * f1 + _TI[0, 2] * f2 \
                            - _MU_R / h * w[0, i]
                        g[1, i] = _TI[1, 0] * f0 + _TI[1, 1] * f1 + _TI[1, 2] * f2 \
                            - (a * w[1, i] - b * w[2, i])
                        g[2, i] = _TI[2, 0] * f0 + _TI[2, 1] * f1 + _TI[2, 2] * f2 \
                            - (b * w[1, i] + a * w[2, i])
                    _solve(lur, pivr, g[0])
                    gc[:n] = g[1]
                    gc[n:] = g[2]
                    _solve(luc, pivc, gc)
                    g[1] = gc[:n]
                    g[2] = gc[n:]
                    acc = 0.0
                    for s in range(3):
                        for i in range(n):
                            v = g[s, i] * inv_scale[i]
                            acc += v * v
                    dw_norm = math.sqrt(acc / (3 * n))
                    if norm_old >= 0.0:
                        rate = dw_norm / norm_old
                        if rate >= 1.0 or rate ** (_NM - k) / (1.0 - rate) * dw_norm > tol:
                            break
                    for s in range(3):
                        for i in range(n):
                            w[s, i] += g[s, i]
                    for s in range(3):
                        for i in range(n):
                            z[s, i] = _T[s, 0] * w[0, i] + _T[s, 1] * w[1, i] \
                                + _T[s, 2] * w[2, i]
                    if dw_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dw_norm < tol):
                        converged = True
                        break
                    norm_old = dw_norm
                if converged or st[S_CURJAC] != 0.0:
                    break
                if not _jac(t, y, fp, mp, ag, dist, st, smooth, jm, sc, dv, big, inv, yj):
                    return JAC_FAILED, count
                st[S_CURJAC] = 1.0
                st[S_LU] = 0.0
            if not converged:
                h_abs *= 0.5
                st[S_LU] = 0.0
                continue
            for i in range(n):
                ytmp[i] = y[i] + z[2, i]
                err[i] = f[i] + (_E[0] * z[0, i] + _E[1] * z[1, i] + _E[2] * z[2, i]) / h
            _solve(lur, pivr, err)
            acc = 0.0
            for i in range(n):
                inv_scale[i] = 1.0 / (atol + max(abs(y[i]), abs(ytmp[i])) * rtol)
                v = err[i] * inv_scale[i]
                acc += v * v
            error_norm = math.sqrt(acc / n)
            safety = 0.9 * (2 * _NM + 1) / (2 * _NM + n_iter)
            if rejected and error_norm > 1.0:
                for i in range(n):
                    fnew[i] = y[i] + err[i]
                _call(t, fnew, fp, mp, ag, dist, dv, sc, err, st)
                for i in range(n):
                    err[i] += (_E[0] * z[0, i] + _E[1] * z[1, i] + _E[2] * z[2, i]) / h
                _solve(lur, pivr, err)
                acc = 0.0
                for i in range(n):
                    v = err[i] * inv_scale[i]
                    acc += v * v
                error_norm = math.sqrt(acc / n)
            if error_norm <= 1.0:
                break
            h_abs *= max(MIN_FACTOR, safety * _factor_step(h_abs, h_abs_old, error_norm,
                                                           err_old))
            st[S_LU] = 0.0
            rejected = True
        refresh = n_iter > 2 and rate >= 0.0 and rate > 1e-3
        factor = min(MAX_FACTOR, safety * _factor_step(h_abs, h_abs_old, error_norm, err_old))
        if not refresh and factor < 1.2:
            factor = 1.0
        else:
            st[S_LU] = 0.0
        _call(t_new, ytmp, fp, mp, ag, dist, dv, sc, fnew, st)
        if refresh and not _jac(t_new, ytmp, fp, mp, ag, dist, st, smooth, jm, sc, dv, big,
                                inv, yj):
            return JAC_FAILED, count
        st[S_CURJAC] = 1.0 if refresh else 0.0
        st[S_HOLD], st[S_EOLD] = st[S_H], error_norm
        st[S_H] = h_abs * factor
        # the accepted step: its polynomial Q = Z^T P, then the new point
        for i in range(n):
            for c in range(3):
                qs[count, i, c] = z[0, i] * _P[0, c] + z[1, i] * _P[1, c] + z[2, i] * _P[2, c]
        count += 1
        ts[count] = t_new
        ys[count] = ytmp
        y[:] = ytmp
        f[:] = fnew
        st[S_T] = t_new
        st[S_STEP] = abs(t_new - t)
        if not gap(t_new, ytmp, fp, sc) > 0.0:
            return EVENT, count
        if t_new >= tb:
            return FINISHED, count
        if st[S_STEP] < st[S_MINSTEP]:
            return STALL_MIN, count
        if count + 1 > st[S_MAXSTEPS]:
            return STALL_MAX, count
        if t_new >= t_pause or count == cap or count - entry >= PAUSE_STEPS:
            return PAUSE, count
