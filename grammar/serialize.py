"""The AST as plain JSON data, and back.

Each node is an object with ``"op"`` naming its kind (``true``, ``false``,
``prop``, ``not``, ``and``, ``or``, ``implies``, ``iff``, ``next``, ``weak_next``,
``eventually``, ``always``, ``until``, ``release``), its operands (``arg``, or
``left`` and ``right``), a proposition's ``name`` and a temporal operator's
``interval``: ``{"lo": "0", "hi": "50" | null, "lo_closed": true, "hi_closed": true}``
with bounds as exact decimal strings (``null`` for infinity).

>>> from grammar.parser import parse
>>> d = to_dict(parse("F[0,2.5) p"))
>>> d
{'op': 'eventually', 'interval': {'lo': '0', 'hi': '2.5', 'lo_closed': True, 'hi_closed': False}, \
'arg': {'op': 'prop', 'name': 'p'}}
>>> from_dict(d) == parse("F[0,2.5) p")
True
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from grammar import ast
from grammar.errors import FormulaError

__all__ = ["from_dict", "interval_to_dict", "to_dict"]

_UNARY: dict[type, str] = {
    ast.Not: "not", ast.Next: "next", ast.WeakNext: "weak_next",
    ast.Eventually: "eventually", ast.Always: "always",
}
_BINARY: dict[type, str] = {
    ast.And: "and", ast.Or: "or", ast.Implies: "implies", ast.Iff: "iff",
    ast.Until: "until", ast.Release: "release",
}
_BY_NAME: dict[str, type] = {v: k for k, v in (_UNARY | _BINARY).items()}


def interval_to_dict(i: ast.Interval) -> dict[str, Any]:
    """An interval as JSON data."""
    return {
        "lo": ast.format_number(i.lo),
        "hi": None if i.hi is None else ast.format_number(i.hi),
        "lo_closed": i.lo_closed,
        "hi_closed": i.hi_closed,
    }


def to_dict(f: ast.Formula) -> dict[str, Any]:
    """``f`` as nested JSON-ready dictionaries."""
    if isinstance(f, ast.BoolConst):
        return {"op": "true" if f.value else "false"}
    if isinstance(f, ast.Prop):
        return {"op": "prop", "name": f.name}
    if isinstance(f, ast.Not):
        return {"op": "not", "arg": to_dict(f.arg)}
    if isinstance(f, (ast.Next, ast.WeakNext, ast.Eventually, ast.Always)):
        return {"op": _UNARY[type(f)], "interval": interval_to_dict(f.interval),
                "arg": to_dict(f.arg)}
    if isinstance(f, (ast.Until, ast.Release)):
        return {"op": _BINARY[type(f)], "interval": interval_to_dict(f.interval),
                "left": to_dict(f.left), "right": to_dict(f.right)}
    return {"op": _BINARY[type(f)], "left": to_dict(f.left), "right": to_dict(f.right)}


def _interval(d: object, path: str) -> ast.Interval:
    if not isinstance(d, dict):
        raise FormulaError(f"{path}: an interval object, not {type(d).__name__}")
    try:
        lo = Fraction(str(d["lo"]))
        hi = None if d.get("hi") is None else Fraction(str(d["hi"]))
        return ast.Interval(lo, hi, bool(d.get("lo_closed", True)), bool(d.get("hi_closed", False)))
    except (KeyError, ValueError, ZeroDivisionError) as exc:
        raise FormulaError(f"{path}: bad interval ({exc})") from None


def from_dict(d: object, path: str = "$") -> ast.Formula:
    """The formula a :func:`to_dict` result stands for; errors name the JSON path."""
    if not isinstance(d, dict) or not isinstance(d.get("op"), str):
        raise FormulaError(f"{path}: a node object with an 'op', not {d!r:.60}")
    op = d["op"]
    if op in ("true", "false"):
        return ast.BoolConst(op == "true")
    if op == "prop":
        name = d.get("name")
        if not isinstance(name, str) or not name:
            raise FormulaError(f"{path}.name: a non-empty string")
        return ast.Prop(name)
    cls = _BY_NAME.get(op)
    if cls is None:
        raise FormulaError(f"{path}.op: unknown operator {op!r}")
    if cls is ast.Not:
        return ast.Not(from_dict(d.get("arg"), f"{path}.arg"))
    if op in ("next", "weak_next", "eventually", "always"):
        return cls(_interval(d.get("interval", {"lo": 0}), f"{path}.interval"),  # type: ignore[no-any-return]
                   from_dict(d.get("arg"), f"{path}.arg"))
    left = from_dict(d.get("left"), f"{path}.left")
    right = from_dict(d.get("right"), f"{path}.right")
    if op in ("until", "release"):
        return cls(_interval(d.get("interval", {"lo": 0}), f"{path}.interval"), left, right)  # type: ignore[no-any-return]
    return cls(left, right)  # type: ignore[no-any-return]
