"""The law linearised: analytic derivatives of the PPC inputs along the object state.

Not a step of the paper: the implicit (Radau) integration of :mod:`sim.run.execute` needs the
Jacobian of the closed loop, whose stiff part is the controller's (see
:class:`sim.plants.closed_loop.ClosedLoop`). With ``a = P_v^{-1} R_v eps_v`` of the velocity funnel
(:mod:`sim.control.funnel`):

* ``a_k`` depends on ``x_O,k`` and ``x_O_dot,k`` only (diagonal blocks):
  ``da_k/dx_O_dot,k = 4 (1 + xi_v eps_v) / ((1 - xi_v^2)^2 rho_v^2)`` and
  ``da_k/dx_O,k = da_k/dx_O_dot,k g_s 2 / ((1 - xi_s^2) rho_s)`` (through ``x*_d_dot``);
* the net wrench ``-g_v [a_f; J_O^{-T} a_t]`` (:func:`net_wrench_jacobian`) adds the pitch and
  yaw derivatives of ``J_O^{-T}``;
* the inputs ``u_i = -c_i g_v J_Oi^{-T} a`` of :mod:`sim.control.input_law` (:func:`input_jacobian`)
  add the ``eta_O`` derivatives of ``J_O``, ``rho_i`` and ``J_Ei`` (:func:`eta_terms`); the
  internal-force term's (an option, :mod:`sim.control.options`) by central differences.

>>> euler_jacobian(1.0, 0.0, 1.0, 0.0).tolist()
[[1.0, -0.0, 0.0], [0.0, 1.0, 0.0], [-0.0, 0.0, 1.0]]
"""

from __future__ import annotations

import math

import numpy as np

from sim.control.funnel import Funnel, FunnelErrors, FunnelLaw, transformed_error
from sim.control.input_law import GraspGeometry, InputLaw, skews
from sim.control.options import add_internal_force, internal_force_term
from sim.errors import SimulationError
from sim.model.kinematics import FloatArray, cross, rotation_partials

__all__ = [
    "a_jacobian",
    "eta_terms",
    "euler_jacobian",
    "euler_jacobian_partials",
    "input_jacobian",
    "net_wrench_jacobian",
]


def euler_jacobian(ct: float, st: float, cp: float, sp: float) -> FloatArray:
    """``J`` of the ZYX angles (``eta_dot`` to the angular velocity) from the cosines and
    sines of the pitch (``ct``, ``st``) and the yaw (``cp``, ``sp``)."""
    return np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])


def euler_jacobian_partials(ct: float, st: float, cp: float, sp: float) -> FloatArray:
    """``dJ / d eta_k`` for ``k = 0, 1, 2`` (roll, pitch, yaw): ``(3, 3, 3)``."""
    out = np.zeros((3, 3, 3))
    out[1] = [[-cp * st, 0.0, 0.0], [-sp * st, 0.0, 0.0], [-ct, 0.0, 0.0]]
    out[2] = [[-sp * ct, -cp, 0.0], [cp * ct, -sp, 0.0], [0.0, 0.0, 0.0]]
    return out


def a_jacobian(
    funnels: FunnelLaw, t: float, x: FloatArray, funnel: Funnel
) -> tuple[FunnelErrors, FloatArray, FloatArray, FloatArray]:
    """The funnel signals, ``a`` and its diagonal derivatives along ``x_O`` and ``x_O_dot``;
    raises :class:`~sim.errors.SimulationError` outside the funnel."""
    err = funnels.errors(t, x, funnel)
    if err is None:
        raise SimulationError(f"du/dx requested outside the funnel at t = {t} s")
    xi_s, rho_s, xi_v, rho_v, a = err[4], err[3], err[8], err[7], err[9]
    eps_v = transformed_error(xi_v)
    one = 1.0 - xi_v * xi_v
    da_dv = 4.0 * (1.0 + xi_v * eps_v) / (one * one * rho_v * rho_v)
    da_dp = da_dv * funnels.g_s * 2.0 / ((1.0 - xi_s * xi_s) * rho_s)
    return err, a, da_dp, da_dv


def net_wrench_jacobian(funnels: FunnelLaw, t: float, x: FloatArray,
                        funnel: Funnel) -> tuple[FloatArray, FloatArray]:
    """The net wrench ``-g_v [a_f; J_O^{-T} a_t]`` and its analytic derivative along ``x``
    (6 x 12).

    ``a_k`` depends on ``x_O,k`` and ``x_O_dot,k`` only; ``J_O^{-T}`` on the pitch and
    yaw. Scalar code (called at every Jacobian refresh of the integration).
    """
    xl = x.tolist()
    pd, vd = funnel.segment.scalar(t)
    rs, rv = funnel.scalars(t)
    ff, gs = funnels.ff, funnels.g_s_list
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
    gv = -funnels.gains.g_v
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


def input_jacobian(law: InputLaw, a: FloatArray, da_dp: FloatArray, da_dv: FloatArray,
                   eta: FloatArray,
                   internal_force: tuple[float, ...] | None) -> tuple[FloatArray, FloatArray]:
    """``u`` (6N) and the analytic ``du/dx`` (6N x 12) at ``a`` and its diagonal derivatives
    (:func:`a_jacobian`), at the object orientation ``eta``; the internal-force term's
    ``eta`` derivative is taken by central differences."""
    geo = law.geometry(eta)
    u, tau = law.inputs(a, geo)
    if internal_force is not None:
        u, tau = add_internal_force(u, tau, geo, internal_force)
        tau = tau - np.einsum(
            "nij,nj->ni", np.linalg.inv(np.transpose(geo.je, (0, 2, 1))),
            internal_force_term(internal_force, geo, law.n)[:, 3:])
    da = np.zeros((6, 12))
    da[:, :6] = np.diag(da_dp)
    da[:, 6:] = np.diag(da_dv)
    scale = law.scale
    out = np.zeros((law.n, 6, 12))
    out[:, :3, :] = scale[:, None, None] * da[None, :3, :]
    dtau = scale[:, None, None] * (
        (geo.jo_inv_t @ da[3:])[None] + np.einsum("nij,jk->nik", skews(geo.levers), da[:3])
    )  # -rho x da_f = S(da_f) rho ... written as -S(rho) da_f = S(rho)^T da_f
    out[:, 3:, :] = np.einsum("nji,njk->nik", geo.je, dtau)
    out[:, 3:, 3:6] += eta_terms(law, eta, geo, a, tau)
    if internal_force is not None:
        h = 1e-7
        for k in range(3):
            d = np.zeros(3)
            d[k] = h
            plus = internal_force_term(internal_force, law.geometry(eta + d), law.n)
            minus = internal_force_term(internal_force, law.geometry(eta - d), law.n)
            out[:, :, 3 + k] += (plus - minus) / (2.0 * h)
    return u.reshape(-1), out.reshape(6 * law.n, 12)


def eta_terms(law: InputLaw, eta: FloatArray, geo: GraspGeometry, a: FloatArray,
              tau: FloatArray) -> FloatArray:
    """``d m_i / d eta_O`` at fixed ``a``: ``(N, 3, 3)``, from ``m_i = J_Ei^T tau_i``."""
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    jo = euler_jacobian(ct, st, cp, sp)
    d_jo = euler_jacobian_partials(ct, st, cp, sp)
    d_rot = rotation_partials(eta)
    scale = law.scale
    a_f, base = a[:3], geo.jo_inv_t @ a[3:]
    out = np.empty((law.n, 3, 3))
    for i in range(law.n):
        je = geo.je[i]
        # eta_Ei_dot = J_Ei^{-1} J_O eta_O_dot, so d eta_Ei / d eta_O = J_Ei^{-1} J_O.
        chain = np.linalg.solve(je, jo)
        cte, ste = je[0, 0] ** 2 + je[1, 0] ** 2, -je[2, 0]
        cte = math.sqrt(cte)
        d_je_e = euler_jacobian_partials(cte, ste, je[1, 1], -je[0, 1])
        d_je = np.einsum("lij,lk->kij", d_je_e, chain)
        for k in range(3):
            d_rho = d_rot[k] @ law.r[i]
            d_base = -geo.jo_inv_t @ d_jo[k].T @ base
            d_tau = scale[i] * (d_base - cross(d_rho, a_f))
            out[i, :, k] = d_je[k].T @ tau[i] + je.T @ d_tau
    return out
