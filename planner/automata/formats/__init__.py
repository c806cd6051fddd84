"""Exports of the explicit TBA (:class:`~planner.automata.tba.TBA`) and readers, by format name.

=========  ==============================================================  ======
format     module                                                          reader
=========  ==============================================================  ======
json       :mod:`~planner.automata.formats.tba_json` (schema, exact trip)  yes
dot        :mod:`~planner.automata.formats.dot` (Graphviz, for viewing)    no
tchecker   :mod:`~planner.automata.formats.tchecker` (tck-liveness input)  yes
hoa        :mod:`~planner.automata.formats.hoa` (untimed fragment only)    yes
uppaal     :mod:`~planner.automata.formats.uppaal` (XML, for simulation)   no
=========  ==============================================================  ======

:func:`export` and :func:`read` dispatch on the name; an unknown name, or a
reader asked of a write-only format, raises
:class:`~planner.errors.FormatNotSupportedError` naming the format.

>>> from planner.automata.tba import TBA, Edge, LetterGuard, Location
>>> a = TBA((Location(0, "l0"),), (0,), (), ("p",), (Edge(0, 0, LetterGuard.TRUE),))
>>> all(read(export(a, f), f) is not None for f in READERS)
True
>>> read("", "dot")
Traceback (most recent call last):
...
planner.errors.FormatNotSupportedError: format 'dot' can be written but not read \
(readers: json, tchecker, hoa)
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import cast

from planner.automata.tba import TBA
from planner.errors import FormatNotSupportedError

__all__ = ["FORMATS", "READERS", "export", "read", "reader", "writer"]

_WRITERS: dict[str, tuple[str, str]] = {
    "json": ("tba_json", "to_json"),
    "dot": ("dot", "to_dot"),
    "tchecker": ("tchecker", "to_tchecker"),
    "hoa": ("hoa", "to_hoa"),
    "uppaal": ("uppaal", "to_uppaal"),
}
_READERS: dict[str, tuple[str, str]] = {
    "json": ("tba_json", "from_json"),
    "tchecker": ("tchecker", "from_tchecker"),
    "hoa": ("hoa", "from_hoa"),
}

FORMATS: tuple[str, ...] = tuple(_WRITERS)
"""Every format that can be written."""
READERS: tuple[str, ...] = tuple(_READERS)
"""Every format that can be read."""


def _load(module: str, name: str) -> Callable[..., object]:
    # Imported on first use: importing one format module does not import the others.
    mod = importlib.import_module(f"planner.automata.formats.{module}")
    return cast(Callable[..., object], getattr(mod, name))


def writer(fmt: str) -> Callable[..., str]:
    """The writer function of format ``fmt`` (one of :data:`FORMATS`)."""
    spec = _WRITERS.get(fmt) if isinstance(fmt, str) else None
    if spec is None:
        raise FormatNotSupportedError(f"unknown format {fmt!r} (formats: {', '.join(FORMATS)})")
    return cast(Callable[..., str], _load(*spec))


def reader(fmt: str) -> Callable[[str], TBA]:
    """The reader function of format ``fmt`` (one of :data:`READERS`)."""
    spec = _READERS.get(fmt) if isinstance(fmt, str) else None
    if spec is None:
        if fmt in _WRITERS:
            raise FormatNotSupportedError(
                f"format {fmt!r} can be written but not read (readers: {', '.join(READERS)})"
            )
        raise FormatNotSupportedError(
            f"unknown format {fmt!r} (readable formats: {', '.join(READERS)})"
        )
    return cast(Callable[[str], TBA], _load(*spec))


def export(tba: TBA, fmt: str, *, non_zeno: bool | None = None) -> str:
    """The text of ``tba`` in format ``fmt`` (one of :data:`FORMATS`).

    ``non_zeno`` chooses the non-Zeno form (:mod:`planner.automata.formats.zeno`) or the plain
    automaton; ``None`` keeps the format's default (non-Zeno for tchecker and uppaal,
    plain for json and dot). HOA is untimed and has no such form: ``True`` is ignored
    there (its ``time-progress:`` header says why).
    """
    if non_zeno is None or fmt == "hoa":
        return writer(fmt)(tba)
    return writer(fmt)(tba, non_zeno=non_zeno)


def read(text: str, fmt: str) -> TBA:
    """The TBA that ``text``, in format ``fmt`` (one of :data:`READERS`), describes."""
    return reader(fmt)(text)
