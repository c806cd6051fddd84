"""Timed words: exact, validated values for the semantics to read.

A timed word is a sequence ``(σ0,τ0)(σ1,τ1)…`` of letters ``σ`` (frozensets of
proposition names) and times ``τ`` with ``τ0 = 0`` and ``τ`` strictly increasing.

* :class:`LassoWord` is an infinite word ``u·v^ω``: positions ``0..n-1`` are
  stored; positions ``loop_start..n-1`` repeat forever, copy ``c`` of loop
  position ``p`` at time ``times[p] + c·period``.
* :class:`FiniteWord` is a finite prefix ``(σ0,τ0)…(σ(n-1),τ(n-1))`` (n ≥ 1).

Times are exact :class:`~fractions.Fraction` values. The constructors accept
``int``, ``Fraction``, ``decimal.Decimal`` and numeric strings (``"2.5"``,
``"5/2"``); ``float`` is always refused (``0.1`` is not one tenth), and so is
``bool``. Letters are sets, frozensets, lists or tuples of proposition names;
a bare string is refused (``"blue"`` would otherwise read as ``{"b","l","u","e"}``).
Every problem is reported as :class:`~planner.errors.WordError` with the index.

>>> w = LassoWord.from_pairs([({"a"}, 0), (set(), "2.5")], [({"b"}, 5)], period=3)
>>> w.time_at(4), sorted(w.letter_at(4))
(Fraction(11, 1), ['b'])
>>> LassoWord.from_delays([({"a"}, 1)], [({"b"}, 2), ((), 3)]) == LassoWord(
...     ({"a"}, {"b"}, ()), (0, 1, 3), loop_start=1, period=5)
True
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction

from planner.errors import WordError
from planner.logic.numbers import exact

__all__ = ["FiniteWord", "LassoWord", "Letter", "LetterLike", "TimeLike", "as_letter", "as_time"]

Letter = frozenset[str]
"""A letter: the set of propositions that hold at a position."""

TimeLike = int | Fraction | Decimal | str
"""What the constructors accept as a time or a delay."""

LetterLike = frozenset[str] | set[str] | list[str] | tuple[str, ...]
"""What the constructors accept as a letter."""


def as_time(x: object, what: str = "time") -> Fraction:
    """``x`` as an exact Fraction; ``what`` names it in the error message.

    >>> as_time("0.1"), as_time(3), as_time("1/3")
    (Fraction(1, 10), Fraction(3, 1), Fraction(1, 3))
    >>> as_time(0.1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    planner.errors.WordError: time 0.1 is a float, which is not exact: pass the string '0.1' ...
    """
    return exact(x, what, error=WordError)


def as_letter(x: object, what: str = "letter") -> Letter:
    """``x`` as a letter (a frozenset of proposition names).

    >>> sorted(as_letter(["b", "a"]))
    ['a', 'b']
    >>> as_letter("blue")
    Traceback (most recent call last):
    ...
    planner.errors.WordError: letter 'blue' is a string; write {'blue'} for a single proposition
    """
    if isinstance(x, str):
        raise WordError(f"{what} {x!r} is a string; write {{{x!r}}} for a single proposition")
    if not isinstance(x, (set, frozenset, list, tuple)):
        raise WordError(f"{what} {x!r} has type {type(x).__name__}; use a set of names")
    for name in x:
        if not isinstance(name, str) or not name:
            raise WordError(f"{what} {x!r} contains {name!r}, not a proposition name")
    return frozenset(x)


def _letters(letters: Iterable[object]) -> tuple[Letter, ...]:
    return tuple(as_letter(s, f"letter {i}") for i, s in enumerate(letters))


def _times(times: Iterable[object], n: int) -> tuple[Fraction, ...]:
    ts = tuple(as_time(t, f"time {i}") for i, t in enumerate(times))
    if len(ts) != n:
        raise WordError(f"{n} letters but {len(ts)} times")
    if n == 0:
        raise WordError("a timed word needs at least one position")
    if ts[0] != 0:
        raise WordError(f"time 0 is {ts[0]}, but a timed word starts at time 0")
    for i in range(1, n):
        if ts[i] <= ts[i - 1]:
            raise WordError(
                f"time {i} is {ts[i]}, not after time {i - 1} = {ts[i - 1]}: "
                "times must be strictly increasing"
            )
    return ts


def _unpair(pairs: Iterable[object], kind: str) -> tuple[list[object], list[object]]:
    letters: list[object] = []
    values: list[object] = []
    for i, pair in enumerate(pairs):
        if not isinstance(pair, (tuple, list)) or len(pair) != 2:
            raise WordError(f"{kind} entry {i} is {pair!r}, not a (letter, number) pair")
        letters.append(pair[0])
        values.append(pair[1])
    return letters, values


@dataclass(frozen=True, slots=True)
class LassoWord:
    """An infinite timed word ``u·v^ω``: a prefix and a loop repeated every ``period``.

    ``letters[i]`` and ``times[i]`` for the stored positions ``0..n-1``; positions
    ``loop_start..n-1`` are the loop. Requires ``times[0] == 0``, strictly increasing
    times and ``period > times[n-1] - times[loop_start]``, so that time strictly
    increases into the next copy of the loop (and diverges: every lasso is non-Zeno).

    >>> w = LassoWord([{"p"}, set()], [0, 1], loop_start=1, period=2)
    >>> [w.time_at(k) for k in range(4)]
    [Fraction(0, 1), Fraction(1, 1), Fraction(3, 1), Fraction(5, 1)]
    >>> LassoWord([set(), set()], [0, 3], loop_start=0, period=3)
    Traceback (most recent call last):
    ...
    planner.errors.WordError: period 3 must exceed times[1] - times[0] = 3, the span of the loop
    """

    letters: tuple[Letter, ...]
    times: tuple[Fraction, ...]
    loop_start: int
    period: Fraction

    def __init__(
        self,
        letters: Sequence[LetterLike],
        times: Sequence[TimeLike],
        loop_start: int,
        period: TimeLike,
    ) -> None:
        ls = _letters(letters)
        ts = _times(times, len(ls))
        n = len(ls)
        if isinstance(loop_start, bool) or not isinstance(loop_start, int):
            raise WordError(f"loop_start {loop_start!r} is not an int")
        if not 0 <= loop_start < n:
            raise WordError(f"loop_start {loop_start} is not a position of the word (0..{n - 1})")
        per = as_time(period, "period")
        span = ts[n - 1] - ts[loop_start]
        if per <= span:
            raise WordError(
                f"period {per} must exceed times[{n - 1}] - times[{loop_start}] = {span}, "
                "the span of the loop"
            )
        object.__setattr__(self, "letters", ls)
        object.__setattr__(self, "times", ts)
        object.__setattr__(self, "loop_start", loop_start)
        object.__setattr__(self, "period", per)

    @classmethod
    def from_pairs(
        cls,
        prefix: Sequence[tuple[LetterLike, TimeLike]],
        loop: Sequence[tuple[LetterLike, TimeLike]],
        period: TimeLike,
    ) -> LassoWord:
        """The word ``prefix · loop^ω`` from (letter, time) pairs; ``loop`` is non-empty."""
        if not loop:
            raise WordError("the loop of a lasso word needs at least one position")
        letters, times = _unpair([*prefix, *loop], "word")
        return cls(letters, times, len(prefix), period)  # type: ignore[arg-type]

    @classmethod
    def from_delays(
        cls,
        prefix: Sequence[tuple[LetterLike, TimeLike]],
        loop: Sequence[tuple[LetterLike, TimeLike]],
    ) -> LassoWord:
        """The word from (letter, delay to the next position) pairs; all delays > 0.

        The first position is at time 0. The delay of the last loop entry leads
        back to the first loop position of the next copy, so the period is the
        sum of the loop's delays.

        >>> LassoWord.from_delays([], [({"p"}, 1)]).period
        Fraction(1, 1)
        """
        if not loop:
            raise WordError("the loop of a lasso word needs at least one position")
        letters, delays = _unpair([*prefix, *loop], "word")
        ds = [as_time(d, f"delay {i}") for i, d in enumerate(delays)]
        for i, d in enumerate(ds):
            if d <= 0:
                raise WordError(f"delay {i} is {d}: delays must be positive")
        times = [Fraction(0)]
        for d in ds[:-1]:
            times.append(times[-1] + d)
        return cls(letters, times, len(prefix), sum(ds[len(prefix) :], Fraction(0)))  # type: ignore[arg-type]

    def __len__(self) -> int:
        """The number of stored positions ``n`` (prefix plus one copy of the loop)."""
        return len(self.letters)

    @property
    def loop_length(self) -> int:
        """The number of positions in the loop."""
        return len(self.letters) - self.loop_start

    def position(self, k: int) -> int:
        """The stored position that unrolled position ``k`` (any k ≥ 0) is a copy of."""
        if k < len(self.letters):
            return k
        return self.loop_start + (k - self.loop_start) % self.loop_length

    def time_at(self, k: int) -> Fraction:
        """The time of unrolled position ``k``."""
        if k < len(self.letters):
            return self.times[k]
        c, r = divmod(k - self.loop_start, self.loop_length)
        return self.times[self.loop_start + r] + c * self.period

    def letter_at(self, k: int) -> Letter:
        """The letter of unrolled position ``k``."""
        return self.letters[self.position(k)]

    def delay_after(self, i: int) -> Fraction:
        """The delay from stored position ``i`` to its successor."""
        return self.time_at(i + 1) - self.times[i]

    def prefix(self, m: int) -> FiniteWord:
        """The finite word of the first ``m`` ≥ 1 unrolled positions."""
        ks = range(m)
        return FiniteWord([self.letter_at(k) for k in ks], [self.time_at(k) for k in ks])

    def propositions(self) -> frozenset[str]:
        """Every proposition that occurs in some letter."""
        return frozenset().union(*self.letters)


@dataclass(frozen=True, slots=True)
class FiniteWord:
    """A finite timed word (n ≥ 1 positions): what has been observed of a run so far.

    >>> FiniteWord.from_delays([{"p"}, set(), {"q"}], [5, "2.5"]).times
    (Fraction(0, 1), Fraction(5, 1), Fraction(15, 2))
    """

    letters: tuple[Letter, ...]
    times: tuple[Fraction, ...]

    def __init__(self, letters: Sequence[LetterLike], times: Sequence[TimeLike]) -> None:
        ls = _letters(letters)
        object.__setattr__(self, "letters", ls)
        object.__setattr__(self, "times", _times(times, len(ls)))

    @classmethod
    def from_pairs(cls, pairs: Sequence[tuple[LetterLike, TimeLike]]) -> FiniteWord:
        """The word from (letter, time) pairs."""
        letters, times = _unpair(pairs, "word")
        return cls(letters, times)  # type: ignore[arg-type]

    @classmethod
    def from_delays(cls, letters: Sequence[LetterLike], delays: Sequence[TimeLike]) -> FiniteWord:
        """The word from its letters and the ``len(letters) - 1`` positive delays between them."""
        if len(delays) != len(letters) - 1:
            raise WordError(
                f"{len(letters)} letters need {len(letters) - 1} delays, not {len(delays)}"
            )
        times = [Fraction(0)]
        for i, d in enumerate(delays):
            dd = as_time(d, f"delay {i}")
            if dd <= 0:
                raise WordError(f"delay {i} is {dd}: delays must be positive")
            times.append(times[-1] + dd)
        return cls(letters, times)

    def __len__(self) -> int:
        return len(self.letters)
