"""The bodies of ``plan`` and ``verify`` checked in plain Python, for the command line.

``python -m app plan`` and ``verify`` take the JSON bodies of ``POST /v1/plans`` and
``POST /v1/verify``. The service checks them with the pydantic models of
:mod:`app.models.plans`; importing those (pydantic, the settings, the web stack) costs more
than planning a small task, so the command line checks the same rules here, on the decoded
JSON: the same fields, types (strict: no ``"3"`` for 3, no ``true`` for 1), bounds, lengths,
defaults, and the same check of every number's text (:func:`planner.check_number`). An error
names the field as pydantic does (``workspace.cells.0``) with pydantic's message;
``tests/app/test_cli_bodies.py`` checks both agree, on valid and invalid bodies. The limits
come from the same ``MITL_*`` environment variables (and ``.env`` file) as the service's
settings, read by :func:`limits` without pydantic-settings.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

__all__ = ["PAPER_PLAN_REQUEST", "BodyError", "limits", "plan_body", "verify_body"]

PAPER_PLAN_REQUEST = {
    "workspace": {
        "cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
        "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]},
    },
    "transitions": {"duration": "5"},
    "initial": {"position": ["1.6", "2", "0.44"]},
    "formula": "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)",
}
"""The paper's example as a ``POST /v1/plans`` body (``python -m app plan paper``)."""

Loc = tuple[str | int, ...]


class BodyError(ValueError):
    """A body breaks a rule: ``errors`` lists ``(location, message)`` pairs."""

    def __init__(self, errors: list[tuple[Loc, str]]) -> None:
        self.errors = errors
        lines = [f"{'.'.join(str(p) for p in loc) or '(body)'}\n  {msg}" for loc, msg in errors]
        super().__init__(f"{len(errors)} validation error(s)\n" + "\n".join(lines))


# ------------------------------------------------------------------ the limits

_DEFAULTS: dict[str, int | float] = {
    "max_formula_length": 10_000,
    "max_formula_depth": 200,
    "max_grid_cells": 100_000,
    "plan_max_states": 2_000_000,
    "plan_time_budget_s": 60.0,
    "max_number_digits": 50,
    "max_number_exponent": 50,
    "max_label_cells": 1_000_000,
    "max_lattice_ticks": 10_000,
}
"""The settings the command line's plan and verify read, with the defaults of
:class:`app.core.config.Settings` (a test keeps both equal)."""

_LOWEST = {"max_number_exponent": 0}


def _dotenv(path: str = ".env") -> dict[str, str]:
    out: dict[str, str] = {}
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return out
    for line in lines:
        line = line.strip()
        if not line or line.startswith("#") or "=" not in line:
            continue
        key, _, value = line.removeprefix("export ").partition("=")
        out[key.strip().upper()] = value.strip().strip("'\"")
    return out


def limits(environ: dict[str, str] | None = None) -> dict[str, Any]:
    """The limits of plan and verify: ``MITL_*`` variables, then ``.env``, then defaults.

    Raises :class:`BodyError` naming the variable when one is not a number in range.
    """
    env = {**_dotenv(), **{k.upper(): v for k, v in (environ or dict(os.environ)).items()}}
    out: dict[str, Any] = {}
    errors: list[tuple[Loc, str]] = []
    for name, default in _DEFAULTS.items():
        raw = env.get(f"MITL_{name.upper()}")
        if raw is None:
            out[name] = default
            continue
        try:
            value: int | float = int(raw) if isinstance(default, int) else float(raw)
        except ValueError:
            errors.append(((f"MITL_{name.upper()}",), f"not a number: {raw!r}"))
            continue
        low = _LOWEST.get(name, 1)
        if (value < low) if isinstance(default, int) else not value > 0:
            errors.append(((f"MITL_{name.upper()}",),
                           f"must be {'>= ' + str(low) if isinstance(default, int) else '> 0'}"))
        out[name] = value
    if errors:
        raise BodyError(errors)
    return out


# ------------------------------------------------------------------ the checks

_Check = Callable[[object, Loc, list[tuple[Loc, str]]], Any]


def _type(value: object, kind: str) -> bool:
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "float":
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "str":
        return isinstance(value, str)
    if kind == "bool":
        return isinstance(value, bool)
    raise AssertionError(kind)  # pragma: no cover


_TYPE_MESSAGE = {"int": "Input should be a valid integer",
                 "float": "Input should be a valid number",
                 "str": "Input should be a valid string",
                 "bool": "Input should be a valid boolean"}


class _Rules:
    """The checks of one body, under the number bounds of ``limits``."""

    def __init__(self, lim: dict[str, Any]) -> None:
        from planner.logic.numbers import NumberBounds

        self.bounds = NumberBounds(lim["max_number_digits"], lim["max_number_exponent"])

    def scalar(self, kind: str, ge: int | None = None, gt: float | None = None) -> _Check:
        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            if not _type(v, kind):
                errs.append((loc, _TYPE_MESSAGE[kind]))
            elif ge is not None and v < ge:  # type: ignore[operator]
                errs.append((loc, f"Input should be greater than or equal to {ge}"))
            elif gt is not None and not v > gt:  # type: ignore[operator]
                errs.append((loc, f"Input should be greater than {gt:g}"))
            return v
        return check

    def name(self, v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
        if not isinstance(v, str):
            errs.append((loc, _TYPE_MESSAGE["str"]))
        elif not v:
            errs.append((loc, "String should have at least 1 character"))
        elif len(v) > 200:
            errs.append((loc, "String should have at most 200 characters"))
        return v

    def number(self, v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
        from planner.logic.numbers import NumberBoundsError, check_number

        if isinstance(v, bool) or not isinstance(v, int | float | str):
            errs.append((loc, "Input should be a valid integer, a valid number or a valid string"))
            return v
        try:
            check_number(v, "the number", self.bounds)
        except NumberBoundsError as exc:
            errs.append((loc, str(exc)))
        return v

    def signed(self, minimum: str) -> _Check:
        """A number that must be > 0 (``minimum`` "exclusive") or >= 0, with the wire models'
        message (``app.models.workspace.Positive`` / ``NonNegative``)."""
        from planner.logic.numbers import exact

        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            before = len(errs)
            self.number(v, loc, errs)
            if len(errs) > before:
                return v
            try:
                x = exact(v, "the number", allow_float=True)
            except ValueError:
                return v  # not a number: the converter names the problem
            if (x <= 0) if minimum == "exclusive" else (x < 0):
                op = ">" if minimum == "exclusive" else ">="
                errs.append((loc, f"must be {op} 0, got {v}"))
            return v
        return check

    @staticmethod
    def literal(*choices: str) -> _Check:
        shown = ", ".join(repr(c) for c in choices[:-1]) + f" or {choices[-1]!r}"

        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            if v not in choices or not isinstance(v, str):
                errs.append((loc, f"Input should be {shown}"))
            return v
        return check

    @staticmethod
    def optional(inner: _Check) -> _Check:
        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            return None if v is None else inner(v, loc, errs)
        return check

    @staticmethod
    def listof(inner: _Check, min_length: int = 0, max_length: int | None = None) -> _Check:
        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            if not isinstance(v, list):
                errs.append((loc, "Input should be a valid list"))
                return v
            if len(v) < min_length:
                errs.append((loc, f"List should have at least {min_length} item"
                             f"{'s' if min_length != 1 else ''} after validation, not {len(v)}"))
                return v
            if max_length is not None and len(v) > max_length:
                errs.append((loc, f"List should have at most {max_length} item"
                             f"{'s' if max_length != 1 else ''} after validation, not {len(v)}"))
                return v
            return [inner(x, (*loc, i), errs) for i, x in enumerate(v)]
        return check

    @staticmethod
    def dictof(inner: _Check) -> _Check:
        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            if not isinstance(v, dict):
                errs.append((loc, "Input should be a valid dictionary"))
                return v
            return {k: inner(x, (*loc, k), errs) for k, x in v.items()}
        return check

    @staticmethod
    def model(fields: dict[str, tuple[_Check, Any]]) -> _Check:
        """An object with these fields: ``(check, default)``, ``...`` for a required one; a
        callable default is called (a fresh list or object for each body)."""
        def check(v: object, loc: Loc, errs: list[tuple[Loc, str]]) -> Any:
            if not isinstance(v, dict):
                errs.append((loc, "Input should be an object"))
                return v
            out: dict[str, Any] = {}
            for key, (inner, default) in fields.items():
                if key in v:
                    out[key] = inner(v[key], (*loc, key), errs)
                elif default is ...:
                    errs.append(((*loc, key), "Field required"))
                else:
                    out[key] = default() if callable(default) else default
            errs.extend(((*loc, key), "Extra inputs are not permitted")
                        for key in v if key not in fields)
            return out
        return check


def _plan_rules(r: _Rules) -> _Check:
    num, name, opt = r.number, r.name, r.optional
    box = r.model({"name": (name, ...), "lower": (r.listof(num, 2, 3), ...),
                   "upper": (r.listof(num, 2, 3), ...)})
    point = r.model({"name": (name, ...), "point": (r.listof(num, 2, 3), ...)})
    workspace = r.model({
        "cells": (r.listof(r.scalar("int", ge=1), 2, 3), ...),
        "l_hat": (r.signed("inclusive"), ...), "l0": (r.signed("exclusive"), ...),
        "origin": (r.listof(num, 3, 3), lambda: [0, 0, 0]),
        "numbering": (r.literal("boustrophedon", "row-major"), "boustrophedon"),
        "height": (opt(num), None),
        "labels": (r.dictof(r.listof(name)), dict),
        "label_boxes": (r.listof(box, 0, 1000), list),
        "label_points": (r.listof(point, 0, 1000), list),
    })
    edge = r.model({"source": (r.scalar("int", ge=1), ...), "target": (r.scalar("int", ge=1), ...),
                    "duration": (num, ...)})
    transitions_fields: dict[str, tuple[_Check, Any]] = {
        "duration": (opt(num), "5"), "durations": (r.listof(edge, 0, 100_000), list),
        "stay": (opt(num), None)}
    initial_fields: dict[str, tuple[_Check, Any]] = {
        "region": (opt(r.scalar("int", ge=1)), None),
        "position": (opt(r.listof(num, 3, 3)), None)}
    options_fields: dict[str, tuple[_Check, Any]] = {
        "objective": (r.literal("auto", "completion", "weighted"), "auto"),
        "alpha": (num, "1"),
        "max_states": (opt(r.scalar("int", ge=1)), None),
        "max_seconds": (opt(r.scalar("float", gt=0)), None),
        "diagnose": (r.scalar("bool"), True)}

    def defaults(fields: dict[str, tuple[_Check, Any]]) -> Callable[[], dict[str, Any]]:
        return lambda: {k: d() if callable(d) else d for k, (_, d) in fields.items()}

    return r.model({
        "workspace": (workspace, ...),
        "transitions": (r.model(transitions_fields), defaults(transitions_fields)),
        "initial": (r.model(initial_fields), defaults(initial_fields)),
        "formula": (r.scalar("str"), ...),
        "options": (r.model(options_fields), defaults(options_fields)),
    })


def _verify_rules(r: _Rules) -> _Check:
    letter = r.model({"labels": (r.listof(r.name), list), "time": (r.number, ...)})
    return r.model({
        "formula": (r.scalar("str"), ...),
        "word": (r.listof(letter, 1, 100_000), ...),
        "loop": (r.optional(r.listof(letter, 0, 100_000)), None),
        "period": (r.optional(r.number), None),
    })


def _checked(rules: Callable[[_Rules], _Check], raw: object, lim: dict[str, Any]) -> dict[str, Any]:
    errs: list[tuple[Loc, str]] = []
    out = rules(_Rules(lim))(raw, (), errs)
    if errs:
        raise BodyError(errs)
    assert isinstance(out, dict)
    return out


def plan_body(raw: object, lim: dict[str, Any]) -> dict[str, Any]:
    """A ``PlanRequest`` body with its defaults filled in, as ``model_dump()`` gives it;
    raises :class:`BodyError`."""
    return _checked(_plan_rules, raw, lim)


def verify_body(raw: object, lim: dict[str, Any]) -> dict[str, Any]:
    """A ``VerifyRequest`` body with its defaults filled in; raises :class:`BodyError`."""
    return _checked(_verify_rules, raw, lim)

