"""The job runners: a registry mapping a job's ``kind`` to ``runner(inputs, progress)``.

A runner takes the job's JSON inputs and a progress callback (fraction done, 0..1) and
returns ``(result, artifacts)``: JSON-able data and named bytes (``"tracking.png"``).
A runner that raises fails the job with the exception as its reason (no retry: the same
inputs would fail again); a worker that dies mid-job is a different matter (the job is
requeued while its attempts last).

Kinds:

* ``simulation``: plan (optionally) and execute a timed run with :func:`sim.run.execute.execute`;
  the inputs are a ``SimulationRequest`` body plus the server's limits.
* ``test``: sleep ``seconds`` in ``steps`` steps reporting progress, then fail with
  ``fail`` as the reason when given, else return ``{"slept": seconds, "echo": echo}`` and,
  with ``plots``, a tiny ``test.png`` and ``test.svg``; ``allocate_mb`` first takes (and holds
  while it sleeps) that much resident memory, to test the memory cap, and ``reserve_mb`` that
  much address space it never writes (which the cap does not count). Only accepted when the setting
  ``enable_test_jobs`` is on (``MITL_ENABLE_TEST_JOBS=1``): it exists for the test suite
  and ``bench/jobs.py`` and has no use in production.
"""

from __future__ import annotations

import base64
import logging
import mmap
import time
from collections.abc import Callable
from typing import Any

from app.jobs.runner_types import Artifacts, JobFailed, Progress, Runner

__all__ = ["COMPILING", "RUNNERS", "Artifacts", "JobFailed", "Progress", "Report", "Runner",
           "log_report", "preload", "run_job"]

RUNNERS: dict[str, Runner] = {}


class Cancelled(BaseException):
    """Raised inside a runner (from its progress callback) when the job was cancelled."""


def runner(kind: str) -> Callable[[Runner], Runner]:
    """Register ``fn`` as the runner of ``kind``."""

    def register(fn: Runner) -> Runner:
        RUNNERS[kind] = fn
        return fn

    return register


def run_job(kind: str, inputs: dict[str, Any], progress: Progress) -> tuple[Any, Artifacts]:
    """Run the job of ``kind``; raises :class:`JobFailed` for an unknown kind."""
    fn = RUNNERS.get(kind)
    if fn is None:
        raise JobFailed(f"unknown job kind {kind!r}")
    return fn(inputs, progress)


def failure_reason(exc: BaseException) -> str:
    """The reason recorded for a runner's exception."""
    if isinstance(exc, JobFailed):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


# A 1x1 PNG: the test kind's plot.
_PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNk+M9QDwADhgGAWjR9awAAAABJRU5E"
    "rkJggg=="
)
_SVG = (b'<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
        b'<rect width="10" height="10" fill="#36c"/></svg>')


@runner("test")
def _test(inputs: dict[str, Any], progress: Progress) -> tuple[Any, Artifacts]:
    seconds = float(inputs.get("seconds", 0.0))
    steps = max(1, int(inputs.get("steps", 10)))
    progress(0.0)
    held = []
    for _ in range(int(inputs.get("allocate_mb") or 0)):
        block = bytearray(1 << 20)
        block[::4096] = b"\1" * 256  # a byte per page: resident (calloc's zero pages are not)
        held.append(block)
    reserved = mmap.mmap(-1, int(inputs.get("reserve_mb") or 0) << 20 or 1)  # never written
    for k in range(1, steps + 1):
        if seconds > 0:
            time.sleep(seconds / steps)
        progress(k / steps)
    if inputs.get("fail"):
        raise JobFailed(str(inputs["fail"]))
    artifacts: Artifacts = {"test.png": _PNG, "test.svg": _SVG} if inputs.get("plots") else {}
    held.clear()
    reserved.close()
    return {"slept": seconds, "echo": inputs.get("echo")}, artifacts


COMPILING = "compiling the simulation core (once per install)"
"""What a worker is doing while numba builds the compiled core into an empty cache."""

Report = Callable[[str, float, int], None]
"""``report(phase, seconds, functions)`` of :func:`preload`: ``("compiling", 0, 0)`` when numba
starts compiling, ``("compiled", seconds, functions)`` when the core is built."""


def preload(report: Report | None = None) -> str | None:
    """Import what the runners need (numpy, scipy, the planner, the simulation), load the
    simulation's compiled core (:func:`sim.run.core.warm_up`: from its disk cache, or built once;
    an unreadable cache is discarded and built again) and run one tiny simulation: a worker
    calls this when it starts, so no job pays for the set-up. ``report`` hears when numba has
    to compile (the cache holds no machine code for this source, numba, Python and CPU: a
    fresh install, an upgrade), and when that is done (:data:`Report`; counted with
    :class:`sim.run.caches.Compilations`); of several workers, one compiles while the others
    wait for it (:func:`sim.run.caches.exclusive`).

    Returns why the compiled core cannot be loaded nor built (the workers report it to
    ``/readyz``), or ``None`` when it runs.
    """
    import importlib

    for name in ("app.jobs.simulation", "app.services.convert", "sim.run.execute",
                 "sim.figures.plots"):
        importlib.import_module(name)
    from app.jobs.simulation import warm_up
    from sim.run.caches import compilations

    watch = compilations()
    before = watch.count
    began: list[float] = []

    def started() -> None:
        if not began:
            began.append(time.monotonic())
            if report is not None:
                report("compiling", 0.0, 0)

    watch.on_start = started
    problem = None
    try:
        try:
            from sim.run.caches import exclusive
            from sim.run.core import cache_dir
            from sim.run.core import warm_up as warm_up_core

            with exclusive(cache_dir()):  # one worker compiles, the others then load
                warm_up_core()
        except Exception as exc:  # every simulation would fail the same way: say so
            problem = f"the simulation's compiled core cannot be loaded or built: {exc}"
            logging.getLogger("app.jobs").error("%s", problem)
        warm_up()
    finally:
        watch.on_start = None
    if began and report is not None:
        report("compiled", time.monotonic() - began[0], watch.count - before)
    return problem


def log_report(log: logging.Logger, who: str) -> Report:
    """A :data:`Report` that logs (the ``worker`` command's RQ workers)."""

    def report(phase: str, seconds: float, functions: int) -> None:
        if phase == "compiling":
            log.warning("%s: %s", who, COMPILING)
        else:
            log.warning("%s: compiled the simulation core in %.0f s (%d functions); later "
                        "starts load it from the cache", who, seconds, functions)

    return report


@runner("simulation")
def _simulation(inputs: dict[str, Any], progress: Progress) -> tuple[Any, Artifacts]:
    from app.jobs.simulation import simulate

    return simulate(inputs, progress)
