"""A timed run of the WTS: a prefix of visits, then a cycle repeated forever.

A :class:`Visit` is the object being in a region at a time (Definition 1 of
the paper holds at that instant). The run's *timed word* reads the labels of
the regions at the visit times; the cycle repeats every ``period`` seconds.

>>> from fractions import Fraction as Fr
>>> def v(r, t, labels=()): return Visit(r, Fr(t), frozenset(labels), (Fr(0), Fr(0), Fr(0)))
>>> run = TimedRun(prefix=(v(1, 0), v(2, 5)), cycle=(v(3, 10, {"goal"}), v(2, 15)), period=Fr(10))
>>> [(x.region, str(x.time)) for x in run.unrolled(1)]
[(1, '0'), (2, '5'), (3, '10'), (2, '15'), (3, '20'), (2, '25')]
>>> word = run.word()
>>> len(word), word.loop_start, word.period
(4, 2, Fraction(10, 1))
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from fractions import Fraction

from planner.errors import WordError
from planner.logic.words import LassoWord

__all__ = ["TimedRun", "Visit"]


@dataclass(frozen=True, slots=True)
class Visit:
    """The object in ``region`` at ``time`` (s); ``center`` is the region's centre (m)."""

    region: int
    time: Fraction
    labels: frozenset[str]
    center: tuple[Fraction, Fraction, Fraction]


@dataclass(frozen=True, slots=True)
class TimedRun:
    """``prefix`` then ``cycle`` forever; copy ``k`` of the cycle is shifted by ``k * period``.

    The first visit is at time 0; times strictly increase; the cycle's last
    visit is followed, after the time that closes the period, by its first
    visit again, which must be a move the WTS can make (checked by the planner).
    """

    prefix: tuple[Visit, ...]
    cycle: tuple[Visit, ...]
    period: Fraction

    def __post_init__(self) -> None:
        visits = (*self.prefix, *self.cycle)
        if not self.cycle:
            raise WordError("a timed run needs a non-empty cycle")
        if visits[0].time != 0:
            raise WordError(f"the first visit is at time {visits[0].time}, not 0")
        for i in range(1, len(visits)):
            if not visits[i].time > visits[i - 1].time:
                raise WordError(f"visit {i} is not later than visit {i - 1}")
        span = self.cycle[-1].time - self.cycle[0].time
        if not self.period > span:
            raise WordError(f"period {self.period} must exceed the cycle's span {span}")

    @property
    def visits(self) -> tuple[Visit, ...]:
        """Prefix and one copy of the cycle."""
        return (*self.prefix, *self.cycle)

    def unrolled(self, copies: int) -> Iterator[Visit]:
        """The prefix and then ``copies + 1`` copies of the cycle, with their real times."""
        yield from self.prefix
        for k in range(copies + 1):
            for v in self.cycle:
                yield Visit(v.region, v.time + k * self.period, v.labels, v.center)

    def word(self) -> LassoWord:
        """The timed word of the run (its behaviour, in the paper's terms)."""
        visits = self.visits
        return LassoWord(
            [v.labels for v in visits],
            [v.time for v in visits],
            loop_start=len(self.prefix),
            period=self.period,
        )
