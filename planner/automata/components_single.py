"""The components with a single request clock: ``X``/``WX``, ``U`` and ``R``.

Each keeps at most one clock, the age of the one request that matters: the
oldest for ``φ U_I ψ`` with ``I = [0,b⟩`` (its deadline comes first), the
youngest for ``φ U_⟨a,∞) ψ`` (also ``F`` and untimed ``U``, with a Büchi set)
and for the bounded ``φ R_I ψ``, the oldest for ``φ R_⟨a,∞) ψ``; ``X_I`` and
``WX_I`` time the next event from the one that triggered them. The intervals
here are unilateral (:mod:`planner.automata.rewriting` reduces the bilateral U/R);
``F_⟨a,b⟩`` and ``G_⟨a,b⟩`` with ``0 < a < b < ∞`` need groups of requests
(:mod:`planner.automata.components_groups`). The model they share (modes, slots,
symbolic and concrete alternatives) is :mod:`planner.automata.components`.

>>> u = UntilOldest("p U[0,3] q", Bounds(0, 3, True, True), 0, 1)
>>> u.nslots, u.max_const, [a.target for a in u.sym_alternatives(0, True)]
(1, 3, [0, 1])
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import cast

from planner.automata.components import (
    Bounds,
    Component,
    GuardAtom,
    LocalState,
    SymAlt,
    _alt,
)

__all__ = ["NextComp", "ReleaseComp", "UntilOldest", "UntilYoungest"]


# ---------------------------------------------------------------- X / WX


class NextComp(Component):
    """``X_I φ`` (``weak=False``) or ``WX_I φ`` (``weak=True``); one clock unless I ⊇ (0,∞)."""

    def __init__(self, name: str, iv: Bounds, arg: int, weak: bool) -> None:
        timed = not (iv.hi is None and iv.lo == 0)
        super().__init__(name, 1 if timed else 0, max(iv.constants()) if timed else 0)
        self.iv, self.arg, self.weak = iv, arg, weak
        self.kind = "WX" if weak else "X"

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        iv = self.iv
        checks: list[tuple[list[GuardAtom], tuple[int, ...]]] = []
        if mode == 1:
            if self.weak:
                for g in (iv.below(0), iv.above(0)):
                    if g is not None and self.nslots:
                        checks.append((g, ()))
                checks.append(([], (self.arg,)))
            else:
                guard = (iv.not_below(0) + iv.not_above(0)) if self.nslots else []
                checks.append((guard, (self.arg,)))
        else:
            checks.append(([], ()))
        resets = (0,) if triggered and self.nslots else ()
        return [_alt(g, req, 1 if triggered else 0, resets) for g, req in checks]


# ---------------------------------------------------------------- U


class UntilOldest(Component):
    """``φ U_I ψ`` with ``I = [0,b⟩`` or ``(0,b⟩``: keeps the age of the OLDEST request."""

    kind = "U-oldest"

    def __init__(self, name: str, iv: Bounds, left: int, right: int) -> None:
        assert iv.lo == 0 and iv.hi is not None
        super().__init__(name, 1, iv.hi)
        self.iv, self.left, self.right = iv, left, right

    def covers(self, a: LocalState, b: LocalState) -> bool:
        if a == b or a == self.initial():
            return True
        if self.nslots and a[0] == 1 and b[0] == 1:
            x, y = a[1][0], b[1][0]
            assert x is not None and y is not None
            return x <= y  # the younger request has the later deadline
        return False

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        iv = self.iv
        pend: list[tuple[list[GuardAtom], tuple[int, ...], int]]
        if mode == 1:
            g = iv.not_above(0)
            pend = [(g, (self.right,), 0), (g, (self.left,), 1)]
        else:
            pend = [([], (), 0)]
        out: list[SymAlt] = []
        for g, req, m in pend:
            if not triggered:
                out.append(_alt(g, req, m))
                continue
            if iv.contains_zero:
                out.append(_alt(g, (*req, self.right), m))
            out.append(_alt(g, (*req, self.left), 1, (0,) if m == 0 else ()))
        return out


class UntilYoungest(Component):
    """``φ U_⟨a,∞) ψ`` (also untimed U and F): keeps the YOUNGEST request; a Büchi set.

    Accepting steps: those that end idle, or in which ψ held while pending.
    """

    kind = "U-youngest"

    def __init__(self, name: str, iv: Bounds, left: int, right: int) -> None:
        assert iv.hi is None
        timed = iv.lo > 0
        super().__init__(name, 1 if timed else 0, iv.lo if timed else 0)
        self.iv, self.left, self.right = iv, left, right

    def covers(self, a: LocalState, b: LocalState) -> bool:
        if a == b or a == self.initial():
            return True
        if self.nslots and a[0] == 1 and b[0] == 1:
            x, y = a[1][0], b[1][0]
            assert x is not None and y is not None
            return x >= y  # the older request reaches the lower bound first
        return False

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        iv = self.iv
        pend: list[tuple[list[GuardAtom], tuple[int, ...], int, bool]]
        if mode == 1:
            pend = [(iv.not_below(0), (self.right,), 0, True), ([], (self.left,), 1, False)]
            below = iv.below(0)
            if self.nslots and below is not None:
                pend.append((below, (self.left, self.right), 1, True))
        else:
            pend = [([], (), 0, False)]
        out: list[SymAlt] = []
        for g, req, m, held in pend:
            if not triggered:
                out.append(_alt(g, req, m, (), held or m == 0))
                continue
            if iv.contains_zero:
                out.append(_alt(g, (*req, self.right), m, (), held or m == 0))
            resets = (0,) if self.nslots else ()
            out.append(_alt(g, (*req, self.left), 1, resets, held))
        return out


# ---------------------------------------------------------------- R


class ReleaseComp(Component):
    """``φ R_I ψ`` with ``I = [0,b⟩/(0,b⟩`` (youngest request) or ``⟨a,∞)`` (oldest)."""

    kind = "R"

    def __init__(self, name: str, iv: Bounds, left: int, right: int) -> None:
        self.bounded = iv.hi is not None
        assert not self.bounded or iv.lo == 0
        timed = self.bounded or iv.lo > 0
        super().__init__(name, 1 if timed else 0, max(iv.constants()) if timed else 0)
        self.iv, self.left, self.right = iv, left, right

    def covers(self, a: LocalState, b: LocalState) -> bool:
        if a == b or a == self.initial():
            return True
        if self.nslots and a[0] == 1 and b[0] == 1:
            x, y = a[1][0], b[1][0]
            assert x is not None and y is not None
            return x >= y if self.bounded else x <= y
        return False

    def discharged(self, state: LocalState) -> bool:
        """Idle, or bounded (``G[0,b]``, ``φ R[0,b] ψ``) with an age at or past ``b``: no
        future event (strictly later) falls in the window any more."""
        if state == self.initial():
            return True
        if not (self.bounded and state[0] == 1):
            return False
        age = state[1][0]
        assert age is not None and self.iv.hi is not None
        return age >= self.iv.hi

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        iv = self.iv
        pend: list[tuple[list[GuardAtom], tuple[int, ...], int]] = []
        if mode == 1:
            if self.bounded:
                above = iv.above(0)
                assert above is not None
                pend = [(iv.not_above(0), (self.right,), 1), (above, (), 0)]
            elif self.nslots:
                below = iv.below(0)
                assert below is not None
                pend = [(below, (), 1), (iv.not_below(0), (self.right,), 1)]
            else:
                pend = [([], (self.right,), 1)]
        else:
            pend = [([], (), 0)]
        out: list[SymAlt] = []
        for g, req, m in pend:
            target, resets = m, cast(tuple[int, ...], ())
            if triggered:
                if iv.contains_zero:
                    req = (*req, self.right)
                target = 1
                if self.nslots and (self.bounded or m == 0):
                    resets = (0,)
            out.append(_alt(g, req, target, resets))
            if target == 1:
                out.append(_alt(g, (*req, self.left), 0))
        return out
