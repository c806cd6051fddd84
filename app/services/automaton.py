"""Automaton exports, computed in a planning worker process (plain data in and out).

The explicit timed Büchi automaton of a formula can be exponential in the formula: before it
is built, :func:`planner.automata.location_bound` (the product of its components' mode
counts, an upper bound on its locations) is compared with the location budget, and an
export whose bound is over it is refused (:class:`AutomatonTooLarge`, answered 422
``automaton-too-large``). The build itself is bounded by the same budget, an edge budget and
the pool's time backstop (the route's), and stops when the client leaves.
"""

from __future__ import annotations

from typing import Any

from app.services.convert import parse_task
from grammar.ast import format_number
from grammar.printers import to_ascii
from planner import Budget, export, to_tba, translate
from planner.automata import location_bound
from planner.errors import FormatNotSupportedError, PlannerError, TBAFormatError

__all__ = ["AutomatonTooLarge", "ExportFailed", "export_automaton"]


class AutomatonTooLarge(PlannerError):
    """The estimated size of the explicit automaton is over its budget (nothing was built)."""

    def __init__(self, estimate: int, limit: int, bound: str) -> None:
        super().__init__(
            f"the explicit automaton may have up to {estimate} locations (the product of its "
            f"components' modes), over the limit of {limit} ({bound}); export a smaller "
            "formula, or split the conjunction"
        )
        self.estimate, self.limit, self.bound = estimate, limit, bound

    def __reduce__(self) -> tuple[Any, ...]:
        return (AutomatonTooLarge, (self.estimate, self.limit, self.bound))


class ExportFailed(PlannerError):
    """The automaton cannot be written in the requested format."""


def export_automaton(body: dict[str, Any], limits: dict[str, Any]) -> dict[str, Any]:
    """The ``AutomatonResponse`` of an ``AutomatonRequest`` body, as plain data."""
    f = parse_task(body["formula"], limits)
    budget = Budget(max_clocks=limits["max_tba_clocks"], max_locations=limits["max_tba_locations"],
                    max_edges=limits["max_tba_edges"])
    network = translate(f, dense=True, budget=budget)
    estimate = location_bound(network)
    if estimate > budget.max_locations:
        raise AutomatonTooLarge(estimate, budget.max_locations, "max_tba_locations")
    tba = to_tba(network, budget=budget)
    fmt = body["format"]
    try:
        content = export(tba, fmt, non_zeno=body["non_zeno"])
    except (FormatNotSupportedError, TBAFormatError) as exc:
        raise ExportFailed(f"format {fmt}: {exc}") from None
    return {
        "formula": to_ascii(f), "format": fmt, "content": content,
        "non_zeno": body["non_zeno"] and fmt != "hoa",
        "facts": {
            "locations": tba.num_locations, "edges": tba.num_edges, "clocks": tba.num_clocks,
            "acceptance_sets": tba.num_acceptance_sets,
            "max_constants": {c: format_number(v) for c, v in tba.max_constants().items()},
        },
    }
