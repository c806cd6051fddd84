"""The simulation's compiled caches: building them all, and knowing when a process compiles.

Three caches make a start fast; each is built once per install (and again after an upgrade
or an edit of its sources, which select a new key) and loaded by every later process:

* the lumped plant's core (:mod:`sim.run.core`, numba; ``sim-core-<key>``): measured 25 s to
  build on a 2-core machine at load 3 and 115 s at load 10, under a second to load;
* the ``"mujoco"`` plant's per-step law (:mod:`sim.plants.mujoco_fast`, numba;
  ``sim-mujoco-<key>``);
* the grammar's LALR tables (:func:`grammar.parser.build_parser`, lark).

:func:`build` builds (or loads) all three and says, for each, where it is, how long it took and
how many functions numba had to compile: none when the cache was complete. ``python -m app
warm`` runs it (the Docker image runs it at build time). :class:`Compilations` counts numba's
compilations in this process as they happen (numba's ``"numba:compile"`` event, which fires
only when a cache holds no machine code for the function, its argument types and this CPU):
the job workers use it to say that they are compiling while they are.

The numba caches are specific to the CPU they were built for (numba keys each entry by the
target CPU's name and features): a cache built on another CPU is not used, the functions are
compiled again. ``NUMBA_CPU_NAME=generic`` builds code for any CPU of the architecture, so a
cache built on one machine serves them all (its cost in speed, measured: ``docs/operations.md``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

__all__ = ["Built", "Compilations", "build", "compilations", "exclusive", "warm_mujoco",
           "warm_parser"]


class Compilations:
    """Numba's compilations in this process, counted as they start and end.

    ``count``: functions (specialisations) compiled since the watch began; ``compiling``:
    whether one is being compiled now; ``on_start`` (if set) is called when the first of a
    burst starts (nested compilations of callees count, but are not a new burst)."""

    def __init__(self) -> None:
        self.count = 0
        self.depth = 0
        self.on_start: Callable[[], None] | None = None

    @property
    def compiling(self) -> bool:
        return self.depth > 0

    def started(self) -> None:
        self.count += 1
        self.depth += 1
        if self.depth == 1 and self.on_start is not None:
            self.on_start()

    def ended(self) -> None:
        self.depth = max(0, self.depth - 1)


_WATCH: Compilations | None = None


def compilations() -> Compilations:
    """The process's :class:`Compilations` (its numba listener registered at the first call;
    compilations before that are not counted)."""
    global _WATCH
    if _WATCH is None:
        from numba.core import event

        watch = Compilations()

        class _Listener(event.Listener):
            def on_start(self, ev: Any) -> None:
                watch.started()

            def on_end(self, ev: Any) -> None:
                watch.ended()

        event.register("numba:compile", _Listener())  # type: ignore[no-untyped-call]
        _WATCH = watch
    return _WATCH


@contextmanager
def exclusive(directory: Path) -> Iterator[None]:
    """Hold the build lock of a cache directory (``flock`` of its ``.lock``) while building
    into it: of several processes starting on an empty cache (the server's job workers), one
    compiles and the others wait, then load what it built, instead of each compiling the same
    code at once on cores they share. The kernel releases the lock of a process that dies."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock, each process builds
        yield
        return
    with open(directory / ".lock", "ab") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


@dataclass(frozen=True)
class Built:
    """One cache after :func:`build`: its name, where it is, the seconds it took, whether it
    had to be built (else it was loaded) and how many functions numba compiled for it."""

    name: str
    path: str
    seconds: float
    built: bool
    compiled: int = 0

    def __str__(self) -> str:
        how = "loaded from the cache"
        if self.built:
            how = (f"built ({self.compiled} function(s) compiled)" if self.compiled
                   else "built")
        return f"{self.name}: {how} in {self.seconds:.1f} s: {self.path}"


def warm_mujoco() -> None:
    """Run the ``"mujoco"`` plant's compiled law through every path a job takes: the paper's
    robots reading the object through their grasps (the law, the record steps' joint terms
    and segments) and through the free body, and the redundant ``arm6`` (the null-space
    torques); a tenth of a second each."""
    from planner import TimedRun, Visit
    from sim.control.options import ControllerOptions
    from sim.model.paper import paper_initial_state, paper_workspace
    from sim.plants.mujoco_plant import EngineSettings
    from sim.run.robots import execute_robots

    ws = paper_workspace()
    c1, c2 = ws.region(1), ws.region(2)
    dur = Fraction(1, 10)
    run = TimedRun(prefix=(Visit(1, Fraction(0), c1.labels, c1.center),),
                   cycle=(Visit(2, dur, c2.labels, c2.center),), period=2 * dur)
    for robots, feedback in (("paper", "grasp"), ("paper", "object"), ("arm6", "grasp")):
        execute_robots(run, ws, robots=robots, initial_state=paper_initial_state(),
                       options=ControllerOptions(feedforward=True), sample_rate=50,
                       engine=EngineSettings(feedback=feedback))


def warm_parser() -> None:
    """Build (or load) the grammar's LALR tables, into
    :func:`grammar.parser.parser_cache_file` (if none is writable, every process builds them,
    in about 0.2 s)."""
    from grammar.parser import build_parser

    build_parser()


def _numba(name: str, path: Callable[[], Path], run: Callable[[], object]) -> Built:
    watch = compilations()
    before, tic = watch.count, time.perf_counter()
    with exclusive(path()):
        run()
    n = watch.count - before
    return Built(name, str(path()), time.perf_counter() - tic, n > 0, n)


def build(report: Callable[[Built], None] | None = None) -> list[Built]:
    """Build or load every compiled cache (see the module), in the directories a later
    process of this install reads (``MITL_SIM_CACHE_DIR`` ...: :func:`sim.run.core.cache_dir`);
    ``report`` is called with each as it is done. Raises what a build raises
    (:class:`sim.errors.SimulationError` if no cache directory is writable)."""
    from grammar.parser import parser_cache_file
    from sim.plants import mujoco_fast
    from sim.run import core

    out: list[Built] = []

    def done(built: Built) -> None:
        out.append(built)
        if report is not None:
            report(built)

    done(_numba("the simulation core", core.cache_dir, core.warm_up))
    done(_numba("the MuJoCo law", mujoco_fast.cache_dir, warm_mujoco))
    tic = time.perf_counter()
    file = parser_cache_file()
    had = file is not None and Path(file).is_file()
    warm_parser()
    done(Built("the grammar's parser", file or "no writable folder (each process builds it)",
               time.perf_counter() - tic, not had))
    return out
