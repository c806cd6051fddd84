"""The compiled caches' bookkeeping (:mod:`sim.run.caches`): numba's compilations counted as
they happen, and the build lock that lets one process compile while the others wait. (The
builds themselves, and a fresh process compiling nothing after them: tests/app/
test_first_start.py.)"""

from __future__ import annotations

import threading
from pathlib import Path

from sim.run.caches import Built, compilations, exclusive


def test_compilations_are_counted_as_they_start_and_end() -> None:
    import numba

    watch = compilations()
    assert compilations() is watch  # one listener per process
    bursts: list[bool] = []
    watch.on_start = lambda: bursts.append(watch.compiling)
    before = watch.count
    try:
        add = numba.njit(lambda x: x + 1)  # no cache: always compiled
        assert add(1) == 2
        assert watch.count == before + 1 and bursts == [True] and not watch.compiling
        assert add(2) == 3  # compiled already: no event
        assert watch.count == before + 1
        assert add(2.5) == 3.5  # a new signature is a new compilation
        assert watch.count == before + 2 and bursts == [True, True]
    finally:
        watch.on_start = None


def test_one_process_builds_while_the_others_wait(tmp_path: Path) -> None:
    entered = threading.Event()

    def second() -> None:
        with exclusive(tmp_path):
            entered.set()

    with exclusive(tmp_path):
        waiter = threading.Thread(target=second)
        waiter.start()
        assert not entered.wait(0.3)  # held: the second waits
    assert entered.wait(30)
    waiter.join(30)
    with exclusive(tmp_path):  # free again
        pass


def test_a_built_cache_says_what_it_cost() -> None:
    assert str(Built("the simulation core", "/c", 24.56, True, 67)) == (
        "the simulation core: built (67 function(s) compiled) in 24.6 s: /c")
    assert str(Built("the grammar's parser", "/p", 0.01, False)) == (
        "the grammar's parser: loaded from the cache in 0.0 s: /p")
