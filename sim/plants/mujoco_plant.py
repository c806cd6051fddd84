"""The ``"mujoco"`` plant: the robots and the object in MuJoCo, driven by the paper's controller.

:class:`MujocoPlant` holds the engine's model (:func:`sim.model.robots.build_scene`: the
object, one robot per agent, each grasp a weld) and steps it at a fixed ``timestep``. At each
step, in this order (``mj_step1`` computes the kinematics of the current state, then the
torques are set, then ``mj_step2`` integrates):

1. the controller reads the object's state ``(x_O, x_O_dot)`` (its pose ``p_O`` and ZYX
   angles ``eta_O``, from the free body; ``eta_O_dot = J(eta_O)^{-1} omega``) and nothing
   else: what the paper lets it see. Its law (:meth:`sim.control.controller.PPCController.\
net_wrench_list`) gives the net wrench ``[F; T] = -g_v [a_f; J_O^{-T} a_t]`` about ``p_O``;
   agent ``i``'s share is the paper's ``u_i = -c_i g_v J_Oi^{-T} a`` as a physical wrench at
   its grasp point ``p_Ei``: the force ``f_i = c_i F`` and the torque
   ``tau_i = c_i (T - rho_i x F)`` with ``rho_i = R_O r_i`` (:mod:`sim.control.input_law`);
2. the joint torques are ``tau_q,i = J_i^T [f_i; tau_i] + (I - J_i^T J_i^{+T}) tau_i0``
   with ``J_i`` (6 x n_i) the geometric Jacobian of the grasp point that the engine reports
   (``mj_jac``, restricted to robot ``i``'s joints) and ``J_i^+`` its Moore-Penrose inverse.
   The null-space torque ``tau_i0 = -k_p (q_i - q_i(0)) - k_d q_i_dot`` (``k_p = 5 N m/rad``
   or N/m, ``k_d = 2``) holds a redundant robot near its start configuration; it does not
   change the end-effector wrench (up to the Moore-Penrose inverse not being the dynamically
   consistent one). For ``n_i <= 6`` with ``J_i`` of full column rank the projector is zero
   and no term is added (the paper's robots);
3. the disturbances of :mod:`sim.model.params` act as applied wrenches: ``w_O(t)`` on the object,
   ``w_i(t)`` at each grasp. The agents' model error is the robots' own dynamics (links,
   platforms, joint damping), which the controller does not know.

The funnel is checked at every step: the law is undefined outside it, and the first step
where some ``|xi| >= 1`` ends the run with a failure (:class:`StepLog` records where).
Nothing is clipped. Contacts are off in the engine (see :mod:`sim.model.robots`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.control.controller import PPCController
from sim.control.funnel import Funnel
from sim.errors import KinematicSingularityError, ParameterError
from sim.model.kinematics import FloatArray
from sim.model.params import CoupledSystem
from sim.model.robots import (
    WELD_DAMPRATIO,
    WELD_TIMECONST,
    Scene,
    build_scene,
    check_weld,
    engine,
)
from sim.plants.mujoco_fast import CompiledLaw

__all__ = ["EngineSettings", "MujocoPlant", "StepLog", "velocity_gains"]

NULL_KP = 5.0
"""Stiffness of the null-space posture torque (N m/rad, N/m)."""
NULL_KD = 2.0
"""Damping of the null-space posture torque (N m s/rad, N s/m)."""


@dataclass(frozen=True)
class EngineSettings:
    """The engine's fixed ``timestep`` (s), its ``integrator`` (``implicitfast`` or
    ``Euler``), the rate (Hz) the run is recorded at for the verdicts (``record_rate``; the
    funnel itself is checked at every step), ``max_steps`` (engine steps per run) and
    ``gravity_compensation`` (the engine cancels the robots' own link weights; not in the
    paper, off by default) and ``feedback``: ``"grasp"`` (default, the paper's Remark: each
    agent computes the object's state from its own end effector through its grasp,
    ``R_O = R_Ei Rbar_i^T``, ``p_O = p_Ei - R_O r_i``, ``omega_O = omega_Ei``) or
    ``"object"`` (every agent reads the object's free body itself); ``law``: ``"compiled"``
    (default, :mod:`sim.plants.mujoco_fast`: one compiled call per record interval) or
    ``"reference"`` (this module's pure-Python loop, which the compiled one must match);
    ``weld_timeconst`` (s) and ``weld_dampratio``: each grasp weld's ``solref``, physical
    properties of the grasp that do not change with the step (1 ms, 1 by default,
    :data:`sim.model.robots.WELD_TIMECONST`); a ``timestep`` above ``weld_timeconst / 2`` is
    refused (:func:`sim.model.robots.check_weld`)."""

    timestep: float = 0.00025
    integrator: str = "implicitfast"
    record_rate: float = 100.0
    max_steps: int = 2_000_000
    gravity_compensation: bool = False
    feedback: str = "grasp"
    law: str = "compiled"
    weld_timeconst: float = WELD_TIMECONST
    weld_dampratio: float = WELD_DAMPRATIO

    def __post_init__(self) -> None:
        if not (math.isfinite(self.timestep) and 1e-6 <= self.timestep <= 0.01):
            raise ParameterError("timestep", f"must be in [1e-6, 0.01] s, got {self.timestep}")
        if self.integrator not in ("implicitfast", "Euler"):
            raise ParameterError("integrator", "must be implicitfast or Euler")
        if not (math.isfinite(self.record_rate) and 0.0 < self.record_rate <= 1.0 / self.timestep):
            raise ParameterError("record_rate", f"must be in (0, 1/timestep] Hz, got "
                                 f"{self.record_rate}")
        if self.feedback not in ("grasp", "object"):
            raise ParameterError("feedback", "must be grasp or object")
        if self.law not in ("compiled", "reference"):
            raise ParameterError("law", "must be compiled or reference")
        if self.max_steps < 1:
            raise ParameterError("max_steps", f"must be >= 1, got {self.max_steps}")
        check_weld(self.weld_timeconst, self.weld_dampratio, self.timestep)

    def as_dict(self) -> dict[str, object]:
        """Plain-JSON view."""
        return {"engine": "mujoco", "timestep": self.timestep, "integrator": self.integrator,
                "record_rate": self.record_rate, "max_steps": self.max_steps,
                "gravity_compensation": self.gravity_compensation,
                "feedback": self.feedback, "law": self.law,
                "weld_timeconst": self.weld_timeconst, "weld_dampratio": self.weld_dampratio}


@dataclass
class StepLog:
    """What one transition's stepping recorded: at the record times ``t``, the object's state
    ``x`` (n, 12), the joints ``q`` and ``qd`` (n, N, n_i), the smallest singular value of
    each robot's ``J_i`` (n, N), the part of each ``u_i`` no joint torque produces
    (``|u_i - J_i J_i^+ u_i|``, force and moment, (n, N, 2)), the grasps' weld error (n, N)
    the geoms' segments (n, G, 2, 3), the engine's whole ``qpos`` (for the pictures) and
    the joint torques ``J_i^T u_i`` of the end effectors' wrenches (n, N, n_i);
    ``exit`` is ``(t, x)`` at the first step outside
    the funnel, or ``None``."""

    t: list[float] = field(default_factory=list)
    x: list[FloatArray] = field(default_factory=list)
    q: list[FloatArray] = field(default_factory=list)
    qd: list[FloatArray] = field(default_factory=list)
    sigma: list[FloatArray] = field(default_factory=list)
    lost: list[FloatArray] = field(default_factory=list)
    slip: list[FloatArray] = field(default_factory=list)
    segments: list[FloatArray] = field(default_factory=list)
    qpos: list[FloatArray] = field(default_factory=list)
    tau: list[FloatArray] = field(default_factory=list)
    steps: int = 0
    exit: tuple[float, FloatArray] | None = None
    stopped: str = ""


def velocity_gains(ctrl: PPCController, funnel: Funnel, t: float, x: FloatArray | list[float],
                   dofs: int = 3) -> list[float]:
    """``g_v d a_k / d e_v,k`` for the forces (k = x, y, z; 0 for the torques): how steeply
    the law's net force falls with the velocity error, inside the funnel
    (``g_v (4 / rho_v^2) (1 + xi eps) / (1 - xi^2)^2``); ``dofs = 6`` adds the torques' (per
    Euler rate, taken about the world axes: ``J_O ~ I`` near ``eta = 0``). It only tells the
    engine's implicit integrator the law's local damping (the wrench itself is the law's,
    exactly). With ``feedback = "object"`` the torques stay explicit: the law then reads the
    object across the welds' compliance, and made implicit that destabilised the roll."""
    pd, vd = funnel.segment.scalar(t)
    rs, rv = funnel.scalars(t)
    ff, gs = ctrl.funnels.ff, ctrl.funnels.g_s_list
    gv = ctrl.gains.g_v
    out = [0.0] * 6
    for k in range(dofs):
        xi = (x[k] - pd[k]) / rs[k]
        eps = math.log1p(xi) - math.log1p(-xi)
        xv = (x[6 + k] - ff * vd[k] + gs[k] * eps) / rv[k]
        ev = math.log1p(xv) - math.log1p(-xv)
        out[k] = gv * 4.0 * (1.0 + xv * ev) / ((1.0 - xv * xv) ** 2 * rv[k] * rv[k])
    return out


class MujocoPlant:
    """The engine's model and data for ``system`` held by robots of model ``robots``, the
    object starting at ``pose`` (``[p_O; eta_O]``) at rest."""

    def __init__(self, system: CoupledSystem, robots: str, pose: FloatArray,
                 settings: EngineSettings | None = None,
                 decor: tuple[tuple[FloatArray, FloatArray, str], ...] = ()) -> None:
        mujoco = engine()
        self.settings = settings or EngineSettings()
        self.system = system
        self.scene: Scene = build_scene(
            system, robots, pose, timestep=self.settings.timestep,
            integrator=self.settings.integrator,
            gravity_compensation=self.settings.gravity_compensation,
            weld_timeconst=self.settings.weld_timeconst,
            weld_dampratio=self.settings.weld_dampratio, decor=decor)
        self.model = mujoco.MjModel.from_xml_string(self.scene.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.n = len(system.agents)
        self.obj = m.body("object").id
        self.ee = [m.body(f"r{i + 1}_ee").id for i in range(self.n)]
        self.ee_site = [m.site(f"r{i + 1}_ee").id for i in range(self.n)]
        names = self.scene.model.joint_names
        self.dofs = [np.array([m.joint(f"r{i + 1}_{j}").dofadr[0] for j in names])
                     for i in range(self.n)]
        self.qadr = [np.array([m.joint(f"r{i + 1}_{j}").qposadr[0] for j in names])
                     for i in range(self.n)]
        self.q_start = [self.data.qpos[a].copy() for a in self.qadr]
        self.redundant = self.scene.model.dof > 6
        self.geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] not in (0, self.obj)]
        self.geom_robot = np.array([int(m.body(m.geom_bodyid[g]).name[1:].split("_")[0]) - 1
                                    for g in self.geoms])
        self._offsets = [tuple(a.grasp.offset) for a in system.agents]
        self._shares = [float(c) for c in system.load_shares]
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        self._eta = [float(v) for v in np.asarray(pose, dtype=np.float64)[3:6]]
        dist = [system.payload.disturbance, *(a.disturbance for a in system.agents)]
        self._dist = (np.array([w.amplitude for w in dist]),
                      np.array([w.frequency for w in dist]), np.array([w.phase for w in dist]))
        self._dist_bodies = np.array([self.obj, *self.ee])
        mujoco.mj_forward(m, self.data)
        r_o = self.data.xmat[self.obj].reshape(3, 3)
        self._r_off = [(self.data.site_xmat[s].reshape(3, 3).T @ r_o).reshape(-1).tolist()
                       for s in self.ee_site]  # R_Ei^T R_O at the start, fixed by the weld
        self._eta_agent = [list(self._eta) for _ in range(self.n)]
        self._compiled: CompiledLaw | None = None

    @property
    def time(self) -> float:
        """The engine's time (s)."""
        return float(self.data.time)

    def object_state(self) -> FloatArray:
        """``[p_O, eta_O, p_O_dot, eta_O_dot]`` (12) from the free body; ``eta_O`` the ZYX
        angles, each nearest the previous one (the pitch stays within the controller's
        80 deg guard, so the principal branch is the one). Scalar code: called every step."""
        d = self.data
        r = d.xmat[self.obj].tolist()
        phi = math.atan2(r[7], r[8])
        theta = math.atan2(-r[6], math.hypot(r[0], r[3]))
        psi = math.atan2(r[3], r[0])
        ref = self._eta
        two_pi = 2.0 * math.pi
        phi += two_pi * round((ref[0] - phi) / two_pi)
        psi += two_pi * round((ref[2] - psi) / two_pi)
        self._eta = [phi, theta, psi]
        wx, wy, wz = d.qvel[3:6].tolist()  # the free joint's angular velocity: body frame
        ox = r[0] * wx + r[1] * wy + r[2] * wz
        oy = r[3] * wx + r[4] * wy + r[5] * wz
        oz = r[6] * wx + r[7] * wy + r[8] * wz
        ct, st = math.cos(theta), math.sin(theta)
        if ct < 1e-6:
            raise KinematicSingularityError("object", theta, math.pi / 2)
        cp, sp = math.cos(psi), math.sin(psi)
        rate = ((cp * ox + sp * oy) / ct, -sp * ox + cp * oy,
                (cp * ox + sp * oy) * st / ct + oz)
        return np.array([*d.qpos[0:3].tolist(), phi, theta, psi, *d.qvel[0:3].tolist(), *rate])

    def step(self, ctrl: PPCController, funnel: Funnel, t_end: float, record_every: int,
             log: StepLog) -> bool:
        """Step until ``t_end`` (s) under the law of ``funnel``; ``False`` when it stopped
        early (funnel exit, step cap, or a state past the Euler guard; ``log`` says)."""
        mujoco = engine()
        if self.settings.law == "compiled":
            if self._compiled is None:
                self._compiled = CompiledLaw(self, NULL_KP, NULL_KD)
            return self._compiled.run(self, ctrl, funnel, t_end, record_every, log, mujoco)
        m, d = self.model, self.data
        dt = self.settings.timestep
        n_steps = round((t_end - d.time) / dt)
        for k in range(n_steps):
            mujoco.mj_step1(m, d)
            x = self.object_state()
            t = float(d.time)
            record = k % record_every == 0
            if self.settings.feedback == "grasp":
                agent = self._apply_grasps(ctrl, funnel, t, x, log if record else None)
                if agent is not None:
                    log.exit = (t, x)
                    log.stopped = f"funnel (as agent {agent + 1} sees the object)"
                    return False
            else:
                wrench = ctrl.net_wrench_list(t, x.tolist(), funnel)
                if wrench is None:
                    log.exit = (t, x)
                    log.stopped = "funnel"
                    return False
                gains = velocity_gains(ctrl, funnel, t, x)
                self._apply(t, x, wrench, gains, log if record else None)
            if record:
                log.t.append(t)
                log.x.append(x)
            mujoco.mj_step2(m, d)
            log.steps += 1
            if log.steps >= self.settings.max_steps:
                log.stopped = f"more than max_steps = {self.settings.max_steps} engine steps"
                return False
        mujoco.mj_forward(m, d)
        return True

    def _apply_grasps(self, ctrl: PPCController, funnel: Funnel, t: float, x: FloatArray,
                      log: StepLog | None) -> int | None:
        """Each agent's own law on the object's state as it computes it from its end effector
        (``feedback = "grasp"``), with all six velocity gains implicit (the feedback is
        collocated); the index of an agent whose estimate left the funnel, else ``None``."""
        m, d = self.model, self.data
        vel = d.actuator_velocity.tolist()
        ctrl_v: list[float] = []
        bias: list[float] = []
        levers = []
        for i in range(self.n):
            state, (rx, ry, rz) = self._agent_state(i, vel[6 * i:6 * i + 6])
            w = ctrl.net_wrench_list(t, state, funnel)
            if w is None:
                return i
            fx, fy, fz, tx, ty, tz = w
            c = self._shares[i]
            g = velocity_gains(ctrl, funnel, t, state, 6)
            u = (c * fx, c * fy, c * fz, c * (tx - (ry * fz - rz * fy)),
                 c * (ty - (rz * fx - rx * fz)), c * (tz - (rx * fy - ry * fx)))
            levers.append((rx, ry, rz))
            for k in range(6):
                ctrl_v.append(u[k] + c * g[k] * vel[6 * i + k])
                bias.append(-c * g[k])
        d.ctrl[:] = ctrl_v
        m.actuator_biasprm[:, 2] = bias
        if self.redundant or log is not None:
            u_all = np.array(ctrl_v) + np.array(bias) * np.array(vel)
            self._joint_terms(x, u_all.reshape(self.n, 6), np.array(levers), log)
        self._disturb(t)
        return None

    def _agent_state(self, i: int, vel: list[float]) -> tuple[list[float],
                                                               tuple[float, float, float]]:
        """Agent ``i``'s object state ``[p_O, eta_O, p_O_dot, eta_O_dot]`` from its end
        effector (pose from the engine, twist ``vel`` = its actuators' velocities) and its
        grasp, and its lever ``rho_i = R_O r_i``."""
        d = self.data
        b = d.site_xmat[self.ee_site[i]].tolist()
        o = self._r_off[i]
        r = [b[3 * a] * o[c] + b[3 * a + 1] * o[3 + c] + b[3 * a + 2] * o[6 + c]
             for a in range(3) for c in range(3)]
        ox, oy, oz = self._offsets[i]
        rx = r[0] * ox + r[1] * oy + r[2] * oz
        ry = r[3] * ox + r[4] * oy + r[5] * oz
        rz = r[6] * ox + r[7] * oy + r[8] * oz
        px, py, pz = d.site_xpos[self.ee_site[i]].tolist()
        vx, vy, vz, wx, wy, wz = vel
        ref = self._eta_agent[i]
        two_pi = 2.0 * math.pi
        phi = math.atan2(r[7], r[8])
        theta = math.atan2(-r[6], math.hypot(r[0], r[3]))
        psi = math.atan2(r[3], r[0])
        phi += two_pi * round((ref[0] - phi) / two_pi)
        psi += two_pi * round((ref[2] - psi) / two_pi)
        self._eta_agent[i] = [phi, theta, psi]
        ct, st = math.cos(theta), math.sin(theta)
        if ct < 1e-6:
            raise KinematicSingularityError("end-effector", theta, math.pi / 2)
        cp, sp = math.cos(psi), math.sin(psi)
        state = [px - rx, py - ry, pz - rz, phi, theta, psi,
                 vx - (wy * rz - wz * ry), vy - (wz * rx - wx * rz), vz - (wx * ry - wy * rx),
                 (cp * wx + sp * wy) / ct, -sp * wx + cp * wy,
                 (cp * wx + sp * wy) * st / ct + wz]
        return state, (rx, ry, rz)

    def _apply(self, t: float, x: FloatArray, wrench: list[float], gains: list[float],
               log: StepLog | None) -> None:
        """Set every robot's grasp wrench from the net wrench (its six actuators: ``ctrl =
        u_i + k_i v_i`` with the bias ``-k_i v_i``, so the explicit force is exactly ``u_i``
        and the engine integrates the law's velocity feedback ``k_i = c_i g`` implicitly),
        the null-space torques of redundant robots, and the disturbances. Scalar code."""
        m, d = self.model, self.data
        r = d.xmat[self.obj].tolist()
        fx, fy, fz, tx, ty, tz = wrench
        vel = d.actuator_velocity.tolist()
        ctrl: list[float] = []
        bias: list[float] = []
        levers = []
        for i, (ox, oy, oz) in enumerate(self._offsets):
            c = self._shares[i]
            rx = r[0] * ox + r[1] * oy + r[2] * oz
            ry = r[3] * ox + r[4] * oy + r[5] * oz
            rz = r[6] * ox + r[7] * oy + r[8] * oz
            levers.append((rx, ry, rz))
            u = (c * fx, c * fy, c * fz, c * (tx - (ry * fz - rz * fy)),
                 c * (ty - (rz * fx - rx * fz)), c * (tz - (rx * fy - ry * fx)))
            for k in range(6):
                g = c * gains[k]
                ctrl.append(u[k] + g * vel[6 * i + k])
                bias.append(-g)
        d.ctrl[:] = ctrl
        m.actuator_biasprm[:, 2] = bias
        if self.redundant or log is not None:
            u_all = np.array(ctrl) + np.array(bias) * np.array(vel)
            self._joint_terms(x, u_all.reshape(self.n, 6), np.array(levers), log)
        self._disturb(t)

    def _joint_terms(self, x: FloatArray, u: FloatArray, levers: FloatArray,
                     log: StepLog | None) -> None:
        """``J_i`` from the engine: the null-space torque of a redundant robot, and at a
        record step the joints, the smallest singular value, the wrench no torque produces
        and the weld's error."""
        mujoco = engine()
        m, d = self.model, self.data
        jacp, jacr = self._jacp, self._jacr
        if self.redundant:
            d.qfrc_applied[:] = 0.0
        rec: list[list[object]] = [[], [], [], [], [], []]
        for i in range(self.n):
            point = d.site_xpos[self.ee_site[i]]
            mujoco.mj_jac(m, d, jacp, jacr, point, self.ee[i])
            dofs = self.dofs[i]
            jac = np.vstack([jacp[:, dofs], jacr[:, dofs]])
            pinv = np.linalg.pinv(jac)
            if self.redundant:
                q, qd = d.qpos[self.qadr[i]], d.qvel[dofs]
                tau0 = -NULL_KP * (q - self.q_start[i]) - NULL_KD * qd
                d.qfrc_applied[dofs] = tau0 - jac.T @ (pinv.T @ tau0)
            if log is not None:
                miss = u[i] - jac @ (pinv @ u[i])
                for store, value in zip(rec, (
                        d.qpos[self.qadr[i]].copy(), d.qvel[dofs].copy(),
                        float(np.linalg.svd(jac, compute_uv=False)[-1]),
                        (float(np.linalg.norm(miss[:3])), float(np.linalg.norm(miss[3:]))),
                        float(np.linalg.norm(point - x[:3] - levers[i])), jac.T @ u[i]),
                        strict=True):
                    store.append(value)
        if log is not None:
            log.q.append(np.array(rec[0]))
            log.qd.append(np.array(rec[1]))
            log.sigma.append(np.array(rec[2]))
            log.lost.append(np.array(rec[3]))
            log.slip.append(np.array(rec[4]))
            log.tau.append(np.array(rec[5]))
            log.segments.append(self.segments())
            log.qpos.append(d.qpos.copy())

    def _disturb(self, t: float) -> None:
        a, w, p = self._dist
        self.data.xfrc_applied[self._dist_bodies] = a * np.sin(w * t + p)

    def segments(self) -> FloatArray:
        """Each robot geom as a capsule: its axis as a segment (G, 2, 3) in the world (a
        capsule's or a cylinder's axis, a sphere's centre twice; radii in :meth:`radii`). A
        cylinder so drawn is a capsule around it: collisions are judged conservatively."""
        m, d = self.model, self.data
        out = np.empty((len(self.geoms), 2, 3))
        for k, g in enumerate(self.geoms):
            c = d.geom_xpos[g]
            if m.geom_type[g] in (3, 5):  # capsule, cylinder: half-length along z
                ax = d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g][1]
                out[k, 0], out[k, 1] = c - ax, c + ax
            else:
                out[k, 0] = out[k, 1] = c
        return out

    def radii(self) -> FloatArray:
        """Radius (m) of each robot geom of :meth:`segments` (a cylinder's in x-y)."""
        return np.array([float(self.model.geom_size[g][0]) for g in self.geoms])
