"""The cells of a partition: the boxes that label them, one region, and their grid order.

:class:`Region` is one cell (built on demand from the workspace's arrays, see
:mod:`planner.search.workspace`); :func:`order_array` numbers the grid's cells in the
paper's boustrophedon order or in row-major order, vectorised.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal, overload

import numpy as np
import numpy.typing as npt

from grammar.ast import format_number
from planner.errors import WorkspaceError
from planner.logic.numbers import exact

__all__ = ["Box", "Numbering", "Point", "Region", "RegionSeq", "order_array"]

Numbering = Literal["boustrophedon", "row-major"]

Point = tuple[Fraction, ...]


def num(x: object, what: str) -> Fraction:
    return exact(x, what, error=WorkspaceError, allow_float=True)


def fmt(p: Sequence[Fraction]) -> str:
    return "(" + ", ".join(format_number(v) if "/" not in format_number(v) else f"{float(v):.6g}"
                           for v in p) + ")"


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box ``[lower, upper]`` used to label regions (2 or 3 coordinates)."""

    lower: Point
    upper: Point

    def __post_init__(self) -> None:
        if len(self.lower) != len(self.upper) or len(self.lower) not in (2, 3):
            raise WorkspaceError("a box has 2 or 3 coordinates in both corners")
        object.__setattr__(self, "lower", tuple(num(v, "box corner") for v in self.lower))
        object.__setattr__(self, "upper", tuple(num(v, "box corner") for v in self.upper))
        for k, (a, b) in enumerate(zip(self.lower, self.upper, strict=True)):
            if not a < b:
                raise WorkspaceError(
                    f"box corner {fmt(self.lower)} is not below {fmt(self.upper)} on axis {k}"
                )


@dataclass(frozen=True, slots=True)
class Region:
    """One cell of the partition.

    ``index`` is the 0-based grid index (x fastest); ``center`` is always 3-D
    (a planar region's z is the held height); ``lower``/``upper`` bound the
    half-open cell on the partitioned axes only.
    """

    id: int
    index: tuple[int, ...]
    center: tuple[Fraction, Fraction, Fraction]
    lower: Point
    upper: Point
    labels: frozenset[str]

    def contains(self, point: Sequence[Fraction]) -> bool:
        """Whether ``point`` lies in the half-open cell (only the partitioned axes count)."""
        return all(lo <= v < hi for lo, v, hi in zip(self.lower, point, self.upper, strict=False))


def order_array(cells: tuple[int, ...], numbering: Numbering) -> npt.NDArray[np.int32]:
    """Grid indices (x fastest) in id order, shape ``(cells, dim)``."""
    nx, ny = cells[0], cells[1]
    nz = cells[2] if len(cells) == 3 else 1
    t = np.arange(nx * ny * nz, dtype=np.int64)
    z, rem = np.divmod(t, nx * ny)
    row, col = np.divmod(rem, nx)
    if numbering == "row-major":
        x, y = col, row
    else:  # reflected (snake) order: every step moves to a face neighbour
        y = np.where(z % 2 == 0, row, ny - 1 - row)
        x = np.where((z * ny + row) % 2 == 0, col, nx - 1 - col)
    cols = [x, y, z] if len(cells) == 3 else [x, y]
    return np.stack(cols, axis=1).astype(np.int32)


class RegionSeq(Sequence[Region]):
    """``n`` regions as a sequence, each built by ``get(id)`` when it is read."""

    __slots__ = ("_get", "_n")

    def __init__(self, n: int, get: Callable[[int], Region]) -> None:
        self._n, self._get = n, get

    def __len__(self) -> int:
        return self._n

    @overload
    def __getitem__(self, i: int) -> Region: ...
    @overload
    def __getitem__(self, i: slice) -> Sequence[Region]: ...
    def __getitem__(self, i: int | slice) -> Region | Sequence[Region]:
        n = self._n
        if isinstance(i, slice):
            return [self._get(j + 1) for j in range(*i.indices(n))]
        j = i + n if i < 0 else i
        if not 0 <= j < n:
            raise IndexError(i)
        return self._get(j + 1)

    def __iter__(self) -> Iterator[Region]:
        return (self._get(j) for j in range(1, self._n + 1))
