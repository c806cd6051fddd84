"""The compiled core of the simulation: where it is cached, what it is given, how it is run.

:func:`integrate_transition` runs one transition of :func:`sim.run.execute.execute` through
:func:`sim.run.core_radau.integrate` (numba): right-hand side, Jacobian, Newton iteration, step
control, event and stall checks all compiled, the Python side only packing the closed loop
into arrays (:func:`pack`) and unpacking the steps. It applies to the default integration
(``SolverSettings(method="Radau", jacobian="fused", core="compiled")``, see
:meth:`sim.integrator.solver.SolverSettings.compiled`); every other setting, and
``core="reference"``, runs the pure-Python reference path, which the tests compare it against.

The machine code is cached on disk (numba's ``cache=True``) in a directory keyed by a hash of
the compiled sources, numba's version and Python's (:func:`cache_dir`): an edit or an
upgrade selects a new, empty directory, so a stale cache is rebuilt, never used. The base is
``MITL_SIM_CACHE_DIR``, else ``NUMBA_CACHE_DIR``, else the user cache directory
(``$XDG_CACHE_HOME`` or ``~/.cache``, ``mitl-planner/``), else the temporary directory: the
first writable one (the install directory is never written). A cache with an unreadable
entry is discarded and built again (:func:`sim.plants.compiled_cache.check`, logged).
:func:`warm_up` loads or builds it by integrating a short transition (about 1 s from a warm
cache, a minute to build).
"""

from __future__ import annotations

import hashlib
import platform
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.errors import SimulationError
from sim.model.kinematics import FloatArray
from sim.plants import compiled_cache

if TYPE_CHECKING:
    from sim.plants.closed_loop import ClosedLoop

__all__ = ["StepPolynomials", "cache_dir", "integrate_transition", "pack", "warm_up"]

_SOURCES = ("plants/core_model.py", "run/core_radau.py", "integrator/radau.py")
"""The compiled sources, relative to ``sim/``: the cache key hashes them."""
_PROFILES = {"quintic": 0.0, "cubic": 1.0, "linear": 2.0}


def _digest() -> str:
    import numba

    h = hashlib.sha256(f"{numba.__version__} {sys.version} {platform.machine()}".encode())
    here = Path(__file__).resolve().parents[1]
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The directory of the compiled core's on-disk cache (created; see the module doc)."""
    return compiled_cache.cache_dir(f"sim-core-{_digest()}", "compiled core")


def _load() -> Any:
    """Import the compiled modules with numba's cache pointed at :func:`cache_dir` (numba
    reads the setting when a function is decorated; it is restored afterwards)."""
    from numba.core import config

    folder = cache_dir()
    compiled_cache.check(folder, "compiled core")  # an unreadable cache is rebuilt, not used
    old = getattr(config, "CACHE_DIR")  # noqa: B009 - numba's config has no stub for it
    setattr(config, "CACHE_DIR", str(folder))  # noqa: B010
    try:
        from sim.run import core_radau
    finally:
        setattr(config, "CACHE_DIR", old)  # noqa: B010
    return core_radau


_radau = _load()
S = _radau


def pack(loop: ClosedLoop) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``fp``, ``mp``, ``ag``, ``dist`` of :mod:`sim.plants.core_model` for the closed loop."""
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
        FP_REFRESH,
        FP_SINF,
        FP_SIZE,
        FP_ST0,
        FP_START,
        FP_T0F,
        FP_VINF,
    )

    fast, funnel, ctrl = loop.fast, loop.funnel, loop.ctrl
    seg = funnel.segment
    fp = np.zeros(FP_SIZE)
    fp[FP_T0F], fp[FP_ST0], fp[FP_DUR] = funnel.t0, seg.t0, seg.duration
    fp[FP_PROF] = _PROFILES[seg.profile]
    fp[FP_START:FP_START + 3] = seg.start
    fp[FP_DELTA:FP_DELTA + 3] = seg.__dict__["_delta_t"]
    fp[FP_ETA:FP_ETA + 3] = seg.eta
    fp[FP_FF] = 1.0 if ctrl.options.feedforward else 0.0
    fp[FP_GV], fp[FP_REFRESH] = ctrl.gains.g_v, loop.refresh
    ds, s_inf, ls, dv, v_inf, lv = funnel.__dict__["_lists"]
    for off, vals in ((FP_DS, ds), (FP_SINF, s_inf), (FP_LS, ls), (FP_DV, dv),
                      (FP_VINF, v_inf), (FP_LV, lv), (FP_GS, ctrl.gains.vector("g_s"))):
        fp[off:off + 6] = vals
    mp = np.array([fast.limit, *fast._ibar6, *fast._inv_total, fast.weight_o])
    ag = np.array([row for _, row in fast._flat_agents], dtype=np.float64).reshape(-1, 19)
    dist = np.array(fast._dist_arrays, dtype=np.float64)
    return fp, mp, ag, dist


class StepPolynomials:
    """The collocation polynomials of consecutive steps ``[ts[k], ts[k+1]]``:
    ``y(t) = ys[k] + qs[k] [x, x^2, x^3]``; called with times (any order) it returns
    ``(12, n)``, like :class:`scipy.integrate.OdeSolution`."""

    def __init__(self, ts: FloatArray, ys: FloatArray, qs: FloatArray) -> None:
        self.ts, self.ys, self.qs = ts, ys, qs

    def __len__(self) -> int:
        return int(self.qs.shape[0])

    def head(self, k: int) -> StepPolynomials:
        """The first ``k`` steps."""
        return StepPolynomials(self.ts[: k + 1], self.ys[: k + 1], self.qs[:k])

    def __call__(self, t: Any) -> FloatArray:
        times = np.atleast_1d(np.asarray(t, dtype=np.float64))
        k = np.clip(np.searchsorted(self.ts, times, side="left") - 1, 0, len(self) - 1)
        x = (times - self.ts[k]) / (self.ts[k + 1] - self.ts[k])
        powers = np.stack([x, x * x, x * x * x], axis=1)  # (m, 3)
        out = self.ys[k] + np.einsum("mic,mc->mi", self.qs[k], powers)
        return np.asarray(out[0] if np.ndim(t) == 0 else out.T)


class Stepped:
    """What one transition's stepping gives :func:`sim.run.execute._integrate`."""

    def __init__(self, ts: FloatArray, ys: FloatArray, dense: StepPolynomials,
                 stall: tuple[float, FloatArray, str] | None, event: bool,
                 counts: tuple[int, int, int, int]) -> None:
        self.ts, self.ys, self.dense, self.stall, self.event = ts, ys, dense, stall, event
        self.nfev, self.njev, self.nlu, self.outside = counts


def integrate_transition(loop: ClosedLoop, t0: float, t1: float, x0: FloatArray,
                         settings: Any, pauses: list[float],
                         on_step: Any) -> Stepped:
    """Step the compiled solver over ``[t0, t1]`` from ``x0``; ``on_step(t)`` is called at
    the first step past each time of ``pauses`` (progress) and at the end."""
    fp, mp, ag, dist = pack(loop)
    n = 12
    st = np.zeros(S.S_SIZE)
    first = settings.first_step
    st[S.S_T], st[S.S_TB] = t0, t1
    st[S.S_H] = min(first, t1 - t0) if first is not None else 1e-6 * (t1 - t0)
    st[S.S_HOLD] = st[S.S_EOLD] = np.nan
    st[S.S_RTOL], st[S.S_ATOL], st[S.S_MAXSTEP] = settings.rtol, settings.atol, settings.max_step
    st[S.S_TOL] = max(10.0 * np.finfo(float).eps / settings.rtol, min(0.03, settings.rtol**0.5))
    st[S.S_MINSTEP], st[S.S_MAXSTEPS] = settings.min_step, settings.max_steps
    if not 0.0 < st[S.S_H] <= t1 - t0:
        raise SimulationError("first_step must be in (0, t1 - t0]")
    y, f = np.array(x0, dtype=np.float64), np.zeros(n)
    jm, smooth = np.zeros((n, n)), np.zeros((n, n))
    lur, luc = np.zeros((n, n)), np.zeros((2 * n, 2 * n))
    pivr, pivc = np.zeros(n, np.int64), np.zeros(2 * n, np.int64)
    yj = np.zeros(n)
    cap = 1024
    ts, ys, qs = np.empty(cap + 1), np.empty((cap + 1, n)), np.empty((cap, n, 3))
    ts[0], ys[0] = t0, y
    count = 0
    marks = [p for p in pauses if t0 < p] + [np.inf]
    while True:
        status, count = _radau.integrate(fp, mp, ag, dist, st, y, f, jm, smooth, lur, pivr, luc,
                                         pivc, ts, ys, qs, count, marks[0], yj)
        if status == S.JAC_FAILED:
            loop.jac(float(st[S.S_JT]), yj.copy())  # raises the reference's error
            raise SimulationError(f"du/dx requested outside the funnel at t = {st[S.S_JT]} s")
        if count > 0:
            on_step(float(ts[count]))
        while marks[0] <= st[S.S_T]:
            marks.pop(0)
        if status != S.PAUSE:
            break
        if count == cap:
            cap *= 4
            ts = np.concatenate([ts, np.empty(cap + 1 - ts.shape[0])])
            ys = np.concatenate([ys, np.empty((cap + 1 - ys.shape[0], n))])
            qs = np.concatenate([qs, np.empty((cap - qs.shape[0], n, 3))])
    stall: tuple[float, FloatArray, str] | None = None
    if status == S.FAILED:
        from sim.integrator.radau import TOO_SMALL_STEP
        stall = (float(ts[count]), ys[count].copy(), TOO_SMALL_STEP)
    elif status == S.STALL_MIN:
        stall = (float(ts[count]), ys[count].copy(), f"step size {st[S.S_STEP]:.3g} s below "
                 f"min_step {settings.min_step:g} s")
    elif status == S.STALL_MAX:
        stall = (float(ts[count]), ys[count].copy(),
                 f"more than max_steps = {settings.max_steps} steps")
    counts = (int(st[S.S_NFEV]), int(st[S.S_NJEV]), int(st[S.S_NLU]), int(st[S.S_OUT]))
    return Stepped(ts[: count + 1].copy(), ys[: count + 1].copy(),
                   StepPolynomials(ts[: count + 1].copy(), ys[: count + 1].copy(),
                                   qs[:count].copy()),
                   stall, status == S.EVENT, counts)


def warm_up() -> float:
    """Load (or build) the compiled core by integrating half a second of the paper's first
    transition; returns the seconds it took."""
    import time

    from sim.control.controller import PPCController
    from sim.integrator.solver import SolverSettings
    from sim.model.params import paper_rod_system
    from sim.model.trajectory import Segment
    from sim.plants.closed_loop import ClosedLoop, FastDynamics
    from sim.plants.plant import CoupledPlant

    tic = time.perf_counter()
    system = paper_rod_system()
    plant = CoupledPlant(system)
    ctrl = PPCController(system.grasps, system.load_shares, l0=0.5,
                         pitch_limit=plant.pitch_limit)
    x0 = np.array([1.6, 2.0, 0.44, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=np.float64)
    seg = Segment((2.0, 2.0, 0.44), (2.0, 6.0, 0.44), 0.0, 5.0)
    loop = ClosedLoop(plant, FastDynamics(plant), ctrl, ctrl.start(0.0, x0, seg), "fused")
    integrate_transition(loop, 0.0, 0.5, x0, SolverSettings(), [], lambda t: None)
    return time.perf_counter() - tic
