"""The controller's options that are **not in the paper**, all off by default.

:class:`ControllerOptions` holds them; this module also holds what each changes in the law
(see :mod:`sim.control.funnel` for the paper's funnels and :mod:`sim.control.input_law` for its
input law):

* ``feedforward``: ``x*_d_dot = x_d_dot - g_s eps_s`` (the paper has no ``x_d_dot`` term):
  :func:`feedforward_factor`;
* ``internal_force``: adds ``(I - G* G^T / N) f_int_d`` to the stacked input (the paper's remark
  on internal forces), which leaves ``G^T u`` unchanged: :func:`internal_force_term` and
  :func:`add_internal_force`;
* ``euclidean_funnel``: ``rho_s0 = l0 / sqrt(3)`` on positions, so that the per-axis funnel
  really keeps ``||e|| < l0`` (with the paper's ``rho_s0 = l0`` it only gives ``sqrt(3) l0``):
  :func:`position_rho_s0`;
* ``wrench_limits``: per-agent bounds on ``||force||`` (N) and ``||tau||`` (N m), only checked
  (a verdict of :mod:`sim.verdicts.verify`), never applied.

>>> ControllerOptions().as_dict()["not_in_paper"]
['feedforward', 'internal_force', 'euclidean_funnel', 'wrench_limits']
>>> round(position_rho_s0(0.5, None, ControllerOptions(euclidean_funnel=True)), 6)
0.288675
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.control.input_law import GraspGeometry
from sim.errors import ParameterError
from sim.model.kinematics import FloatArray, cross

__all__ = [
    "ControllerOptions",
    "WrenchLimit",
    "add_internal_force",
    "check_options",
    "feedforward_factor",
    "internal_force_many",
    "internal_force_term",
    "position_rho_s0",
]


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


def check_options(options: ControllerOptions, n: int) -> None:
    """Raise :class:`~sim.errors.ParameterError` unless ``options`` fit ``n`` agents."""
    if options.internal_force is not None:
        f_int = np.asarray(options.internal_force, dtype=np.float64)
        if f_int.shape != (6 * n,) or not np.all(np.isfinite(f_int)):
            raise ParameterError("internal_force", f"must be {6 * n} finite numbers")
    if options.wrench_limits is not None and len(options.wrench_limits) != n:
        raise ParameterError("wrench_limits", f"need one limit per agent ({n})")


def position_rho_s0(l0: float, rho_s0_position: float | None,
                    options: ControllerOptions) -> float:
    """``rho_s0`` on positions (m): ``l0`` (the paper, Step I-a) unless a value is given, and
    ``l0 / sqrt(3)`` with ``euclidean_funnel``."""
    pos = l0 if rho_s0_position is None else rho_s0_position
    if options.euclidean_funnel:
        pos = l0 / math.sqrt(3.0)
    return pos


def feedforward_factor(options: ControllerOptions) -> float:
    """The factor of ``x_d_dot`` in ``x*_d_dot``: 0 in the paper, 1 with ``feedforward``."""
    return 1.0 if options.feedforward else 0.0


def internal_force_term(internal_force: tuple[float, ...], geo: GraspGeometry,
                        n: int) -> FloatArray:
    """``(I - G* G^T / N) f_int_d`` as ``(N, 6)`` at the grasp geometry ``geo``."""
    f = np.asarray(internal_force, dtype=np.float64).reshape(n, 6)
    jo_t = np.linalg.inv(geo.jo_inv_t)  # J_O^T
    # G^T f = sum_i J_Oi^T f_i = [sum f_F; J_O^T sum (rho_i x f_F + J_Ei^{-T} f_M)]
    torque = cross(geo.levers, f[:, :3]) + np.linalg.solve(
        np.transpose(geo.je, (0, 2, 1)), f[:, 3:, None])[:, :, 0]
    w = np.concatenate([f[:, :3].sum(axis=0), jo_t @ torque.sum(axis=0)])
    # J_Oi^{-T} w = [w_F; J_Ei^T (J_O^{-T} w_T - rho_i x w_F)]
    proj = np.empty((n, 6))
    proj[:, :3] = w[:3]
    t_i = (geo.jo_inv_t @ w[3:])[None, :] - cross(geo.levers, w[:3])
    proj[:, 3:] = np.einsum("nji,nj->ni", geo.je, t_i)
    return np.asarray(f - proj / n)


def internal_force_many(internal_force: tuple[float, ...], geo: GraspGeometry,
                        n: int) -> tuple[FloatArray, FloatArray]:
    """:func:`internal_force_term` at many instants (a stacked ``geo``, leading axis ``t``):
    the term ``(t, N, 6)`` and the torques it adds, ``J_Ei^{-T}`` times its moment rows
    ``(t, N, 3)``; array operations only."""
    f = np.asarray(internal_force, dtype=np.float64).reshape(n, 6)
    je_t = np.transpose(geo.je, (0, 1, 3, 2))  # (t, N, 3, 3)
    jo_t = np.linalg.inv(geo.jo_inv_t)  # (t, 3, 3)
    moments = np.broadcast_to(f[None, :, 3:, None], (*geo.je.shape[:2], 3, 1))
    torque = cross(geo.levers, f[None, :, :3]) + np.linalg.solve(je_t, moments)[..., 0]
    w_f = f[:, :3].sum(axis=0)
    w_t = np.einsum("tij,tj->ti", jo_t, torque.sum(axis=1))
    t_i = np.einsum("tij,tj->ti", geo.jo_inv_t, w_t)[:, None, :] - cross(geo.levers, w_f)
    proj = np.empty((geo.je.shape[0], n, 6))
    proj[..., :3] = w_f
    proj[..., 3:] = np.einsum("tnji,tnj->tni", geo.je, t_i)
    du = f[None] - proj / n
    dtau = np.linalg.solve(je_t, du[..., 3:, None])[..., 0]
    return np.asarray(du), np.asarray(dtau, dtype=np.float64)


def add_internal_force(u: FloatArray, tau: FloatArray, geo: GraspGeometry,
                       internal_force: tuple[float, ...]) -> tuple[FloatArray, FloatArray]:
    """``u`` (N, 6, updated in place) plus the internal-force term, and the torques ``tau``
    (N, 3) it implies (``tau_i`` gains ``J_Ei^{-T}`` times the term's moment rows)."""
    du = internal_force_term(internal_force, geo, u.shape[0])
    u += du
    tau = tau + np.einsum("nij,nj->ni", np.linalg.inv(np.transpose(geo.je, (0, 2, 1))),
                          du[:, 3:])
    return u, tau
