"""The committed openapi.yaml is what the app generates, and it is a valid OpenAPI document."""

from __future__ import annotations

from pathlib import Path

import yaml
from openapi_spec_validator import validate

from app.openapi_doc import openapi_dict, openapi_yaml

COMMITTED = Path(__file__).resolve().parents[2] / "openapi.yaml"


def test_committed_openapi_is_up_to_date() -> None:
    assert COMMITTED.read_text(encoding="utf-8") == openapi_yaml(), (
        "openapi.yaml is stale: regenerate it with\n"
        "    .venv/bin/python -m app openapi > openapi.yaml"
    )


def test_openapi_is_valid() -> None:
    validate(yaml.safe_load(COMMITTED.read_text(encoding="utf-8")))


def test_every_operation_has_an_id_a_one_line_summary_and_examples() -> None:
    doc = openapi_dict()
    for path, item in doc["paths"].items():
        for method, op in item.items():
            assert op.get("operationId"), (method, path)
            summary = op.get("summary", "")
            assert summary and "\n" not in summary, (method, path)
            body = op.get("requestBody")
            if body is not None:
                schema = body["content"]["application/json"]["schema"]
                name = schema["$ref"].rsplit("/", 1)[-1]
                assert doc["components"]["schemas"][name].get("examples"), (method, path)
