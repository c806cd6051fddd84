"""The first level of the paper's PPC: the position and velocity funnels of one transition.

Per transition ``pi_j -> pi_j'`` starting at ``t0`` (all vectors per DOF ``k = 1..6``, with
positions in m, angles in rad, times in s):

* ``rho_s(t) = (rho_s0 - rho_s_inf) exp(-l_s (t - t0)) + rho_s_inf`` with ``rho_s0 = l0`` on
  positions (Step I-a) and a given value above ``|e_s(t0)|`` on orientations;
* ``e_s = x_O - x_d``, ``xi_s = e_s / rho_s``, ``eps_s = ln((1 + xi_s) / (1 - xi_s))``;
* ``x*_d_dot = -g_s eps_s`` (reference velocity);
* ``e_v = x_O_dot - x*_d_dot``, ``rho_v`` like ``rho_s`` with ``rho_v0 = 2 |e_v(t0)| + 0.1``
  (the paper's simulation choice), ``xi_v = e_v / rho_v``, ``eps_v`` as ``eps_s``,
  ``R_v = diag(2 / (1 - xi_v^2))``, and ``a = P_v^{-1} R_v eps_v`` (``P_v = diag(rho_v)``),
  which the input law (:mod:`sim.control.input_law`) turns into the agents' inputs.

:class:`Gains` holds the paper's PPC constants (defaults = the paper's simulation),
:class:`Funnel` the performance functions ``rho_s(t)``, ``rho_v(t)`` of one transition (m, rad,
m/s, rad/s over s), fixed at its start by :meth:`FunnelLaw.start`, and :class:`FunnelLaw` the
errors above. The ``eps`` are computed as ``log1p(xi) - log1p(-xi)``; outside the funnel
(``|xi| >= 1``) they are undefined and :meth:`FunnelLaw.errors` returns ``None``.

>>> Gains().g_v, Gains().vector("g_s").tolist()
(2.5, [0.1, 0.1, 0.1, 0.1, 0.1, 0.1])
>>> round(float(transformed_error(np.array([0.5]))[0]), 12) == round(math.log(3.0), 12)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from sim.errors import ParameterError, SimulationError
from sim.model.kinematics import FloatArray
from sim.model.trajectory import Segment

__all__ = [
    "Funnel",
    "FunnelErrors",
    "FunnelLaw",
    "FunnelStartError",
    "Gains",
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


class FunnelErrors(NamedTuple):
    """The signals of the funnels at one instant (6-vectors, or ``(n, 6)`` at many)."""

    x_d: FloatArray
    xd_dot: FloatArray
    e_s: FloatArray
    rho_s: FloatArray
    xi_s: FloatArray
    xd_star: FloatArray
    e_v: FloatArray
    rho_v: FloatArray
    xi_v: FloatArray
    a: FloatArray
    """``P_v^{-1} R_v eps_v``."""


class FunnelLaw:
    """The funnels with the gains ``gains``, ``rho_s0`` (6) at each start, and the factor
    ``ff`` of ``x_d_dot`` in ``x*_d_dot`` (0 in the paper, see :mod:`sim.control.options`)."""

    def __init__(self, gains: Gains, rho_s0: FloatArray, ff: float) -> None:
        self.gains = gains
        self.rho_s0 = rho_s0
        if np.any(self.rho_s0 <= gains.vector("rho_s_inf")):
            raise ParameterError("rho_s_inf", "must be below rho_s0 on every DOF")
        self.g_s = gains.vector("g_s")
        self.g_s_list = self.g_s.tolist()
        self.ff = ff

    def start(self, t0: float, x: FloatArray, segment: Segment) -> Funnel:
        """The funnels of the transition starting at ``t0`` from the state ``x`` (12).

        ``rho_s`` restarts at ``rho_s0``; then ``rho_v0 = 2 |e_v(t0)| + 0.1`` uses the
        ``x*_d_dot`` of the restarted ``rho_s``. Raises :class:`FunnelStartError` when
        ``|xi_s(t0)| >= 1`` on some DOF.
        """
        g = self.gains
        x_d, xd_dot, _ = segment(t0)
        e_s = x[:6] - x_d
        xi_s = e_s / self.rho_s0
        if np.any(np.abs(xi_s) >= 1.0):
            raise FunnelStartError(t0, xi_s, e_s, self.rho_s0)
        xd_star = self.ff * xd_dot - self.g_s * transformed_error(xi_s)
        e_v = x[6:] - xd_star
        rho_v0 = g.rho_v0_factor * np.abs(e_v) + g.rho_v0_offset
        return Funnel(
            t0=t0, segment=segment, rho_s0=self.rho_s0.copy(), rho_s_inf=g.vector("rho_s_inf"),
            l_s=g.vector("l_s"), rho_v0=rho_v0, rho_v_inf=g.vector("rho_v_inf"),
            l_v=g.vector("l_v"), xi_s0=xi_s, e_v0=e_v,
        )

    def errors(self, t: float, x: FloatArray, funnel: Funnel) -> FunnelErrors | None:
        """The signals at time ``t`` (s) and object state ``x`` (12); ``None`` outside."""
        x_d, xd_dot, _ = funnel.segment(t)
        rho_s = funnel.rho_s(t)
        e_s = x[:6] - x_d
        xi_s = e_s / rho_s
        if not np.abs(xi_s).max() < 1.0:
            return None
        xd_star = self.ff * xd_dot - self.g_s * (np.log1p(xi_s) - np.log1p(-xi_s))
        rho_v = funnel.rho_v(t)
        e_v = x[6:] - xd_star
        xi_v = e_v / rho_v
        if not np.abs(xi_v).max() < 1.0:
            return None
        a = 2.0 * (np.log1p(xi_v) - np.log1p(-xi_v)) / ((1.0 - xi_v * xi_v) * rho_v)
        return FunnelErrors(x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, a)

    def errors_many(self, t: FloatArray, x: FloatArray, funnel: Funnel) -> FunnelErrors:
        """:meth:`errors` at many instants, vectorised: ``t`` (n), ``x`` (n, 12); entries
        outside the funnel are ``nan`` or infinite instead of ``None``."""
        x_d, xd_dot, _ = funnel.segment.sample(t)
        rho_s, rho_v = funnel.rho_s_many(t), funnel.rho_v_many(t)
        e_s = x[:, :6] - x_d
        xi_s = e_s / rho_s
        with np.errstate(invalid="ignore", divide="ignore"):
            xd_star = self.ff * xd_dot - self.g_s * transformed_error(xi_s)
            e_v = x[:, 6:] - xd_star
            xi_v = e_v / rho_v
            a = 2.0 * transformed_error(xi_v) / ((1.0 - xi_v * xi_v) * rho_v)
        return FunnelErrors(x_d, xd_dot, e_s, rho_s, xi_s, xd_star, e_v, rho_v, xi_v, a)

    def xi(self, t: float, x: FloatArray, funnel: Funnel) -> FloatArray:
        """``[xi_s; xi_v]`` (12); entries of ``xi_v`` are ``nan`` when ``|xi_s| >= 1``."""
        x_d, xd_dot, _ = funnel.segment(t)
        xi_s = (x[:6] - x_d) / funnel.rho_s(t)
        with np.errstate(invalid="ignore", divide="ignore"):
            xd_star = self.ff * xd_dot - self.g_s * transformed_error(xi_s)
        xi_v = (x[6:] - xd_star) / funnel.rho_v(t)
        return np.concatenate([xi_s, xi_v])
