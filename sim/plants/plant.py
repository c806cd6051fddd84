"""The coupled object-agent dynamics of the paper: the plant, hidden from the controller.

State ``x = [x_O; x_O_dot]`` in R^12 with ``x_O = [p_O; eta_O]`` (m, rad, ZYX roll-pitch-yaw);
input ``u = [u_1; ...; u_N]`` in R^6N, each ``u_i = [f_i; m_i]`` dual to ``x_Ei_dot``: a force
``f_i`` (N, inertial frame) and ``m_i = J_Ei^T tau_i`` (N m), the Euler-rate dual of a torque.
The dynamics are the paper's

    M~(x) x_O_ddot + C~(x, x_dot) x_O_dot + h~(x, x_dot) + w~(x, t) = G^T(x) u,

with ``M~ = M_O + sum J_Oi^T M_i J_Oi``, ``C~ = C_O + sum J_Oi^T (M_i J_Oi_dot + C_i J_Oi)``,
``h~ = g_O + sum J_Oi^T (g_i + f_i)``, ``w~ = w_O + sum J_Oi^T w_i``.

Modelling assumptions (the parameters live in :mod:`sim.model.params`, with the paper's rod in
:func:`~sim.model.params.paper_rod_system`; the numbers there are plausible choices, not the
paper's):

* The object is a rigid body: mass, principal inertia in its own frame, weight.
* Agent ``i`` is a lumped task-space body at the grasp point ``p_Ei``, rigidly attached:
  a constant translational mass ``diag(a_i)`` along the inertial axes (anisotropic, as the
  bases move in x-y: x and y carry the platform, z only the arm), a rotational inertia that
  turns with the end effector (principal values in the ``E_i`` frame), so its task-space
  inertia is ``M_i = blockdiag(diag(a_i), J_Ei^T R_Ei I_i R_Ei^T J_Ei)``, and a weight
  ``m_g,i g`` at ``p_Ei`` (the platform's own weight rests on the floor).
* ``C_O``, ``C_i`` are the rigid-body Coriolis matrices in Euler coordinates,
  ``J^T (I_w J_dot + S(omega) I_w J)``, so ``M~_dot - 2 C~`` is skew-symmetric.
* The agents' ``f_i`` is viscous friction plus a bounded smooth model error: the force
  ``b_i . v + k_i . tanh(v / v_s)`` with ``v = p_Ei_dot`` and the torque
  ``b_r,i omega + k_r,i . tanh(omega / w_s)`` (mapped to Euler-rate duals by ``J_Ei^T``).
* Disturbances ``w_O``, ``w_i`` are sinusoidal wrenches (force N, torque N m, inertial
  frame), amplitudes, frequencies and phases drawn from a seed.
* Nothing depends on ``p_O`` except through gravity, which is linear; ``M~`` depends only on
  ``eta_O``.

>>> plant = CoupledPlant(paper_rod_system(seed=0))
>>> x0 = paper_rod_initial_state()
>>> plant.rhs(0.0, x0).shape
(12,)
>>> round(plant.energy(x0), 5)  # (1 + 2 + 1.5 + 1.2) kg * 9.81 m/s^2 * 0.44 m
24.60348
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.errors import ParameterError, StateError
from sim.model.kinematics import (
    PITCH_LIMIT,
    FloatArray,
    euler_from_rotation,
    euler_rate_jacobian,
    euler_rate_jacobian_dot,
    euler_rate_jacobian_inv,
    euler_rate_jacobian_partials,
    euler_rate_jacobian_second_partials,
    grasp_state,
    rotation,
    rotation_partials,
    skew,
)
from sim.model.params import (
    STANDARD_GRAVITY,
    Agent,
    CoupledSystem,
    RigidObject,
    SinusoidalDisturbance,
    SmoothUncertainty,
    paper_rod_initial_state,
    paper_rod_system,
)

__all__ = [
    "STANDARD_GRAVITY",
    "Agent",
    "CoupledPlant",
    "CoupledSystem",
    "CoupledTerms",
    "RigidObject",
    "SinusoidalDisturbance",
    "SmoothUncertainty",
    "paper_rod_initial_state",
    "paper_rod_system",
]


@dataclass(frozen=True)
class CoupledTerms:
    """The paper's coupled terms at one state, in object coordinates ``x_O``.

    ``mass`` ``M~`` (6x6), ``coriolis`` ``C~`` (6x6), ``gravity`` ``g_O + G^T g``, ``friction``
    ``G^T f`` (friction and model error), ``disturbance`` ``w~``, ``grasp`` ``G`` (6N x 6).
    """

    mass: FloatArray
    coriolis: FloatArray
    gravity: FloatArray
    friction: FloatArray
    disturbance: FloatArray
    grasp: FloatArray

    @property
    def bias(self) -> FloatArray:
        """The paper's ``h~ = g_O + G^T g + G^T f``."""
        return np.asarray(self.gravity + self.friction)


def _rotational_terms(
    inertia_world: FloatArray, jac: FloatArray, jac_dot: FloatArray, omega: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Rigid-body rotation in Euler coordinates: ``(J^T I J, J^T (I J_dot + S(omega) I J))``."""
    ij = inertia_world @ jac
    return jac.T @ ij, jac.T @ (inertia_world @ jac_dot + skew(omega) @ ij)


def _dual(wrench: FloatArray, jac: FloatArray) -> FloatArray:
    """A physical wrench ``[F; tau]`` as the Euler-rate dual ``[F; J^T tau]``."""
    return np.concatenate([wrench[:3], jac.T @ wrench[3:]])


@dataclass(frozen=True)
class _Body:
    """One agent's parameters as arrays, computed once per plant."""

    a: FloatArray  # translational mass, 3x3 diagonal (kg)
    ie: FloatArray  # rotational inertia in E_i, 3x3 diagonal (kg m^2)
    r: FloatArray  # grasp offset in the object frame (m)
    rbar: FloatArray  # R(alpha_i)
    alpha: FloatArray  # alpha_i (rad)
    weight: float  # m_g,i g (N)
    b: FloatArray  # linear damping (N s/m)
    br: float  # angular damping (N m s/rad)
    kf: FloatArray  # model-error force gains (N)
    kt: FloatArray  # model-error torque gains (N m)
    vs: float  # speed scale (m/s)
    ws: float  # rate scale (rad/s)
    dist: tuple[FloatArray, FloatArray, FloatArray]  # disturbance amplitude, frequency, phase

    def friction(self, v: FloatArray, omega: FloatArray) -> tuple[FloatArray, ...]:
        """Friction + model error: force, torque, and their (diagonal) derivatives."""
        tv, tw = np.tanh(v / self.vs), np.tanh(omega / self.ws)
        return (
            self.b * v + self.kf * tv,
            self.br * omega + self.kt * tw,
            self.b + self.kf / self.vs * (1.0 - tv**2),
            self.br + self.kt / self.ws * (1.0 - tw**2),
        )


def _arrays(w: SinusoidalDisturbance) -> tuple[FloatArray, FloatArray, FloatArray]:
    return np.array(w.amplitude), np.array(w.frequency), np.array(w.phase)


def _sinusoid(d: tuple[FloatArray, FloatArray, FloatArray], t: float) -> FloatArray:
    return np.asarray(d[0] * np.sin(d[1] * t + d[2]))


class CoupledPlant:
    """The coupled dynamics of a :class:`CoupledSystem`, as an ODE ``x_dot = f(t, x, u)``.

    :meth:`terms` gives the paper's ``M~, C~, h~, w~, G``; :meth:`rhs` and :meth:`jacobian`
    evaluate the same dynamics in Newton-Euler form (the rigidly coupled bodies about
    ``p_O`` with twist ``[p_O_dot; omega]``), which is cheaper and has a compact analytic
    Jacobian; the tests check that both forms agree. Every method that inverts ``J`` of the
    object or an end effector raises :class:`~sim.errors.KinematicSingularityError` past
    ``pitch_limit`` (rad).
    """

    def __init__(self, system: CoupledSystem, pitch_limit: float = PITCH_LIMIT) -> None:
        if not 0.0 < pitch_limit < math.pi / 2:
            raise ParameterError("pitch_limit", f"must be in (0, pi/2) rad, got {pitch_limit}")
        self.system = system
        self.pitch_limit = pitch_limit
        self.n_agents = len(system.agents)
        self._mass = system.payload.mass
        self._inertia = np.diag(system.payload.inertia)
        self._dist = _arrays(system.payload.disturbance)
        self._bodies = [
            _Body(
                a=np.diag(ag.translational_mass),
                ie=np.diag(ag.rotational_inertia),
                r=np.array(ag.grasp.offset),
                rbar=ag.grasp.rotation,
                alpha=np.array(ag.grasp.angle_offset),
                weight=ag.gravity_mass * system.gravity,
                b=np.array(ag.linear_damping),
                br=ag.angular_damping,
                kf=np.array(ag.uncertainty.force_gain),
                kt=np.array(ag.uncertainty.torque_gain),
                vs=ag.uncertainty.speed_scale,
                ws=ag.uncertainty.rate_scale,
                dist=_arrays(ag.disturbance),
            )
            for ag in system.agents
        ]
        self._ibar = self._inertia + sum(b.rbar @ b.ie @ b.rbar.T for b in self._bodies)
        self._total = self._mass * np.eye(3) + sum(b.a for b in self._bodies)

    @property
    def input_dim(self) -> int:
        """``6 N``."""
        return 6 * self.n_agents

    def _state(self, x: FloatArray) -> FloatArray:
        v = np.asarray(x, dtype=np.float64)
        if v.shape != (12,) or not np.all(np.isfinite(v)):
            raise StateError(f"state must be 12 finite numbers [p, eta, p_dot, eta_dot], got {v!r}")
        return v

    def _input(self, u: FloatArray | None) -> FloatArray:
        if u is None:
            return np.zeros(self.input_dim)
        v = np.asarray(u, dtype=np.float64)
        if v.shape != (self.input_dim,) or not np.all(np.isfinite(v)):
            raise StateError(f"input must be {self.input_dim} finite numbers, got {v!r}")
        return v

    def terms(self, t: float, x: FloatArray) -> CoupledTerms:
        """The paper's ``M~, C~, g~, G^T f, w~`` and ``G`` at time ``t`` (s) and state ``x``."""
        x = self._state(x)
        eta, eta_dot = x[3:6], x[9:]
        euler_rate_jacobian_inv(eta, self.pitch_limit, "object")
        rot, jac = rotation(eta), euler_rate_jacobian(eta)
        omega = jac @ eta_dot
        mass, cor = np.zeros((6, 6)), np.zeros((6, 6))
        mass[:3, :3] = self._mass * np.eye(3)
        mass[3:, 3:], cor[3:, 3:] = _rotational_terms(
            rot @ self._inertia @ rot.T, jac, euler_rate_jacobian_dot(eta, eta_dot), omega
        )
        grav = np.array([0.0, 0.0, self._mass * self.system.gravity, 0.0, 0.0, 0.0])
        fric = np.zeros(6)
        dist = _dual(_sinusoid(self._dist, t), jac)
        big_g = np.zeros((self.input_dim, 6))
        for i, (agent, body) in enumerate(zip(self.system.agents, self._bodies, strict=True)):
            gs = grasp_state(x[:6], x[6:], agent.grasp, self.pitch_limit)
            jo, je = gs.jacobian, gs.euler_jacobian
            je_dot = euler_rate_jacobian_dot(gs.pose[3:], gs.velocity[3:])
            m_i, c_i = np.zeros((6, 6)), np.zeros((6, 6))
            m_i[:3, :3] = body.a
            m_i[3:, 3:], c_i[3:, 3:] = _rotational_terms(
                gs.rotation @ body.ie @ gs.rotation.T, je, je_dot, omega
            )
            mass += jo.T @ m_i @ jo
            cor += jo.T @ (m_i @ gs.jacobian_dot + c_i @ jo)
            grav += jo[2] * body.weight
            force, torque, _, _ = body.friction(gs.velocity[:3], omega)
            fric += jo.T @ np.concatenate([force, je.T @ torque])
            dist += jo.T @ _dual(_sinusoid(body.dist, t), je)
            big_g[6 * i : 6 * i + 6] = jo
        return CoupledTerms(mass, cor, grav, fric, dist, big_g)

    def rhs(self, t: float, x: FloatArray, u: FloatArray | None = None) -> FloatArray:
        """``x_dot = [x_O_dot; M~^{-1} (G^T u - C~ x_O_dot - h~ - w~)]``; ``u = None`` is zero.

        >>> plant = CoupledPlant(paper_rod_system().conservative())
        >>> np.round(plant.rhs(0.0, paper_rod_initial_state())[6:], 9) + 0.0
        array([ 0.  ,  0.  , -9.81,  0.  ,  0.  ,  0.  ])
        """
        return self._newton_euler(t, self._state(x), self._input(u), False)[0]

    def jacobian(self, t: float, x: FloatArray, u: FloatArray | None = None) -> FloatArray:
        """The analytic ``d x_dot / d x`` (12 x 12) at fixed ``t`` and ``u``.

        The columns for ``p_O`` are zero: nothing depends on the position (gravity is linear).
        """
        jac = self._newton_euler(t, self._state(x), self._input(u), True)[1]
        assert jac is not None
        return jac

    def input_matrix(self, x: FloatArray) -> FloatArray:
        """``d x_dot / d u = [0; M~^{-1} G^T]`` (12 x 6N); the dynamics are affine in ``u``."""
        tm = self.terms(0.0, x)
        return np.vstack([np.zeros((6, self.input_dim)), np.linalg.solve(tm.mass, tm.grasp.T)])

    def grasp_matrix(self, x: FloatArray) -> FloatArray:
        """``G(x_O)`` (6N x 6) at the state ``x`` (only the pose is used)."""
        x = self._state(x)
        return np.vstack(
            [grasp_state(x[:6], x[6:], g, self.pitch_limit).jacobian for g in self.system.grasps]
        )

    def net_wrench(self, x: FloatArray, u: FloatArray) -> FloatArray:
        """``G^T u = sum_i J_Oi^T u_i``, the generalized force of the inputs on ``x_O``."""
        return np.asarray(self.grasp_matrix(x).T @ self._input(u))

    def kinetic_energy(self, x: FloatArray) -> float:
        """``T`` (J), from the bodies' velocities directly (no Euler-angle inversion)."""
        x = self._state(x)
        rot = rotation(x[3:6])
        omega = euler_rate_jacobian(x[3:6]) @ x[9:]
        p_dot = x[6:9]
        total = self._mass * p_dot @ p_dot + omega @ rot @ self._ibar @ rot.T @ omega
        for body in self._bodies:
            v = p_dot + np.cross(omega, rot @ body.r)
            total += v @ body.a @ v
        return 0.5 * float(total)

    def potential_energy(self, x: FloatArray) -> float:
        """``U = g (m_O z_O + sum m_g,i z_Ei)`` (J), zero at ``z = 0``."""
        x = self._state(x)
        rot = rotation(x[3:6])
        u = self._mass * self.system.gravity * x[2]
        for body in self._bodies:
            u += body.weight * (x[2] + (rot @ body.r)[2])
        return float(u)

    def energy(self, x: FloatArray) -> float:
        """Mechanical energy ``T + U`` (J); constant in free motion of a conservative system."""
        return self.kinetic_energy(x) + self.potential_energy(x)

    def _newton_euler(
        self, t: float, x: FloatArray, u: FloatArray, want_jacobian: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        """``x_dot`` and, if asked, ``d x_dot / d x``, from ``Mb [p_ddot; omega_dot] = res``.

        ``Mb = [[m_O I + sum A_i, -sum A_i S_i], [sum S_i A_i, I_w - sum S_i A_i S_i]]``
        (``S_i = S(rho_i)``), ``res`` = external wrench about ``p_O`` minus the centripetal and
        gyroscopic terms, and ``eta_ddot = J^{-1} (omega_dot - J_dot eta_dot)``.
        """
        eta, p_dot, eta_dot = x[3:6], x[6:9], x[9:]
        rot, jac = rotation(eta), euler_rate_jacobian(eta)
        jac_inv = euler_rate_jacobian_inv(eta, self.pitch_limit, "object")
        d_jac = euler_rate_jacobian_partials(eta)
        jac_dot = np.einsum("kij,k->ij", d_jac, eta_dot)
        omega = jac @ eta_dot
        s_w = skew(omega)
        i_w = rot @ self._ibar @ rot.T
        top, low = np.zeros((3, 3)), i_w.copy()
        w_o = _sinusoid(self._dist, t)
        res = np.concatenate(
            [-w_o[:3] - [0.0, 0.0, self._mass * self.system.gravity], -w_o[3:] - s_w @ i_w @ omega]
        )
        if want_jacobian:
            d_rot = rotation_partials(eta)
            d_iw = np.array([dr @ self._ibar @ rot.T + rot @ self._ibar @ dr.T for dr in d_rot])
            d_top, d_low = np.zeros((3, 3, 3)), d_iw.copy()
            r_eta, r_pd, r_w = np.zeros((6, 3)), np.zeros((6, 3)), np.zeros((6, 3))
            r_eta[3:] = -np.einsum("ij,kjl,l->ik", s_w, d_iw, omega)
            r_w[3:] = -(s_w @ i_w - skew(i_w @ omega))
        for i, body in enumerate(self._bodies):
            rho = rot @ body.r
            s_r = skew(rho)
            top -= body.a @ s_r
            low -= s_r @ body.a @ s_r
            eta_e = euler_from_rotation(rot @ body.rbar, eta + body.alpha)
            je_inv = euler_rate_jacobian_inv(eta_e, self.pitch_limit, "end-effector")
            tau_u = je_inv.T @ u[6 * i + 3 : 6 * i + 6]
            f_fr, t_fr, d_f, d_t = body.friction(p_dot + s_w @ rho, omega)
            w_i = _sinusoid(body.dist, t)
            q = u[6 * i : 6 * i + 3] - f_fr - w_i[:3] - body.a @ s_w @ s_w @ rho
            q[2] -= body.weight
            res[:3] += q
            res[3:] += tau_u - t_fr - w_i[3:] + s_r @ q
            if not want_jacobian:
                continue
            d_rho = np.einsum("kij,j->ik", d_rot, body.r)  # column k: d rho / d eta_k
            d_je = np.einsum("lij,lk->kij", euler_rate_jacobian_partials(eta_e), je_inv @ jac)
            for k in range(3):
                s_k = skew(d_rho[:, k])
                d_top[k] -= body.a @ s_k
                d_low[k] -= s_k @ body.a @ s_r + s_r @ body.a @ s_k
                dq = -(d_f * (s_w @ d_rho[:, k])) - body.a @ s_w @ s_w @ d_rho[:, k]
                r_eta[:3, k] += dq
                r_eta[3:, k] += np.cross(d_rho[:, k], q) + s_r @ dq
                r_eta[3:, k] -= je_inv.T @ d_je[k].T @ tau_u
            r_pd[:3] -= np.diag(d_f)
            r_pd[3:] -= s_r @ np.diag(d_f)
            d_cent = np.outer(omega, rho) + (omega @ rho) * np.eye(3) - 2.0 * np.outer(rho, omega)
            dq_w = np.diag(d_f) @ s_r - body.a @ d_cent
            r_w[:3] += dq_w
            r_w[3:] += s_r @ dq_w - np.diag(d_t)
        big_m = np.empty((6, 6))
        big_m[:3, :3], big_m[:3, 3:], big_m[3:, :3], big_m[3:, 3:] = self._total, top, top.T, low
        y = np.linalg.solve(big_m, res)
        eta_ddot = jac_inv @ (y[3:] - jac_dot @ eta_dot)
        x_dot = np.concatenate([x[6:], y[:3], eta_ddot])
        if not want_jacobian:
            return x_dot, None
        k_mat = np.einsum("kij,j->ik", d_jac, eta_dot)  # column k: (dJ/d eta_k) eta_dot
        # (d Mb / d eta_k) y, with d Mb / d eta_k = [[0, d_top_k], [d_top_k^T, d_low_k]].
        dm_y = np.vstack(
            [
                np.einsum("kij,j->ik", d_top, y[3:]),
                np.einsum("kji,j->ik", d_top, y[:3]) + np.einsum("kij,j->ik", d_low, y[3:]),
            ]
        )
        rhs_eta = r_eta + r_w @ k_mat - dm_y
        dy_eta, dy_pd, dy_etad = np.split(
            np.linalg.solve(big_m, np.hstack([rhs_eta, r_pd, r_w @ jac])), 3, axis=1
        )
        second = np.einsum(
            "klij,k,j->il", euler_rate_jacobian_second_partials(eta), eta_dot, eta_dot
        )
        first = np.einsum("lij,j->il", d_jac, eta_ddot)
        out = np.zeros((12, 12))
        out[:6, 6:] = np.eye(6)
        out[6:9, 3:6], out[6:9, 6:9], out[6:9, 9:] = dy_eta[:3], dy_pd[:3], dy_etad[:3]
        out[9:, 3:6] = jac_inv @ (dy_eta[3:] - second - first)
        out[9:, 6:9] = jac_inv @ dy_pd[3:]
        out[9:, 9:] = jac_inv @ (dy_etad[3:] - jac_dot - k_mat)
        return x_dot, out
