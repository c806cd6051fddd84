"""Peak-preserving decimation (sim.figures.decimate.extremes): bounded points, exact extremes."""

from __future__ import annotations

import numpy as np
import pytest

from sim.figures.decimate import extremes


def spiky(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 50.0, n))
    y = np.cumsum(rng.normal(size=n))
    y[rng.integers(0, n, 12)] += rng.normal(scale=500.0, size=12)  # 1-row spikes
    return t, y


@pytest.mark.parametrize("columns", [1, 7, 300, 1000])
def test_every_column_keeps_its_extremes_and_ends(columns: int) -> None:
    t, y = spiky(20_000)
    rows = extremes(t, y, columns)
    assert np.all(np.diff(rows) > 0)  # ascending, no repeats
    assert len(rows) <= 4 * columns
    assert y[rows].max() == y.max() and y[rows].min() == y.min()
    assert rows[0] == 0 and rows[-1] == len(t) - 1
    col = np.minimum(((t - t[0]) * (columns / (t[-1] - t[0]))).astype(int), columns - 1)
    for c in np.unique(col):
        inside, kept = y[col == c], y[rows][col[rows] == c]
        assert kept.max() == inside.max() and kept.min() == inside.min()


def test_short_curves_are_kept_whole() -> None:
    t, y = spiky(400)
    assert np.array_equal(extremes(t, y, 100), np.arange(400))


def test_gaps_stay_gaps_and_nan_is_never_an_extreme() -> None:
    t, y = spiky(10_000, seed=1)
    y[5_000:5_300] = np.nan
    rows = extremes(t, y, 50)
    assert len(rows) <= 5 * 50
    assert np.isnan(y[rows]).any()
    assert np.nanmax(y[rows]) == np.nanmax(y) and np.nanmin(y[rows]) == np.nanmin(y)


def test_a_constant_time_axis_and_bad_input() -> None:
    y = np.arange(1000.0)
    assert set(extremes(np.zeros(1000), y, 10).tolist()) == {0, 999}
    with pytest.raises(ValueError, match="non-decreasing"):
        extremes(np.arange(1000.0)[::-1], y, 10)
    with pytest.raises(ValueError, match="rows"):
        extremes(np.arange(10.0), y, 10)
    with pytest.raises(ValueError, match="columns"):
        extremes(np.arange(1000.0), y, 0)
