"""The command line's plain-Python check of plan and verify bodies (:mod:`app.bodies`) agrees
with the API's pydantic models: the same bodies accepted with the same defaults, the same
refused at the same field, and the same limits read from the environment."""

from __future__ import annotations

import copy
from typing import Any

import pytest
from pydantic import BaseModel, ValidationError

from app.bodies import BodyError, limits, plan_body, verify_body
from app.core.config import Settings, get_settings
from app.models.plans import PAPER_PLAN_REQUEST, PlanRequest, VerifyRequest

LIMITS = limits({})
WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5"}
PLAN: dict[str, Any] = {"workspace": WS, "formula": "F[0,50] p"}
FULL: dict[str, Any] = {
    "workspace": {**WS, "origin": [0, "0.5", 1.25], "numbering": "row-major", "height": 2,
                  "labels": {"5": ["blue"], "14": ["green", "g2"]},
                  "label_boxes": [{"name": "obs", "lower": [8, 4], "upper": [12, 12]}],
                  "label_points": [{"name": "goal", "point": ["13", "13", 1]}]},
    "transitions": {"duration": None, "stay": "2.5",
                    "durations": [{"source": 1, "target": 2, "duration": 3}]},
    "initial": {"region": 2, "position": ["1.6", 2, 0.44]},
    "formula": "G !obs",
    "options": {"objective": "weighted", "alpha": 0.5, "max_states": 10, "max_seconds": 2,
                "diagnose": False},
}
VERIFY: dict[str, Any] = {"formula": "F[0,10] p",
                          "word": [{"time": 0}, {"labels": ["p"], "time": "5"}],
                          "loop": [{"labels": [], "time": 6.5}], "period": "2"}


def _set(body: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(body)
    node: Any = out
    keys: list[Any] = [int(k) if k.isdigit() and isinstance(node, list) else k
                       for k in path.split(".")]
    for k in keys[:-1]:
        node = node[int(k) if isinstance(node, list) else k]
    last = keys[-1]
    if value is _DROP:
        del node[last]
    else:
        node[int(last) if isinstance(node, list) else last] = value
    return out


_DROP = object()


def _pydantic_locs(model: type[BaseModel], raw: Any) -> list[tuple[Any, ...]]:
    try:
        model.model_validate(raw)
    except ValidationError as exc:
        return [tuple(e["loc"]) for e in exc.errors()]
    return []


@pytest.mark.parametrize("raw", [PLAN, FULL, PAPER_PLAN_REQUEST])
def test_valid_plan_bodies_match_model_dump(raw: dict[str, Any]) -> None:
    assert plan_body(raw, LIMITS) == PlanRequest.model_validate(raw).model_dump()


def test_valid_verify_bodies_match_model_dump() -> None:
    for raw in (VERIFY, {"formula": "p", "word": [{"time": 0}]}):
        assert verify_body(raw, LIMITS) == VerifyRequest.model_validate(raw).model_dump()


PLAN_BREAKS = [
    ("formula", _DROP), ("formula", 3), ("workspace", _DROP), ("workspace", []),
    ("colour", "red"), ("workspace.cells", [4]), ("workspace.cells", [4, 4, 4, 4]),
    ("workspace.cells.0", 0), ("workspace.cells.0", "4"), ("workspace.cells.0", True),
    ("workspace.cells.0", 4.0), ("workspace.l_hat", True), ("workspace.l_hat", None),
    ("workspace.l_hat", "1" * 60), ("workspace.l0", "1e999"), ("workspace.origin", [0, 0]),
    ("workspace.l0", "0"), ("workspace.l0", -1), ("workspace.l_hat", "-0.5"),
    ("workspace.numbering", "spiral"), ("workspace.labels", {"5": [""]}),
    ("workspace.labels", {"5": "blue"}), ("workspace.labels", []),
    ("workspace.label_boxes", [{"name": "o", "lower": [1]}]),
    ("workspace.label_points", [{"name": "o", "point": [1, 2], "extra": 1}]),
    ("workspace.extra", 1), ("transitions.duration", []), ("transitions.durations",
                                                           [{"source": 0, "target": 1}]),
    ("transitions.stay", False), ("initial.region", 0), ("initial.position", [1, 2]),
    ("options.objective", "fastest"), ("options.alpha", [1]), ("options.max_states", 0),
    ("options.max_seconds", 0), ("options.max_seconds", "1"), ("options.diagnose", 1),
    ("options.unknown", True),
]


@pytest.mark.parametrize(("path", "value"), PLAN_BREAKS, ids=[p for p, _ in PLAN_BREAKS])
def test_invalid_plan_bodies_are_refused_at_the_same_field(path: str, value: Any) -> None:
    raw = _set(FULL, path, value)
    expected = _pydantic_locs(PlanRequest, raw)
    assert expected, "pydantic accepts it: the case proves nothing"
    with pytest.raises(BodyError) as info:
        plan_body(raw, LIMITS)
    got = [loc for loc, _ in info.value.errors]
    # pydantic adds the union branch it tried (``workspace.l_hat.int``): compare up to it
    assert any(e[: len(got[0])] == got[0] for e in expected), (got, expected)
    assert str(info.value).count("\n") >= 2  # the location, then the message


VERIFY_BREAKS = [("word", []), ("word", _DROP), ("word.0.time", _DROP), ("word.0.labels", "p"),
                 ("loop", {}), ("period", True), ("formula", None), ("word.1.extra", 1)]


@pytest.mark.parametrize(("path", "value"), VERIFY_BREAKS, ids=[p for p, _ in VERIFY_BREAKS])
def test_invalid_verify_bodies_are_refused_at_the_same_field(path: str, value: Any) -> None:
    raw = _set(VERIFY, path, value)
    expected = _pydantic_locs(VerifyRequest, raw)
    assert expected
    with pytest.raises(BodyError) as info:
        verify_body(raw, LIMITS)
    got = info.value.errors[0][0]
    assert any(e[: len(got)] == got for e in expected), (got, expected)


def test_not_an_object_is_refused() -> None:
    for raw in ([], "x", None, 3):
        with pytest.raises(BodyError):
            plan_body(raw, LIMITS)


def test_limits_are_the_settings_defaults_and_read_the_environment(
        monkeypatch: pytest.MonkeyPatch) -> None:
    defaults = Settings()
    assert {k: getattr(defaults, k) for k in LIMITS} == LIMITS
    monkeypatch.setenv("MITL_MAX_NUMBER_DIGITS", "5")
    monkeypatch.setenv("MITL_PLAN_TIME_BUDGET_S", "1.5")
    get_settings.cache_clear()
    try:
        mine = limits()
        assert mine["max_number_digits"] == get_settings().max_number_digits == 5
        assert mine["plan_time_budget_s"] == 1.5
        raw = _set(PLAN, "workspace.l_hat", "1.23456")
        assert _pydantic_locs(PlanRequest, raw)  # the model reads the same setting
        with pytest.raises(BodyError, match="digits"):
            plan_body(raw, mine)
    finally:
        get_settings.cache_clear()
    for bad in ("x", "0"):
        with pytest.raises(BodyError, match="MITL_MAX_GRID_CELLS"):
            limits({"MITL_MAX_GRID_CELLS": bad})
