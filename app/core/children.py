"""Child processes that die with their parent and answer SIGTERM.

The server's helper processes (the planning pool, the job workers) are started with the
``spawn`` context, so they never inherit the listening socket or the parent's signal
handlers (a forked child of uvicorn keeps the port open and ignores SIGTERM). Each one calls
:func:`die_with_parent` first thing: on Linux the kernel sends it SIGKILL when the parent
goes (``PR_SET_PDEATHSIG``), and everywhere a daemon thread notices the parent is gone
(its parent id changes) within ``poll_s`` seconds and exits. So a ``kill -9`` of the server
leaves nothing behind that holds its port, its data directory or a CPU.

>>> _PR_SET_PDEATHSIG  # prctl(2) option: the signal sent when the parent goes
1
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import signal
import sys
import threading

__all__ = ["die_with_parent", "set_parent_death_signal", "watch_parent"]

_PR_SET_PDEATHSIG = 1


def set_parent_death_signal(sig: int = signal.SIGKILL) -> bool:
    """Ask the kernel to send ``sig`` to this process when its parent exits (Linux only).

    Returns whether the request was made. (The kernel sends it when the *thread* that
    started this process exits; the server starts its helpers from long-lived threads.)
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)) == 0
    except (OSError, AttributeError):
        return False


def watch_parent(parent: int, poll_s: float = 0.5) -> threading.Thread:
    """A daemon thread that ends this process (exit status 3) once ``parent`` is gone."""

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(3)
            threading.Event().wait(poll_s)

    thread = threading.Thread(target=watch, daemon=True, name="parent-watch")
    thread.start()
    return thread


def die_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """Make this process (a helper of ``parent``) end when ``parent`` ends.

    SIGTERM gets its default action (end the process), Ctrl-C is left to the parent, the
    kernel's parent-death signal is set, and a thread watches the parent id as a fallback
    (and catches a parent that died before the signal was set).
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with contextlib.suppress(ValueError):  # not the main thread: leave SIGINT as it is
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    set_parent_death_signal(signal.SIGKILL)
    if os.getppid() != parent:
        os._exit(3)
    watch_parent(parent, poll_s)
