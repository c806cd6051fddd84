"""The compiled stepping loop of the ``"mujoco"`` plant (``EngineSettings.law = "compiled"``,
the default; ``"reference"`` is the pure-Python loop of
:meth:`sim.plants.mujoco_plant.MujocoPlant.step`, which this one must match).

Per engine step, Python makes three calls: ``mj_step1``, one call of the compiled law
(:func:`sim.plants.mujoco_law.law`: the object's state, each agent's estimate through its
grasp, the funnel law, the implicit gains, the actuators, the disturbances, all written into
MuJoCo's own arrays) and ``mj_step2``. Redundant robots add one ``mj_jac`` per robot and one
compiled call for the null-space torques; so do record steps (``record_rate``: the joints,
``J_i``'s smallest singular value, the wrench no torque produces, the weld error, the geoms'
segments), compiled as well (:func:`sim.plants.mujoco_law.joint_terms`, ``segments``).

The machine code is cached on disk (numba's ``cache=True``) in a directory chosen as
:func:`sim.run.core.cache_dir` chooses its own (the same bases, a leaf keyed by a hash of the
compiled sources, numba's version and Python's): ``sim-mujoco-<hash>``.
"""

from __future__ import annotations

import hashlib
import math
import platform
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.control.funnel import Funnel
from sim.errors import KinematicSingularityError
from sim.model.kinematics import FloatArray
from sim.plants import compiled_cache

if TYPE_CHECKING:
    from sim.control.controller import PPCController

MujocoPlant = Any
"""A :class:`sim.plants.mujoco_plant.MujocoPlant` (not imported: that module imports this one)."""
StepLog = Any
"""A :class:`sim.plants.mujoco_plant.StepLog`."""

__all__ = ["CompiledLaw", "cache_dir", "pack_funnel"]

_SOURCES = (Path(__file__).resolve().parent / "mujoco_law.py",
            Path(__file__).resolve().parent / "core_model.py")
_PROFILES = {"quintic": 0.0, "cubic": 1.0, "linear": 2.0}


def _digest() -> str:
    import numba

    h = hashlib.sha256(f"{numba.__version__} {sys.version} {platform.machine()}".encode())
    for path in _SOURCES:
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The directory of the compiled law's on-disk cache (created; see the module doc)."""
    return compiled_cache.cache_dir(f"sim-mujoco-{_digest()}", "compiled MuJoCo law")


_LAW: Any = None


def _law() -> Any:
    """:mod:`sim.plants.mujoco_law`, imported with numba's cache at :func:`cache_dir`."""
    global _LAW
    if _LAW is None:
        from numba.core import config

        folder = cache_dir()
        compiled_cache.check(folder, "compiled MuJoCo law")  # unreadable: rebuilt, not used
        old = getattr(config, "CACHE_DIR")  # noqa: B009 - numba's config has no stub for it
        setattr(config, "CACHE_DIR", str(folder))  # noqa: B010
        try:
            from sim.plants import mujoco_law
        finally:
            setattr(config, "CACHE_DIR", old)  # noqa: B010
        _LAW = mujoco_law
    return _LAW


def pack_funnel(ctrl: PPCController, funnel: Funnel) -> FloatArray:
    """``fp`` of :mod:`sim.plants.core_model` for ``funnel`` under ``ctrl``'s law."""
    from sim.plants.core_model import (
        FP_DELTA,
        FP_DS,
        FP_DUR,
        FP_DV,
        FP_ETA,
        FP_FF,
        FP_GS,
        FP_GV,
        FP_LS,
        FP_LV,
        FP_PROF,
        FP_SINF,
        FP_SIZE,
        FP_ST0,
        FP_START,
        FP_T0F,
        FP_VINF,
    )

    seg = funnel.segment
    fp = np.zeros(FP_SIZE)
    fp[FP_T0F], fp[FP_ST0], fp[FP_DUR] = funnel.t0, seg.t0, seg.duration
    fp[FP_PROF] = _PROFILES[seg.profile]
    fp[FP_START:FP_START + 3] = seg.start
    fp[FP_DELTA:FP_DELTA + 3] = seg.__dict__["_delta_t"]
    fp[FP_ETA:FP_ETA + 3] = seg.eta
    fp[FP_FF], fp[FP_GV] = ctrl.funnels.ff, ctrl.gains.g_v
    ds, s_inf, ls, dv, v_inf, lv = funnel.__dict__["_lists"]
    for off, vals in ((FP_DS, ds), (FP_SINF, s_inf), (FP_LS, ls), (FP_DV, dv),
                      (FP_VINF, v_inf), (FP_LV, lv), (FP_GS, ctrl.funnels.g_s_list)):
        fp[off:off + 6] = vals
    return fp


class CompiledLaw:
    """The buffers and views of one plant's compiled loop (built once per plant)."""

    def __init__(self, plant: MujocoPlant, kp: float, kd: float) -> None:
        self.mod, self.kp, self.kd = _law(), kp, kd
        m, d, n = plant.model, plant.data, plant.n
        self.grasp = plant.settings.feedback == "grasp"
        self.sites = np.array(plant.ee_site, dtype=np.int64)
        self.r_off = np.array(plant._r_off, dtype=np.float64).reshape(n, 9)
        self.offsets = np.array(plant._offsets, dtype=np.float64).reshape(n, 3)
        self.shares = np.array(plant._shares, dtype=np.float64)
        self.dist = np.ascontiguousarray(np.array(plant._dist, dtype=np.float64).reshape(3, -1))
        self.dist_bodies = np.array(plant._dist_bodies, dtype=np.int64)
        self.x = np.zeros(12)
        self.levers = np.zeros((n, 3))
        self.info = np.zeros(2)
        self.sc = np.zeros(64)
        self.eta_obj = np.zeros(3)
        self.eta_agent = np.zeros((n, 3))
        self.views = (m.actuator_biasprm, d.xmat, d.qpos, d.qvel, d.site_xpos, d.site_xmat,
                      d.actuator_velocity, d.ctrl, d.xfrc_applied, d.qfrc_applied)
        ni = len(plant.dofs[0])
        self.dofs = np.array(plant.dofs, dtype=np.int64).reshape(n, ni)
        self.qadr = np.array(plant.qadr, dtype=np.int64).reshape(n, ni)
        self.q_start = np.array(plant.q_start, dtype=np.float64).reshape(n, ni)
        self.jac = np.zeros((n, 6, ni))
        self.u, self.q, self.qd = np.zeros((n, 6)), np.zeros((n, ni)), np.zeros((n, ni))
        self.sigma, self.lost, self.slip = np.zeros(n), np.zeros((n, 2)), np.zeros(n)
        self.geoms = np.array(plant.geoms, dtype=np.int64)
        self.seg = np.zeros((len(plant.geoms), 2, 3))

    def _joint_terms(self, plant: MujocoPlant, mujoco: Any, log: StepLog | None) -> None:
        """The null-space torques (redundant robots) and, with ``log``, the record."""
        m, d = plant.model, plant.data
        jacp, jacr = plant._jacp, plant._jacr
        for i in range(plant.n):
            mujoco.mj_jac(m, d, jacp, jacr, d.site_xpos[plant.ee_site[i]], plant.ee[i])
            self.jac[i, :3] = jacp[:, self.dofs[i]]
            self.jac[i, 3:] = jacr[:, self.dofs[i]]
        rec = log is not None
        if rec:
            np.multiply(self.views[0][:, 2], d.actuator_velocity, out=self.u.reshape(-1))
            self.u.reshape(-1)[:] += d.ctrl
        self.mod.joint_terms(self.jac, self.dofs, self.qadr, self.q_start, d.qpos, d.qvel,
                             self.kp, self.kd, plant.redundant, rec, self.u, self.x,
                             self.levers, d.site_xpos, self.sites, d.qfrc_applied, self.q,
                             self.qd, self.sigma, self.lost, self.slip)
        if log is not None:
            self.mod.segments(self.geoms, m.geom_type, m.geom_size, d.geom_xpos, d.geom_xmat,
                              self.seg)
            log.q.append(self.q.copy())
            log.qd.append(self.qd.copy())
            log.sigma.append(self.sigma.copy())
            log.lost.append(self.lost.copy())
            log.slip.append(self.slip.copy())
            log.segments.append(self.seg.copy())
            log.qpos.append(d.qpos.copy())

    def run(self, plant: MujocoPlant, ctrl: PPCController, funnel: Funnel, t_end: float,
            record_every: int, log: StepLog, mujoco: Any) -> bool:
        """:meth:`MujocoPlant.step` (same arguments, same result and log), compiled."""
        self.eta_obj[:] = plant._eta
        self.eta_agent[:] = plant._eta_agent
        try:
            return self._run(plant, ctrl, funnel, t_end, record_every, log, mujoco)
        finally:
            plant._eta = self.eta_obj.tolist()
            plant._eta_agent = self.eta_agent.tolist()

    def _run(self, plant: MujocoPlant, ctrl: PPCController, funnel: Funnel, t_end: float,
             record_every: int, log: StepLog, mujoco: Any) -> bool:
        m, d = plant.model, plant.data
        law, step1, step2 = self.mod.law, mujoco.mj_step1, mujoco.mj_step2
        biasprm, xmat, qpos, qvel, sxpos, sxmat, vel, ctrl_v, xfrc, _ = self.views
        fp, limit, grasp, obj = pack_funnel(ctrl, funnel), float(ctrl.pitch_limit), \
            self.grasp, int(plant.obj)
        sites, r_off, offsets, shares = self.sites, self.r_off, self.offsets, self.shares
        eta_obj, eta_agent, dist, dbod = self.eta_obj, self.eta_agent, self.dist, \
            self.dist_bodies
        x, levers, info, sc = self.x, self.levers, self.info, self.sc
        redundant = plant.redundant
        max_steps = plant.settings.max_steps
        n_steps = round((t_end - d.time) / plant.settings.timestep)
        left = max_steps - log.steps  # the reference stops once log.steps reaches max_steps
        k = -1
        try:
            for k in range(n_steps):  # k counts the steps taken (see finally)
                step1(m, d)
                t = d.time
                code = law(t, grasp, fp, limit, obj, xmat, qpos, qvel, sites, sxpos, sxmat,
                           vel, r_off, offsets, shares, eta_obj, eta_agent, dist, dbod, x,
                           levers, ctrl_v, biasprm, xfrc, info, sc)
                if code:
                    k -= 1
                    self._stop(code, t, ctrl, log)
                    return False
                if k % record_every == 0:
                    self._joint_terms(plant, mujoco, log)
                    log.t.append(t)
                    log.x.append(x.copy())
                elif redundant:
                    self._joint_terms(plant, mujoco, None)
                step2(m, d)
                if k + 1 >= left:
                    log.stopped = f"more than max_steps = {max_steps} engine steps"
                    return False
        finally:
            log.steps += k + 1
        mujoco.mj_forward(m, d)
        return True

    def _stop(self, code: int, t: float, ctrl: PPCController, log: StepLog) -> None:
        mod, info = self.mod, self.info
        if code == mod.EXIT:
            log.exit = (t, self.x.copy())
            log.stopped = ("funnel" if info[0] < 0 else
                           f"funnel (as agent {int(info[0]) + 1} sees the object)")
            return
        if code == mod.SINGULAR_OBJECT:
            raise KinematicSingularityError("object", float(info[1]), math.pi / 2)
        if code == mod.SINGULAR_EE:
            raise KinematicSingularityError("end-effector", float(info[1]), math.pi / 2)
        raise KinematicSingularityError("object", float(info[1]), float(ctrl.pitch_limit))
