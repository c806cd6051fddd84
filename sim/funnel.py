"""Parameters of the prescribed-performance law: gains, options, funnels, start errors.

:class:`Gains` holds the paper's PPC constants (defaults = the paper's simulation),
:class:`ControllerOptions` the options that are not in the paper, :class:`Funnel` the
performance functions ``rho_s(t)``, ``rho_v(t)`` of one transition (m, rad, m/s, rad/s over
s), fixed at its start. See :mod:`sim.controller` for the law itself.

>>> Gains().g_v, Gains().vector("g_s").tolist()
(2.5, [0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
>>> round(float(transformed_error(np.array([0.5]))[0]), 12) == round(math.log(3.0), 12)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.errors import ParameterError, SimulationError
from sim.kinematics import FloatArray
from sim.trajectory import Segment

__all__ = [
    "ControllerOptions",
    "Funnel",
    "FunnelStartError",
    "Gains",
    "WrenchLimit",
    "transformed_error",
]

Vec6 = tuple[float, float, float, float, float, float]


def transformed_error(xi: FloatArray) -> FloatArray:
    """``eps = ln((1 + xi) / (1 - xi))`` computed as ``log1p(xi) - log1p(-xi)`` (``|xi| < 1``)."""
    return np.asarray(np.log1p(xi) - np.log1p(-xi))


def _six(value: object, name: str, *, positive: bool = True) -> Vec6:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape == ():
        arr = np.full(6, float(arr))
    if arr.shape != (6,) or not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"must be a number or 6 finite numbers, got {value!r}")
    if positive and np.any(arr <= 0.0):
        raise ParameterError(name, f"must be > 0, got {arr.tolist()}")
    return (float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3]), float(arr[4]),
            float(arr[5]))


@dataclass(frozen=True)
class Gains:
    """The PPC parameters; the defaults are the paper's simulation values.

    ``rho_s0_position`` (m) is ``None`` for the paper's rule ``rho_s0 = l0``;
    ``rho_s0_orientation`` (rad) must exceed the initial orientation errors. ``rho_s_inf``,
    ``l_s`` (1/s), ``g_s`` (1/s), ``rho_v_inf``, ``l_v`` (1/s) take one number or six (per DOF);
    ``rho_v0 = rho_v0_factor |e_v(t_j)| + rho_v0_offset`` at each switch; ``g_v`` is scalar.
    """

    rho_s0_position: float | None = None
    rho_s0_orientation: float = 0.5
    rho_s_inf: float | Vec6 = 0.01
    l_s: float | Vec6 = 1.0
    g_s: float | Vec6 = 0.1
    rho_v0_factor: float = 2.0
    rho_v0_offset: float = 0.1
    rho_v_inf: float | Vec6 = 0.01
    l_v: float | Vec6 = 1.0
    g_v: float = 2.5

    def __post_init__(self) -> None:
        for name in ("rho_s_inf", "l_s", "g_s", "rho_v_inf", "l_v"):
            object.__setattr__(self, name, _six(getattr(self, name), name))
        for name in ("rho_s0_orientation", "g_v", "rho_v0_offset"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(name, f"must be finite and > 0, got {v}")
            object.__setattr__(self, name, v)
        factor = float(self.rho_v0_factor)
        if not (math.isfinite(factor) and factor > 1.0):
            raise ParameterError("rho_v0_factor", f"must be > 1 so rho_v0 > |e_v|, got {factor}")
        object.__setattr__(self, "rho_v0_factor", factor)
        if self.rho_s0_position is not None:
            v = float(self.rho_s0_position)
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError("rho_s0_position", f"must be finite and > 0 m, got {v}")
            object.__setattr__(self, "rho_s0_position", v)
        if self.rho_v0_offset <= max(self.vector("rho_v_inf")):
            raise ParameterError("rho_v0_offset", "must exceed rho_v_inf (rho_v0 > rho_v_inf)")

    def vector(self, name: str) -> FloatArray:
        """A per-DOF parameter as a 6-vector."""
        return np.array(getattr(self, name), dtype=np.float64)

    def as_dict(self) -> dict[str, object]:
        """Plain-JSON view."""
        out: dict[str, object] = {}
        for key in ("rho_s0_position", "rho_s0_orientation", "rho_v0_factor", "rho_v0_offset",
                    "g_v"):
            out[key] = getattr(self, key)
        for key in ("rho_s_inf", "l_s", "g_s", "rho_v_inf", "l_v"):
            out[key] = list(getattr(self, key))
        return out


@dataclass(frozen=True)
class WrenchLimit:
    """Per-agent bounds: ``||force|| <= force`` (N) and ``||tau|| <= torque`` (N m)."""

    force: float = math.inf
    torque: float = math.inf

    def __post_init__(self) -> None:
        for name in ("force", "torque"):
            v = float(getattr(self, name))
            if not v > 0.0:
                raise ParameterError(f"wrench_limits.{name}", f"must be > 0, got {v}")
            object.__setattr__(self, name, v)


@dataclass(frozen=True)
class ControllerOptions:
    """Options **not in the paper**, all off by default (see the module docstring)."""

    feedforward: bool = False
    internal_force: tuple[float, ...] | None = None
    euclidean_funnel: bool = False
    wrench_limits: tuple[WrenchLimit, ...] | None = None

    def as_dict(self) -> dict[str, object]:
        """Plain-JSON view (infinite limits as ``None``)."""
        limits = None
        if self.wrench_limits is not None:
            limits = [
                {"force": _finite_or_none(w.force), "torque": _finite_or_none(w.torque)}
                for w in self.wrench_limits
            ]
        return {
            "feedforward": self.feedforward,
            "internal_force": None if self.internal_force is None else list(self.internal_force),
            "euclidean_funnel": self.euclidean_funnel,
            "wrench_limits": limits,
            "not_in_paper": ["feedforward", "internal_force", "euclidean_funnel",
                             "wrench_limits"],
        }


def _finite_or_none(v: float) -> float | None:
    return v if math.isfinite(v) else None


class FunnelStartError(SimulationError, ValueError):
    """The errors at a switch are not inside the new funnels: the transition cannot start.

    ``xi_s`` (6) are the normalized pose errors ``e_s(t0) / rho_s0``; ``dofs`` the offending
    DOFs (0-based); ``t0`` the switch time (s).
    """

    def __init__(self, t0: float, xi_s: FloatArray, e_s: FloatArray, rho_s0: FloatArray,
                 extra: str = "") -> None:
        self.t0 = t0
        self.xi_s = tuple(float(v) for v in xi_s)
        self.dofs = tuple(int(k) for k in np.flatnonzero(np.abs(xi_s) >= 1.0))
        names = ("x", "y", "z", "roll", "pitch", "yaw")
        bad = ", ".join(f"{names[k]}: |e| = {abs(e_s[k]):.4g} >= rho_s0 = {rho_s0[k]:.4g}"
                        for k in self.dofs)
        super().__init__(
            f"infeasible start at t = {t0:g} s: xi_s({t0:g}) = ({_g(xi_s[:3])}) for the position "
            f"and ({_g(xi_s[3:])}) for the orientation must lie in (-1, 1) ({bad}); the paper's "
            f"funnel starts at rho_s0 and cannot contain this error{extra}"
        )


def _g(v: FloatArray) -> str:
    return ", ".join(f"{float(x):.4g}" for x in np.asarray(v) + 0.0)


@dataclass(frozen=True)
class Funnel:
    """The performance functions of one transition, fixed at its start ``t0`` (s)."""

    t0: float
    segment: Segment
    rho_s0: FloatArray
    rho_s_inf: FloatArray
    l_s: FloatArray
    rho_v0: FloatArray
    rho_v_inf: FloatArray
    l_v: FloatArray
    xi_s0: FloatArray = field(repr=False)
    e_v0: FloatArray = field(repr=False)

    def __post_init__(self) -> None:
        for name, lam in (("s", self.l_s), ("v", self.l_v)):
            uniform = float(lam[0]) if np.all(lam == lam[0]) else None
            object.__setattr__(self, f"_uniform_{name}", uniform)
        object.__setattr__(self, "_lists", (
            (self.rho_s0 - self.rho_s_inf).tolist(), self.rho_s_inf.tolist(), self.l_s.tolist(),
            (self.rho_v0 - self.rho_v_inf).tolist(), self.rho_v_inf.tolist(), self.l_v.tolist(),
        ))

    def scalars(self, t: float) -> tuple[list[float], list[float]]:
        """``rho_s(t)`` and ``rho_v(t)`` as plain lists of 6 floats (the fast path)."""
        ds, s_inf, ls, dv, v_inf, lv = self.__dict__["_lists"]
        dt = t - self.t0
        us: float | None = self.__dict__["_uniform_s"]
        uv: float | None = self.__dict__["_uniform_v"]
        if us is not None and uv is not None:
            es, ev = math.exp(-us * dt), math.exp(-uv * dt)
            return ([d * es + r for d, r in zip(ds, s_inf, strict=True)],
                    [d * ev + r for d, r in zip(dv, v_inf, strict=True)])
        return ([d * math.exp(-lam * dt) + r for d, r, lam in zip(ds, s_inf, ls, strict=True)],
                [d * math.exp(-lam * dt) + r for d, r, lam in zip(dv, v_inf, lv, strict=True)])

    def rho_s(self, t: float) -> FloatArray:
        """``rho_s(t)`` (m, rad)."""
        lam: float | None = self.__dict__["_uniform_s"]
        decay = math.exp(-lam * (t - self.t0)) if lam is not None else np.exp(
            -self.l_s * (t - self.t0))
        return np.asarray((self.rho_s0 - self.rho_s_inf) * decay + self.rho_s_inf)

    def rho_v(self, t: float) -> FloatArray:
        """``rho_v(t)`` (m/s, rad/s)."""
        lam: float | None = self.__dict__["_uniform_v"]
        decay = math.exp(-lam * (t - self.t0)) if lam is not None else np.exp(
            -self.l_v * (t - self.t0))
        return np.asarray((self.rho_v0 - self.rho_v_inf) * decay + self.rho_v_inf)

    def rho_s_many(self, t: FloatArray) -> FloatArray:
        """``rho_s`` at each time of ``t``, shape ``(n, 6)``."""
        d = (np.asarray(t)[:, None] - self.t0)
        return np.asarray((self.rho_s0 - self.rho_s_inf) * np.exp(-self.l_s * d) + self.rho_s_inf)

    def rho_v_many(self, t: FloatArray) -> FloatArray:
        """``rho_v`` at each time of ``t``, shape ``(n, 6)``."""
        d = (np.asarray(t)[:, None] - self.t0)
        return np.asarray((self.rho_v0 - self.rho_v_inf) * np.exp(-self.l_v * d) + self.rho_v_inf)
