"""The ``"mujoco"`` plant's stepping loop, compiled: one call per record interval.

The same arithmetic as the reference path of :class:`sim.plants.mujoco_plant.MujocoPlant`
(``object_state``, ``_apply_grasps`` / ``_apply``, :func:`~sim.plants.mujoco_plant.\
velocity_gains` and ``_disturb``) written for numba over the engine's own arrays (MuJoCo's
numpy views of ``MjData`` / ``MjModel``, written in place) and preallocated buffers: nothing
here allocates (but the record's and the redundant robots' SVDs). The funnel's and the
segment's numbers come packed in ``fp`` as for the lumped plant's compiled core
(:mod:`sim.plants.core_model`); they are computed once per step (:func:`_prepare`: the
desired pose, ``rho_s``, ``rho_v``) and each agent's law reads them (:func:`_net`: the
velocity funnel's ``a`` and its diagonal derivative, as ``core_model._funnel_a`` computes
them, with one ``atanh`` where it takes two ``log1p``).

:func:`law` returns a code (:data:`OK`, :data:`EXIT`, :data:`SINGULAR_OBJECT`,
:data:`SINGULAR_EE`, :data:`PITCH`) and ``info = [agent, angle]`` says which agent and which
pitch; the caller raises the reference's exceptions from them.

:func:`interval` runs up to one record interval of engine steps in one call: MuJoCo's C
``mj_step1``, the law, the null-space and record terms (``mj_jac`` for each robot) and
``mj_step2``, called directly from the machine code as external symbols of ``libmujoco``
(the library the ``mujoco`` package ships and its bindings use; loaded into the process once
by :func:`load_engine`, before this module is imported: numba resolves the symbols by name, so
the cached machine code holds no address). ``mjModel*`` and ``mjData*`` are the bindings'
``_address``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, types

from sim.model.kinematics import FloatArray
from sim.plants.core_model import (
    FP_DS,
    FP_DV,
    FP_FF,
    FP_GS,
    FP_GV,
    FP_LS,
    FP_LV,
    FP_SINF,
    FP_T0F,
    FP_VINF,
    IntArray,
    desired,
)

__all__ = ["EXIT", "OK", "PITCH", "SINGULAR_EE", "SINGULAR_OBJECT", "interval", "joint_terms",
           "law", "segments"]

OK, EXIT, SINGULAR_OBJECT, SINGULAR_EE, PITCH = 0, 1, 2, 3, 4
TWO_PI = 2.0 * math.pi

_PTR = types.uintp
mj_step1: Any = types.ExternalFunction("mj_step1", types.void(_PTR, _PTR))
mj_step2: Any = types.ExternalFunction("mj_step2", types.void(_PTR, _PTR))
mj_step: Any = types.ExternalFunction("mj_step", types.void(_PTR, _PTR))
mj_jac: Any = types.ExternalFunction("mj_jac", types.void(_PTR, _PTR, _PTR, _PTR, _PTR,
                                                          types.intc))
"""MuJoCo's C functions (``mjModel*``, ``mjData*`` as addresses): resolved by name in the
process's loaded libraries (:func:`sim.plants.mujoco_fast.load_engine`)."""


@njit(cache=True)
def _euler(r: FloatArray, ref: FloatArray, eta: FloatArray) -> float:
    """ZYX angles of the row-major rotation ``r`` (9) into ``eta``, each nearest ``ref``
    (``ref`` is updated); returns ``cos(theta)``."""
    phi = math.atan2(r[7], r[8])
    theta = math.atan2(-r[6], math.hypot(r[0], r[3]))
    psi = math.atan2(r[3], r[0])
    phi += TWO_PI * round((ref[0] - phi) / TWO_PI)
    psi += TWO_PI * round((ref[2] - psi) / TWO_PI)
    ref[0], ref[1], ref[2] = phi, theta, psi
    eta[0], eta[1], eta[2] = phi, theta, psi
    return math.cos(theta)


@njit(cache=True)
def _rates(eta: FloatArray, wx: float, wy: float, wz: float, out: FloatArray,
           cs: FloatArray) -> None:
    """ZYX angle rates of the world angular velocity ``w`` at ``eta`` into ``out`` (3);
    ``cs`` (4) gets ``cos theta, sin theta, cos psi, sin psi`` (for :func:`_net`)."""
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    cs[0], cs[1], cs[2], cs[3] = ct, st, cp, sp
    out[0] = (cp * wx + sp * wy) / ct
    out[1] = -sp * wx + cp * wy
    out[2] = (cp * wx + sp * wy) * st / ct + wz


@njit(cache=True)
def _prepare(t: float, fp: FloatArray, pre: FloatArray) -> None:
    """The funnel's and the segment's numbers at ``t``, the same for every agent, into ``pre``
    (24): ``x_d`` (6), ``x_d_dot`` (6), ``rho_s`` (6) and ``rho_v`` (6), as
    :func:`sim.plants.core_model._funnel_a` computes them (one exp per distinct rate)."""
    desired(t, fp, pre[0:6], pre[6:12])
    dt = t - fp[FP_T0F]
    ls_, es, lv_, ev = math.nan, 0.0, math.nan, 0.0
    for k in range(6):
        if fp[FP_LS + k] != ls_:
            ls_ = fp[FP_LS + k]
            es = math.exp(-ls_ * dt)
        if fp[FP_LV + k] != lv_:
            lv_ = fp[FP_LV + k]
            ev = math.exp(-lv_ * dt)
        pre[12 + k] = fp[FP_DS + k] * es + fp[FP_SINF + k]
        pre[18 + k] = fp[FP_DV + k] * ev + fp[FP_VINF + k]


@njit(cache=True)
def _net(x: FloatArray, fp: FloatArray, pre: FloatArray, limit: float, w: FloatArray,
         g: FloatArray, sc: FloatArray, cs: FloatArray) -> int:
    """The net wrench ``w`` (6) of the law at ``x`` (the funnel's numbers at this step in
    ``pre``, :func:`_prepare`) and its velocity gains ``g_v d a_k / d e_v,k`` (6) into ``g``:
    :data:`OK`, :data:`EXIT` outside the funnel, :data:`PITCH` past the pitch guard (checked
    after the funnel, as the reference does). ``log1p(xi) - log1p(-xi)`` is computed as
    ``2 atanh(xi)`` (one call, the same to rounding); ``cs`` the trigonometry of ``x``'s
    angles (:func:`_rates`), for ``J_O^{-T}`` (:func:`sim.plants.core_model.wrench_of`'s)."""
    a = sc[12:18]
    ff, gv = fp[FP_FF], fp[FP_GV]
    for k in range(6):
        rs, rv = pre[12 + k], pre[18 + k]
        xi = (x[k] - pre[k]) / rs
        if not -1.0 < xi < 1.0:
            return EXIT
        gs = fp[FP_GS + k]
        xv = (x[6 + k] - ff * pre[6 + k] + gs * (2.0 * math.atanh(xi))) / rv
        if not -1.0 < xv < 1.0:
            return EXIT
        eps_v = 2.0 * math.atanh(xv)
        one = 1.0 - xv * xv
        a[k] = 2.0 * eps_v / (one * rv)
        g[k] = gv * (4.0 * (1.0 + xv * eps_v) / (one * one * rv * rv))
    if not abs(x[4]) <= limit:
        return PITCH
    ct, st, cp, sp = cs[0], cs[1], cs[2], cs[3]
    a3, a4, a5 = a[3], a[4], a[5]
    m = -gv
    w[0], w[1], w[2] = m * a[0], m * a[1], m * a[2]
    w[3] = m * (cp / ct * a3 - sp * a4 + cp * st / ct * a5)
    w[4] = m * (sp / ct * a3 + cp * a4 + sp * st / ct * a5)
    w[5] = m * a5
    return OK


@njit(cache=True)
def _share(i: int, c: float, w: FloatArray, rx: float, ry: float, rz: float, g: FloatArray,
           dofs: int, vel: FloatArray, ctrl: FloatArray, biasprm: FloatArray) -> None:
    """Agent ``i``'s six actuators: ``ctrl = u_i + k v`` and bias ``-k`` (``k = c g``)."""
    fx, fy, fz = w[0], w[1], w[2]
    u0, u1, u2 = c * fx, c * fy, c * fz
    u3 = c * (w[3] - (ry * fz - rz * fy))
    u4 = c * (w[4] - (rz * fx - rx * fz))
    u5 = c * (w[5] - (rx * fy - ry * fx))
    b = 6 * i
    for k, u in enumerate((u0, u1, u2, u3, u4, u5)):
        gk = c * g[k] if k < dofs else 0.0
        ctrl[b + k] = u + gk * vel[b + k]
        biasprm[b + k, 2] = -gk


@njit(cache=True)
def law(t: float, grasp: bool, fp: FloatArray, limit: float, obj: int, xmat: FloatArray,
        qpos: FloatArray, qvel: FloatArray, sites: IntArray, site_xpos: FloatArray,
        site_xmat: FloatArray, vel: FloatArray, r_off: FloatArray, offsets: FloatArray,
        shares: FloatArray, eta_obj: FloatArray, eta_agent: FloatArray, dist: FloatArray,
        dist_bodies: IntArray, x: FloatArray, levers: FloatArray, ctrl: FloatArray,
        biasprm: FloatArray, xfrc: FloatArray, info: FloatArray, sc: FloatArray) -> int:
    """One engine step's law (see the module): the object's state into ``x`` (12), then each
    agent's actuators (``ctrl``, ``biasprm[:, 2]``; ``levers`` (N, 3) their ``rho_i``), then
    the disturbances into ``xfrc`` (rows ``dist_bodies``). ``grasp``: each agent reads the
    object through its own grasp (else all read the free body). ``sc`` scratch of 96.
    ``dist`` (7, 6 (N + 1)): amplitude, frequency, phase, then ``sin`` and ``cos`` of
    ``frequency t + phase`` at this step (kept by :func:`interval`), then ``cos`` and ``sin`` of
    ``frequency dt``."""
    cs_o, cs_a = sc[88:92], sc[92:96]
    r = xmat[obj]
    if _euler(r, eta_obj, x[3:6]) < 1e-6:
        info[1] = x[4]
        return SINGULAR_OBJECT
    wx, wy, wz = qvel[3], qvel[4], qvel[5]  # the free joint's angular velocity: body frame
    _rates(x[3:6], r[0] * wx + r[1] * wy + r[2] * wz, r[3] * wx + r[4] * wy + r[5] * wz,
           r[6] * wx + r[7] * wy + r[8] * wz, x[9:12], cs_o)
    for k in range(3):
        x[k] = qpos[k]
        x[6 + k] = qvel[k]
    n = offsets.shape[0]
    w, g, st, ra, pre = sc[30:36], sc[36:42], sc[42:54], sc[54:63], sc[64:88]
    _prepare(t, fp, pre)
    if not grasp:
        code = _net(x, fp, pre, limit, w, g, sc, cs_o)
        if code != OK:
            info[0] = -1.0
            info[1] = x[4]
            return code
    for i in range(n):
        o = offsets[i]
        if grasp:
            b, f = site_xmat[int(sites[i])], r_off[i]
            for a in range(3):
                for c in range(3):
                    ra[3 * a + c] = (b[3 * a] * f[c] + b[3 * a + 1] * f[3 + c]
                                     + b[3 * a + 2] * f[6 + c])
        else:
            for a in range(9):
                ra[a] = r[a]
        rx = ra[0] * o[0] + ra[1] * o[1] + ra[2] * o[2]
        ry = ra[3] * o[0] + ra[4] * o[1] + ra[5] * o[2]
        rz = ra[6] * o[0] + ra[7] * o[1] + ra[8] * o[2]
        levers[i, 0], levers[i, 1], levers[i, 2] = rx, ry, rz
        if grasp:
            p = site_xpos[int(sites[i])]
            bv = 6 * i
            vx, vy, vz = vel[bv], vel[bv + 1], vel[bv + 2]
            ex, ey, ez = vel[bv + 3], vel[bv + 4], vel[bv + 5]
            if _euler(ra, eta_agent[i], st[3:6]) < 1e-6:
                info[0] = i
                info[1] = st[4]
                return SINGULAR_EE
            st[0], st[1], st[2] = p[0] - rx, p[1] - ry, p[2] - rz
            st[6] = vx - (ey * rz - ez * ry)
            st[7] = vy - (ez * rx - ex * rz)
            st[8] = vz - (ex * ry - ey * rx)
            _rates(st[3:6], ex, ey, ez, st[9:12], cs_a)
            code = _net(st, fp, pre, limit, w, g, sc, cs_a)
            if code != OK:
                info[0] = i
                info[1] = st[4]
                return code
        _share(i, shares[i], w, rx, ry, rz, g, 6 if grasp else 3, vel, ctrl, biasprm)
    for k in range(dist_bodies.shape[0]):
        row = int(dist_bodies[k])
        for j in range(6):
            c = 6 * k + j
            xfrc[row, j] = dist[0, c] * dist[3, c]
    return OK


@njit(cache=True)
def _pinv(j: FloatArray, out: FloatArray) -> float:
    """The Moore-Penrose inverse of ``j`` (6, m) into ``out`` (m, 6) from one SVD (singular
    values below ``1e-15`` times the largest count as zero, as ``np.linalg.pinv``'s); returns
    the smallest singular value."""
    u, s, vt = np.linalg.svd(j, full_matrices=False)
    k = s.shape[0]
    cut = 1e-15 * s[0]
    for a in range(vt.shape[1]):
        for b in range(u.shape[0]):
            acc = 0.0
            for c in range(k):
                if s[c] > cut:
                    acc += vt[c, a] * u[b, c] / s[c]
            out[a, b] = acc
    return float(s[k - 1])


@njit(cache=True)
def joint_terms(jac: FloatArray, dofs: IntArray, qadr: IntArray, q_start: FloatArray,
                qpos: FloatArray, qvel: FloatArray, kp: float, kd: float, redundant: bool,
                record: bool, u: FloatArray, x: FloatArray, levers: FloatArray,
                site_xpos: FloatArray, sites: IntArray, qfrc: FloatArray, q: FloatArray,
                qd: FloatArray, sigma: FloatArray, lost: FloatArray, slip: FloatArray) -> None:
    """``_joint_terms`` of the reference: ``jac`` (N, 6, n_i) each robot's grasp Jacobian on
    its joints (``dofs``, ``qadr`` (N, n_i) its velocity and position addresses). Redundant
    robots: the posture torques ``(I - J_i^T J_i^{+T}) tau_i0`` into ``qfrc`` (zeroed first).
    ``record``: the joints ``q``, ``qd`` (N, n_i), the smallest singular value ``sigma`` (N),
    the part of ``u`` (N, 6) no torque produces ``lost`` (N, 2) and the weld error ``slip``."""
    if redundant:
        qfrc[:] = 0.0
    n, m = dofs.shape
    tau0 = np.empty(m)
    y = np.empty(6)
    z = np.empty(m)
    pinv = np.empty((m, 6))
    for i in range(n):
        j = jac[i]
        smallest = _pinv(j, pinv)
        if redundant:
            for k in range(m):
                tau0[k] = (-kp * (qpos[qadr[i, k]] - q_start[i, k]) - kd * qvel[dofs[i, k]])
            for a in range(6):
                acc = 0.0
                for b in range(m):
                    acc += pinv[b, a] * tau0[b]
                y[a] = acc
            for k in range(m):
                acc = 0.0
                for a in range(6):
                    acc += j[a, k] * y[a]
                qfrc[dofs[i, k]] = tau0[k] - acc
        if not record:
            continue
        for k in range(m):
            q[i, k] = qpos[qadr[i, k]]
            qd[i, k] = qvel[dofs[i, k]]
        sigma[i] = smallest
        for k in range(m):
            acc = 0.0
            for a in range(6):
                acc += pinv[k, a] * u[i, a]
            z[k] = acc
        f2 = t2 = 0.0
        for a in range(6):
            acc = 0.0
            for k in range(m):
                acc += j[a, k] * z[k]
            e = u[i, a] - acc
            if a < 3:
                f2 += e * e
            else:
                t2 += e * e
        lost[i, 0], lost[i, 1] = math.sqrt(f2), math.sqrt(t2)
        p = site_xpos[sites[i]]
        s2 = 0.0
        for a in range(3):
            e = p[a] - x[a] - levers[i, a]
            s2 += e * e
        slip[i] = math.sqrt(s2)


@njit(cache=True)
def segments(geoms: IntArray, gtype: IntArray, gsize: FloatArray, gxpos: FloatArray,
             gxmat: FloatArray, out: FloatArray) -> None:
    """Each robot geom's axis as a segment into ``out`` (G, 2, 3), as
    :meth:`~sim.plants.mujoco_plant.MujocoPlant.segments` does."""
    for k in range(geoms.shape[0]):
        g = geoms[k]
        c = gxpos[g]
        if gtype[g] == 3 or gtype[g] == 5:  # capsule, cylinder: half-length along z
            h = gsize[g, 1]
            for a in range(3):
                ax = gxmat[g, 3 * a + 2] * h
                out[k, 0, a] = c[a] - ax
                out[k, 1, a] = c[a] + ax
        else:
            for a in range(3):
                out[k, 0, a] = out[k, 1, a] = c[a]


@njit(cache=True)
def bare_steps(mp: int, dp: int, n: int, split: bool) -> None:
    """``n`` calls of MuJoCo's ``mj_step`` from machine code, or with ``split`` of ``mj_step1``
    then ``mj_step2`` as the loop makes them (baselines of ``bench/sim_robots.py``)."""
    for _ in range(n):
        if split:
            mj_step1(mp, dp)
            mj_step2(mp, dp)
        else:
            mj_step(mp, dp)


@njit(cache=True)
def interval(mp: int, dp: int, n: int, t: float, dt: float, record: bool, redundant: bool,
             grasp: bool, fp: FloatArray, limit: float, obj: int, xmat: FloatArray,
             qpos: FloatArray, qvel: FloatArray, sites: IntArray, site_xpos: FloatArray,
             site_xmat: FloatArray, vel: FloatArray, r_off: FloatArray, offsets: FloatArray,
             shares: FloatArray, eta_obj: FloatArray, eta_agent: FloatArray, dist: FloatArray,
             dist_bodies: IntArray, x: FloatArray, levers: FloatArray, ctrl: FloatArray,
             biasprm: FloatArray, xfrc: FloatArray, info: FloatArray, sc: FloatArray,
             ee: IntArray, jacp: FloatArray, jacr: FloatArray, jac: FloatArray,
             dofs: IntArray, qadr: IntArray, q_start: FloatArray, kp: float, kd: float,
             u: FloatArray, qfrc: FloatArray, q: FloatArray, qd: FloatArray,
             sigma: FloatArray, lost: FloatArray, slip: FloatArray, geoms: IntArray,
             gtype: IntArray, gsize: FloatArray, gxpos: FloatArray, gxmat: FloatArray,
             seg: FloatArray, qpos_rec: FloatArray, tau: FloatArray, out: FloatArray) -> int:
    """Up to ``n`` engine steps from time ``t`` (the engine's; ``dt`` its step, added after
    each step as MuJoCo adds it), each: ``mj_step1``, :func:`law` (its code ends the call
    before the step is integrated), the joint terms (redundant robots, and the record at the
    first step when ``record``: the joints, ``J_i``'s figures, the segments into ``seg``, the
    whole ``qpos`` into ``qpos_rec``, the joint torques ``J_i^T u_i`` into ``tau`` (N, n_i))
    and ``mj_step2``. ``out`` (16) = ``[steps taken,
    recorded (0 / 1), the time of the last law call, the record's time, the record's object
    state (12)]``. The same order of operations as the
    reference loop of :meth:`sim.plants.mujoco_plant.MujocoPlant.step`."""
    out[0] = 0.0
    out[1] = 0.0
    n_rob, m = dofs.shape
    jp, jr = jacp.ctypes.data, jacr.ctypes.data
    for c in range(dist.shape[1]):  # the disturbances' phases, exact at the interval's start
        arg = dist[1, c] * t + dist[2, c]
        dist[3, c], dist[4, c] = math.sin(arg), math.cos(arg)
        dist[5, c], dist[6, c] = math.cos(dist[1, c] * dt), math.sin(dist[1, c] * dt)
    spos = site_xpos.ctypes.data
    for k in range(n):
        mj_step1(mp, dp)
        out[2] = t
        code = law(t, grasp, fp, limit, obj, xmat, qpos, qvel, sites, site_xpos, site_xmat,
                   vel, r_off, offsets, shares, eta_obj, eta_agent, dist, dist_bodies, x,
                   levers, ctrl, biasprm, xfrc, info, sc)
        if code != OK:
            return code
        rec = record and k == 0
        if rec or redundant:
            for i in range(n_rob):
                mj_jac(mp, dp, jp, jr, spos + 24 * sites[i], np.intc(ee[i]))
                for a in range(3):
                    for c in range(m):
                        jac[i, a, c] = jacp[a, dofs[i, c]]
                        jac[i, 3 + a, c] = jacr[a, dofs[i, c]]
            if rec:
                for i in range(n_rob):
                    for a in range(6):
                        u[i, a] = biasprm[6 * i + a, 2] * vel[6 * i + a] + ctrl[6 * i + a]
            joint_terms(jac, dofs, qadr, q_start, qpos, qvel, kp, kd, redundant, rec, u, x,
                        levers, site_xpos, sites, qfrc, q, qd, sigma, lost, slip)
            if rec:
                for i in range(n_rob):
                    for c in range(m):
                        acc = 0.0
                        for a in range(6):
                            acc += jac[i, a, c] * u[i, a]
                        tau[i, c] = acc
                segments(geoms, gtype, gsize, gxpos, gxmat, seg)
                for a in range(qpos.shape[0]):
                    qpos_rec[a] = qpos[a]
                out[1] = 1.0
                out[3] = t
                for a in range(12):
                    out[4 + a] = x[a]
        mj_step2(mp, dp)
        t += dt
        for c in range(dist.shape[1]):  # advanced by a rotation: no sin per step
            sn, cn = dist[3, c], dist[4, c]
            dist[3, c] = sn * dist[5, c] + cn * dist[6, c]
            dist[4, c] = cn * dist[5, c] - sn * dist[6, c]
        out[0] = k + 1.0
    return OK
