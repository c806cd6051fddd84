"""The workspace as float arrays, for the verdicts (:mod:`sim.verdicts.verify`) and the robots'
floor tiles: region boxes, cell lookup, distances and Definition 1's margin."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner import Workspace
from sim.model.kinematics import FloatArray

__all__ = ["Geometry"]


@dataclass(frozen=True)
class Geometry:
    """The workspace as float arrays: ``dim`` partitioned axes, region boxes by id."""

    dim: int
    l_hat: float
    l0: float
    lower: FloatArray  # (R, dim)
    upper: FloatArray  # (R, dim)
    centre: FloatArray  # (R, 3)
    origin: FloatArray  # (dim,)
    side: float
    ids: dict[tuple[int, ...], int]
    lookup: np.ndarray  # ids by cell index, shape = the grid's cell counts (0: no region)

    @staticmethod
    def of(ws: Workspace) -> Geometry:
        """Floats of ``ws``."""
        regs = ws.regions
        lookup = np.zeros(tuple(int(c) for c in ws.cells[: ws.dim]), dtype=int)
        for r in regs:
            lookup[tuple(r.index)] = r.id
        return Geometry(
            dim=ws.dim, l_hat=float(ws.l_hat), l0=float(ws.l0),
            lower=np.array([[float(v) for v in r.lower] for r in regs]),
            upper=np.array([[float(v) for v in r.upper] for r in regs]),
            centre=np.array([[float(v) for v in r.center] for r in regs]),
            origin=np.array([float(v) for v in ws.origin[: ws.dim]]),
            side=float(ws.side), ids={r.index: r.id for r in regs}, lookup=lookup,
        )

    def region_ids(self, p: FloatArray) -> np.ndarray:
        """Id of the cell holding each row of ``p`` (n, 3); 0 outside the grid."""
        idx = np.floor((p[:, : self.dim] - self.origin) / self.side)
        shape = np.array(self.lookup.shape)
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        out = np.zeros(p.shape[0], dtype=int)
        cells = idx[inside].astype(int)
        out[inside] = self.lookup[tuple(cells.T)]
        return out

    def box_margin(self, p: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
        """Distance from each row of ``p`` to the boundary of the box, minus ``L_hat`` (m)."""
        q = p[:, : self.dim]
        return np.asarray(np.minimum(q - lower, upper - q).min(axis=1) - self.l_hat)

    def union(self, a: int, b: int) -> tuple[FloatArray, FloatArray]:
        """Bounding box of two regions (their union when they are adjacent or equal)."""
        return (np.minimum(self.lower[a - 1], self.lower[b - 1]),
                np.maximum(self.upper[a - 1], self.upper[b - 1]))

    def distance(self, p: FloatArray, rid: int) -> FloatArray:
        """Distance from each row of ``p`` to region ``rid``'s cell (0 inside), m."""
        q = p[:, : self.dim]
        d = np.maximum(np.maximum(self.lower[rid - 1] - q, q - self.upper[rid - 1]), 0.0)
        return np.asarray(np.sqrt((d * d).sum(axis=1)))

    def definition1(self, p: FloatArray, rid: int) -> float:
        """Margin (m) of Definition 1 for region ``rid`` at the point ``p`` (3)."""
        q = p[None, :]
        dist = float(np.linalg.norm(p[: self.dim] - self.centre[rid - 1, : self.dim]))
        ball = float(self.box_margin(q, self.lower[rid - 1], self.upper[rid - 1])[0])
        return min(self.l0 - dist, ball)
