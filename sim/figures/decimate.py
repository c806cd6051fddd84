"""Peak-preserving decimation of a curve for drawing: per pixel column, the first, last,
lowest and highest rows (the "M4" reduction).

A curve of ``n`` rows drawn into an axes ``w`` pixels wide is covered, column by column, by
the vertical span from its lowest to its highest value there, joined to its neighbours by its
first and last rows. Keeping exactly these four rows of each column draws the same picture
with at most ``4 w`` points, and every extreme (the marked peak of the plots among them) is a
data row, drawn exactly, never an average.

>>> t = np.linspace(0.0, 1.0, 10_001)
>>> y = np.sin(40 * t); y[7_777] = 5.0
>>> rows = extremes(t, y, 100)
>>> len(rows) <= 400, float(y[rows].max()), float(y[rows].min()) == float(y.min())
(True, 5.0, True)
"""

from __future__ import annotations

import numpy as np

__all__ = ["extremes"]


def extremes(t: np.ndarray, y: np.ndarray, columns: int) -> np.ndarray:
    """The rows (ascending indices) of the curve ``(t, y)`` to draw in ``columns`` columns.

    ``t`` is non-decreasing. Per column of equal width over ``[t[0], t[-1]]``: the first and
    last rows, the lowest and highest finite values, and the first ``NaN`` (so a gap stays a
    gap). At most ``5 * columns`` rows; all rows when there are no more than ``4 * columns``.
    """
    n = int(t.shape[0])
    if y.shape[0] != n:
        raise ValueError(f"t has {n} rows but y has {y.shape[0]}")
    if columns < 1:
        raise ValueError(f"columns must be at least 1, got {columns}")
    if n <= 4 * columns:
        return np.arange(n)
    if np.any(np.diff(t) < 0):
        raise ValueError("t must be non-decreasing")
    span = float(t[-1] - t[0])
    if span > 0.0:
        col = np.minimum(((t - t[0]) * (columns / span)).astype(np.int64), columns - 1)
    else:
        col = np.zeros(n, dtype=np.int64)
    starts = np.flatnonzero(np.concatenate([[True], col[1:] != col[:-1]]))
    ends = np.concatenate([starts[1:], [n]]) - 1
    bad = np.isnan(y)
    # stable sorts by (column, value): a column's first entry is its lowest (highest) value
    lowest = np.lexsort((np.where(bad, np.inf, y), col))[starts]
    highest = np.lexsort((-np.where(bad, -np.inf, y), col))[starts]
    gaps = np.flatnonzero(bad)
    first_gap = gaps[np.unique(col[gaps], return_index=True)[1]] if len(gaps) else gaps
    return np.unique(np.concatenate([starts, ends, lowest, highest, first_gap]))
