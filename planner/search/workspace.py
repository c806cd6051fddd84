"""The workspace partition of the paper: a grid of equal cells of side ``D = 2 L̂ + 2 l0``.

``L̂`` bounds the distance from the object's centre to any point of the coupled
object-agents system and ``l0 > 0`` is a margin. A cell is the half-open box
``[c - D/2, c + D/2)`` around its centre ``c``. Neighbours are the face-adjacent
cells (centres at distance ``D``). Two readings of the grid:

* **3-D** (``cells = (nx, ny, nz)``): cubes, as in the paper's definition;
* **planar** (``cells = (nx, ny)``): x-y squares, the object's height held at
  ``height``; Definition 1 and every containment check are done in x-y.

Regions are numbered from 1 in the paper's *boustrophedon* order (consecutive
ids are adjacent: row 1 left to right, row 2 right to left, ...) or in plain
*row-major* order; the id is stable and appears in every answer.

>>> ws = Workspace(cells=(4, 4), l_hat=Fraction(3, 2), l0=Fraction(1, 2))
>>> ws.side, [ws.region(i).center[:2] for i in (1, 4, 5, 8)]
(Fraction(4, 1), [(Fraction(2, 1), Fraction(2, 1)), (Fraction(14, 1), Fraction(2, 1)), \
(Fraction(14, 1), Fraction(6, 1)), (Fraction(2, 1), Fraction(6, 1))])
>>> ws.neighbours(1)
(2, 8)
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from grammar.ast import format_number
from planner.errors import InitialPoseError, WorkspaceError
from planner.search.regions import Box, Numbering, Region, RegionSeq, fmt, num, order_array

__all__ = [
    "DEFAULT_MAX_REGIONS",
    "Box",
    "Numbering",
    "Region",
    "Workspace",
]

DEFAULT_MAX_REGIONS = 100_000
"""Default limit on the number of cells of a grid."""


@dataclass(frozen=True)
class Workspace:
    """A partitioned workspace: the grid, its numbering and the labels of its regions.

    ``origin`` is the lower corner of the grid (3 coordinates; default 0);
    ``labels`` maps region ids to their atomic propositions (see
    :meth:`labelled` for labels by box or point). ``height`` is the object's
    height for a planar grid (default ``origin_z + L̂ + l0``, the paper's centre
    height); it is ignored in 3-D.
    """

    cells: tuple[int, ...]
    l_hat: Fraction
    l0: Fraction
    origin: tuple[Fraction, Fraction, Fraction] = (Fraction(0), Fraction(0), Fraction(0))
    numbering: Numbering = "boustrophedon"
    labels: Mapping[int, frozenset[str]] = field(default_factory=dict)
    height: Fraction | None = None
    max_regions: int = DEFAULT_MAX_REGIONS
    _index: npt.NDArray[np.int32] = field(init=False, repr=False, compare=False)
    _grid: npt.NDArray[np.int32] = field(init=False, repr=False, compare=False)
    _letters: tuple[frozenset[str], ...] = field(init=False, repr=False, compare=False)
    _letter_of: npt.NDArray[np.int32] = field(init=False, repr=False, compare=False)
    _letter_row: array[int] = field(init=False, repr=False, compare=False)
    _cache: dict[int, Region] = field(init=False, repr=False, compare=False)
    _mids: dict[tuple[int, int], Fraction] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cells = tuple(self.cells)
        if len(cells) not in (2, 3):
            raise WorkspaceError(f"cells: give 2 (planar) or 3 (3-D) counts, not {len(cells)}")
        for k, n in enumerate(cells):
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise WorkspaceError(f"cells[{k}]: a positive whole number of cells, not {n!r}")
        total = math.prod(cells)
        if total > self.max_regions:
            raise WorkspaceError(
                f"cells: the grid has {total} cells, over the limit of {self.max_regions}"
            )
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "l_hat", num(self.l_hat, "l_hat"))
        object.__setattr__(self, "l0", num(self.l0, "l0"))
        if self.l_hat < 0:
            raise WorkspaceError(f"l_hat: must be >= 0, not {format_number(self.l_hat)}")
        if self.l0 <= 0:
            raise WorkspaceError(f"l0: must be > 0, not {format_number(self.l0)}")
        if len(self.origin) != 3:
            raise WorkspaceError("origin: give 3 coordinates (x, y, z)")
        origin = tuple(num(v, f"origin[{k}]") for k, v in enumerate(self.origin))
        object.__setattr__(self, "origin", origin)
        if self.numbering not in ("boustrophedon", "row-major"):
            raise WorkspaceError(
                f"numbering: 'boustrophedon' or 'row-major', not {self.numbering!r}"
            )
        height = (
            origin[2] + self.l_hat + self.l0 if self.height is None
            else num(self.height, "height")
        )
        object.__setattr__(self, "height", height)
        labels: dict[int, frozenset[str]] = {}
        for rid, names in dict(self.labels).items():
            if not isinstance(rid, int) or not 1 <= rid <= total:
                raise WorkspaceError(f"labels: region {rid!r} is not a region id 1..{total}")
            labels[rid] = _names(names, f"labels[{rid}]")
        object.__setattr__(self, "labels", labels)
        self._build()

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_bounds(
        cls,
        bounds: Sequence[tuple[object, object]],
        l_hat: object,
        l0: object,
        **kwargs: object,
    ) -> Workspace:
        """The grid filling ``bounds`` (2 or 3 ``(min, max)`` pairs) with whole cells of side D."""
        lh, l0_ = num(l_hat, "l_hat"), num(l0, "l0")
        side = 2 * lh + 2 * l0_
        if side <= 0:
            raise WorkspaceError("l0: must be > 0")
        cells: list[int] = []
        origin = [Fraction(0), Fraction(0), Fraction(0)]
        if len(bounds) not in (2, 3):
            raise WorkspaceError(f"bounds: give 2 or 3 (min, max) pairs, not {len(bounds)}")
        for k, (lo_raw, hi_raw) in enumerate(bounds):
            lo, hi = num(lo_raw, f"bounds[{k}][0]"), num(hi_raw, f"bounds[{k}][1]")
            n = (hi - lo) / side
            if n <= 0 or n.denominator != 1:
                raise WorkspaceError(
                    f"bounds[{k}]: the extent {format_number(hi - lo)} m is not a positive "
                    f"whole number of cells of side D = 2 l_hat + 2 l0 = {format_number(side)} m"
                )
            cells.append(int(n))
            origin[k] = lo
        return cls(cells=tuple(cells), l_hat=lh, l0=l0_,
                   origin=(origin[0], origin[1], origin[2]), **kwargs)  # type: ignore[arg-type]

    def _build(self) -> None:
        """The grid as arrays, in O(cells) vectorised work: ``_index[id - 1]`` is a region's
        grid index, ``_grid[index]`` its id; labels become a small table of distinct letters
        (``_letters``) and one int per region (``_letter_of[id]``, 0: no label)."""
        order = order_array(self.cells, self.numbering)  # (n, dim), id order
        grid = np.zeros(self.cells, dtype=np.int32)
        grid[tuple(order.T)] = np.arange(1, len(order) + 1, dtype=np.int32)
        letters: dict[frozenset[str], int] = {frozenset(): 0}
        letter_of = np.zeros(len(order) + 1, dtype=np.int32)
        for rid, names in self.labels.items():
            letter_of[rid] = letters.setdefault(names, len(letters))
        object.__setattr__(self, "_index", order)
        object.__setattr__(self, "_grid", grid)
        object.__setattr__(self, "_letters", tuple(letters))
        object.__setattr__(self, "_letter_of", letter_of)
        object.__setattr__(self, "_letter_row", array("i", letter_of.tobytes()))
        object.__setattr__(self, "_cache", {})
        object.__setattr__(self, "_mids", {})

    def labelled(
        self,
        by_region: Mapping[int, Iterable[str]] | None = None,
        boxes: Iterable[tuple[str, Box]] = (),
        points: Iterable[tuple[str, Sequence[object]]] = (),
    ) -> Workspace:
        """A copy with more labels: by region id, by box, or by point.

        A box labels every region whose cell it overlaps with positive area
        (volume in 3-D); a point labels the region whose cell contains it.
        """
        labels: dict[int, set[str]] = {rid: set(v) for rid, v in self.labels.items()}
        for rid, names in (by_region or {}).items():
            if not isinstance(rid, int) or not 1 <= rid <= self.num_regions:
                raise WorkspaceError(
                    f"labels: region {rid!r} is not a region id 1..{self.num_regions}"
                )
            labels.setdefault(rid, set()).update(_names(names, f"labels[{rid}]"))
        for name, box in boxes:
            hit = self._ids_overlapping(box)
            if not hit.size:
                raise WorkspaceError(
                    f"box for {name!r} from {fmt(box.lower)} to {fmt(box.upper)} "
                    "overlaps no region of the grid"
                )
            label = _name(name, "box label")
            for rid in hit.tolist():
                labels.setdefault(rid, set()).add(label)
        for name, raw in points:
            point = tuple(num(v, f"point for {name!r}") for v in raw)
            region = self.region_at(point)
            if region is None:
                raise WorkspaceError(f"point {fmt(point)} for {name!r} is outside the grid")
            labels.setdefault(region.id, set()).add(_name(name, "point label"))
        return Workspace(
            cells=self.cells, l_hat=self.l_hat, l0=self.l0, origin=self.origin,
            numbering=self.numbering, height=self.height, max_regions=self.max_regions,
            labels={rid: frozenset(v) for rid, v in labels.items() if v},
        )

    # ------------------------------------------------------------------ queries

    @property
    def dim(self) -> int:
        """2 for a planar grid, 3 for a 3-D grid."""
        return len(self.cells)

    @property
    def planar(self) -> bool:
        """True for a planar grid (x-y squares, height held)."""
        return self.dim == 2

    @property
    def side(self) -> Fraction:
        """The cell side ``D = 2 L̂ + 2 l0``."""
        return 2 * self.l_hat + 2 * self.l0

    @property
    def num_regions(self) -> int:
        """How many regions (cells) the grid has."""
        return len(self._index)

    @property
    def regions(self) -> Sequence[Region]:
        """Every region, in id order (``regions[i].id == i + 1``); built on demand."""
        return RegionSeq(self.num_regions, self.region)

    def region(self, rid: int) -> Region:
        """The region with id ``rid``."""
        if not isinstance(rid, int) or not 1 <= rid <= len(self._index):
            raise WorkspaceError(f"region {rid!r} is not a region id 1..{len(self._index)}")
        out = self._cache.get(rid)
        if out is None:
            side = self.side
            index = tuple(int(i) for i in self._index[rid - 1])
            lower = tuple(self.origin[k] + index[k] * side for k in range(self.dim))
            upper = tuple(v + side for v in lower)
            out = Region(rid, index, self.center(rid), lower, upper, self.label_of(rid))
            if len(self._cache) < 4096:
                self._cache[rid] = out
        return out

    def center(self, rid: int) -> tuple[Fraction, Fraction, Fraction]:
        """The centre of region ``rid`` (no check of the id; the coordinates of each grid line
        are computed once)."""
        index = self._index[rid - 1].tolist()
        mids = self._mids
        out = []
        for k, i in enumerate(index):
            v = mids.get((k, i))
            if v is None:
                side = self.side
                v = mids[(k, i)] = self.origin[k] + i * side + side / 2
            out.append(v)
        if self.dim == 2:
            assert self.height is not None
            out.append(self.height)
        return (out[0], out[1], out[2])

    def label_of(self, rid: int) -> frozenset[str]:
        """The propositions of region ``rid`` (no check of the id: the planner's hot path)."""
        return self._letters[self._letter_row[rid]]

    @property
    def letters(self) -> tuple[frozenset[str], ...]:
        """The distinct labels, ``letters[0]`` the empty one (see :attr:`letter_of`)."""
        return self._letters

    @property
    def letter_of(self) -> npt.NDArray[np.int32]:
        """Per region id (index 0 unused), the index of its label in :attr:`letters`."""
        return self._letter_of

    @property
    def index_array(self) -> npt.NDArray[np.int32]:
        """The grid index of every region, ``(regions, dim)``, in id order."""
        return self._index

    @property
    def grid(self) -> npt.NDArray[np.int32]:
        """The id of every cell, an array of shape :attr:`cells`."""
        return self._grid

    def id_at(self, index: Sequence[int]) -> int | None:
        """The id of the region at grid index ``index``, or ``None`` outside the grid."""
        if len(index) != self.dim or not all(0 <= i < n for i, n in zip(index, self.cells,
                                                                         strict=True)):
            return None
        return int(self._grid[tuple(index)])

    def propositions(self) -> frozenset[str]:
        """Every proposition that labels some region."""
        out: frozenset[str] = frozenset()
        for names in self._letters:
            out |= names
        return out

    def neighbours(self, rid: int) -> tuple[int, ...]:
        """The ids of the face-adjacent regions, sorted."""
        index = self.region(rid).index
        out = []
        for k in range(self.dim):
            for step in (-1, 1):
                j = list(index)
                j[k] += step
                other = self.id_at(j)
                if other is not None:
                    out.append(other)
        return tuple(sorted(out))

    def adjacency(self) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.int32]]:
        """Every ordered pair of face-adjacent regions as two id arrays ``(source, target)``,
        sorted by source then target (vectorised: O(cells))."""
        src: list[npt.NDArray[np.int32]] = []
        dst: list[npt.NDArray[np.int32]] = []
        g = self._grid
        for k in range(self.dim):
            lo = g[tuple(slice(0, -1) if j == k else slice(None) for j in range(self.dim))]
            hi = g[tuple(slice(1, None) if j == k else slice(None) for j in range(self.dim))]
            a, b = lo.ravel(), hi.ravel()
            src += [a, b]
            dst += [b, a]
        s = np.concatenate(src) if src else np.zeros(0, np.int32)
        t = np.concatenate(dst) if dst else np.zeros(0, np.int32)
        order = np.lexsort((t, s))
        return s[order], t[order]

    def region_at(self, point: Sequence[object]) -> Region | None:
        """The region whose half-open cell contains ``point`` (x-y only when planar)."""
        p = [num(v, "point") for v in point]
        if len(p) < self.dim:
            raise WorkspaceError(f"point: give at least {self.dim} coordinates")
        index = []
        for k in range(self.dim):
            i = math.floor((p[k] - self.origin[k]) / self.side)
            if not 0 <= i < self.cells[k]:
                return None
            index.append(i)
        return self.region(int(self._grid[tuple(index)]))

    def _box_ranges(self, box: Box) -> list[range]:
        """Per axis, the grid indices of the cells that overlap ``box`` with positive length."""
        if len(box.lower) < self.dim:
            raise WorkspaceError(f"box: give {self.dim} coordinates for this grid")
        out = []
        for k in range(self.dim):
            # Cell i spans [i, i + 1) in cell units: it overlaps (lo, hi) iff lo - 1 < i < hi.
            lo = (box.lower[k] - self.origin[k]) / self.side
            hi = (box.upper[k] - self.origin[k]) / self.side
            out.append(range(max(0, math.floor(lo)), min(self.cells[k], math.ceil(hi))))
        return out

    def box_cells(self, box: Box) -> int:
        """How many cells ``box`` overlaps (without listing them: constant time)."""
        return math.prod(len(r) for r in self._box_ranges(box))

    def regions_overlapping(self, box: Box) -> tuple[int, ...]:
        """Ids of the regions whose cell overlaps ``box`` with positive measure, sorted.

        Found from the box's index ranges: the cost is the number of cells it overlaps.
        """
        return tuple(self._ids_overlapping(box).tolist())

    def _ids_overlapping(self, box: Box) -> npt.NDArray[np.int32]:
        ranges = self._box_ranges(box)
        if any(not len(r) for r in ranges):
            return np.zeros(0, np.int32)
        ids = self._grid[tuple(slice(r.start, r.stop) for r in ranges)].ravel()
        return np.sort(ids)

    def check_initial(self, position: Sequence[object], region: int | None = None) -> Region:
        """The region the object starts in, checked against Definition 1.

        The object is in region ``π`` when its distance to the centre of ``π``
        is below ``l0`` (then the ball of radius L̂ around it, holding the whole
        coupled system, is inside ``π``). Planar grids measure in x-y. Raises
        :class:`InitialPoseError` naming the failed condition and by how much.
        """
        p = tuple(num(v, f"initial position[{k}]") for k, v in enumerate(position))
        if len(p) != 3:
            raise InitialPoseError("initial position: give 3 coordinates (x, y, z) in m")
        target = self.region(region) if region is not None else self.region_at(p)
        if target is None:
            raise InitialPoseError(f"initial position {fmt(p)} m is outside the grid")
        c = target.center
        diff = [p[k] - c[k] for k in range(self.dim)]
        dist2 = sum((d * d for d in diff), Fraction(0))
        if dist2 >= self.l0 * self.l0:
            dist = math.sqrt(dist2)
            where = "in x-y (planar grid)" if self.planar else "in 3-D"
            per_axis = ", ".join(f"{'xyz'[k]}: {float(d):+.4g}" for k, d in enumerate(diff))
            hint = ""
            if not self.planar and abs(diff[2]) >= self.l0:
                hint = (
                    f"; the height differs by {float(diff[2]):+.4g} m: use a planar grid "
                    "(x-y cells, height held) or start at the centre's height"
                )
            raise InitialPoseError(
                f"initial position {fmt(p)} m is not in region {target.id} (Definition 1): "
                f"its distance {dist:.4g} m {where} to the centre {fmt(c)} must be below "
                f"l0 = {format_number(self.l0)} m, exceeded by {dist - float(self.l0):.4g} m "
                f"(offset {per_axis}){hint}"
            )
        return target


def _name(name: object, what: str) -> str:
    if not isinstance(name, str) or not name.strip():
        raise WorkspaceError(f"{what}: {name!r} is not a proposition name")
    return name


def _names(names: Iterable[str] | str, what: str) -> frozenset[str]:
    if isinstance(names, str):
        raise WorkspaceError(f"{what}: give a list of names, not the string {names!r}")
    return frozenset(_name(n, what) for n in names)
