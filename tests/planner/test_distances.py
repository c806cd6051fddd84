"""The Dijkstras of ``planner.search.distances`` (SciPy's C one and the Python one small graphs
take) give the exact times, also past 2**53."""

from __future__ import annotations

import heapq
import math
import random
from fractions import Fraction

import pytest

import planner.search.distances as distances_module
from planner.search.distances import (
    EXACT_LIMIT,
    after_move,
    keep_mask,
    least_cycle,
    pairwise,
    seeded,
)
from planner.search.workspace import Workspace
from planner.search.wts import WTS, build_wts
from tests.planner.oracle import as_networkx


def _reference(wts: WTS, seeds: dict[int, int], keep: set[int], forward: bool) -> dict[int, int]:
    """Exact multi-source Dijkstra on Python ints, over networkx's copy of the WTS."""
    g = as_networkx(wts)
    scale = wts.tick_scale
    adj: dict[int, list[tuple[int, int]]] = {r: [] for r in g.nodes}
    for a, b, data in g.edges(data=True):
        if a in keep and b in keep:
            c = int(data["duration"] * scale)
            if forward:
                adj[a].append((b, c))
            else:
                adj[b].append((a, c))
    dist: dict[int, int] = {}
    heap = [(c, r) for r, c in seeds.items() if r in keep]
    heapq.heapify(heap)
    while heap:
        d, r = heapq.heappop(heap)
        if r in dist:
            continue
        dist[r] = d
        for p, c in adj[r]:
            if p not in dist:
                heapq.heappush(heap, (d + c, p))
    return dist


def _random_wts(rng: random.Random, huge: bool) -> WTS:
    cells = rng.choice([(3, 2), (4, 4), (2, 2, 3), (5, 1)])
    ws = Workspace(cells=cells, l_hat=1, l0=1)
    base = Fraction(10**15) if huge else Fraction(1)
    durations = {(r.id, o): base * rng.randint(1, 9) + Fraction(rng.randint(1, 99), 100)
                 for r in ws.regions for o in ws.neighbours(r.id)}
    return build_wts(ws, durations=durations, stay=rng.choice([None, "0.75"]))


@pytest.mark.parametrize("engine", ["c", "python"])
@pytest.mark.parametrize("huge", [False, True])
def test_seeded_distances_are_exact(huge: bool, engine: str, monkeypatch: pytest.MonkeyPatch
                                    ) -> None:
    monkeypatch.setattr(distances_module, "_use_c", lambda wts: engine == "c")
    rng = random.Random(22 + huge)
    for _ in range(60):
        wts = _random_wts(rng, huge)
        regions = list(wts.regions)
        keep = {r for r in regions if rng.random() < 0.8} or {1}
        seeds = {r: rng.randint(0, 50) * (10**17 if huge else 1)
                 for r in rng.sample(regions, rng.randint(1, 3))}
        mask = keep_mask(wts, keep)
        for forward in (False, True):
            got = seeded(wts, list(seeds), list(seeds.values()), mask, from_seeds=forward)
            want = _reference(wts, seeds, keep, forward)
            assert {r for r in regions if got[r] != math.inf} == set(want)
            assert all(got[r] == want[r] and int(got[r]) == want[r] for r in want)
            if huge and want:
                assert max(want.values()) >= EXACT_LIMIT  # the exact fallback was needed
        nxt = after_move(wts, got, mask)
        for r in regions:
            options = [c + want[t] for t, _d, c in wts.moves(r) if t in keep and t in want]
            expect = min(options) if options and r in keep else math.inf
            assert nxt[r] == expect
        pairs = pairwise(wts, sorted(keep)[:5], mask)
        for a, row in pairs.items():
            ref = _reference(wts, {a: 0}, keep, True)
            assert row == {b: ref[b] for b in sorted(keep)[:5] if b in ref}


def test_least_cycle() -> None:
    ws = Workspace(cells=(3, 1), l_hat=1, l0=1)
    assert least_cycle(build_wts(ws, durations={(1, 2): 3, (2, 3): 1}), None) == 2
    assert least_cycle(build_wts(ws, 2, stay="1.5"), None) == 3  # ticks of 1/2 s
    assert least_cycle(build_wts(ws, durations={(1, 2): 3, (2, 3): 1}),
                       keep_mask(build_wts(ws, 1), {1, 2})) == 6
