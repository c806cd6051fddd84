"""Workspace partition and WTS: numbering, adjacency, labels, Definition 1, durations."""

from __future__ import annotations

from fractions import Fraction

import pytest

from planner.errors import InitialPoseError, WorkspaceError
from planner.search.workspace import Box, Workspace
from planner.search.wts import build_wts, fraction_gcd

PAPER_LABELS = {5: {"blue"}, 14: {"green"}, 6: {"obs"}, 10: {"obs"}}


def paper_workspace(**kw: object) -> Workspace:
    return Workspace(cells=(4, 4), l_hat="1.5", l0="0.5", labels=PAPER_LABELS, **kw)  # type: ignore[arg-type]


def test_paper_partition() -> None:
    ws = paper_workspace()
    assert ws.side == 4 and ws.planar and len(ws.regions) == 16
    assert ws.region(1).center == (2, 2, 2)
    # rows: 1..4 left to right, 8..5, 9..12, 16..13
    rows = [[ws.id_at((x, y)) for x in range(4)] for y in range(4)]
    assert rows == [[1, 2, 3, 4], [8, 7, 6, 5], [9, 10, 11, 12], [16, 15, 14, 13]]
    assert ws.region(14).labels == {"green"} and ws.region(5).labels == {"blue"}
    assert ws.propositions() == {"blue", "green", "obs"}
    assert ws.neighbours(1) == (2, 8) and ws.neighbours(11) == (6, 10, 12, 14)


@pytest.mark.parametrize("cells", [(1, 1), (5, 1), (1, 4), (3, 4), (4, 4), (2, 3, 4), (3, 3, 3)])
def test_boustrophedon_consecutive_ids_are_adjacent(cells: tuple[int, ...]) -> None:
    ws = Workspace(cells=cells, l_hat=1, l0=1)
    grid = [tuple(int(i) for i in ix) for ix in ws.index_array]
    assert sorted(r.index for r in ws.regions) == sorted(grid)
    for r in ws.regions[:-1]:
        assert r.id + 1 in ws.neighbours(r.id), (cells, r.id)
        a, b = r.center, ws.region(r.id + 1).center
        assert sum(abs(x - y) for x, y in zip(a, b, strict=True)) == ws.side


def test_row_major_numbering() -> None:
    ws = Workspace(cells=(3, 2), l_hat=1, l0=1, numbering="row-major")
    assert [r.index for r in ws.regions] == [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]


def test_neighbours_are_face_adjacent_and_symmetric() -> None:
    ws = Workspace(cells=(3, 3, 2), l_hat=1, l0=1)
    for r in ws.regions:
        for other in ws.neighbours(r.id):
            assert r.id in ws.neighbours(other)
            d2 = sum((a - b) ** 2 for a, b in zip(r.center, ws.region(other).center, strict=True))
            assert d2 == ws.side**2
    assert len(ws.neighbours(ws.region_at((5, 5, 1)).id)) == 5  # type: ignore[union-attr]


def test_region_at_uses_half_open_cells() -> None:
    ws = paper_workspace()
    assert ws.region_at(("0", "0", "0")).id == 1  # type: ignore[union-attr]
    assert ws.region_at((4, 0, 0)).id == 2  # type: ignore[union-attr]
    assert ws.region_at((16, 0, 0)) is None
    assert ws.region_at((Fraction(-1, 10), 0, 0)) is None


def test_labels_by_box_and_point() -> None:
    ws = Workspace(cells=(4, 4), l_hat="1.5", l0="0.5")
    ws2 = ws.labelled(
        by_region={1: ["start"]},
        boxes=[("obs", Box((8, 4), (12, 12)))],
        points=[("goal", ("13", "13", "0.4"))],
    )
    assert ws2.region(1).labels == {"start"}
    assert {r.id for r in ws2.regions if "obs" in r.labels} == {6, 11}
    assert ws2.region(13).labels == {"goal"}
    # a box touching cells only on their faces labels nothing there
    ws3 = ws.labelled(boxes=[("wall", Box((4, 0), (8, 4)))])
    assert {r.id for r in ws3.regions if r.labels} == {2}


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda: Workspace(cells=(4,), l_hat=1, l0=1), "give 2 (planar) or 3"),
        (lambda: Workspace(cells=(0, 4), l_hat=1, l0=1), "cells[0]"),
        (lambda: Workspace(cells=(4, 4), l_hat=1, l0=0), "l0: must be > 0"),
        (lambda: Workspace(cells=(4, 4), l_hat=-1, l0=1), "l_hat: must be >= 0"),
        (lambda: Workspace(cells=(4, 4), l_hat="x", l0=1), "l_hat 'x' is not a number"),
        (lambda: Workspace(cells=(4, 4), l_hat=1, l0=1, labels={17: {"a"}}), "region 17"),
        (lambda: Workspace(cells=(4, 4), l_hat=1, l0=1, labels={1: "abc"}), "list of names"),
        (lambda: Workspace(cells=(10_000, 1_000), l_hat=1, l0=1), "10000000 cells"),
        (lambda: Workspace(cells=(2, 2), l_hat=1, l0=1, numbering="spiral"), "numbering"),  # type: ignore[arg-type]
        (lambda: paper_workspace().labelled(boxes=[("x", Box((100, 100), (101, 101)))]),
         "overlaps no region"),
        (lambda: paper_workspace().labelled(points=[("x", (100, 1, 1))]), "outside the grid"),
        (lambda: Box((1, 1), (1, 2)), "not below"),
        (lambda: Workspace.from_bounds([(0, 10), (0, 16)], l_hat="1.5", l0="0.5"), "bounds[0]"),
    ],
)
def test_workspace_errors_name_the_field(make: object, words: str) -> None:
    with pytest.raises(WorkspaceError, match=None) as info:
        make()  # type: ignore[operator]
    assert words in str(info.value)


def test_from_bounds() -> None:
    ws = Workspace.from_bounds([(0, 16), ("-4", 12)], l_hat="1.5", l0="0.5")
    assert ws.cells == (4, 4) and ws.region(1).center[:2] == (2, -2)


def test_initial_pose_planar_reading_of_the_paper() -> None:
    ws = paper_workspace()
    assert ws.check_initial(("1.6", "2", "0.44")).id == 1


def test_initial_pose_3d_reading_of_the_paper_is_refused() -> None:
    ws = Workspace(cells=(4, 4, 1), l_hat="1.5", l0="0.5")
    with pytest.raises(InitialPoseError) as info:
        ws.check_initial(("1.6", "2", "0.44"))
    msg = str(info.value)
    assert "not in region 1" in msg and "l0 = 0.5" in msg and "z: -1.56" in msg
    assert "planar grid" in msg
    assert ws.check_initial(("1.6", "2", "2")).id == 1


def test_initial_pose_errors() -> None:
    ws = paper_workspace()
    with pytest.raises(InitialPoseError, match="outside the grid"):
        ws.check_initial((-1, 2, 0))
    with pytest.raises(InitialPoseError, match="exceeded by"):
        ws.check_initial((3, 3, 0))  # in region 1's cell, 1.41 m from its centre
    with pytest.raises(InitialPoseError, match="region 2"):
        ws.check_initial(("1.6", "2", "0"), region=2)
    with pytest.raises(InitialPoseError, match="3 coordinates"):
        ws.check_initial((1, 2))


def test_wts_of_the_paper() -> None:
    t = build_wts(paper_workspace(), duration="5")
    assert t.num_regions == 16 and t.num_edges == 48
    assert t.initial == (1,) and t.duration(1, 8) == 5 and t.labels(14) == {"green"}
    assert t.successors(1) == [(2, Fraction(5)), (8, Fraction(5))]
    assert not t.has_edge(1, 1) and not t.has_stay()
    assert t.time_step() == 5


def test_wts_per_edge_durations_stay_and_validation() -> None:
    ws = Workspace(cells=(2, 2), l_hat=1, l0=1)
    t = build_wts(ws, "3", durations={(1, 2): "2.5", (2, 1): 7}, stay="0.5", initial=[1, 4])
    assert t.duration(1, 2) == Fraction(5, 2) and t.duration(2, 1) == 7
    assert t.duration(1, 4) == 3 and t.duration(4, 4) == Fraction(1, 2)
    assert t.time_step() == Fraction(1, 2) and t.initial == (1, 4)
    with pytest.raises(WorkspaceError, match="not adjacent"):
        build_wts(ws, 1, durations={(1, 3): 1})
    with pytest.raises(WorkspaceError, match="no duration for the transition 1 -> 4"):
        build_wts(ws, durations={(1, 2): 1})
    with pytest.raises(WorkspaceError, match="must be > 0"):
        build_wts(ws, 0)
    with pytest.raises(WorkspaceError, match="must be > 0"):
        build_wts(ws, 1, stay="-1")
    with pytest.raises(WorkspaceError, match="initial: region 9"):
        build_wts(ws, 1, initial=[9])
    with pytest.raises(WorkspaceError, match="region 5 is not a region id"):
        build_wts(ws, 1, durations={(5, 1): 1})


def test_fraction_gcd() -> None:
    assert fraction_gcd([Fraction(5), Fraction(15)]) == 5
    assert fraction_gcd([Fraction(3, 4), Fraction(1, 6)]) == Fraction(1, 12)
