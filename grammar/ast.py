"""The MITL abstract syntax tree: intervals and formula nodes.

Every node is a frozen, slotted dataclass, so formulas are immutable values
that compare and hash structurally and can be shared freely.

The *core* language is what the semantics and the automata construction are
defined on: ``true``/``false``, atomic propositions, negation, conjunction,
disjunction, next, weak next, until and release. The *derived* operators
(``->``, ``<->``, ``F``, ``G``) stay what the user wrote, so printing gives
back the formula as it was entered; :func:`grammar.normal_forms.core`
rewrites them down to the core.

>>> from fractions import Fraction
>>> f = Eventually(Interval(Fraction(0), Fraction(50), True, True), Prop("green"))
>>> f.interval.contains(Fraction(50))
True
>>> f.interval.contains(Fraction(51))
False
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

from grammar.errors import IntervalError

__all__ = [
    "CHAIN_RUN",
    "FORMULA_TYPES",
    "FULL",
    "Always",
    "And",
    "BinaryNode",
    "BoolConst",
    "Eventually",
    "Formula",
    "Iff",
    "Implies",
    "Interval",
    "Next",
    "Not",
    "Or",
    "Prop",
    "Release",
    "TemporalBinary",
    "TemporalUnary",
    "Until",
    "WeakNext",
    "chain",
    "children",
    "flatten",
    "format_number",
]


@dataclass(frozen=True, slots=True)
class Interval:
    """A non-punctual interval of non-negative delays with exact bounds.

    ``hi`` is ``None`` for an unbounded interval, whose upper end is then
    open. MITL is non-punctual: ``0 <= lo < hi``.

    >>> Interval(Fraction(2), Fraction(5), False, True).contains(Fraction(2))
    False
    >>> Interval(Fraction(3), Fraction(3), True, True)
    Traceback (most recent call last):
    ...
    grammar.errors.IntervalError: punctual interval [3,3]: MITL needs lower bound < upper bound
    """

    lo: Fraction = Fraction(0)
    hi: Fraction | None = None
    lo_closed: bool = True
    hi_closed: bool = False

    def __post_init__(self) -> None:
        # Normalise the types so that Interval(0, 5) == Interval(Fraction(0), Fraction(5)).
        object.__setattr__(self, "lo", Fraction(self.lo))
        if self.hi is not None:
            object.__setattr__(self, "hi", Fraction(self.hi))
        problem = self.problem()
        if problem is not None:
            raise IntervalError(problem)

    def problem(self) -> str | None:
        """Why this interval is not a valid MITL interval, or ``None``."""
        text = self.ascii()
        if self.lo < 0:
            return f"negative lower bound in {text}: delays are non-negative"
        if self.hi is None:
            if self.hi_closed:
                return f"unbounded interval {text} cannot be closed at infinity"
            return None
        if self.hi < 0:
            return f"negative upper bound in {text}: delays are non-negative"
        if self.hi == self.lo:
            return f"punctual interval {text}: MITL needs lower bound < upper bound"
        if self.hi < self.lo:
            return (
                f"empty interval {text}: lower bound {_num(self.lo)} "
                f"exceeds upper bound {_num(self.hi)}"
            )
        return None

    @property
    def bounded(self) -> bool:
        """True when the upper bound is finite."""
        return self.hi is not None

    @property
    def is_full(self) -> bool:
        """True for ``[0, inf)``, the interval of an operator written without one."""
        return self.lo == 0 and self.lo_closed and self.hi is None

    @property
    def contains_zero(self) -> bool:
        """True when a delay of 0 lies in the interval."""
        return self.lo == 0 and self.lo_closed

    def contains(self, t: Fraction | int) -> bool:
        """Whether the delay ``t`` lies in the interval."""
        if t < self.lo or (t == self.lo and not self.lo_closed):
            return False
        if self.hi is None:
            return True
        return t < self.hi or (t == self.hi and self.hi_closed)

    def below(self, t: Fraction | int) -> bool:
        """Whether ``t`` is before the interval (too early to be in it)."""
        return t < self.lo or (t == self.lo and not self.lo_closed)

    def above(self, t: Fraction | int) -> bool:
        """Whether ``t`` is past the interval (too late to be in it, ever)."""
        if self.hi is None:
            return False
        return t > self.hi or (t == self.hi and not self.hi_closed)

    def constants(self) -> tuple[Fraction, ...]:
        """The finite bounds of the interval."""
        return (self.lo,) if self.hi is None else (self.lo, self.hi)

    def ascii(self) -> str:
        """The interval in ASCII, e.g. ``[0,inf)``."""
        left = "[" if self.lo_closed else "("
        if self.hi is None:
            return f"{left}{_num(self.lo)},inf)"
        right = "]" if self.hi_closed else ")"
        return f"{left}{_num(self.lo)},{_num(self.hi)}{right}"


def format_number(x: Fraction) -> str:
    """The exact decimal spelling of ``x``, or ``p/q`` when it has none.

    >>> format_number(Fraction(1, 10)), format_number(Fraction(50)), format_number(Fraction(1, 3))
    ('0.1', '50', '1/3')
    """
    if x.denominator == 1:
        return str(x.numerator)
    d, twos, fives = x.denominator, 0, 0
    while d % 2 == 0:
        d, twos = d // 2, twos + 1
    while d % 5 == 0:
        d, fives = d // 5, fives + 1
    if d != 1:
        return f"{x.numerator}/{x.denominator}"
    places = max(twos, fives)
    scaled = abs(x.numerator) * (10**places // x.denominator)
    digits = str(scaled).rjust(places + 1, "0")
    sign = "-" if x < 0 else ""
    return f"{sign}{digits[:-places]}.{digits[-places:]}"


_num = format_number

FULL = Interval()
"""``[0, inf)``: the interval of an operator written without one."""


# --------------------------------------------------------------------------- core


@dataclass(frozen=True, slots=True)
class BoolConst:
    """``true`` or ``false``."""

    value: bool


@dataclass(frozen=True, slots=True)
class Prop:
    """An atomic proposition, e.g. a region label such as ``green``."""

    name: str


@dataclass(frozen=True, slots=True)
class Not:
    """Negation ``!arg``."""

    arg: Formula


@dataclass(frozen=True, slots=True)
class And:
    """Conjunction ``left & right``."""

    left: Formula
    right: Formula


@dataclass(frozen=True, slots=True)
class Or:
    """Disjunction ``left | right``."""

    left: Formula
    right: Formula


@dataclass(frozen=True, slots=True)
class Next:
    """``X_I arg``: the next delay lies in ``I`` and ``arg`` holds at the next position."""

    interval: Interval
    arg: Formula


@dataclass(frozen=True, slots=True)
class WeakNext:
    """``WX_I arg``: the next delay is not in ``I``, or ``arg`` holds next (dual of X)."""

    interval: Interval
    arg: Formula


@dataclass(frozen=True, slots=True)
class Until:
    """``left U_I right`` (non-strict: ``left`` is required before the witness only)."""

    interval: Interval
    left: Formula
    right: Formula


@dataclass(frozen=True, slots=True)
class Release:
    """``left R_I right``, the dual of until: ``!(!left U_I !right)``."""

    interval: Interval
    left: Formula
    right: Formula


# ------------------------------------------------------------------------ derived


@dataclass(frozen=True, slots=True)
class Implies:
    """``left -> right``, derived: ``!left | right``."""

    left: Formula
    right: Formula


@dataclass(frozen=True, slots=True)
class Iff:
    """``left <-> right``, derived: ``(left -> right) & (right -> left)``."""

    left: Formula
    right: Formula


@dataclass(frozen=True, slots=True)
class Eventually:
    """``F_I arg``, derived: ``true U_I arg``."""

    interval: Interval
    arg: Formula


@dataclass(frozen=True, slots=True)
class Always:
    """``G_I arg``, derived: ``!F_I !arg``, i.e. ``false R_I arg``."""

    interval: Interval
    arg: Formula


Formula: TypeAlias = (
    BoolConst | Prop | Not | And | Or | Next | WeakNext | Until | Release
    | Implies | Iff | Eventually | Always
)
"""Any MITL formula node."""

FORMULA_TYPES = (
    BoolConst, Prop, Not, And, Or, Next, WeakNext, Until, Release, Implies, Iff, Eventually, Always
)
"""Every formula node type, for ``isinstance`` checks."""

TemporalUnary = (Next, WeakNext, Eventually, Always)
"""Node types with an interval and one operand ``arg``."""

TemporalBinary = (Until, Release)
"""Node types with an interval and two operands ``left``, ``right``."""

BinaryNode = (And, Or, Implies, Iff)
"""Boolean node types with two operands ``left``, ``right``."""


def children(f: Formula) -> tuple[Formula, ...]:
    """The direct subformulas of ``f``, left to right.

    >>> children(And(Prop("a"), Not(Prop("b"))))
    (Prop(name='a'), Not(arg=Prop(name='b')))
    """
    if isinstance(f, (BoolConst, Prop)):
        return ()
    if isinstance(f, (Not, Next, WeakNext, Eventually, Always)):
        return (f.arg,)
    return (f.left, f.right)


CHAIN_RUN = 16
"""The longest run of a flat chain that :func:`chain` builds left-deep."""


def chain(cls: type[And] | type[Or], operands: list[Formula]) -> Formula:
    """The tree the parser builds for the flat chain ``a & b & c ...`` (or ``|``).

    Up to :data:`CHAIN_RUN` operands it is left-deep, as the operator's left associativity
    reads it (``a & b & c`` is ``(a & b) & c``); a longer chain is split in halves, each
    built the same way, so that its depth grows with the logarithm of its length, not with
    the length: a flat conjunction of 219 terms is 18 deep (a leaf counts 1), not 219 (the
    same formula, since ``&`` and ``|`` are associative). The printers write such a tree
    back as the flat chain it came from.

    >>> chain(And, [Prop("a"), Prop("b"), Prop("c")]) == And(And(Prop("a"), Prop("b")), Prop("c"))
    True
    """
    n = len(operands)
    if n == 0:
        raise ValueError("a chain needs at least one operand")
    if n <= CHAIN_RUN:
        node = operands[0]
        for x in operands[1:]:
            node = cls(node, x)
        return node
    mid = n // 2
    return cls(chain(cls, operands[:mid]), chain(cls, operands[mid:]))


def flatten(f: And | Or) -> list[Formula]:
    """The operands of the maximal chain of ``f``'s operator at ``f``, left to right.

    >>> flatten(And(Prop("a"), And(Prop("b"), Or(Prop("c"), Prop("d")))))
    [Prop(name='a'), Prop(name='b'), Or(left=Prop(name='c'), right=Prop(name='d'))]
    """
    cls = type(f)
    out: list[Formula] = []
    stack: list[Formula] = [f]
    while stack:
        g = stack.pop()
        if type(g) is cls:
            assert isinstance(g, (And, Or))
            stack.append(g.right)
            stack.append(g.left)
        else:
            out.append(g)
    return out
