"""The weighted transition system (WTS) of a partitioned workspace, as arrays.

States are the regions, transitions the face adjacencies, and each transition
carries the duration ``δt`` the controller is given to move the object between
the two regions (uniform, or per edge). Optional "stay" self-loops let the
object wait in a region; they are off by default, as in the paper.

The graph is kept in compressed sparse rows (CSR), built in O(regions) by vectorised
code: the transitions out of region ``r`` are ``targets[indptr[r - 1]:indptr[r]]``
(region ids, sorted), and beside them ``duration_index``, an index into
``duration_table``, the distinct durations as exact :class:`~fractions.Fraction`\\ s
(a grid has one, or a few). The search reads the transitions of the regions it
meets, one region at a time (:meth:`WTS.moves`); the bounds run C Dijkstras over
:meth:`WTS.tick_matrix` (integer ticks, see :mod:`planner.search.distances`).

>>> from planner.search.workspace import Workspace
>>> ws = Workspace(cells=(2, 2), l_hat=Fraction(3, 2), l0=Fraction(1, 2), labels={3: {"goal"}})
>>> t = build_wts(ws, duration="5", initial=[1])
>>> [r for r, _ in t.successors(1)], t.duration(1, 2), t.time_step()
([2, 4], Fraction(5, 1), Fraction(5, 1))
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from grammar.ast import format_number
from planner.errors import WorkspaceError
from planner.logic.numbers import exact
from planner.search.workspace import Workspace

if TYPE_CHECKING:
    import scipy.sparse as sp  # imported by tick_matrix: small plans never load SciPy

__all__ = ["WTS", "Move", "build_wts", "fraction_gcd"]

Move = tuple[int, Fraction | int, int]
"""``(target region, duration, duration in ticks)``; a whole duration is an ``int`` (the same
number, and cheaper to hash in the search's memos)."""


def _duration(x: object, what: str) -> Fraction:
    d = exact(x, what, error=WorkspaceError, allow_float=True)
    if d <= 0:
        raise WorkspaceError(f"{what}: a duration must be > 0 s, not {format_number(d)}")
    return d


def fraction_gcd(values: Iterable[Fraction]) -> Fraction:
    """The largest rational ``g`` of which every value is a whole multiple.

    >>> fraction_gcd([Fraction(3, 2), Fraction(5, 2), Fraction(1)])
    Fraction(1, 2)
    """
    vals = list(values)
    if not vals:
        raise ValueError("no values")
    den = math.lcm(*(v.denominator for v in vals))
    return Fraction(math.gcd(*(int(v * den) for v in vals)), den)


@dataclass(frozen=True, eq=False)
class WTS:
    """A weighted transition system over the regions of a workspace (CSR arrays, exact
    durations beside them; see the module doc)."""

    workspace: Workspace
    indptr: npt.NDArray[np.int64]
    targets: npt.NDArray[np.int32]
    duration_index: npt.NDArray[np.int32]
    duration_table: tuple[Fraction, ...]
    initial: tuple[int, ...]
    _moves: dict[int, tuple[Move, ...]] = field(default_factory=dict, init=False, repr=False)
    _matrices: dict[tuple[object, ...], sp.csr_matrix] = field(
        default_factory=dict, init=False, repr=False)

    # ------------------------------------------------------------ regions
    @property
    def num_regions(self) -> int:
        """How many regions (states)."""
        return len(self.indptr) - 1

    @property
    def regions(self) -> range:
        """The region ids, ``1..num_regions``."""
        return range(1, self.num_regions + 1)

    @property
    def num_edges(self) -> int:
        """How many transitions (stay loops included)."""
        return len(self.targets)

    def labels(self, region: int) -> frozenset[str]:
        """The propositions true in ``region``."""
        return self.workspace.label_of(region)

    def center(self, region: int) -> tuple[Fraction, Fraction, Fraction]:
        """The centre of ``region`` (3 exact coordinates)."""
        return self.workspace.center(region)

    # ------------------------------------------------------------ transitions
    def _row(self, region: int) -> slice:
        return slice(int(self.indptr[region - 1]), int(self.indptr[region]))

    def _edge(self, source: int, target: int) -> int | None:
        row = self._row(source)
        ts = self.targets[row]
        k = int(np.searchsorted(ts, target))
        if k < len(ts) and ts[k] == target:
            return int(row.start + k)
        return None

    def has_edge(self, source: int, target: int) -> bool:
        """Whether there is a transition ``source -> target``."""
        return 1 <= source <= self.num_regions and self._edge(source, target) is not None

    def duration(self, source: int, target: int) -> Fraction:
        """The duration of the transition ``source -> target``."""
        e = self._edge(source, target) if 1 <= source <= self.num_regions else None
        if e is None:
            raise WorkspaceError(f"no transition {source} -> {target} in the WTS")
        return self.duration_table[int(self.duration_index[e])]

    def successors(self, region: int) -> list[tuple[int, Fraction]]:
        """``(target, duration)`` for every transition out of ``region``, sorted by target."""
        row = self._row(region)
        table = self.duration_table
        return [(t, table[i]) for t, i in zip(self.targets[row].tolist(),
                                              self.duration_index[row].tolist(), strict=True)]

    def edges(self) -> Iterator[tuple[int, int, Fraction]]:
        """Every transition ``(source, target, duration)``, sorted."""
        for r in self.regions:
            for t, d in self.successors(r):
                yield r, t, d

    def has_stay(self) -> bool:
        """Whether some region has a self-loop."""
        sources = np.repeat(np.arange(1, self.num_regions + 1), np.diff(self.indptr))
        return bool(np.any(sources == self.targets))

    def durations(self) -> frozenset[Fraction]:
        """Every distinct transition duration."""
        return frozenset(self.duration_table)

    def time_step(self) -> Fraction:
        """``g``, the gcd of the durations: every reachable time is a multiple of it."""
        return fraction_gcd(self.duration_table)

    @cached_property
    def tick_scale(self) -> int:
        """Ticks per second: the lcm of the durations' denominators, so that every
        duration is a whole number of ticks (the search's integer time)."""
        return math.lcm(*(d.denominator for d in self.duration_table))

    @cached_property
    def tick_table(self) -> tuple[int, ...]:
        """Each entry of :attr:`duration_table` in ticks (exact ints)."""
        scale = self.tick_scale
        return tuple(d.numerator * (scale // d.denominator) for d in self.duration_table)

    @cached_property
    def edge_ticks(self) -> npt.NDArray[np.float64]:
        """Each transition's ticks as a float64 (exact below 2**53, see
        :mod:`planner.search.distances`)."""
        return np.asarray(self.tick_table, dtype=np.float64)[self.duration_index]

    @property
    def min_ticks(self) -> int:
        """The shortest transition, in ticks."""
        return min(self.tick_table)

    def moves(self, region: int) -> tuple[Move, ...]:
        """``(target, duration, ticks)`` out of ``region``, sorted by target; built the first
        time a region is asked for, so a search pays only for the regions it meets."""
        out = self._moves.get(region)
        if out is None:
            row = self._row(region)
            table, ticks = self.duration_table, self.tick_table
            out = tuple(
                (t, (table[i].numerator if table[i].denominator == 1 else table[i]), ticks[i])
                for t, i in zip(self.targets[row].tolist(), self.duration_index[row].tolist(),
                                strict=True))
            self._moves[region] = out
        return out

    def tick_matrix(self, keep: npt.NDArray[np.bool_] | None = None,
                    reverse: bool = False) -> sp.csr_matrix:
        """The transitions as a sparse matrix of ticks (float64, every entry a whole number
        >= 1) over region indices ``id - 1``; with ``keep`` (a mask over ids, index 0
        unused) only transitions between kept regions; ``reverse`` transposes. Cached."""
        key = (None if keep is None else keep.tobytes(), reverse)
        out = self._matrices.get(key)
        if out is None:
            import scipy.sparse as sp

            n = self.num_regions
            src = np.repeat(np.arange(n, dtype=np.int32), np.diff(self.indptr))
            dst = self.targets - 1
            w = self.edge_ticks
            if keep is not None:
                on = keep[src + 1] & keep[dst + 1]
                src, dst, w = src[on], dst[on], w[on]
            if reverse:
                src, dst = dst, src
            out = sp.csr_matrix((w, (src, dst)), shape=(n, n))
            if len(self._matrices) >= 8:
                self._matrices.clear()
            self._matrices[key] = out
        return out

    def with_stay(self, stay: Fraction) -> WTS:
        """This WTS with a self-loop of duration ``stay`` on every region (replacing any)."""
        src = np.repeat(np.arange(1, self.num_regions + 1, dtype=np.int32),
                        np.diff(self.indptr))
        moving = src != self.targets
        table = list(self.duration_table)
        if stay not in table:
            table.append(stay)
        return _assemble(self.workspace, src[moving], self.targets[moving],
                         self.duration_index[moving], table, table.index(stay), self.initial)


def _assemble(ws: Workspace, src: npt.NDArray[np.int32], dst: npt.NDArray[np.int32],
              index: npt.NDArray[np.int32], table: list[Fraction], stay: int | None,
              initial: tuple[int, ...]) -> WTS:
    """The CSR arrays of transitions ``src -> dst`` (duration ``table[index]``), with a
    self-loop of duration ``table[stay]`` on every region when ``stay`` is given; unused
    durations leave the table."""
    n = ws.num_regions
    if stay is not None:
        ids = np.arange(1, n + 1, dtype=np.int32)
        src = np.concatenate([src, ids])
        dst = np.concatenate([dst, ids])
        index = np.concatenate([index, np.full(n, stay, dtype=np.int32)])
    order = np.lexsort((dst, src))
    src, dst, index = src[order], dst[order], index[order]
    used = np.unique(index)
    remap = np.zeros(len(table), dtype=np.int32)
    remap[used] = np.arange(len(used), dtype=np.int32)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=n + 1)[1:], out=indptr[1:])
    return WTS(ws, indptr, dst.astype(np.int32), remap[index].astype(np.int32),
               tuple(table[i] for i in used.tolist()), initial)


def build_wts(
    workspace: Workspace,
    duration: object | None = None,
    *,
    durations: Mapping[tuple[int, int], object] | None = None,
    stay: object | None = None,
    initial: Iterable[int] = (1,),
) -> WTS:
    """The WTS of ``workspace``: one transition per pair of face-adjacent regions.

    ``duration`` is the uniform ``δt``; ``durations`` gives it per edge (a value
    given for ``(a, b)`` also serves ``(b, a)`` unless that one is given too);
    every transition needs one or the other. ``stay`` adds a self-loop of that
    duration to every region. ``initial`` lists the initial regions.
    """
    default = None if duration is None else _duration(duration, "duration")
    n = workspace.num_regions
    src, dst = workspace.adjacency()
    table: list[Fraction] = [] if default is None else [default]
    slot: dict[Fraction, int] = {d: i for i, d in enumerate(table)}
    index = np.full(len(src), -1 if default is None else 0, dtype=np.int32)
    keys = src.astype(np.int64) * (n + 1) + dst
    given: dict[tuple[int, int], int] = {}
    for key, value in (durations or {}).items():
        if not (isinstance(key, tuple) and len(key) == 2):
            raise WorkspaceError(f"durations: key {key!r} is not a pair of region ids")
        a, b = key
        for rid in (a, b):
            workspace.region(rid)
        e = int(np.searchsorted(keys, a * (n + 1) + b))
        if e >= len(keys) or keys[e] != a * (n + 1) + b:
            raise WorkspaceError(
                f"durations[{a}, {b}]: regions {a} and {b} are not adjacent, so no transition"
            )
        d = _duration(value, f"durations[{a}, {b}]")
        given[(a, b)] = slot.setdefault(d, len(slot))
    table = list(slot)
    for (a, b), i in given.items():
        index[int(np.searchsorted(keys, a * (n + 1) + b))] = i
        if (b, a) not in given:
            index[int(np.searchsorted(keys, b * (n + 1) + a))] = i
    missing = np.flatnonzero(index < 0)
    if missing.size:
        e = int(missing[0])
        raise WorkspaceError(
            f"durations: no duration for the transition {src[e]} -> {dst[e]}; "
            "give one per edge or a uniform duration"
        )
    stay_slot: int | None = None
    if stay is not None:
        d_stay = _duration(stay, "stay")
        stay_slot = slot.setdefault(d_stay, len(slot))
        table = list(slot)
    init = tuple(dict.fromkeys(initial))
    if not init:
        raise WorkspaceError("initial: give at least one initial region")
    for rid in init:
        if not isinstance(rid, int) or not 1 <= rid <= n:
            raise WorkspaceError(f"initial: region {rid!r} is not a region id 1..{n}")
    if len(src) == 0 and stay_slot is None:
        raise WorkspaceError("the workspace has a single region and no stay loop: no transition")
    return _assemble(workspace, src, dst, index, table, stay_slot, init)
