"""A job worker's compiling of the simulation core, told: the phase each worker writes into
shared memory while it preloads (:func:`shared_report`), which its :class:`~app.jobs.workers.
Supervisor` reads for ``/readyz`` (:meth:`Phases.warming`) and the log (:meth:`Phases.tell`,
one line when a worker starts compiling, one when it is done, with the time it took)."""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

from app.jobs.runners import COMPILING, Report

__all__ = ["Phases", "shared_report"]

log = logging.getLogger("app.jobs")


def shared_report(phase: Any) -> Report | None:
    """The :data:`app.jobs.runners.Report` of a worker: its phase into the shared ``phase``
    (``[compiling since, compiled at, functions]``, wall-clock times; 0: not yet)."""
    if phase is None:
        return None

    def report(what: str, seconds: float, functions: int) -> None:
        if what == "compiling":
            phase[0] = time.time()
        else:
            phase[2] = functions
            phase[1] = time.time()

    return report


class Phases:
    """The shared phases of ``n`` worker slots, and how much of each the log has said."""

    def __init__(self, n: int) -> None:
        self.shared: list[Any] = [None] * n
        self.told = [0] * n  # 0 nothing, 1 the start, 2 the end
        self.lock = threading.Lock()

    def new(self, ctx: Any, slot: int) -> Any:
        """The shared phase of a worker about to start in ``slot``."""
        phase = self.shared[slot] = ctx.Array("d", 3, lock=False)
        self.told[slot] = 0
        return phase

    def warming(self, warmed: list[Any]) -> str | None:
        """``"compiling the simulation core (once per install): 34 s so far"`` while a worker
        that has not preloaded (``warmed``: each slot's event) compiles, else ``None``."""
        since = [p[0] for p, e in zip(self.shared, warmed, strict=True)
                 if p is not None and p[0] and not p[1] and not (e is not None and e.is_set())]
        if not since:
            return None
        return f"{COMPILING}: {max(0.0, time.time() - min(since)):.0f} s so far"

    def tell(self, procs: list[Any]) -> None:
        """Log what the workers (``procs``, by slot) have started or ended since last told."""
        with self.lock:
            for slot, phase in enumerate(self.shared):
                proc = procs[slot]
                if phase is None or proc is None:
                    continue
                if self.told[slot] == 0 and phase[0]:
                    self.told[slot] = 1
                    log.warning("job worker %d (pid %s): %s; /readyz answers 503 until it is "
                                "done", slot, proc.pid, COMPILING)
                if self.told[slot] == 1 and phase[1]:
                    self.told[slot] = 2
                    log.warning("job worker %d (pid %s): compiled the simulation core in %.0f s "
                                "(%d functions); later starts load it from the cache", slot,
                                proc.pid, phase[1] - phase[0], int(phase[2]))
