"""The published schema is as strict as the validators (issue 20, case 8: ``l0: 0.0`` passed
the schema and got a 422): what the schema allows the server accepts, and the other way."""

from __future__ import annotations

from typing import Any

import pytest
from pydantic import ValidationError

from app.main import create_app
from app.models.workspace import WorkspaceIn


def _schema(name: str) -> dict[str, Any]:
    spec = create_app().openapi()
    schema: dict[str, Any] = spec["components"]["schemas"][name]
    return schema


def test_l0_and_l_hat_carry_their_bounds_in_the_schema() -> None:
    props = _schema("WorkspaceIn")["properties"]
    numeric = [b for b in props["l0"]["anyOf"] if b["type"] in ("integer", "number")]
    assert numeric and all(b["exclusiveMinimum"] == 0 for b in numeric)
    numeric = [b for b in props["l_hat"]["anyOf"] if b["type"] in ("integer", "number")]
    assert numeric and all(b["minimum"] == 0 for b in numeric)


@pytest.mark.parametrize("l0", [0, 0.0, "0", "-0.5", -1])
def test_what_the_schema_refuses_the_validator_refuses(l0: Any) -> None:
    with pytest.raises(ValidationError, match=r"must be > 0"):
        WorkspaceIn.model_validate({"cells": [2, 2], "l_hat": "1", "l0": l0})


@pytest.mark.parametrize("l0", [1, 0.5, "0.5", "1e-3", "1/2"])
def test_what_the_schema_allows_the_validator_allows(l0: Any) -> None:
    WorkspaceIn.model_validate({"cells": [2, 2], "l_hat": "0", "l0": l0})
