"""Exact numbers from user input: every bound, duration and coordinate of the planner is a Fraction.

Numbers come from decimal text (``"0.1"`` is 1/10 exactly), integers, Fractions or Decimals.
A binary float is refused unless the caller allows it: ``0.1`` as a float is not 1/10, and
a planner that silently rounds would plan against constants the user never wrote.

>>> exact("0.1"), exact(3), exact("5/2")
(Fraction(1, 10), Fraction(3, 1), Fraction(5, 2))
>>> exact(0.25, allow_float=True)
Fraction(1, 4)
>>> exact(0.1)
Traceback (most recent call last):
...
ValueError: value 0.1 is a float, which is not exact: pass the string '0.1' or Fraction(1, 10)

Every number is checked on its *text* before it becomes a Fraction (:func:`check_number`):
at most ``max_digits`` digits (in the mantissa; in each of ``p`` and ``q`` of ``p/q``) and an
exponent of at most ``max_exponent`` in magnitude. ``Fraction("1e-15000000")`` would build a
15-million-digit denominator in one uninterruptible step; here it is refused at once:

>>> exact("1e-15000000")
Traceback (most recent call last):
...
planner.logic.numbers.NumberBoundsError: value '1e-15000000' has an exponent of \
-15000000, over the limit of 1000 in magnitude
>>> check_number("1.25e3", "x", NumberBounds(max_digits=2))
Traceback (most recent call last):
...
planner.logic.numbers.NumberBoundsError: x '1.25e3' has 3 digits, over the limit of 2

Text is read with ASCII digits only (no ``"1_000"``, no other scripts' digits), so that what
was checked is what is converted.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction

__all__ = [
    "HARD_BOUNDS",
    "NumberBounds",
    "NumberBoundsError",
    "NumberLike",
    "check_number",
    "exact",
]

NumberLike = int | Fraction | Decimal | str
"""What the planner accepts as a number."""


@dataclass(frozen=True, slots=True)
class NumberBounds:
    """How long a number's text may be: its digits and the magnitude of its exponent.

    A number within bounds is at most ``10**(max_digits + max_exponent)`` in numerator and
    denominator, so converting it, and any arithmetic on a few of them, costs microseconds.
    """

    max_digits: int = 1000
    max_exponent: int = 1000


HARD_BOUNDS = NumberBounds()
"""The planner's own ceiling, applied to every number :func:`exact` reads (a service may
apply tighter bounds at its boundary with :func:`check_number`)."""


class NumberBoundsError(ValueError):
    """A number whose text is over a bound; ``bound`` names it, ``limit`` is its value."""

    def __init__(self, message: str, *, bound: str, limit: int) -> None:
        super().__init__(message)
        self.bound = bound
        self.limit = limit

    def __reduce__(self) -> tuple[object, ...]:
        # Picklable (errors cross process boundaries in the service's worker pools).
        return (_bounds_error, (self.args[0], self.bound, self.limit))


def _bounds_error(message: str, bound: str, limit: int) -> NumberBoundsError:
    return NumberBoundsError(message, bound=bound, limit=limit)


# The numbers read from text: a sign, then a ratio p/q or a decimal with an optional
# exponent, in ASCII digits (Fraction() would also take "1_000" and other scripts' digits).
_RATIO = re.compile(r"\s*([+-]?)([0-9]+)/([0-9]+)\s*\Z")
_DECIMAL = re.compile(
    r"\s*([+-]?)(?=[0-9]|\.[0-9])([0-9]*)(?:\.([0-9]*))?(?:[eE]([+-]?[0-9]+))?\s*\Z"
)
_LOG10_2 = math.log10(2)


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 40 else repr(text[:24]) + f"… ({len(text)} characters)"


def check_number(x: object, what: str = "value", bounds: NumberBounds = HARD_BOUNDS) -> None:
    """Raise :class:`NumberBoundsError` when ``x`` is over ``bounds``; cost: linear in its text.

    Text that is not a number at all passes here (:func:`exact` then says so).

    >>> check_number("0.1"), check_number(10**5, "n", NumberBounds(max_digits=6))
    (None, None)
    >>> check_number("9" * 5000, "bound")
    Traceback (most recent call last):
    ...
    planner.logic.numbers.NumberBoundsError: bound '999999999999999999999999'… (5000 characters) \
has 5000 digits, over the limit of 1000
    """
    limit_d, limit_e = bounds.max_digits, bounds.max_exponent
    if isinstance(x, bool):
        return
    if isinstance(x, int):
        # Digits from the bit length: no conversion to text (itself quadratic).
        if x.bit_length() * _LOG10_2 > limit_d + 1 or len(str(abs(x))) > limit_d:
            raise NumberBoundsError(
                f"{what} has more than {limit_d} digits, over the limit of {limit_d}",
                bound="max_digits", limit=limit_d)
        return
    if isinstance(x, float):
        x = repr(x)  # the shortest decimal that reads back as x: at most 17 digits
    elif isinstance(x, Decimal):
        if not x.is_finite():
            return
        x = str(x)
    if not isinstance(x, str):
        return
    m = _RATIO.match(x)
    if m is not None:
        for part in m.groups()[1:]:
            if len(part) > limit_d:
                raise NumberBoundsError(
                    f"{what} {_shown(x)} has a {len(part)}-digit term, over the limit of "
                    f"{limit_d} digits", bound="max_digits", limit=limit_d)
        return
    m = _DECIMAL.match(x)
    if m is None:
        return
    whole, frac, exp = m.group(2), m.group(3) or "", m.group(4)
    digits = len(whole) + len(frac)
    if digits > limit_d:
        raise NumberBoundsError(
            f"{what} {_shown(x)} has {digits} digits, over the limit of {limit_d}",
            bound="max_digits", limit=limit_d)
    if exp is not None:
        e = exp.lstrip("+-")
        if len(e) > 24 or int(e) > limit_e:
            shown = exp if len(exp) <= 24 else exp[:24] + "…"
            raise NumberBoundsError(
                f"{what} {_shown(x)} has an exponent of {shown}, over the limit of {limit_e} "
                "in magnitude", bound="max_exponent", limit=limit_e)


def exact(
    x: object,
    what: str = "value",
    *,
    error: type[Exception] = ValueError,
    allow_float: bool = False,
) -> Fraction:
    """``x`` as an exact Fraction; ``what`` names it in the message of ``error``.

    With ``allow_float``, a float is read from its shortest decimal spelling
    (``0.1`` becomes 1/10), which is what a JSON number written as ``0.1`` means.
    A number over :data:`HARD_BOUNDS` raises :class:`NumberBoundsError` (a ``ValueError``)
    before any conversion, or ``error`` when that is a subclass of it.
    """
    if isinstance(x, bool):
        raise error(f"{what} {x!r} is a bool, not a number")
    if not isinstance(x, Fraction):
        try:
            check_number(x, what)
        except NumberBoundsError as exc:
            if error in (ValueError, NumberBoundsError):
                raise
            raise error(str(exc)) from None
    if isinstance(x, float):
        if x != x or x in (float("inf"), float("-inf")):
            raise error(f"{what} {x!r} is not a finite number")
        value = Fraction(repr(x))
        if allow_float:
            return value
        raise error(
            f"{what} {x!r} is a float, which is not exact: pass the string '{x!r}' or "
            f"Fraction({value.numerator}, {value.denominator})"
        )
    if isinstance(x, Decimal):
        if not x.is_finite():
            raise error(f"{what} {x!r} is not a finite number")
        return Fraction(x)
    if isinstance(x, (int, Fraction)):
        return Fraction(x)
    if isinstance(x, str):
        parsed = _from_text(x)
        if parsed is None:
            raise error(f"{what} {_shown(x)} is not a number")
        return parsed
    raise error(f"{what} {x!r} has type {type(x).__name__}; use int, Fraction or a decimal string")


def _from_text(text: str) -> Fraction | None:
    """The Fraction ``text`` spells (checked by :func:`check_number` first), or ``None``."""
    m = _RATIO.match(text)
    if m is not None:
        sign, p, q = m.groups()
        if int(q) == 0:
            return None
        return Fraction(-int(p) if sign == "-" else int(p), int(q))
    m = _DECIMAL.match(text)
    if m is None:
        return None
    sign, whole, frac, exp = m.group(1), m.group(2), m.group(3) or "", m.group(4)
    n = int(whole + frac)
    shift = (int(exp) if exp else 0) - len(frac)
    value = Fraction(n * 10**shift) if shift >= 0 else Fraction(n, 10**-shift)
    return -value if sign == "-" else value
