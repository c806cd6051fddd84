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
"""

from __future__ import annotations

from decimal import Decimal
from fractions import Fraction

__all__ = ["NumberLike", "exact"]

NumberLike = int | Fraction | Decimal | str
"""What the planner accepts as a number."""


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
    """
    if isinstance(x, bool):
        raise error(f"{what} {x!r} is a bool, not a number")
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
        try:
            return Fraction(x.strip())
        except (ValueError, ZeroDivisionError):
            raise error(f"{what} {x!r} is not a number") from None
    raise error(f"{what} {x!r} has type {type(x).__name__}; use int, Fraction or a decimal string")
