"""The memory cap of a job worker (``MITL_JOB_MEMORY_MB``).

Two guards, so a job that grows past the cap fails with the reason ``memory`` and is not
requeued (the same inputs would grow the same way):

* in the worker, once it is set up, :func:`cap_growth` limits its address space
  (``RLIMIT_AS``) to what it has then plus the cap: an allocation beyond raises
  :class:`MemoryError` inside the job, which fails it (:func:`memory_reason`);
* the supervisor reads each worker's resident size (:func:`rss_bytes`) every tick and kills
  a busy one that holds more than the cap over what it held when last seen idle (memory the
  address-space limit does not see, or a platform without it).
"""

from __future__ import annotations

import os

__all__ = ["cap_growth", "memory_reason", "rss_bytes"]

MB = 1 << 20


def _vm_size() -> int | None:
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def cap_growth(cap_mb: int) -> bool:
    """Limit this process's address space to its current size plus ``cap_mb``; whether a
    limit was set (not on platforms without ``RLIMIT_AS`` or ``/proc``)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        return False
    now = _vm_size()
    if now is None or cap_mb <= 0:
        return False
    limit = now + cap_mb * MB
    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    return True


def rss_bytes(pid: int) -> int | None:
    """The resident size of process ``pid`` (bytes), or ``None`` when it cannot be read."""
    try:
        with open(f"/proc/{pid}/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def memory_reason(cap_mb: int, used: int | None = None) -> str:
    """The failure reason of a job that passed the cap."""
    seen = "" if used is None else f" (resident {used // MB} MB)"
    return (f"memory: the job needed more than the cap of {cap_mb} MB{seen} "
            "(MITL_JOB_MEMORY_MB); it is not retried")
