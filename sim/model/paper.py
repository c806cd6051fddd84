"""The paper's simulation example (ACC 2017), written out as project objects.

A planar 4 x 4 grid with ``L_hat = 1.5`` m, ``l0 = 0.5`` m (cells of side ``D = 4`` m,
boustrophedon ids, region 1 centred at ``(2, 2)``), blue in region 5, green in 14, obstacles
in 6 and 10, every transition 5 s, and the formula
``G[0,inf) !obs & F[0,50] (green & F[0,20] blue)``. The object starts at
``p_O(0) = (1.6, 2, 0.44)`` m, ``eta_O(0) = 0``, at rest; on the planar grid its height is
held at 0.44 m. The 3-D reading (centres at ``z = L_hat + l0 = 2`` m) puts that start 1.56 m
below the centre of region 1 and is refused.

Two plans, each closed by the cycle ``12 -> 5`` (period 10 s) since a timed run is infinite:

* ``"fastest"``: 1-8-9-16-15-14-11-12-5 at 0, 5, ..., 40 s (green at 25 s, blue at 40 s);
* ``"paper"``: the paper's run 1-2-3-4-5-12-13-14-11-12-5 at 0, 5, ..., 50 s.

>>> run = paper_run("fastest")
>>> [v.region for v in run.prefix], [(v.region, int(v.time)) for v in run.cycle]
([1, 8, 9, 16, 15, 14, 11, 12, 5], [(12, 45), (5, 50)])
"""

from __future__ import annotations

from fractions import Fraction
from typing import Literal

import numpy as np

from planner import TimedRun, Visit, Workspace
from sim.model.kinematics import FloatArray

__all__ = ["PAPER_FORMULA", "PAPER_PLANS", "paper_initial_state", "paper_run", "paper_workspace"]

PAPER_FORMULA = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"
"""The paper's specification, in the project's ASCII syntax."""

PAPER_PLANS: dict[str, tuple[int, ...]] = {
    "fastest": (1, 8, 9, 16, 15, 14, 11, 12, 5),
    "paper": (1, 2, 3, 4, 5, 12, 13, 14, 11, 12, 5),
}
"""Prefixes of the two plans (region ids, one every 5 s from t = 0)."""

PlanName = Literal["fastest", "paper"]


def paper_workspace(*, planar: bool = True) -> Workspace:
    """The 4 x 4 grid of the paper, planar (default) or as one 3-D layer centred at z = 2 m."""
    labels = {5: frozenset({"blue"}), 14: frozenset({"green"}), 6: frozenset({"obs"}),
              10: frozenset({"obs"})}
    cells = (4, 4) if planar else (4, 4, 1)
    return Workspace(cells=cells, l_hat=Fraction(3, 2), l0=Fraction(1, 2), labels=labels)


def paper_run(name: PlanName = "fastest", workspace: Workspace | None = None,
              step: Fraction = Fraction(5)) -> TimedRun:
    """The plan ``name`` as a timed run: its prefix, then the cycle 12 -> 5 of period 10 s."""
    ws = workspace or paper_workspace()
    prefix = PAPER_PLANS[name]

    def visit(region: int, k: int) -> Visit:
        reg = ws.region(region)
        return Visit(region, k * step, reg.labels, reg.center)

    n = len(prefix)
    return TimedRun(
        prefix=tuple(visit(r, k) for k, r in enumerate(prefix)),
        cycle=(visit(12, n), visit(5, n + 1)),
        period=2 * step,
    )


def paper_initial_state(z: float = 0.44) -> FloatArray:
    """``p_O(0) = (1.6, 2, z)`` m, ``eta_O = 0``, at rest (the paper prints z = 0.44 m)."""
    return np.array([1.6, 2.0, z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
