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
import mmap
import time
from collections.abc import Callable
from typing import Any

from app.jobs.runner_types import Artifacts, JobFailed, Progress, Runner

__all__ = ["RUNNERS", "Artifacts", "JobFailed", "Progress", "Runner", "preload", "run_job"]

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


def preload() -> str | None:
    """Import what the runners need (numpy, scipy, the planner, the simulation), load the
    simulation's compiled core (:func:`sim.run.core.warm_up`: from its disk cache, or built once;
    an unreadable cache is discarded and built again) and run one tiny simulation: a worker
    calls this when it starts, so no job pays for the set-up.

    Returns why the compiled core cannot be loaded nor built (the workers report it to
    ``/readyz``), or ``None`` when it runs.
    """
    import importlib
    import logging

    for name in ("app.jobs.simulation", "app.services.convert", "sim.run.execute",
                 "sim.figures.plots"):
        importlib.import_module(name)
    from app.jobs.simulation import warm_up

    problem = None
    try:
        from sim.run.core import warm_up as warm_up_core

        warm_up_core()
    except Exception as exc:  # every simulation would fail the same way: say so
        problem = f"the simulation's compiled core cannot be loaded or built: {exc}"
        logging.getLogger("app.jobs").error("%s", problem)
    warm_up()
    return problem


@runner("simulation")
def _simulation(inputs: dict[str, Any], progress: Progress) -> tuple[Any, Artifacts]:
    from app.jobs.simulation import simulate

    return simulate(inputs, progress)
