"""The embedded backend: a SQLite job table (WAL) in the data directory, and worker processes.

:class:`SqliteJobs` is the backend the settings name ``embedded``: the store
(:mod:`app.jobs.sqlite_store`: the schema, the connections and the client's transactions;
:mod:`app.jobs.sqlite_leases`: claims, leases, requeues and recovery) with the server's own
pool of worker processes under a supervisor (:mod:`app.jobs.workers`), started by
:meth:`SqliteJobs.start_pool`. The store refuses (503) what it could not keep: see
:mod:`app.jobs.store_health`.
"""

from __future__ import annotations

from pathlib import Path

from app.jobs.sqlite_leases import LeasedStore
from app.jobs.workers import Supervisor

__all__ = ["SqliteJobs"]


class SqliteJobs(LeasedStore):
    """The SQLite job store and, once :meth:`start_pool` ran, its supervised workers."""

    def __init__(
        self, path: Path | str, *, queue_bound: int = 1000, max_attempts: int = 3,
        time_limit_s: float = 1800.0, retention_s: float = 7 * 86400.0,
        lease_s: float = 10.0, min_free_bytes: int = 1 << 20,
    ) -> None:
        self._supervisor: Supervisor | None = None
        super().__init__(path, queue_bound=queue_bound, max_attempts=max_attempts,
                         time_limit_s=time_limit_s, retention_s=retention_s, lease_s=lease_s,
                         min_free_bytes=min_free_bytes)

    def start_pool(self, workers: int, *, tick_s: float = 0.25, preload: bool = True,
                   memory_mb: int = 0) -> None:
        """Start ``workers`` worker processes under a supervisor thread (each capped at
        ``memory_mb``, 0: no cap)."""
        if workers > 0 and self._supervisor is None:
            self._supervisor = Supervisor(self, workers, tick_s=tick_s, preload=preload,
                                          memory_mb=memory_mb)
            self._supervisor.start()

    @property
    def workers_ready(self) -> bool:
        """Whether the workers this server started have preloaded (``/readyz``)."""
        return self._supervisor is None or self._supervisor.ready

    @property
    def workers_warming(self) -> str | None:
        """What the workers do while not ready, when it is worth saying (``/readyz``)."""
        return None if self._supervisor is None else self._supervisor.warming

    @property
    def workers_problem(self) -> str | None:
        """Why the workers this server started cannot run simulations (``/readyz``)."""
        return None if self._supervisor is None else self._supervisor.problem

    def close(self) -> None:
        if self._supervisor is not None:
            self._supervisor.stop()
            self._supervisor = None
        super().close()
