"""A lean 3-stage Radau IIA (order 5) integrator for small dense stiff systems.

The method of Hairer & Wanner, *Solving ODEs II*, Sec. IV.8 (RADAU5), with the same
decisions as :class:`scipy.integrate.Radau` so that both take the same steps on the same
problem: the collocation system is solved by a simplified Newton iteration in the
eigenbasis of ``A^{-1}`` (the real ``mu_real / h - J`` and the complex ``mu_complex / h - J``,
the Jacobian frozen over steps, both factored at once as one block-diagonal real ``3n x 3n``
matrix, the complex block in real form), started from the previous step's
collocation polynomial; the embedded error estimate is filtered through the real
factorization (and once more after a rejection); the step size follows the predictive
(Gustafsson) controller with a safety factor that falls with the Newton iterations; ``J`` is
refreshed after a slowly converging step or a failed Newton iteration, the factorizations
only when ``h`` changes by 20 % or more.

What it saves over SciPy is overhead only, which dominates for a 12-dimensional system: no
argument checking or wrapping per call, one LAPACK ``getrf``/``getrs`` for both systems, no
complex arithmetic, scalar norms, one interpolant object per step. The tableau constants
are derived here from the Butcher matrix (the tests check them against SciPy's). A
right-hand side returning a non-finite value makes the Newton iteration fail, so the step is
retried at half its size.

>>> import numpy as np
>>> ode = RadauIIA(lambda t, y: -y, 0.0, np.ones(1), 1.0, jac=lambda t, y: -np.eye(1),
...                rtol=1e-8, atol=1e-10, first_step=1e-3)
>>> while ode.status == "running":
...     _ = ode.step()
>>> abs(float(ode.y[0]) - float(np.exp(-1.0))) < 1e-8
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import DenseOutput
from scipy.linalg import lapack

from sim.model.kinematics import FloatArray

__all__ = ["MU_COMPLEX", "MU_REAL", "TI", "C", "E", "P", "RadauIIA", "RadauInterpolant", "T"]

_S6 = math.sqrt(6.0)
C = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
"""Collocation nodes (right Radau points on [0, 1])."""

_A = np.array([
    [(88.0 - 7.0 * _S6) / 360.0, (296.0 - 169.0 * _S6) / 1800.0, (-2.0 + 3.0 * _S6) / 225.0],
    [(296.0 + 169.0 * _S6) / 1800.0, (88.0 + 7.0 * _S6) / 360.0, (-2.0 - 3.0 * _S6) / 225.0],
    [(16.0 - _S6) / 36.0, (16.0 + _S6) / 36.0, 1.0 / 9.0],
])
"""The Butcher matrix of Radau IIA, order 5."""


def _eigenbasis() -> tuple[float, complex, FloatArray]:
    """``A^{-1} = T diag-block(mu_real, [[Re, -Im], [Im, Re]] of mu_complex) T^{-1}``; each
    eigenvector scaled to a last component of 1 (real form: ``[v_real, Re v, Im v]`` for the
    eigenvalue with positive imaginary part); ``mu_complex`` is the other one, its conjugate:
    in that basis the complex pair of Newton corrections is ``W_1 + i W_2``."""
    lam, vec = np.linalg.eig(np.linalg.inv(_A))
    k_real = int(np.argmin(np.abs(lam.imag)))
    k_cplx = int(np.argmax(lam.imag))
    v_real = (vec[:, k_real] / vec[2, k_real]).real
    v_cplx = vec[:, k_cplx] / vec[2, k_cplx]
    basis = np.column_stack([v_real, v_cplx.real, v_cplx.imag])
    return float(lam[k_real].real), complex(lam[k_cplx].conjugate()), np.asarray(basis)


MU_REAL, MU_COMPLEX, T = _eigenbasis()
TI = np.linalg.inv(T)
_EYE3 = np.eye(3)
E = np.array([-13.0 - 7.0 * _S6, -13.0 + 7.0 * _S6, -1.0]) / 3.0
"""Weights of the embedded error estimate ``(mu_real / h - J)^{-1} (f0 + E Z / h)``."""
P = np.linalg.inv(np.array([[c, c * c, c * c * c] for c in C])).T
"""``Q = Z^T P``: coefficients of ``x, x^2, x^3`` of the collocation polynomial."""

NEWTON_MAXITER = 6
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
TOO_SMALL_STEP = "Required step size is less than spacing between numbers."

Fun = Callable[[float, FloatArray], FloatArray]


class RadauInterpolant(DenseOutput):
    """The collocation polynomial of one step ``[t_old, t]``: ``y_old + Q [x, x^2, x^3]``."""

    def __init__(self, t_old: float, t: float, y_old: FloatArray, q: FloatArray) -> None:
        super().__init__(t_old, t)
        self.h = t - t_old
        self.q = q
        self.y_old = y_old

    def predict(self, t: FloatArray, y: FloatArray) -> FloatArray:
        """``(p(t_k) - y)_k`` for the times ``t`` (3): the next step's Newton start."""
        x = (t - self.t_old) / self.h
        x2 = x * x
        return np.asarray((self.q @ np.array([x, x2, x2 * x])).T + (self.y_old - y))

    def _call_impl(self, t: Any) -> FloatArray:
        x = (np.asarray(t, dtype=np.float64) - self.t_old) / self.h
        if x.ndim == 0:
            return np.asarray(self.y_old + self.q @ np.array([x, x * x, x * x * x]))
        powers = np.vstack([x, x * x, x * x * x])
        return np.asarray(self.q @ powers + self.y_old[:, None])


def _rms(v: FloatArray) -> float:
    flat = v.ravel()
    return math.sqrt(float(flat @ flat) / flat.size)


class RadauIIA:
    """Radau IIA of order 5 from ``t0`` to ``t_bound`` for ``y' = fun(t, y)`` with the dense
    Jacobian ``jac(t, y)`` (the constructor's signature is SciPy's); the interface of
    :class:`scipy.integrate.OdeSolver` that :mod:`sim.run.execute` uses (``step``, ``status``,
    ``t``, ``y``, ``step_size``, ``dense_output``, ``nfev``, ``njev``, ``nlu``).
    """

    def __init__(self, fun: Fun, t0: float, y0: FloatArray, t_bound: float, *, jac: Fun,
                 rtol: float = 1e-3, atol: float = 1e-6, first_step: float | None = None,
                 max_step: float = math.inf) -> None:
        if not t_bound > t0:
            raise ValueError("RadauIIA integrates forward only (t_bound > t0)")
        self._fun, self._jac = fun, jac
        self.t, self.t_bound, self.t_old = float(t0), float(t_bound), float(t0)
        self.y = np.array(y0, dtype=np.float64)
        self.n = self.y.shape[0]
        self.rtol, self.atol, self.max_step = float(rtol), float(atol), float(max_step)
        self.nfev, self.njev, self.nlu = 0, 0, 0
        self.f = self.fun(self.t, self.y)
        if first_step is None:
            first_step = 1e-6 * (t_bound - t0)  # the project always passes one
        if not 0.0 < first_step <= t_bound - t0:
            raise ValueError("first_step must be in (0, t_bound - t0]")
        self.h_abs = float(first_step)
        self.h_abs_old: float | None = None
        self.error_norm_old: float | None = None
        self.newton_tol = max(10.0 * np.finfo(float).eps / rtol, min(0.03, rtol**0.5))
        self.J = self.jacobian(self.t, self.y)
        self.current_jac = True
        self.lu: tuple[Any, Any] | None = None
        n = self.n
        self._diag = np.arange(3 * n) * (3 * n + 1)
        self._upper = (n + np.arange(n)) * (3 * n) + 2 * n + np.arange(n)  # block (1, 2)
        self._lower = (2 * n + np.arange(n)) * (3 * n) + n + np.arange(n)  # block (2, 1)
        self.sol: RadauInterpolant | None = None
        self.step_size: float | None = None
        self.status = "running"

    def fun(self, t: float, y: FloatArray) -> FloatArray:
        self.nfev += 1
        return self._fun(t, y)

    def jacobian(self, t: float, y: FloatArray) -> FloatArray:
        self.njev += 1
        return np.asarray(self._jac(t, y), dtype=np.float64)

    def _factor(self, h: float) -> None:
        """Factor ``K = L (x) I - I (x) J`` (``3n x 3n``, block diagonal): the real
        ``mu_real / h - J`` and, in real form, the complex ``mu_complex / h - J``; ``L`` is the
        eigenvalue block of ``A^{-1} / h``. One LAPACK call for both (counted as two, like
        SciPy's separate real and complex factorizations)."""
        self.nlu += 2
        n = self.n
        k = np.kron(_EYE3, -self.J)
        a, b = MU_COMPLEX.real / h, MU_COMPLEX.imag / h
        flat = k.reshape(-1)
        flat[self._diag] += np.repeat([MU_REAL / h, a, a], n)
        flat[self._upper] = -b
        flat[self._lower] = b
        lu, piv, info = lapack.dgetrf(k, overwrite_a=True)
        if info < 0:  # pragma: no cover - argument errors only
            raise ValueError(f"LAPACK getrf failed (info = {info})")
        # a singular factor (info > 0) is used as is, like SciPy's: Newton then fails
        self.lu = (lu, piv)

    def _solve_real(self, b: FloatArray) -> FloatArray:
        """``(mu_real / h - J)^{-1} b``: the first block of ``K`` (its LU is block diagonal,
        partial pivoting never leaves a block)."""
        assert self.lu is not None
        rhs = np.zeros(3 * self.n)
        rhs[: self.n] = b
        return np.asarray(lapack.dgetrs(self.lu[0], self.lu[1], rhs)[0][: self.n])

    def _newton(self, t: float, y: FloatArray, h: float, z0: FloatArray,
                inv_scale: FloatArray) -> tuple[bool, int, FloatArray, float | None]:
        """Simplified Newton on the collocation system: converged, iterations, ``Z``, rate."""
        assert self.lu is not None
        lu, piv = self.lu
        a, b = MU_COMPLEX.real / h, MU_COMPLEX.imag / h
        lam = np.array([[MU_REAL / h, 0.0, 0.0], [0.0, a, -b], [0.0, b, a]])
        shape = (3, self.n)
        w = TI @ z0
        z = z0
        f = np.empty((3, self.n))
        times = (t + C[0] * h, t + C[1] * h, t + h)
        tol = self.newton_tol
        fun = self._fun
        norm_old: float | None = None
        rate: float | None = None
        for k in range(NEWTON_MAXITER):
            f[0] = fun(times[0], y + z[0])
            f[1] = fun(times[1], y + z[1])
            f[2] = fun(times[2], y + z[2])
            self.nfev += 3
            if not np.isfinite(f).all():
                return False, k + 1, z, rate
            # real: (mu_r/h - J) dW_0 = g_0; complex: (mu_c/h - J)(dW_1 + i dW_2) = g_1 + i g_2
            g = TI @ f - lam @ w
            dw = lapack.dgetrs(lu, piv, g.reshape(-1))[0].reshape(shape)
            dw_norm = _rms(dw * inv_scale)
            if norm_old is not None:
                rate = dw_norm / norm_old
                if rate >= 1.0 or rate ** (NEWTON_MAXITER - k) / (1.0 - rate) * dw_norm > tol:
                    return False, k + 1, z, rate
            w = w + dw
            z = T @ w
            if dw_norm == 0.0 or (rate is not None and rate / (1.0 - rate) * dw_norm < tol):
                return True, k + 1, z, rate
            norm_old = dw_norm
        return False, NEWTON_MAXITER, z, rate

    def step(self) -> str | None:
        """One accepted step (or a failure: ``status = "failed"`` and a message)."""
        if self.status != "running":
            raise RuntimeError("attempt to step on a finished or failed solver")
        t, y, f = self.t, self.y, self.f
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        h_abs, h_abs_old, err_old = self.h_abs, self.h_abs_old, self.error_norm_old
        if h_abs > self.max_step or h_abs < min_step:
            h_abs = self.max_step if h_abs > self.max_step else min_step
            h_abs_old, err_old = None, None
        rejected = False
        while True:
            if h_abs < min_step:
                self.status = "failed"
                return TOO_SMALL_STEP
            t_new = min(t + h_abs, self.t_bound)
            h = t_new - t
            h_abs = abs(h)
            # start from the previous step's collocation polynomial
            z0 = np.zeros((3, self.n)) if self.sol is None else self.sol.predict(t + h * C, y)
            inv_scale = 1.0 / (self.atol + np.abs(y) * self.rtol)
            while True:
                if self.lu is None:
                    self._factor(h)
                converged, n_iter, z, rate = self._newton(t, y, h, z0, inv_scale)
                if converged or self.current_jac:
                    break
                self.J = self.jacobian(t, y)
                self.current_jac = True
                self.lu = None
            if not converged:
                h_abs *= 0.5
                self.lu = None
                continue
            y_new = y + z[2]
            ze = (E @ z) / h
            error = self._solve_real(f + ze)
            inv_scale = 1.0 / (self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol)
            error_norm = _rms(error * inv_scale)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1.0:
                error = self._solve_real(self.fun(t, y + error) + ze)
                error_norm = _rms(error * inv_scale)
            if error_norm <= 1.0:
                break
            h_abs *= max(MIN_FACTOR, safety * _factor(h_abs, h_abs_old, error_norm, err_old))
            self.lu = None
            rejected = True
        refresh = n_iter > 2 and rate is not None and rate > 1e-3
        factor = min(MAX_FACTOR, safety * _factor(h_abs, h_abs_old, error_norm, err_old))
        if not refresh and factor < 1.2:
            factor = 1.0
        else:
            self.lu = None
        f_new = self.fun(t_new, y_new)
        if refresh:
            self.J = self.jacobian(t_new, y_new)
        self.current_jac = refresh
        self.h_abs_old, self.error_norm_old = self.h_abs, error_norm
        self.h_abs = h_abs * factor
        self.t_old, self.t, self.y, self.f = t, t_new, y_new, f_new
        self.step_size = abs(t_new - t)
        self.sol = RadauInterpolant(t, t_new, y, z.T @ P)
        if t_new >= self.t_bound:
            self.status = "finished"
        return None

    def dense_output(self) -> RadauInterpolant:
        """The interpolant of the last step."""
        assert self.sol is not None
        return self.sol


def _factor(h_abs: float, h_abs_old: float | None, error_norm: float,
            error_norm_old: float | None) -> float:
    """Step-size factor: the predictive controller of Hairer & Wanner (IV.8.25) when the
    previous step is known, else the classical ``err^(-1/4)``."""
    if error_norm == 0.0:
        return math.inf
    mult = 1.0
    if error_norm_old is not None and h_abs_old is not None:
        mult = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    return float(min(1.0, mult) * error_norm**-0.25)
