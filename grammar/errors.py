"""Errors of the MITL front end: one root, :class:`FormulaError`, and specific subclasses.

Every error that can carry a position does: ``line`` and ``column`` (1-based),
and an ``excerpt``, the offending line with a caret under the column.
"""

from __future__ import annotations

__all__ = [
    "FormulaError",
    "FormulaNumberTooLongError",
    "FormulaSyntaxError",
    "FormulaTooDeepError",
    "FormulaTooLongError",
    "IntervalError",
    "excerpt",
]


def excerpt(text: str, line: int, column: int, width: int = 72) -> str:
    """The ``line``-th line of ``text`` (1-based) with a caret under ``column``.

    Long lines are cut to a window of ``width`` characters around the column.

    >>> print(excerpt("p & & q", 1, 5))
    p & & q
        ^
    """
    lines = text.splitlines() or [""]
    src = lines[min(max(line, 1), len(lines)) - 1]
    col = max(column, 1) - 1
    start = 0
    if len(src) > width:
        start = max(0, min(col - width // 2, len(src) - width))
        src = src[start : start + width]
        if start > 0:
            src = "…" + src[1:]
        if start + width < len(lines[min(max(line, 1), len(lines)) - 1]):
            src = src[:-1] + "…"
    return f"{src}\n{' ' * (col - start)}^"


def _restore(cls: type[BaseException], args: tuple[object, ...], state: dict[str, object]) -> (
    BaseException
):
    """Rebuild a pickled error without calling its keyword-only constructor."""
    obj = cls.__new__(cls)
    BaseException.__init__(obj, *args)
    obj.__dict__.update(state)
    return obj


class FormulaError(ValueError):
    """Root of every error raised for a formula that cannot be accepted.

    ``line``/``column`` are 1-based and ``None`` when the error has no single position.
    """

    def __init__(
        self,
        message: str,
        *,
        line: int | None = None,
        column: int | None = None,
        excerpt: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.line = line
        self.column = column
        self.excerpt = excerpt

    def __reduce__(self) -> tuple[object, ...]:
        # Picklable (errors cross process boundaries in the service's worker pools).
        return (_restore, (type(self), self.args, self.__dict__))

    def __str__(self) -> str:
        where = f" at line {self.line}, column {self.column}" if self.line is not None else ""
        text = f"{self.message}{where}"
        if self.excerpt:
            text += "\n" + self.excerpt
        return text


class FormulaSyntaxError(FormulaError):
    """The text is not a formula: an unexpected character or token, or a missing one.

    ``expected`` lists, in readable form, what would have been accepted at the position.
    """

    def __init__(
        self,
        message: str,
        *,
        line: int,
        column: int,
        excerpt: str,
        expected: tuple[str, ...] = (),
    ) -> None:
        super().__init__(message, line=line, column=column, excerpt=excerpt)
        self.expected = expected


class IntervalError(FormulaError):
    """An interval that MITL does not allow: punctual, empty, negative, or closed at infinity."""


class FormulaTooLongError(FormulaError):
    """The formula text is longer than the configured limit."""


class FormulaTooDeepError(FormulaError):
    """The formula nests deeper than the configured limit."""


class FormulaNumberTooLongError(FormulaError):
    """A number literal with more digits than the configured limit (refused before conversion)."""
