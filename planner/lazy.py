"""Lazy exports for the planner's packages (PEP 562): a package names what it exports and the
module each name lives in, and imports that module only when the name is first read.

>>> getattr_, dir_ = exports("planner.logic", {"exact": "planner.logic.numbers"})
>>> getattr_("exact").__name__, "exact" in dir_()
('exact', True)
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["exports"]


def exports(package: str, table: Mapping[str, str]
            ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``, whose names ``table`` maps to the
    modules that define them; a name read once is kept in the package's namespace."""

    def getattr_(name: str) -> Any:
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    def dir_() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(table))

    return getattr_, dir_
