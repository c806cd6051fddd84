"""Components with groups of requests: ``G_⟨a,b⟩`` and ``F_⟨a,b⟩`` for 0 < a < b < ∞.

* :class:`GWindows`: ``G_⟨a,b⟩ φ`` with merged windows (deterministic),
  at most ⌈b/(b−a)⌉ windows, two clocks each;
* :class:`FGroups`: ``F_⟨a,b⟩ φ`` in dense time, at most 2⌈b/(b−a)⌉
  nondeterministic groups, two clocks each (the explicit TBA);
* :class:`FLattice`: ``F_⟨a,b⟩ φ`` deterministic and concrete (the network).

>>> g = GWindows("G[1,2] p", Bounds(1, 2, True, True), 0)
>>> g.nslots, FGroups("F[1,2] p", Bounds(1, 2, True, True), 0).nslots
(4, 8)
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from fractions import Fraction
from typing import cast

from planner.automata.components import (
    Age,
    Bounds,
    Component,
    ConcreteAlt,
    GuardAtom,
    LocalState,
    SymAlt,
    _alt,
)

__all__ = ["FGroups", "FLattice", "GWindows"]


def _ring(mode: Hashable) -> tuple[int, int]:
    return cast(tuple[int, int], mode)


# ---------------------------------------------------------------- ring buffers of groups


class _Groups(Component):
    """Shared machinery: a ring buffer of at most ``k`` groups, two slots per group.

    A mode is ``(start, count)``; group ``i`` (0 = oldest) uses slots
    ``2r, 2r+1`` with ``r = (start + i) mod k``: slot ``2r`` is the age of its
    first request, ``2r+1`` of its last. Groups are only dropped oldest first and
    added youngest last, so the ring needs no clock copies.
    """

    def __init__(self, name: str, iv: Bounds, arg: int, k: int) -> None:
        assert iv.hi is not None and 0 < iv.lo < iv.hi
        super().__init__(name, 2 * k, iv.hi)
        self.iv, self.arg, self.k = iv, arg, k
        self.gap = iv.hi - iv.lo

    def initial_mode(self) -> Hashable:
        return (0, 0)

    def _slots(self, mode: Hashable, i: int) -> tuple[int, int]:
        start, _count = _ring(mode)
        r = (start + i) % self.k
        return 2 * r, 2 * r + 1

    def active_slots(self, mode: Hashable) -> tuple[int, ...]:
        _start, count = _ring(mode)
        return tuple(s for i in range(count) for s in self._slots(mode, i))

    def _drop(self, mode: Hashable, p: int) -> tuple[int, int]:
        start, count = _ring(mode)
        return ((start + p) % self.k, count - p) if count > p else (0, 0)

    def _open(self, mode: Hashable) -> tuple[tuple[int, int], tuple[int, ...]]:
        start, count = _ring(mode)
        f, l_ = self._slots(mode, count)
        return (start, count + 1), (f, l_)

    def mode_name(self, mode: Hashable) -> str:
        start, count = _ring(mode)
        return f"{count}@{start}"

    def _concrete(self, state: LocalState, triggered: bool) -> tuple[ConcreteAlt, ...]:
        # Concrete states are rotated to start 0: the ring position only matters to the
        # timed automaton (which cannot copy clocks), not to the semantics.
        return tuple(
            ConcreteAlt(alt.req, self._canonical(alt.state), alt.accepting)
            for alt in super()._concrete(state, triggered)
        )

    def _canonical(self, state: LocalState) -> LocalState:
        mode, ages = state
        start, count = _ring(mode)
        if start == 0:
            return state
        rot = 2 * start
        return ((0, count), ages[rot:] + ages[:rot])

    def mode_bound(self) -> int:
        return self.k * self.k + 1


class GWindows(_Groups):
    """``G_⟨a,b⟩ φ``, 0 < a < b < ∞: merged windows, at most ⌈b/(b−a)⌉ (2 clocks each)."""

    kind = "G-windows"

    def __init__(self, name: str, iv: Bounds, arg: int) -> None:
        assert iv.hi is not None
        super().__init__(name, iv, arg, math.ceil(Fraction(iv.hi, iv.hi - iv.lo)))
        join_eq = iv.lo_closed or iv.hi_closed
        self.join_op, self.open_op = ("<=", ">") if join_eq else ("<", ">=")

    def windows(self, state: LocalState) -> list[tuple[Age, bool, Age, bool]]:
        """The future delays τ > 0 at which φ is required, as disjoint intervals.

        Group ``(f, l)`` needs φ at ``τ`` with ``f + τ`` not below and ``l + τ``
        not above the interval: ``τ ∈ ⟨lo − f, hi − l⟩``, clipped to ``τ > 0``.
        """
        iv = self.iv
        assert iv.hi is not None
        mode, ages = state
        out: list[tuple[Age, bool, Age, bool]] = []
        for i in range(_ring(mode)[1]):
            fs, ls = self._slots(mode, i)
            f, l_ = ages[fs], ages[ls]
            assert f is not None and l_ is not None
            lo, lo_closed = iv.lo - f, iv.lo_closed
            if lo <= 0:
                lo, lo_closed = 0, False
            hi, hi_closed = iv.hi - l_, iv.hi_closed
            if hi < lo or (hi == lo and not (lo_closed and hi_closed)):
                continue
            out.append((lo, lo_closed, hi, hi_closed))
        return out

    def covers(self, a: LocalState, b: LocalState) -> bool:
        """``a`` covers ``b`` when every time ``a`` needs φ, ``b`` needs it too.

        The windows are exactly the union of the request windows, and future
        triggers add the same windows to both, so this is a simulation.
        """
        if a == b:
            return True
        wb = self.windows(b)
        for lo, lc, hi, hc in self.windows(a):
            if not any(
                (blo < lo or (blo == lo and (blc or not lc)))
                and (bhi > hi or (bhi == hi and (bhc or not hc)))
                for blo, blc, bhi, bhc in wb
            ):
                return False
        return True

    def discharged(self, state: LocalState) -> bool:
        """No window left in the future: φ is required at no later event."""
        return not self.windows(state)

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        iv = self.iv
        _start, n = _ring(mode)
        out: list[SymAlt] = []
        for p in range(n + 1):  # the p oldest windows are past b: dropped
            for q in range(n - p + 1):  # the next q are inside: need φ; the rest not yet
                guard: list[GuardAtom] = []
                for i in range(n):
                    f, l_ = self._slots(mode, i)
                    if i < p:
                        g = iv.above(l_)
                    elif i < p + q:
                        g = iv.not_below(f) + iv.not_above(l_)
                    else:
                        g = iv.below(f)
                    assert g is not None
                    guard += g
                req = (self.arg,) if q else ()
                rest = self._drop(mode, p)
                if not triggered:
                    out.append(_alt(guard, req, rest))
                    continue
                if rest[1]:
                    _f, last = self._slots(rest, rest[1] - 1)
                    out.append(_alt([*guard, (last, self.join_op, self.gap)], req, rest, (last,)))
                    if rest[1] < self.k:
                        new, resets = self._open(rest)
                        out.append(_alt([*guard, (last, self.open_op, self.gap)], req, new, resets))
                else:
                    new, resets = self._open(rest)
                    out.append(_alt(guard, req, new, resets))
        return out


class FGroups(_Groups):
    """``F_⟨a,b⟩ φ``, 0 < a < b < ∞, dense time: ≤ 2⌈b/(b−a)⌉ nondeterministic groups.

    A trigger may join the youngest group while the windows of all its requests
    still intersect (age of its first request < b − a, or = with both ends
    closed) or open a new group; a group is discharged when φ holds, the age of
    its last request is not below the interval and that of its first not above.
    """

    kind = "F-groups"

    def __init__(self, name: str, iv: Bounds, arg: int) -> None:
        assert iv.hi is not None
        super().__init__(name, iv, arg, 2 * math.ceil(Fraction(iv.hi, iv.hi - iv.lo)))
        self.join_op = "<=" if (iv.lo_closed and iv.hi_closed) else "<"

    def windows(self, state: LocalState) -> list[tuple[Age, bool, Age, bool]]:
        """Per group, oldest first: the future delays τ > 0 at which φ discharges it."""
        iv = self.iv
        assert iv.hi is not None
        mode, ages = state
        out: list[tuple[Age, bool, Age, bool]] = []
        for i in range(_ring(mode)[1]):
            fs, ls = self._slots(mode, i)
            f, l_ = ages[fs], ages[ls]
            assert f is not None and l_ is not None
            lo, lo_closed = iv.lo - l_, iv.lo_closed
            if lo <= 0:
                lo, lo_closed = 0, False
            out.append((lo, lo_closed, iv.hi - f, iv.hi_closed))
        return out

    def covers(self, a: LocalState, b: LocalState) -> bool:
        """``a`` covers ``b`` when it has at most as many groups and, matched from the
        youngest, each of its discharge windows contains the one of ``b``: every
        discharge, join or opening of ``b`` can then be matched by ``a``."""
        if a == b:
            return True
        wa, wb = self.windows(a), self.windows(b)
        if len(wa) > len(wb):
            return False
        for (lo, lc, hi, hc), (blo, blc, bhi, bhc) in zip(
            reversed(wa), reversed(wb), strict=False
        ):
            if blo < lo or (blo == lo and blc and not lc):
                return False
            if bhi > hi or (bhi == hi and bhc and not hc):
                return False
        return True

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        iv = self.iv
        _start, n = _ring(mode)
        out: list[SymAlt] = []
        for p in range(n + 1):  # discharge the p oldest groups (p = 0: no φ needed)
            guard: list[GuardAtom] = []
            for i in range(n):
                f, l_ = self._slots(mode, i)
                guard += iv.not_above(f)
                if p:
                    g = iv.not_below(l_) if i < p else iv.below(l_)
                    assert g is not None
                    guard += g
            req = (self.arg,) if p else ()
            rest = self._drop(mode, p)
            if not triggered:
                out.append(_alt(guard, req, rest))
                continue
            if rest[1]:
                first, last = self._slots(rest, rest[1] - 1)
                out.append(_alt([*guard, (first, self.join_op, self.gap)], req, rest, (last,)))
            if rest[1] < self.k:
                new, resets = self._open(rest)
                out.append(_alt(guard, req, new, resets))
        return out


# ---------------------------------------------------------------- F on the lattice


class FLattice(Component):
    """``F_⟨a,b⟩ φ``, 0 < a < b < ∞, concrete and deterministic (exact on any word).

    State: the age ``A`` of the oldest active request (age not below a), and the
    ages ``W`` of the waiting requests (age below a), oldest first. φ now with
    ``A`` within b discharges every active request; ``A`` past b rejects. The
    state space is finite on a time lattice (at most a/g waiting ages).
    :attr:`symbolic` is the dense-time :class:`FGroups` used for the explicit TBA.
    """

    kind = "F-lattice"

    def __init__(self, name: str, iv: Bounds, arg: int) -> None:
        assert iv.hi is not None
        super().__init__(name, 0, iv.hi)
        self.iv, self.arg = iv, arg
        self.symbolic = FGroups(name, iv, arg)

    def initial(self) -> LocalState:
        return (None, ())

    def advance(self, state: LocalState, delay: Age) -> LocalState:
        a, w = state
        if delay == 0 or (a is None and not w):
            return state
        cap, top = self.cap, self.max_const
        a2 = None if a is None else (cap if a + delay > top else a + delay)  # type: ignore[operator]
        return (a2, tuple(x + delay for x in w if x is not None))

    def covers(self, a: LocalState, b: LocalState) -> bool:
        """``a`` covers ``b`` when its requests are a subset of those of ``b``."""
        (x, wa), (y, wb) = a, b
        if x is not None and (y is None or x > y):  # type: ignore[operator]
            return False
        return set(wa) <= set(wb)

    def _concrete(self, state: LocalState, triggered: bool) -> tuple[ConcreteAlt, ...]:
        a, w = state
        iv = self.iv
        act: Age | None = a  # type: ignore[assignment]
        wait = tuple(x for x in w if x is not None and iv.is_below(x))
        for x in w:
            if x is not None and not iv.is_below(x):
                act = x if act is None or x > act else act
        if act is not None and iv.is_above(act):
            return ()
        if act is not None and act > self.max_const:
            act = self.cap
        wait2: tuple[Age | None, ...] = (*wait, 0) if triggered else wait
        out = [ConcreteAlt((), (act, wait2), False)]
        if act is not None:
            out.append(ConcreteAlt((self.arg,), (None, wait2), False))
        return tuple(out)

    def _alternatives(self, mode: Hashable, triggered: bool) -> list[SymAlt]:
        raise TypeError("FLattice is concrete only: use .symbolic for the explicit TBA")

    def mode_name(self, mode: Hashable) -> str:
        return str(mode)
