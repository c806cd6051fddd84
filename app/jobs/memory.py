"""The memory cap of a job worker (``MITL_JOB_MEMORY_MB``): a cap on *resident* memory.

The cap is the resident size (RSS, what the machine's RAM holds for the process) a job's
process may reach while it runs the job: the embedded backend's worker process, or the RQ
work horse forked for the job. A job past it fails with a reason that starts ``memory:``
and is not retried (the same inputs would grow the same way). Address space is not capped:
``RLIMIT_AS`` counted the reservations of numba, LLVM, OSMesa and the thread stacks, which
cost no memory, so a cap of 600 MB failed every simulation at the import of
``libllvmlite.so`` and one of 1000 MB dropped MuJoCo's pictures (issue 31).

Two guards, on both backends:

* in the job's process, :class:`RssWatch` (a thread) reads ``/proc/self/statm`` every
  :data:`POLL_S` while a job runs. Over the cap it raises :class:`MemoryError` in the job's
  thread (between two Python bytecodes: the runner fails with the ``memory:`` reason, and
  the process carries on); if the job is still over the cap :data:`GRACE_S` later (stuck in
  compiled code that does not return), it calls its ``on_hard`` callback (which records the
  failure) and ends the process with :data:`EXIT_MEMORY`;
* the embedded supervisor also reads each busy worker's RSS (:func:`rss_bytes`) every tick
  and kills one past the cap, failing its job with the same reason; an idle worker that
  rests above the cap is replaced.

A cap below what a worker needs at rest could never run a job: :data:`MIN_JOB_MEMORY_MB` is
that floor (measured: a worker with the simulation stack preloaded rests at about 225 MB
resident on Linux x86-64, Python 3.11, numba 0.6x), and the settings refuse a smaller
non-zero cap at start.
"""

from __future__ import annotations

import ctypes
import os
import threading
import time
from collections.abc import Callable
from typing import Any

__all__ = ["EXIT_MEMORY", "GRACE_S", "MIN_JOB_MEMORY_MB", "POLL_S", "RssWatch",
           "memory_reason", "rss_bytes"]

MB = 1 << 20

MIN_JOB_MEMORY_MB = 320
"""The least non-zero cap: a preloaded worker rests at about 225 MB resident (numpy, SciPy,
numba's compiled core, the planner and the app), and a job needs some room above that."""

POLL_S = 0.05
"""How often the watch reads the resident size while a job runs."""

GRACE_S = 2.0
"""How long a job over the cap may take to notice its :class:`MemoryError`."""

EXIT_MEMORY = 75
"""The exit status of a job process ended by the watch (the job was failed first)."""

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def rss_bytes(pid: int | None = None) -> int | None:
    """The resident size of process ``pid`` (this one by default), in bytes, or ``None``
    when it cannot be read (no ``/proc``)."""
    where = "self" if pid is None else str(pid)
    try:
        with open(f"/proc/{where}/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        return None


def memory_reason(cap_mb: int, used: int | None = None) -> str:
    """The failure reason of a job that passed the cap."""
    seen = "" if used is None else f" (resident {used // MB} MB)"
    return (f"memory: the job needed more than the cap of {cap_mb} MB of resident memory"
            f"{seen} (MITL_JOB_MEMORY_MB); it is not retried")


def _raise_in(thread_id: int, exc: type[BaseException]) -> None:
    """Raise ``exc`` in the thread ``thread_id`` at its next bytecode."""
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread_id), ctypes.py_object(exc))


class RssWatch:
    """Watch this process's resident size while a job runs (a context manager).

    ``with RssWatch(cap_mb, on_hard): run_job(...)``: over ``cap_mb`` the job's thread gets a
    :class:`MemoryError`; :attr:`tripped` then holds the reason. If the process is still over
    the cap :data:`GRACE_S` later, ``on_hard(reason)`` is called (from the watch's thread) and
    the process exits with :data:`EXIT_MEMORY`. ``cap_mb == 0`` watches nothing.
    """

    def __init__(self, cap_mb: int, on_hard: Callable[[str], Any] | None = None, *,
                 poll_s: float = POLL_S, grace_s: float = GRACE_S) -> None:
        self.cap_mb, self.on_hard, self.poll_s, self.grace_s = cap_mb, on_hard, poll_s, grace_s
        self.tripped: str | None = None
        self._done = threading.Event()
        self._thread: threading.Thread | None = None
        self._target = 0

    def __enter__(self) -> RssWatch:
        if self.cap_mb > 0 and rss_bytes() is not None:
            self._target = threading.get_ident()
            self._thread = threading.Thread(target=self._run, daemon=True, name="rss-watch")
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join(1.0)
            # a MemoryError raised but not yet delivered is dropped: the caller reads tripped
            ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self._target), None)

    def _run(self) -> None:
        cap = self.cap_mb * MB
        over_since: float | None = None
        while not self._done.wait(self.poll_s):
            used = rss_bytes()
            if used is None or used <= cap:
                over_since = None
                continue
            now = time.monotonic()
            if self.tripped is None:
                self.tripped = memory_reason(self.cap_mb, used)
                over_since = now
                if not self._done.is_set():
                    _raise_in(self._target, MemoryError)
            elif over_since is not None and now - over_since > self.grace_s:
                if self._done.is_set():
                    return
                try:
                    if self.on_hard is not None:
                        self.on_hard(self.tripped)
                finally:
                    os._exit(EXIT_MEMORY)
