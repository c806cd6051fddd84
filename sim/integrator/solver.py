"""The integrator of the closed loop and its settings (not a step of the paper).

:class:`SolverSettings` chooses the method, tolerances and stall limits of the integration that
:func:`sim.run.execute.execute` runs per transition; :data:`SOLVERS` maps the method names to the
solver classes: the in-project Radau IIA of :mod:`sim.integrator.radau` (default), SciPy's Radau
with its LU calls made straight to LAPACK (:class:`LapackRadau`), and SciPy's BDF and LSODA.

>>> SolverSettings().integrator().__name__
'RadauIIA'
>>> SolverSettings(jacobian="finite-difference").integrator().__name__
'LapackRadau'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import BDF, LSODA, Radau
from scipy.linalg import lapack

from sim.errors import ParameterError, SimulationError
from sim.integrator.radau import RadauIIA
from sim.model.kinematics import FloatArray

__all__ = ["SOLVERS", "LapackRadau", "SolverSettings"]


class LapackRadau(Radau):
    """:class:`scipy.integrate.Radau` with its dense LU calls made straight to LAPACK.

    Same method and results; only the factorization and solve wrappers differ: SciPy's
    ``lu_factor``/``lu_solve`` check and convert their arguments on every call, which costs
    more than the 12x12 solves themselves (about a quarter of the run time here).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)

        def lu(a: FloatArray) -> tuple[Any, Any]:
            self.nlu += 1
            getrf = lapack.zgetrf if np.iscomplexobj(a) else lapack.dgetrf
            factors, piv, info = getrf(a, overwrite_a=True)
            if info < 0:  # pragma: no cover - argument errors only
                raise SimulationError(f"LAPACK getrf failed with info = {info}")
            return factors, piv

        def solve_lu(factors: tuple[Any, Any], b: FloatArray) -> FloatArray:
            lu_, piv = factors
            getrs = lapack.zgetrs if np.iscomplexobj(lu_) else lapack.dgetrs
            x, _info = getrs(lu_, piv, b)
            return np.asarray(x)

        if not isinstance(getattr(self, "J", None), np.ndarray):  # pragma: no cover - sparse
            return
        self.lu = lu
        self.solve_lu = solve_lu


SOLVERS: dict[str, Any] = {"Radau": RadauIIA, "scipy-Radau": LapackRadau, "BDF": BDF,
                            "LSODA": LSODA}
"""``Radau`` is the in-project Radau IIA (:mod:`sim.integrator.radau`, same method and step control
as SciPy's, less overhead); ``scipy-Radau`` is :class:`scipy.integrate.Radau` itself. The
in-project one needs an analytic Jacobian: with ``jacobian="finite-difference"``, ``Radau``
runs SciPy's (and its difference quotients)."""


@dataclass(frozen=True)
class SolverSettings:
    """Integrator settings: ``method`` (``Radau``, ``scipy-Radau``, ``BDF`` or ``LSODA``;
    see :data:`SOLVERS`), tolerances,
    ``max_step`` (s), ``first_step`` (s) after each switch, ``jacobian`` (``"fused"``,
    ``"plant"`` or ``"finite-difference"``, see :class:`~sim.plants.closed_loop.ClosedLoop`),
    ``boundary_tolerance`` and ``boundary_band`` (a stall with ``1 - max |xi|`` below them is
    reported as pressed against the funnel; it stays a numerical failure), ``min_step`` (s) and
    ``max_steps`` (per transition): a solver below the one or past the other has stalled.
    ``core`` is ``"compiled"`` (default: the numba core of :mod:`sim.run.core` runs the
    integration when it applies, see :meth:`compiled`) or ``"reference"`` (the pure-Python
    path, always)."""

    method: str = "Radau"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float = math.inf
    first_step: float | None = 1e-5
    jacobian: str = "fused"
    boundary_tolerance: float = 1e-12
    boundary_band: float = 1e-6
    min_step: float = 1e-10
    max_steps: int = 200_000
    core: str = "compiled"

    def __post_init__(self) -> None:
        if self.method not in SOLVERS:
            raise ParameterError("solver.method", f"must be one of {sorted(SOLVERS)}")
        for name in ("rtol", "atol", "max_step", "boundary_tolerance", "boundary_band",
                     "min_step"):
            v = float(getattr(self, name))
            if not v > 0.0:
                raise ParameterError(f"solver.{name}", f"must be > 0, got {v}")
        if self.jacobian not in ("fused", "plant", "finite-difference"):
            raise ParameterError("solver.jacobian", "must be fused, plant or finite-difference")
        if self.first_step is not None and not self.first_step > 0.0:
            raise ParameterError("solver.first_step", "must be > 0 or None")
        if self.core not in ("compiled", "reference"):
            raise ParameterError("solver.core", "must be compiled or reference")

    def compiled(self) -> bool:
        """Whether the compiled core runs the integration: ``core="compiled"`` with the
        in-project Radau and the fused Jacobian (the other methods and Jacobians exist for
        cross-checks and run the reference path)."""
        return self.core == "compiled" and self.method == "Radau" and self.jacobian == "fused"

    def integrator(self) -> Any:
        """The solver class of :attr:`method` (SciPy's Radau in place of the in-project one
        when the Jacobian is by finite differences: the in-project one needs it analytic)."""
        cls = SOLVERS[self.method]
        if cls is RadauIIA and self.jacobian == "finite-difference":
            cls = LapackRadau
        return cls

    def as_dict(self) -> dict[str, object]:
        """Plain-JSON view (an infinite ``max_step`` as ``None``)."""
        return {"method": self.method, "rtol": self.rtol, "atol": self.atol,
                "max_step": self.max_step if math.isfinite(self.max_step) else None,
                "first_step": self.first_step, "jacobian": self.jacobian,
                "min_step": self.min_step, "max_steps": self.max_steps,
                "boundary_tolerance": self.boundary_tolerance,
                "boundary_band": self.boundary_band, "core": self.core}
