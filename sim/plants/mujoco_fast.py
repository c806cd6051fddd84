"""The compiled stepping loop of the ``"mujoco"`` plant (``EngineSettings.law = "compiled"``,
the default; ``"reference"`` is the pure-Python loop of
:meth:`sim.plants.mujoco_plant.MujocoPlant.step`, which this one must match).

Python makes one call per record interval (``record_rate``, 100 Hz: 20 engine steps at
0.5 ms): :func:`sim.plants.mujoco_law.interval`, machine code that calls MuJoCo's C
``mj_step1``, the compiled law (the object's state, each agent's estimate through its grasp,
the funnel law, the implicit gains, the actuators, the disturbances, all written into MuJoCo's
own arrays), the null-space torques of redundant robots (``mj_jac`` per robot) and
``mj_step2`` for each step, and at the interval's first step the record (the joints, ``J_i``'s
smallest singular value, the wrench no torque produces, the weld error, the geoms' segments,
``qpos``), which Python then appends to the log. The C functions are found by name in
``libmujoco``, which :func:`load_engine` loads into the process (the very library the
``mujoco`` bindings use) before the compiled module is imported.

The machine code is cached on disk (numba's ``cache=True``) in a directory chosen as
:func:`sim.run.core.cache_dir` chooses its own (the same bases, a leaf keyed by a hash of the
compiled sources, numba's, MuJoCo's and Python's versions): ``sim-mujoco-<hash>``.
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
from sim.errors import KinematicSingularityError, SimulationError
from sim.model.kinematics import FloatArray
from sim.plants import compiled_cache

if TYPE_CHECKING:
    from sim.control.controller import PPCController

MujocoPlant = Any
"""A :class:`sim.plants.mujoco_plant.MujocoPlant` (not imported: that module imports this one)."""
StepLog = Any
"""A :class:`sim.plants.mujoco_plant.StepLog`."""

__all__ = ["CompiledLaw", "cache_dir", "load_engine", "pack_funnel"]

_SOURCES = (Path(__file__).resolve().parent / "mujoco_law.py",
            Path(__file__).resolve().parent / "core_model.py")
_PROFILES = {"quintic": 0.0, "cubic": 1.0, "linear": 2.0}


def _digest() -> str:
    import numba

    from sim.model.robots import engine

    h = hashlib.sha256(f"{numba.__version__} {engine().__version__} {sys.version} "
                       f"{platform.machine()}".encode())
    for path in _SOURCES:
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The directory of the compiled law's on-disk cache (created; see the module doc)."""
    return compiled_cache.cache_dir(f"sim-mujoco-{_digest()}", "compiled MuJoCo law")


_LAW: Any = None
_ENGINE_LIB: str | None = None


def load_engine() -> str:
    """Load the ``mujoco`` package's own ``libmujoco`` into the process's symbol table (once;
    its path): the compiled loop calls its C functions by name. Raises
    :class:`~sim.errors.SimulationError` when the package ships no such library."""
    global _ENGINE_LIB
    if _ENGINE_LIB is None:
        import importlib

        from sim.model.robots import engine

        here = Path(engine().__file__).resolve().parent
        found = sorted(p for p in here.iterdir()
                       if p.name.startswith("libmujoco.") or p.name.startswith("mujoco.dll")
                       or p.name.startswith("libmujoco.dylib"))
        found = [p for p in found if "filament" not in p.name]
        if not found:
            raise SimulationError(f"no libmujoco beside the mujoco package in {here}: use "
                                  "the reference law (settings law 'reference')")
        llvm = importlib.import_module("llvmlite.binding")  # numba's own dependency
        llvm.load_library_permanently(str(found[0]))
        _ENGINE_LIB = str(found[0])
    return _ENGINE_LIB


def _law() -> Any:
    """:mod:`sim.plants.mujoco_law`, imported with numba's cache at :func:`cache_dir` (after
    :func:`load_engine`)."""
    global _LAW
    if _LAW is None:
        from numba.core import config

        load_engine()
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
        dist = np.array(plant._dist, dtype=np.float64).reshape(3, -1)
        self.dist = np.zeros((7, dist.shape[1]))  # + the phases' sin, cos and the step's
        self.dist[:3] = dist
        self.dist_bodies = np.array(plant._dist_bodies, dtype=np.int64)
        self.x = np.zeros(12)
        self.levers = np.zeros((n, 3))
        self.info = np.zeros(2)
        self.sc = np.zeros(96)
        self.eta_obj = np.zeros(3)
        self.eta_agent = np.zeros((n, 3))
        self.views = (m.actuator_biasprm, d.xmat, d.qpos, d.qvel, d.site_xpos, d.site_xmat,
                      d.actuator_velocity, d.ctrl, d.xfrc_applied, d.qfrc_applied)
        ni = len(plant.dofs[0])
        self.dofs = np.array(plant.dofs, dtype=np.int64).reshape(n, ni)
        self.qadr = np.array(plant.qadr, dtype=np.int64).reshape(n, ni)
        self.q_start = np.array(plant.q_start, dtype=np.float64).reshape(n, ni)
        self.jac = np.zeros((n, 6, ni))
        self.tau = np.zeros((n, ni))
        self.u, self.q, self.qd = np.zeros((n, 6)), np.zeros((n, ni)), np.zeros((n, ni))
        self.sigma, self.lost, self.slip = np.zeros(n), np.zeros((n, 2)), np.zeros(n)
        self.geoms = np.array(plant.geoms, dtype=np.int64)
        self.seg = np.zeros((len(plant.geoms), 2, 3))
        self.ee = np.array(plant.ee, dtype=np.int64)
        self.jacp, self.jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        self.qpos_rec = np.zeros(m.nq)
        self.out = np.zeros(16)
        if d.site_xpos.strides != (24, 8) or not d.site_xpos.flags.c_contiguous:
            raise SimulationError("MuJoCo's site_xpos is not a contiguous (nsite, 3) array")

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
        interval = self.mod.interval
        biasprm, xmat, qpos, qvel, sxpos, sxmat, vel, ctrl_v, xfrc, qfrc = self.views
        fp, limit, grasp, obj = pack_funnel(ctrl, funnel), float(ctrl.pitch_limit), \
            self.grasp, int(plant.obj)
        mp, dp, dt = int(m._address), int(d._address), float(m.opt.timestep)
        max_steps = plant.settings.max_steps
        n_steps = round((t_end - d.time) / plant.settings.timestep)
        left = max_steps - log.steps  # the reference stops once log.steps reaches max_steps
        out, seg, qpos_rec = self.out, self.seg, self.qpos_rec
        rest = (self.sites, sxpos, sxmat, vel, self.r_off, self.offsets, self.shares,
                self.eta_obj, self.eta_agent, self.dist, self.dist_bodies, self.x,
                self.levers, ctrl_v, biasprm, xfrc, self.info, self.sc, self.ee, self.jacp,
                self.jacr, self.jac, self.dofs, self.qadr, self.q_start, self.kp, self.kd,
                self.u, qfrc, self.q, self.qd, self.sigma, self.lost, self.slip, self.geoms,
                m.geom_type, m.geom_size, d.geom_xpos, d.geom_xmat, seg, qpos_rec, self.tau, out)
        redundant = bool(plant.redundant)
        start = 0
        while start < n_steps:
            count = max(1, min(record_every, n_steps - start, left - start))
            code = interval(mp, dp, count, float(d.time), dt, True, redundant, grasp, fp,
                            limit, obj, xmat, qpos, qvel, *rest)
            taken = int(out[0])
            log.steps += taken
            if out[1]:
                log.q.append(self.q.copy())
                log.qd.append(self.qd.copy())
                log.sigma.append(self.sigma.copy())
                log.lost.append(self.lost.copy())
                log.slip.append(self.slip.copy())
                log.tau.append(self.tau.copy())
                log.segments.append(seg.copy())
                log.qpos.append(qpos_rec.copy())
                log.t.append(float(out[3]))
                log.x.append(out[4:16].copy())
            if code:
                self._stop(int(code), float(out[2]), ctrl, log)
                return False
            start += taken
            if start >= left:
                log.stopped = f"more than max_steps = {max_steps} engine steps"
                return False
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
