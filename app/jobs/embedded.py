"""The embedded backend: a SQLite job table (WAL) in the data directory, and worker processes.

Storage (``<data_dir>/jobs.sqlite``)::

    jobs(id TEXT PRIMARY KEY,            -- UUID4
         kind TEXT, inputs TEXT,          -- JSON
         status TEXT,                     -- queued | running | succeeded | failed | cancelled
         progress REAL, attempts INTEGER, max_attempts INTEGER, time_limit_s REAL,
         error TEXT,                      -- the reason of a failure ("timeout", ...)
         worker TEXT, lease_until REAL,   -- "host:pid" of the claimant; heartbeat lease
         cancel_requested_at REAL,
         idempotency_key TEXT UNIQUE, body_hash TEXT,
         created_at, updated_at, started_at, finished_at, expires_at REAL)
    results(job_id TEXT PRIMARY KEY → jobs ON DELETE CASCADE, result TEXT)          -- JSON
    artifacts(job_id → jobs ON DELETE CASCADE, name TEXT, data BLOB, PRIMARY KEY(job_id, name))
    outcomes(job_id TEXT PRIMARY KEY → jobs ON DELETE CASCADE, outcome TEXT)  -- the result's
                                                                      -- "outcome" (JSON)

Every change is one transaction (``BEGIN IMMEDIATE``; ``synchronous=FULL``), so a job is on
disk before ``submit`` returns. A worker claims the oldest queued job with one
``UPDATE … WHERE id = (SELECT … LIMIT 1) AND status = 'queued' RETURNING …`` and renews its
lease while it runs; its writes (progress, result) only apply while it still owns the job.

Workers and their supervisor are in :mod:`app.jobs.workers`. The store refuses (503) what it
could not keep: see :mod:`app.jobs.store_health`.
"""

from __future__ import annotations

import builtins
import contextlib
import json
import logging
import os
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from app.jobs.base import (
    BackendUnavailable,
    IdempotencyConflict,
    Job,
    JobBackend,
    JobNotFound,
    JobStateError,
    QueueFull,
    body_hash,
)
from app.jobs.store_health import (
    FULL_RETRY_S,
    FileIdentity,
    free_bytes,
    guarded,
    is_store_error,
)

log = logging.getLogger("app.jobs")

SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY,
    kind TEXT NOT NULL,
    inputs TEXT NOT NULL,
    status TEXT NOT NULL
        CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    progress REAL NOT NULL DEFAULT 0,
    attempts INTEGER NOT NULL DEFAULT 0,
    max_attempts INTEGER NOT NULL,
    time_limit_s REAL NOT NULL,
    error TEXT,
    worker TEXT,
    lease_until REAL,
    cancel_requested_at REAL,
    idempotency_key TEXT UNIQUE,
    body_hash TEXT NOT NULL,
    created_at REAL NOT NULL,
    updated_at REAL NOT NULL,
    started_at REAL,
    finished_at REAL,
    expires_at REAL
);
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs (status, created_at);
CREATE INDEX IF NOT EXISTS jobs_by_created ON jobs (created_at);
CREATE INDEX IF NOT EXISTS jobs_by_expiry ON jobs (expires_at) WHERE expires_at IS NOT NULL;
CREATE TABLE IF NOT EXISTS results (
    job_id TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    result TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS health (
    name TEXT PRIMARY KEY,
    at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS artifacts (
    job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (job_id, name)
);
CREATE TABLE IF NOT EXISTS outcomes (
    job_id TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    outcome TEXT NOT NULL
);
"""

_COLUMNS = (
    "id, kind, inputs, status, progress, attempts, max_attempts, created_at, updated_at, "
    "started_at, finished_at, expires_at, error, cancel_requested_at, idempotency_key, worker, "
    "(SELECT group_concat(name, char(31)) FROM artifacts WHERE job_id = jobs.id) AS names, "
    "(SELECT outcome FROM outcomes WHERE job_id = jobs.id) AS outcome"
)

HOST = socket.gethostname()


def worker_id(pid: int | None = None) -> str:
    """``host:pid`` of a worker process."""
    return f"{HOST}:{os.getpid() if pid is None else pid}"


def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` of this host runs (a zombie counts as dead)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except (OSError, IndexError):
        return True


def _owner_gone(worker: str | None) -> bool:
    """Whether the worker ``host:pid`` is known dead (only decidable on this host)."""
    if not worker:
        return True
    host, _, pid = worker.rpartition(":")
    return host == HOST and pid.isdigit() and not _pid_alive(int(pid))


class SqliteJobs(JobBackend):
    """The SQLite job store; one connection per thread."""

    name = "embedded"

    def __init__(
        self, path: Path | str, *, queue_bound: int = 1000, max_attempts: int = 3,
        time_limit_s: float = 1800.0, retention_s: float = 7 * 86400.0,
        lease_s: float = 10.0, min_free_bytes: int = 1 << 20,
    ) -> None:
        self.path = Path(path)
        self.min_free_bytes = min_free_bytes
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.queue_bound, self.max_attempts = queue_bound, max_attempts
        self.time_limit_s, self.retention_s, self.lease_s = time_limit_s, retention_s, lease_s
        self._local = threading.local()
        self._supervisor: Any = None  # an app.jobs.workers.Supervisor
        self._workers = 0
        self._schema = False
        try:
            self._conn()
        except sqlite3.Error as exc:  # read-only, full...: unavailable (503) until it works
            if not is_store_error(exc):
                raise
            log.warning("the job store %s cannot be used now: %s", self.path, exc)
        self._identity = FileIdentity(self.path)

    # -- connections ------------------------------------------------------------------------

    def _conn(self) -> sqlite3.Connection:
        db: sqlite3.Connection | None = getattr(self._local, "db", None)
        if db is None:
            db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None,
                                 check_same_thread=False)
            db.row_factory = sqlite3.Row
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=FULL")
            db.execute("PRAGMA busy_timeout=30000")
            db.execute("PRAGMA foreign_keys=ON")
            if not self._schema:
                db.executescript(SCHEMA)
                self._schema = True
            self._local.db = db
        return db

    def drop_connection(self) -> None:
        """Forget this thread's connection (after a store error: the next call reconnects,
        e.g. read-write once a read-only file system is writable again)."""
        db = getattr(self._local, "db", None)
        self._local.db = None
        if db is not None:
            with contextlib.suppress(sqlite3.Error):
                db.close()

    @contextlib.contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        """A write transaction (``BEGIN IMMEDIATE``: the write lock is taken up front)."""
        db = self._conn()
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
            db.execute("COMMIT")
        except BaseException:
            if db.in_transaction:  # a failed COMMIT (disk full) may have rolled back already
                with contextlib.suppress(sqlite3.Error):
                    db.execute("ROLLBACK")
            raise

    def _writable(self) -> None:
        """Refuse (:class:`BackendUnavailable`) a write the store could not keep: its file
        was deleted or replaced, or its disk has less than ``min_free_bytes`` free."""
        self._identity.check()
        free = free_bytes(self.path.parent)
        if free < self.min_free_bytes:
            raise BackendUnavailable(
                f"the job store's disk is full ({self.path.parent}: {free} bytes free, under "
                f"the minimum of {self.min_free_bytes}); nothing was stored",
                retry_after=FULL_RETRY_S)

    @guarded
    def check(self) -> None:
        """Readiness: the file is the one opened, the disk has room, and a write commits."""
        self._writable()
        with self._tx() as db:
            db.execute("INSERT OR REPLACE INTO health (name, at) VALUES ('ready', ?)",
                       (time.time(),))

    # -- rows -------------------------------------------------------------------------------

    @staticmethod
    def _job(row: sqlite3.Row) -> Job:
        names = row["names"]
        return Job(
            id=row["id"], kind=row["kind"], status=row["status"], progress=row["progress"],
            attempts=row["attempts"], max_attempts=row["max_attempts"],
            inputs=json.loads(row["inputs"]), created_at=row["created_at"],
            updated_at=row["updated_at"], started_at=row["started_at"],
            finished_at=row["finished_at"], expires_at=row["expires_at"], error=row["error"],
            cancel_requested=row["cancel_requested_at"] is not None,
            idempotency_key=row["idempotency_key"], worker=row["worker"],
            artifacts=sorted(names.split("\x1f")) if names else [],
            outcome=json.loads(row["outcome"]) if row["outcome"] else None,
        )

    def _get(self, db: sqlite3.Connection, job_id: str) -> Job:
        row = db.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ? AND "
                         "(expires_at IS NULL OR expires_at >= ?)",
                         (job_id, time.time())).fetchone()
        if row is None:
            raise JobNotFound(f"no job {job_id}")
        return self._job(row)

    # -- the interface ----------------------------------------------------------------------

    @guarded
    def submit(
        self, kind: str, inputs: dict[str, Any], *, idempotency_key: str | None = None,
        fingerprint: Any = None, time_limit_s: float | None = None,
    ) -> tuple[Job, bool]:
        digest = body_hash(kind, inputs if fingerprint is None else fingerprint)
        self._writable()
        now = time.time()
        job_id = str(uuid.uuid4())
        with self._tx() as db:
            if idempotency_key is not None:
                row = db.execute("SELECT id, body_hash FROM jobs WHERE idempotency_key = ?",
                                 (idempotency_key,)).fetchone()
                if row is not None:
                    if row["body_hash"] != digest:
                        raise IdempotencyConflict(idempotency_key, row["id"])
                    return self._get(db, row["id"]), False
            (waiting,) = db.execute(
                "SELECT count(*) FROM jobs WHERE status = 'queued'").fetchone()
            if waiting >= self.queue_bound:
                raise QueueFull(self.queue_bound, retry_after=5)
            db.execute(
                "INSERT INTO jobs (id, kind, inputs, status, max_attempts, time_limit_s, "
                "idempotency_key, body_hash, created_at, updated_at) "
                "VALUES (?, ?, ?, 'queued', ?, ?, ?, ?, ?, ?)",
                (job_id, kind, json.dumps(inputs, allow_nan=False), self.max_attempts,
                 time_limit_s or self.time_limit_s, idempotency_key, digest, now, now),
            )
            return self._get(db, job_id), True

    @guarded
    def get(self, job_id: str) -> Job:
        return self._get(self._conn(), job_id)

    @guarded
    def list(self, *, status: str | None = None, limit: int = 50,
             offset: int = 0) -> tuple[builtins.list[Job], int]:
        db = self._conn()
        where = "WHERE (expires_at IS NULL OR expires_at >= ?)"
        args: tuple[Any, ...] = (time.time(),)
        if status:
            where, args = where + " AND status = ?", (*args, status)
        (total,) = db.execute(f"SELECT count(*) FROM jobs {where}", args).fetchone()
        rows = db.execute(
            f"SELECT {_COLUMNS} FROM jobs {where} ORDER BY created_at DESC, id LIMIT ? OFFSET ?",
            (*args, limit, offset),
        ).fetchall()
        return [self._job(r) for r in rows], int(total)

    @guarded
    def cancel(self, job_id: str) -> Job:
        self._identity.check()
        now = time.time()
        with self._tx() as db:
            job = self._get(db, job_id)
            if job.status == "queued":
                db.execute(
                    "UPDATE jobs SET status = 'cancelled', cancel_requested_at = ?, "
                    "finished_at = ?, updated_at = ?, expires_at = ? WHERE id = ?",
                    (now, now, now, now + self.retention_s, job_id),
                )
            elif job.status == "running":
                if not job.cancel_requested:
                    db.execute("UPDATE jobs SET cancel_requested_at = ?, updated_at = ? "
                               "WHERE id = ?", (now, now, job_id))
            elif job.status in ("succeeded", "failed"):
                raise JobStateError(job, f"job {job_id} has {job.status} already")
            out = self._get(db, job_id)
        self.changed(job_id)
        return out

    @guarded
    def delete(self, job_id: str) -> None:
        self._identity.check()
        with self._tx() as db:
            job = self._get(db, job_id)
            if job.status == "running":
                raise JobStateError(job, f"job {job_id} is running: cancel it first")
            db.execute("DELETE FROM jobs WHERE id = ?", (job_id,))
        self.changed(job_id)

    @guarded
    def result(self, job_id: str) -> Any:
        db = self._conn()
        job = self._get(db, job_id)
        row = db.execute("SELECT result FROM results WHERE job_id = ?", (job_id,)).fetchone()
        if job.status != "succeeded" or row is None:
            raise JobStateError(job, _no_result(job))
        return json.loads(row["result"])

    @guarded
    def artifact(self, job_id: str, name: str) -> bytes:
        db = self._conn()
        self._get(db, job_id)
        row = db.execute("SELECT data FROM artifacts WHERE job_id = ? AND name = ?",
                         (job_id, name)).fetchone()
        if row is None:
            raise JobNotFound(f"job {job_id} has no artifact {name!r}")
        return bytes(row["data"])

    @guarded
    def versions(self, job_ids: builtins.list[str]) -> dict[str, Any]:
        """``(updated_at, status, progress, attempts, cancel)`` per job: one indexed query
        per 500 ids, nothing decoded."""
        out: dict[str, Any] = {}
        db = self._conn()
        for start in range(0, len(job_ids), 500):
            chunk = job_ids[start: start + 500]
            marks = ", ".join("?" * len(chunk))
            for row in db.execute(
                "SELECT id, updated_at, status, progress, attempts, cancel_requested_at "
                f"FROM jobs WHERE id IN ({marks})", chunk).fetchall():
                out[row[0]] = tuple(row)[1:]
        return out

    @guarded
    def waiting(self) -> int:
        """Jobs queued now."""
        (n,) = self._conn().execute(
            "SELECT count(*) FROM jobs WHERE status = 'queued'").fetchone()
        return int(n)

    # -- the worker's side ------------------------------------------------------------------

    def has_queued(self) -> bool:
        """Whether a job waits (a cheap read, before trying to claim)."""
        return self._conn().execute(
            "SELECT 1 FROM jobs WHERE status = 'queued' LIMIT 1").fetchone() is not None

    def claim(self, worker: str) -> tuple[str, str, dict[str, Any]] | None:
        """Atomically take the oldest queued job: ``(id, kind, inputs)``, or ``None``."""
        now = time.time()
        with self._tx() as db:
            row = db.execute(
                "UPDATE jobs SET status = 'running', attempts = attempts + 1, worker = ?, "
                "lease_until = ?, started_at = ?, updated_at = ?, progress = 0, error = NULL "
                "WHERE id = (SELECT id FROM jobs WHERE status = 'queued' "
                "            ORDER BY created_at, rowid LIMIT 1) AND status = 'queued' "
                "RETURNING id, kind, inputs",
                (worker, now + self.lease_s, now, now),
            ).fetchone()
        if row is None:
            return None
        return row["id"], row["kind"], json.loads(row["inputs"])

    def heartbeat(self, job_id: str, worker: str, progress: float | None = None) -> str:
        """Renew the lease (and record progress); ``"ok"``, ``"cancel"`` or ``"lost"``."""
        now = time.time()
        with self._tx() as db:
            if progress is None:
                row = db.execute(
                    "UPDATE jobs SET lease_until = ? WHERE id = ? AND worker = ? "
                    "AND status = 'running' RETURNING cancel_requested_at",
                    (now + self.lease_s, job_id, worker)).fetchone()
            else:
                row = db.execute(
                    "UPDATE jobs SET lease_until = ?, progress = ?, updated_at = ? "
                    "WHERE id = ? AND worker = ? AND status = 'running' "
                    "RETURNING cancel_requested_at",
                    (now + self.lease_s, min(1.0, max(0.0, progress)), now, job_id, worker),
                ).fetchone()
        if row is None:
            return "lost"
        return "ok" if row["cancel_requested_at"] is None else "cancel"

    def finish(self, job_id: str, worker: str, result: Any, artifacts: dict[str, bytes]) -> bool:
        """Store the result and mark the job succeeded (only while ``worker`` owns it)."""
        now = time.time()
        text = json.dumps(result, allow_nan=False, separators=(",", ":"))
        with self._tx() as db:
            row = db.execute(
                "UPDATE jobs SET status = 'succeeded', progress = 1, finished_at = ?, "
                "updated_at = ?, expires_at = ?, lease_until = NULL "
                "WHERE id = ? AND worker = ? AND status = 'running' RETURNING id",
                (now, now, now + self.retention_s, job_id, worker)).fetchone()
            if row is None:
                return False
            db.execute("INSERT OR REPLACE INTO results (job_id, result) VALUES (?, ?)",
                       (job_id, text))
            db.executemany(
                "INSERT OR REPLACE INTO artifacts (job_id, name, data) VALUES (?, ?, ?)",
                [(job_id, name, data) for name, data in artifacts.items()])
            outcome = result.get("outcome") if isinstance(result, dict) else None
            if isinstance(outcome, dict):
                db.execute("INSERT OR REPLACE INTO outcomes (job_id, outcome) VALUES (?, ?)",
                           (job_id, json.dumps(outcome, allow_nan=False)))
        return True

    def end(self, job_id: str, worker: str | None, status: str, error: str | None) -> bool:
        """Mark a running job ``failed`` or ``cancelled`` (owned by ``worker`` when given)."""
        now = time.time()
        owner = "" if worker is None else " AND worker = ?"
        args: tuple[Any, ...] = (status, error, now, now, now + self.retention_s, job_id)
        with self._tx() as db:
            row = db.execute(
                "UPDATE jobs SET status = ?, error = ?, finished_at = ?, updated_at = ?, "
                f"expires_at = ?, lease_until = NULL WHERE id = ? AND status = 'running'{owner} "
                "RETURNING id", args + ((worker,) if worker is not None else ())).fetchone()
        return row is not None

    # -- the supervisor's side --------------------------------------------------------------

    def _requeue(self, db: sqlite3.Connection, row: sqlite3.Row, reason: str,
                 refund: bool = False) -> None:
        now = time.time()
        attempts = row["attempts"] - (1 if refund else 0)
        if row["cancel_requested_at"] is not None:
            status, error = "cancelled", None
        elif attempts >= row["max_attempts"]:
            status, error = "failed", f"{reason}; gave up after {attempts} attempt(s)"
        else:
            db.execute(
                "UPDATE jobs SET status = 'queued', attempts = ?, error = ?, worker = NULL, "
                "lease_until = NULL, progress = 0, updated_at = ? "
                "WHERE id = ? AND status = 'running'",
                (attempts, reason, now, row["id"]))
            log.warning("job %s requeued: %s", row["id"], reason)
            return
        db.execute(
            "UPDATE jobs SET status = ?, error = ?, attempts = ?, worker = NULL, "
            "lease_until = NULL, finished_at = ?, updated_at = ?, expires_at = ? "
            "WHERE id = ? AND status = 'running'",
            (status, error, attempts, now, now, now + self.retention_s, row["id"]))
        log.warning("job %s %s: %s", row["id"], status, reason)

    def requeue_of(self, worker: str, reason: str, refund: bool = False) -> None:
        """Requeue (or fail, when out of attempts) the running jobs of ``worker``."""
        with self._tx() as db:
            for row in db.execute(
                "SELECT id, attempts, max_attempts, cancel_requested_at FROM jobs "
                "WHERE status = 'running' AND worker = ?", (worker,)).fetchall():
                self._requeue(db, row, reason, refund)

    def recover(self, skip: Callable[[str], bool] = lambda w: False) -> int:
        """Requeue running jobs whose worker is gone: its lease expired, or its process on this
        host is dead (``skip`` exempts workers the caller supervises). Returns how many."""
        now = time.time()
        n = 0
        with self._tx() as db:
            for row in db.execute(
                "SELECT id, attempts, max_attempts, cancel_requested_at, worker, lease_until "
                "FROM jobs WHERE status = 'running'").fetchall():
                if skip(row["worker"] or ""):
                    continue
                if (row["lease_until"] or 0) < now:
                    reason = f"worker {row['worker']} stopped renewing its lease"
                elif _owner_gone(row["worker"]):
                    reason = f"worker {row['worker']} died"
                else:
                    continue
                self._requeue(db, row, reason)
                n += 1
        return n

    def running_of(self, workers: builtins.list[str]) -> builtins.list[sqlite3.Row]:
        """Running jobs of ``workers``: id, worker, started_at, time_limit_s, cancel time."""
        if not workers:
            return []
        marks = ", ".join("?" * len(workers))
        return self._conn().execute(
            "SELECT id, worker, started_at, time_limit_s, cancel_requested_at FROM jobs "
            f"WHERE status = 'running' AND worker IN ({marks})", workers).fetchall()

    def purge(self) -> int:
        """Delete jobs past their retention; returns how many."""
        with self._tx() as db:
            cur = db.execute("DELETE FROM jobs WHERE expires_at IS NOT NULL AND expires_at < ?",
                             (time.time(),))
            return cur.rowcount

    # -- lifecycle --------------------------------------------------------------------------

    def start_pool(self, workers: int, *, tick_s: float = 0.25, preload: bool = True) -> None:
        """Start ``workers`` worker processes under a supervisor thread."""
        if workers > 0 and self._supervisor is None:
            from app.jobs.workers import Supervisor

            self._supervisor = Supervisor(self, workers, tick_s=tick_s, preload=preload)
            self._supervisor.start()

    def close(self) -> None:
        if self._supervisor is not None:
            self._supervisor.stop()
            self._supervisor = None
        db = getattr(self._local, "db", None)
        if db is not None:
            db.close()
            self._local.db = None


def _no_result(job: Job) -> str:
    if job.status == "failed":
        return f"job {job.id} failed: {job.error}"
    if job.status == "cancelled":
        return f"job {job.id} was cancelled"
    return f"job {job.id} is {job.status}; its result is not there yet"
