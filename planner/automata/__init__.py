"""Timed Büchi automata: the model, the translation of MITL into it, and what reads it.

This layer holds the explicit timed Büchi automaton (:mod:`~planner.automata.tba`), the
translation of a formula into a network of one component per temporal subformula, searchable
on the fly (:mod:`~planner.automata.network` after the rewriting of
:mod:`~planner.automata.rewriting`; the components are in the ``components*`` modules), the
explicit product of those components (:func:`to_tba`, in
:mod:`~planner.automata.components_product`), the checks on automata (acceptance of a lasso
word in :mod:`~planner.automata.membership`, Büchi emptiness by zones in
:mod:`~planner.automata.emptiness`) and the exports and readers of
:mod:`planner.automata.formats`. It imports :mod:`planner.logic` (words, exact numbers),
:mod:`planner.errors` and :mod:`grammar`, never :mod:`planner.search`. The component classes
and skeletons are the translation's own parts: import them from their modules.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner.lazy import exports

if TYPE_CHECKING:
    from planner.automata.components_product import location_bound, product_tba, to_tba
    from planner.automata.emptiness import Emptiness, check, is_empty
    from planner.automata.formats import FORMATS, READERS, export, read, reader, writer
    from planner.automata.membership import (
        DEFAULT_MAX_CONFIGS,
        accepting_cycle_exists,
        accepts,
        live_clocks,
        network_accepts,
    )
    from planner.automata.network import (
        Budget,
        NetState,
        Network,
        Successor,
        translate,
    )
    from planner.automata.rewriting import rewrite
    from planner.automata.tba import (
        TBA,
        ClockConstraint,
        ComparisonOp,
        Cube,
        Edge,
        LetterGuard,
        Location,
    )

_EXPORTS: dict[str, str] = {
    "location_bound": "planner.automata.components_product",
    "product_tba": "planner.automata.components_product",
    "to_tba": "planner.automata.components_product",
    "Emptiness": "planner.automata.emptiness",
    "check": "planner.automata.emptiness",
    "is_empty": "planner.automata.emptiness",
    "FORMATS": "planner.automata.formats",
    "READERS": "planner.automata.formats",
    "export": "planner.automata.formats",
    "read": "planner.automata.formats",
    "reader": "planner.automata.formats",
    "writer": "planner.automata.formats",
    "DEFAULT_MAX_CONFIGS": "planner.automata.membership",
    "accepting_cycle_exists": "planner.automata.membership",
    "accepts": "planner.automata.membership",
    "live_clocks": "planner.automata.membership",
    "network_accepts": "planner.automata.membership",
    "Budget": "planner.automata.network",
    "NetState": "planner.automata.network",
    "Network": "planner.automata.network",
    "Successor": "planner.automata.network",
    "translate": "planner.automata.network",
    "rewrite": "planner.automata.rewriting",
    "TBA": "planner.automata.tba",
    "ClockConstraint": "planner.automata.tba",
    "ComparisonOp": "planner.automata.tba",
    "Cube": "planner.automata.tba",
    "Edge": "planner.automata.tba",
    "LetterGuard": "planner.automata.tba",
    "Location": "planner.automata.tba",
}
"""Where each exported name lives: imported on first use (PEP 562), so that importing
one module of the package does not import the others."""

__all__ = [
    "DEFAULT_MAX_CONFIGS",
    "FORMATS",
    "READERS",
    "TBA",
    "Budget",
    "ClockConstraint",
    "ComparisonOp",
    "Cube",
    "Edge",
    "Emptiness",
    "LetterGuard",
    "Location",
    "NetState",
    "Network",
    "Successor",
    "accepting_cycle_exists",
    "accepts",
    "check",
    "export",
    "is_empty",
    "live_clocks",
    "location_bound",
    "network_accepts",
    "product_tba",
    "read",
    "reader",
    "rewrite",
    "to_tba",
    "translate",
    "writer",
]


__getattr__, __dir__ = exports(__name__, _EXPORTS)
