"""The base of every request model: unknown fields are rejected."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    """A request body: unknown fields are an error, values are not silently coerced."""

    model_config = ConfigDict(extra="forbid", strict=True)


class Out(BaseModel):
    """A response body."""

    model_config = ConfigDict(extra="forbid")


def strict_with_examples(*examples: dict[str, Any]) -> ConfigDict:
    """The configuration of a :class:`Strict` body whose schema shows ``examples``."""
    return ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": list(examples)})
