"""Shortest WTS times, exactly, by the C Dijkstra of :mod:`scipy.sparse.csgraph`.

The planner's times are exact; csgraph works in float64. Here every weight is a whole
number of *ticks* (:attr:`~planner.search.wts.WTS.tick_scale`), and a float64 holds every
integer below ``2**53`` exactly, and adds two of them exactly while the sum stays below it.
Dijkstra only ever adds an edge weight to a settled distance (a simple path's length), so
when ``largest seed + (regions + 1) x longest edge < 2**53`` every value it computes is the
exact integer. :func:`seeded` checks that bound before each call and, when it fails, runs
the same Dijkstra in Python on exact ints instead. The results are exact either way.

Small graphs (under :data:`C_FROM` regions) take the Python Dijkstra too, unless SciPy is
already loaded: the answers are the same integers, and a command-line plan of a small
workspace does not pay SciPy's import (about as long as the whole plan).

>>> from planner.search.workspace import Workspace
>>> from planner.search.wts import build_wts
>>> wts = build_wts(Workspace(cells=(4, 1), l_hat=1, l0=1), 2)
>>> seeded(wts, [4], [0]).tolist()[1:]
[6.0, 4.0, 2.0, 0.0]
"""

from __future__ import annotations

import heapq
import math
import sys
from array import array
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from planner.search.wts import WTS

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = [
    "EXACT_LIMIT", "Distances", "after_move", "as_row", "keep_mask", "least_cycle", "pairwise",
    "seeded",
]

EXACT_LIMIT = 2**53
"""Every integer below it is a float64, and sums below it are exact."""

C_FROM = 2_000
"""From this many regions on, the distances use SciPy's C Dijkstra (below it too once SciPy
is imported)."""


def _use_c(wts: WTS) -> bool:
    return wts.num_regions >= C_FROM or "scipy.sparse.csgraph" in sys.modules

Array = npt.NDArray[np.float64]


def keep_mask(wts: WTS, keep: Iterable[int] | None) -> npt.NDArray[np.bool_] | None:
    """``keep`` (region ids) as a mask over ids (index 0 unused), ``None`` for all."""
    if keep is None:
        return None
    mask = np.zeros(wts.num_regions + 1, dtype=bool)
    ids = np.fromiter(keep, dtype=np.int64)
    mask[ids] = True
    if mask[1:].all():
        return None
    return mask


def _python(wts: WTS, ids: Sequence[int], costs: Sequence[int],
            keep: npt.NDArray[np.bool_] | None, reverse: bool) -> npt.NDArray[np.object_]:
    """The same multi-source Dijkstra on exact Python ints (the fallback)."""
    n = wts.num_regions
    adj: list[list[tuple[int, int]]] = [[] for _ in range(n + 1)]
    for r in wts.regions:
        if keep is not None and not keep[r]:
            continue
        for t, _d, c in wts.moves(r):
            if keep is None or keep[t]:
                if reverse:
                    adj[t].append((r, c))
                else:
                    adj[r].append((t, c))
    dist: dict[int, int] = {}
    heap = [(c, r) for r, c in zip(ids, costs, strict=True)]
    heapq.heapify(heap)
    while heap:
        d, r = heapq.heappop(heap)
        if r in dist:
            continue
        dist[r] = d
        for p, c in adj[r]:
            if p not in dist:
                heapq.heappush(heap, (d + c, p))
    out = np.full(n + 1, math.inf, dtype=object)  # exact Python ints, whatever their size
    for r, d in dist.items():
        out[r] = d
    return out


def _augmented(wts: WTS, m: sp.csr_matrix, keep: npt.NDArray[np.bool_] | None,
               reverse: bool) -> sp.csr_matrix:
    """``m`` with one more row, ``n``, holding an edge to every region (their weights are
    set per call); cached beside the WTS's matrices."""
    key = ("augmented", None if keep is None else keep.tobytes(), reverse)
    cache = wts._matrices
    out = cache.get(key)
    if out is None:
        n = wts.num_regions
        indptr = np.concatenate([m.indptr, [m.indptr[-1] + n]])
        indices = np.concatenate([m.indices, np.arange(n, dtype=m.indices.dtype)])
        data = np.concatenate([m.data, np.full(n, np.inf)])
        import scipy.sparse as sp

        out = sp.csr_matrix((data, indices, indptr), shape=(n + 1, n + 1))
        cache[key] = out
    return out


def seeded(wts: WTS, ids: Sequence[int], costs: Sequence[int],
           keep: npt.NDArray[np.bool_] | None = None, from_seeds: bool = False) -> Array:
    """``min over seeds s of cost(s) + time(x -> s)`` for every region ``x`` (the time *to* a
    seed), or ``cost(s) + time(s -> x)`` with ``from_seeds``; over the regions of ``keep``
    only (the seeds among them). Indexed by id (index 0 unused), ``inf`` where no seed is
    reachable. Exact (see the module doc): float64 integers, or, past the bound, an
    object array of Python ints."""
    n = wts.num_regions
    out = np.full(n + 1, np.inf)
    if keep is not None:
        pairs = [(r, c) for r, c in zip(ids, costs, strict=True) if keep[r]]
        ids, costs = [r for r, _ in pairs], [c for _, c in pairs]
    if not len(ids):
        return out
    top = max(costs) + (n + 1) * max(wts.tick_table)
    if top >= EXACT_LIMIT:
        return _python(wts, ids, costs, keep, not from_seeds)  # type: ignore[return-value]
    if not _use_c(wts):  # the same integers, below 2**53: exact as float64
        return _python(wts, ids, costs, keep, not from_seeds).astype(np.float64)
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    m = wts.tick_matrix(keep, reverse=not from_seeds)  # backwards: the time to the seeds
    src = np.asarray(ids, dtype=np.int64) - 1
    if not any(costs):
        d = dijkstra(m, directed=True, indices=src, min_only=True)
    else:
        # A super source n with an edge of cost + 1 to each seed (>= 1: no explicit zeros).
        # A super source n with an edge of cost + 1 to each seed (>= 1: no explicit zeros);
        # its row holds an edge to every region, of infinite weight but at the seeds.
        base = _augmented(wts, m, keep, not from_seeds)
        data = base.data.copy()
        start = int(base.indptr[n])
        data[start:] = np.inf
        data[start + src] = np.asarray(costs, dtype=np.float64) + 1
        big = sp.csr_matrix((data, base.indices, base.indptr), shape=(n + 1, n + 1))
        d = dijkstra(big, directed=True, indices=n)[:n] - 1  # type: ignore[call-overload]
    out[1:] = d
    return out


def after_move(wts: WTS, at: Array, keep: npt.NDArray[np.bool_] | None) -> Array:
    """``min over moves r -> s of ticks + at[s]`` for every region ``r`` (a value from the
    next event on); moves leaving ``keep`` do not count. Exact: integer floats, sums of
    two below :data:`EXACT_LIMIT` (``at``'s finite values are below it too, by
    :func:`seeded`'s bound)."""
    n = wts.num_regions
    kind = object if at.dtype == object else np.float64
    w = wts.edge_ticks if kind is np.float64 else np.asarray(
        wts.tick_table, dtype=object)[wts.duration_index]
    vals = w + at[wts.targets]
    if keep is not None:
        vals[~keep[wts.targets]] = np.inf
    out = np.full(n + 1, np.inf, dtype=kind)
    counts = np.diff(wts.indptr)
    rows = np.flatnonzero(counts)
    if len(rows):
        out[rows + 1] = np.minimum.reduceat(vals, wts.indptr[rows])
    if keep is not None:
        out[~keep] = np.inf
    return out


def pairwise(wts: WTS, ids: Sequence[int],
             keep: npt.NDArray[np.bool_] | None) -> dict[int, dict[int, int]]:
    """``out[a][b]``: the least time from ``a`` to ``b`` (ticks) for ``a, b`` in ``ids``, over
    the regions of ``keep``; pairs with no path are left out. Runs the C Dijkstra from 32
    sources at a time and keeps only the columns of ``ids``."""
    ids = [r for r in ids if keep is None or keep[r]]
    out: dict[int, dict[int, int]] = {}
    cols = np.asarray(ids, dtype=np.int64)
    if ((len(ids) + 1) * max(wts.tick_table) * (wts.num_regions + 1) >= EXACT_LIMIT
            or not _use_c(wts)):
        for a in ids:
            row = seeded(wts, [a], [0], keep, from_seeds=True)
            out[a] = {b: int(row[b]) for b in ids if row[b] != math.inf}
        return out
    from scipy.sparse.csgraph import dijkstra

    m = wts.tick_matrix(keep)
    for k in range(0, len(ids), 32):
        chunk = ids[k:k + 32]
        d = dijkstra(m, directed=True, indices=np.asarray(chunk, dtype=np.int64) - 1)
        sub = d[:, cols - 1].tolist()
        for a, row in zip(chunk, sub, strict=True):
            out[a] = {b: int(v) for b, v in zip(ids, row, strict=True) if v != math.inf}
    return out


def least_cycle(wts: WTS, keep: npt.NDArray[np.bool_] | None) -> int:
    """A lower bound (ticks) on every cycle through the regions of ``keep``: a cycle has a
    stay (self-loop) or at least two moves (as :func:`planner.search.lasso.cycle_lower_bound`,
    over the arrays). 0 when there is no move.

    >>> from planner.search.workspace import Workspace
    >>> from planner.search.wts import build_wts
    >>> least_cycle(build_wts(Workspace(cells=(2, 1), l_hat=1, l0=1), 5, stay=3), None)
    3
    """
    src = np.repeat(np.arange(1, wts.num_regions + 1), np.diff(wts.indptr))
    ticks = np.asarray(wts.tick_table, dtype=object)[wts.duration_index]
    on = np.ones(len(src), dtype=bool) if keep is None else keep[src] & keep[wts.targets]
    stay = on & (src == wts.targets)
    move = on & (src != wts.targets)
    options = [min(ticks[stay].tolist())] if stay.any() else []
    if move.any():
        options.append(2 * min(ticks[move].tolist()))
    return int(min(options, default=0))


def as_row(values: Array) -> Sequence[float]:
    """An array of ticks as a sequence that is fast to index from Python: ``array('d')``
    (8 bytes a value) for float64, a list of exact ints for the object arrays past
    :data:`EXACT_LIMIT`."""
    if values.dtype == object:
        return list(values.tolist())
    return array("d", values.astype(np.float64).tobytes())


class Distances(Mapping[int, int]):
    """A row of exact distances (ticks) by region id, read as a mapping: the regions
    reached are the keys. Holds the floats as a Python list (fast to index)."""

    __slots__ = ("_row",)

    def __init__(self, row: Array) -> None:
        self._row = as_row(row)

    def get(self, region: int, default: int | None = None) -> int | None:  # type: ignore[override]
        row = self._row
        if 0 < region < len(row):
            v = row[region]
            if v != math.inf:
                return int(v)
        return default

    def __getitem__(self, region: int) -> int:
        v = self.get(region)
        if v is None:
            raise KeyError(region)
        return v

    def __contains__(self, region: object) -> bool:
        return isinstance(region, int) and self.get(region) is not None

    def __iter__(self) -> Iterator[int]:
        return (r for r, v in enumerate(self._row) if r and v != math.inf)

    def __len__(self) -> int:
        return sum(1 for _ in self)
