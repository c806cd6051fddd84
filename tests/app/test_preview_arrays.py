"""The preview's regions, built from the workspace's arrays, are the per-region answer."""

from __future__ import annotations

import json
from fractions import Fraction

import pytest

from app.services.preview import preview_regions
from planner import Box, Workspace


def _reference(ws: Workspace) -> list[dict[str, object]]:
    return [
        {"id": r.id, "index": list(r.index), "center": [float(c) for c in r.center],
         "lower": [float(c) for c in r.lower], "upper": [float(c) for c in r.upper],
         "labels": sorted(r.labels), "neighbours": list(ws.neighbours(r.id))}
        for r in ws.regions
    ]


@pytest.mark.parametrize(("cells", "numbering"), [
    ((4, 4), "boustrophedon"), ((7, 3), "row-major"), ((3, 4, 2), "boustrophedon"),
    ((1, 1), "row-major"), ((5, 1, 3), "row-major"),
])
def test_preview_regions_are_those_of_each_region(cells: tuple[int, ...], numbering: str) -> None:
    ws = Workspace(cells=cells, l_hat=Fraction(1, 3), l0=Fraction(1, 7),
                   origin=(Fraction(-1, 3), Fraction(5, 11), Fraction(2, 9)),
                   numbering=numbering, labels={1: {"start", "a\\\"b"}})  # type: ignore[arg-type]
    side = ws.side
    ws = ws.labelled(boxes=[("obs", Box(tuple(o + side / 2 for o in ws.origin[:len(cells)]),
                                        tuple(o + 2 * side for o in ws.origin[:len(cells)])))])
    text = preview_regions(ws)
    assert text == json.dumps(_reference(ws), separators=(",", ":"), allow_nan=False)
