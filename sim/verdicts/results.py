"""Plain data of an execution: transition records, traces, verdicts, failures, and their JSON
form (shared by :mod:`sim.run.execute`, which fills them, and :mod:`sim.verdicts.verify`,
which judges them).

Everything here converts to plain JSON through :func:`plain`: only ``str``, ``int``,
``float``, ``bool``, ``list``, ``dict`` and ``None``; a non-finite float (which the
simulation never produces on purpose) becomes ``None``, so ``NaN`` never appears.

>>> plain({"a": np.array([1.0, np.inf]), "b": (np.float64(2.5), np.int64(3))})
{'a': [1.0, None], 'b': [2.5, 3]}
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from importlib import metadata
from typing import Literal

import numpy as np

from sim.control.funnel import Funnel
from sim.model.kinematics import FloatArray

__all__ = [
    "DOF_NAMES",
    "Cause",
    "Failure",
    "StepRecord",
    "Trace",
    "TransitionRecord",
    "Verdict",
    "plain",
    "project_version",
]

Cause = Literal["infeasible start", "numerical", "genuine"]

DOF_NAMES = tuple(f"{kind}.{axis}" for kind in ("e_s", "e_v")
                  for axis in ("x", "y", "z", "roll", "pitch", "yaw"))
"""Names of the 12 normalized errors ``[xi_s; xi_v]``, in order."""


def plain(value: object) -> object:
    """``value`` as plain JSON data (numpy arrays to lists, non-finite floats to ``None``)."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "iub":
            return value.tolist()
        if value.dtype.kind == "f":
            if value.ndim == 0:
                return plain(float(value))
            finite = np.isfinite(value)
            if np.all(finite):
                return value.tolist()
            out = value.astype(object)  # whole-array: no Python loop over the samples
            out[~finite] = None
            return out.tolist()
        return plain(value.tolist())
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"not plain data: {type(value).__name__}")


def dumps(value: object) -> str:
    """Compact JSON text of :func:`plain` data (``allow_nan=False``)."""
    return json.dumps(plain(value), allow_nan=False, separators=(",", ":"))


def project_version() -> str:
    """The installed ``mitl-planner`` version, or ``"unknown"``."""
    try:
        return metadata.version("mitl-planner")
    except metadata.PackageNotFoundError:
        return "unknown"


@dataclass(frozen=True)
class Verdict:
    """One checked property: ``holds``, its ``margin`` (in ``unit``; positive when it holds,
    ``None`` when it does not apply), the worst instant ``at`` (s), a ``detail`` and, when it
    fails, the ``first_failure`` (s)."""

    name: str
    holds: bool
    margin: float | None
    unit: str
    at: float | None = None
    detail: str = ""
    first_failure: float | None = None
    """The first instant (s) where the margin was not positive; ``None`` when it holds."""
    undetermined: bool = False
    """The run cannot judge it (``holds`` is then false but it is not violated): no accepted
    step, or a transition a numerical failure left unfinished."""

    @property
    def status(self) -> str:
        """``"holds"``, ``"fails"`` or ``"undetermined"``."""
        return "holds" if self.holds else "undetermined" if self.undetermined else "fails"

    def as_dict(self) -> dict[str, object]:
        """Plain-JSON view."""
        out = plain({"name": self.name, "holds": self.holds, "status": self.status,
                     "margin": self.margin, "unit": self.unit, "at": self.at,
                     "detail": self.detail, "first_failure": self.first_failure})
        assert isinstance(out, dict)
        return out


@dataclass(frozen=True)
class Failure:
    """Why an execution stopped early.

    ``cause``: ``"infeasible start"`` (the errors at a switch are outside the new funnels),
    ``"genuine"`` (a located crossing: ``1 - max |xi|`` reached 0 within an accepted step, or a
    pitch at the roll-pitch-yaw guard), or ``"numerical"`` (the solver stalled, whatever the
    margin: the run's outcome is then undetermined). ``dof`` names the worst normalized
    error; ``xi``, ``e``, ``rho`` are the 12 values ``[s; v]`` at ``time`` (s).
    """

    transition: int
    time: float
    cause: Cause
    dof: str | None
    xi: tuple[float, ...]
    e: tuple[float, ...]
    rho: tuple[float, ...]
    message: str
    solver: dict[str, object] = field(default_factory=dict)
    advice: str = ""
    """What to do about it (a numerical failure: tighten the tolerances, or for a demand
    beyond double precision, change the gains or the timing)."""

    @property
    def reached_funnel(self) -> bool:
        """Whether an error was at or past its funnel (some ``|xi| >= 1``, or not finite):
        a funnel exit or an infeasible start, not a pitch at the guard."""
        return any(not math.isfinite(v) or abs(v) >= 1.0 for v in self.xi)

    def as_dict(self) -> dict[str, object]:
        """Plain-JSON view."""
        out = plain({"transition": self.transition, "time": self.time, "cause": self.cause,
                     "dof": self.dof, "xi": list(self.xi), "e": list(self.e),
                     "rho": list(self.rho), "message": self.message, "solver": self.solver,
                     "advice": self.advice or None})
        assert isinstance(out, dict)
        return out


@dataclass
class Trace:
    """Signals along the run at times ``t`` (n): object pose, desired pose, errors, funnels,
    inputs. ``transition`` (n) is the index of the transition each row belongs to.

    Shapes: ``x`` (n, 12) ``[p_O, eta_O, p_O_dot, eta_O_dot]``; ``x_d``, ``e_s``, ``rho_s``,
    ``xi_s``, ``e_v``, ``rho_v``, ``xi_v`` (n, 6); ``u`` (n, N, 6) the paper's ``u_i``;
    ``torque`` (n, N, 3) the physical torques ``tau_i`` (N m); ``region`` (n) the id of the
    region holding ``p_O`` (0 outside the grid).
    """

    t: FloatArray
    transition: np.ndarray
    x: FloatArray
    x_d: FloatArray
    e_s: FloatArray
    rho_s: FloatArray
    xi_s: FloatArray
    e_v: FloatArray
    rho_v: FloatArray
    xi_v: FloatArray
    u: FloatArray
    torque: FloatArray
    region: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def select(self, mask: np.ndarray) -> Trace:
        """The rows where ``mask`` is true."""
        return Trace(**{k: getattr(self, k)[mask] for k in self.__dataclass_fields__})

    @staticmethod
    def concat(parts: list[Trace]) -> Trace:
        """Rows of ``parts`` in order."""
        keys = Trace.__dataclass_fields__
        return Trace(**{k: np.concatenate([getattr(p, k) for p in parts]) for k in keys})

    def as_dict(self, agents: int) -> dict[str, object]:
        """Columns as plain lists: ``t``, ``p_O``, ``eta_O``, ``p_d``, ``eta_d``, ``e_s``,
        ``rho_s``, ``xi_s``, ``e_v``, ``rho_v``, ``xi_v``, ``u`` (one list per agent),
        ``region`` and ``transition``."""
        out = plain({
            "t": self.t, "p_O": self.x[:, :3], "eta_O": self.x[:, 3:6],
            "p_d": self.x_d[:, :3], "eta_d": self.x_d[:, 3:],
            "e_s": self.e_s, "rho_s": self.rho_s, "xi_s": self.xi_s,
            "e_v": self.e_v, "rho_v": self.rho_v, "xi_v": self.xi_v,
            "u": [self.u[:, i, :] for i in range(agents)],
            "region": self.region, "transition": self.transition,
        })
        assert isinstance(out, dict)
        return out


@dataclass(frozen=True)
class StepRecord:
    """Input sizes and funnel ratios at every accepted solver step (the resolution at which the
    peaks are found; the 100 Hz samples can miss a 10 ms spike after a switch).

    Shapes, with ``n`` steps and ``N`` agents: ``t`` (n) s, ``transition`` (n),
    ``force_norm`` and ``torque_norm`` (n, N) ``||f_i||`` (N) and ``||tau_i||`` (N m),
    ``xi_s`` and ``xi_v`` (n, 6) the funnel ratios ``|e_k| / rho_k`` of positions and
    velocities, ``ratio`` (n) their maximum (the funnels hold while it is below 1).
    """

    t: FloatArray
    transition: np.ndarray
    force_norm: FloatArray
    torque_norm: FloatArray
    xi_s: FloatArray
    xi_v: FloatArray
    ratio: FloatArray

    @staticmethod
    def of(steps: Trace) -> StepRecord:
        """The record of a trace at the solver's steps (array operations only)."""
        xi_s, xi_v = np.abs(steps.xi_s), np.abs(steps.xi_v)
        ratio = (np.maximum(xi_s.max(axis=1), xi_v.max(axis=1)) if len(steps)
                 else np.zeros(0))
        return StepRecord(steps.t, steps.transition, np.linalg.norm(steps.u[..., :3], axis=2),
                          np.linalg.norm(steps.torque, axis=2), xi_s, xi_v, ratio)


@dataclass
class TransitionRecord:
    """One executed transition ``source -> target`` over ``[t0, t1]`` (s)."""

    index: int
    source: int
    target: int
    t0: float
    t1: float
    funnel: Funnel
    t_end: float = math.nan
    x_end: FloatArray = field(default_factory=lambda: np.full(12, np.nan))
    steps: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    nan_evaluations: int = 0
    wall_time: float = 0.0
    completed: bool = False

    def stats(self) -> dict[str, object]:
        """Solver statistics as plain data."""
        return {"steps": self.steps, "nfev": self.nfev, "njev": self.njev, "nlu": self.nlu,
                "outside_evaluations": self.nan_evaluations, "wall_time": self.wall_time}
