"""The committed OpenAPI document, generated from the app.

``python -m app openapi > openapi.yaml`` regenerates it; a test fails when the
committed file differs from what the app generates.
"""

from __future__ import annotations

import json
from typing import Any

import yaml


def openapi_dict() -> dict[str, Any]:
    """The app's OpenAPI document as data (built without starting a server)."""
    from app.main import create_app

    doc: dict[str, Any] = create_app().openapi()
    return doc


def openapi_yaml() -> str:
    """The document as YAML with keys in the app's order."""
    return yaml.safe_dump(openapi_dict(), sort_keys=False, allow_unicode=True, width=100)


def openapi_json() -> str:
    """The document as indented JSON."""
    return json.dumps(openapi_dict(), indent=2, ensure_ascii=False) + "\n"
