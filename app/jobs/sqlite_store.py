"""The embedded backend's store: the SQLite job table (WAL) and every transaction on it.

Storage (``<data_dir>/jobs.sqlite``)::

    jobs(id TEXT PRIMARY KEY,            -- UUID4
         kind TEXT, inputs TEXT,          -- JSON
         status TEXT,                     -- queued | running | succeeded | failed | cancelled
         progress REAL, attempts INTEGER, max_attempts INTEGER, time_limit_s REAL,
         error TEXT,                      -- the reason of a failure ("timeout", ...)
         worker TEXT, lease_until REAL,   -- "host:pid" of the claimant; heartbeat lease
         cancel_requested_at REAL,
         idempotency_key TEXT UNIQUE, body_hash TEXT,
         created_at, updated_at, started_at, finished_at, expires_at REAL,
         client TEXT)                     -- who submitted it (app.core.clients), for the
                                          -- per-client share of the workers
    results(job_id TEXT PRIMARY KEY → jobs ON DELETE CASCADE, result TEXT)          -- JSON
    artifacts(job_id → jobs ON DELETE CASCADE, name TEXT, data BLOB, PRIMARY KEY(job_id, name))
    outcomes(job_id TEXT PRIMARY KEY → jobs ON DELETE CASCADE, outcome TEXT)  -- the result's
                                                                      -- "outcome" (JSON)

Every change is one transaction (``BEGIN IMMEDIATE``; ``synchronous=FULL``), so a job is on
disk before ``submit`` returns. :class:`SqliteStore` holds the schema, the connections and
the client's side (submit, read, cancel, delete); the workers' and the supervisor's side
(claims, leases, requeues) is :class:`~app.jobs.sqlite_leases.LeasedStore`. The store
refuses (503) what it could not keep: see :mod:`app.jobs.store_health`.
"""

from __future__ import annotations

import builtins
import contextlib
import json
import logging
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from app.jobs.base import (
    BackendUnavailable,
    Download,
    IdempotencyConflict,
    Job,
    JobBackend,
    JobNotFound,
    JobStateError,
    QueueFull,
    body_hash,
    no_result,
)
from app.jobs.sqlite_blobs import open_blob
from app.jobs.store_health import (
    FULL_RETRY_S,
    OTHER_RETRY_S,
    RESERVE_BYTES,
    FileIdentity,
    free_bytes,
    guarded,
    integrity_problem,
    is_store_error,
    keep_reserve,
)

__all__ = ["RESERVE_BYTES", "SCHEMA", "SqliteStore"]

_T = TypeVar("_T")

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
    expires_at REAL,
    client TEXT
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


class SqliteStore(JobBackend):
    """The SQLite job store, the client's side; one connection per thread."""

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
        self._schema = False
        self._corrupt: str | None = None
        try:
            self._integrity()
            if self._corrupt is None:
                self._conn()
                self._keep_reserve()
        except sqlite3.Error as exc:  # read-only, full...: unavailable (503) until it works
            if not is_store_error(exc):
                raise
            log.warning("the job store %s cannot be used now: %s", self.path, exc)
        self._identity = FileIdentity(self.path)

    @property
    def reserve(self) -> Path:
        """A file of ``RESERVE_BYTES`` kept next to the store: given back to the file system
        when a full disk refuses a delete or a cancel, so that the API can always free space
        (and mark jobs ended); made again once there is room."""
        return self.path.parent / (self.path.name + ".reserve")

    def _keep_reserve(self) -> None:
        keep_reserve(self.reserve, self.min_free_bytes)

    def _freeing(self, op: Callable[[], _T]) -> _T:
        """``op()`` (a write that frees space or ends a job); when the disk is full, once more
        after giving the reserve file back."""
        try:
            return op()
        except sqlite3.OperationalError as exc:
            if "full" not in str(exc) or not self.reserve.exists():
                raise
            log.warning("the job store's disk is full: the reserve file is given back so that "
                        "deletes and cancels go on")
            self.drop_connection()
            with contextlib.suppress(OSError):
                self.reserve.unlink()
            return op()

    def _integrity(self) -> None:
        """At start, before the schema is touched: a store that fails the integrity check is
        left as it is (nothing is created over it) and every use answers 503 naming it."""
        self._corrupt = integrity_problem(self.path)
        if self._corrupt is not None:
            log.error("%s", self._corrupt)

    # -- connections ------------------------------------------------------------------------

    def _conn(self) -> sqlite3.Connection:
        if self._corrupt is not None:
            raise BackendUnavailable(self._corrupt, retry_after=OTHER_RETRY_S)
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
                columns = {r[1] for r in db.execute("PRAGMA table_info(jobs)")}
                if "client" not in columns:  # a store made before the column existed
                    with contextlib.suppress(sqlite3.OperationalError):  # another did it
                        db.execute("ALTER TABLE jobs ADD COLUMN client TEXT")
                db.execute("CREATE INDEX IF NOT EXISTS jobs_by_client "
                           "ON jobs (status, client, created_at)")  # per-client shares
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
        self._keep_reserve()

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
        fingerprint: Any = None, time_limit_s: float | None = None, client: str | None = None,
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
                "idempotency_key, body_hash, created_at, updated_at, client) "
                "VALUES (?, ?, ?, 'queued', ?, ?, ?, ?, ?, ?, ?)",
                (job_id, kind, json.dumps(inputs, allow_nan=False), self.max_attempts,
                 time_limit_s or self.time_limit_s, idempotency_key, digest, now, now, client),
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
        out = self._freeing(lambda: self._cancel(job_id))
        self.changed(job_id)
        return out

    def _cancel(self, job_id: str) -> Job:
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
            return self._get(db, job_id)

    @guarded
    def delete(self, job_id: str) -> None:
        self._identity.check()

        def op() -> None:
            with self._tx() as db:
                job = self._get(db, job_id)
                if job.status == "running":
                    raise JobStateError(job, f"job {job_id} is running: cancel it first")
                db.execute("DELETE FROM jobs WHERE id = ?", (job_id,))

        self._freeing(op)
        self.changed(job_id)

    @guarded
    def result(self, job_id: str) -> Any:
        db = self._conn()
        job = self._get(db, job_id)
        row = db.execute("SELECT result FROM results WHERE job_id = ?", (job_id,)).fetchone()
        if job.status != "succeeded" or row is None:
            raise JobStateError(job, no_result(job))
        return json.loads(row["result"])

    @guarded
    def result_text(self, job_id: str) -> str:
        db = self._conn()
        job = self._get(db, job_id)
        row = db.execute("SELECT result FROM results WHERE job_id = ?", (job_id,)).fetchone()
        if job.status != "succeeded" or row is None:
            raise JobStateError(job, no_result(job))
        text: str = row["result"]
        return text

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
    def download(self, job_id: str, name: str | None = None) -> Download:
        """The result or artifact as an incremental BLOB read on a connection of its own
        (:func:`app.jobs.sqlite_blobs.open_blob`)."""
        db = self._conn()
        job = self._get(db, job_id)
        if name is None:
            row = db.execute("SELECT rowid FROM results WHERE job_id = ?", (job_id,)).fetchone()
            if job.status != "succeeded" or row is None:
                raise JobStateError(job, no_result(job))
            return open_blob(self.path, "results", "result", row[0])
        row = db.execute("SELECT rowid FROM artifacts WHERE job_id = ? AND name = ?",
                         (job_id, name)).fetchone()
        if row is None:
            raise JobNotFound(f"job {job_id} has no artifact {name!r}")
        return open_blob(self.path, "artifacts", "data", row[0])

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

    def close(self) -> None:
        db = getattr(self._local, "db", None)
        if db is not None:
            db.close()
            self._local.db = None
