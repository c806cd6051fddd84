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

Every change is one transaction (``BEGIN IMMEDIATE``; ``synchronous=FULL``), so a job is on
disk before ``submit`` returns. A worker claims the oldest queued job with one
``UPDATE … WHERE id = (SELECT … LIMIT 1) AND status = 'queued' RETURNING …`` and renews its
lease while it runs; its writes (progress, result) only apply while it still owns the job.

Workers are processes started with the ``spawn`` context (the server runs threads). A
:class:`Supervisor` (a thread in the server, or the ``worker`` command) starts them,
replaces any that dies (its job is requeued while attempts last, else failed with the
reason), kills one whose job is past its time limit (the job fails with reason
``"timeout"``) or was cancelled and does not stop, requeues jobs whose worker vanished
(lease expired, or its process on this host is gone), and purges jobs past retention.
"""

from __future__ import annotations

import builtins
import contextlib
import json
import logging
import multiprocessing
import os
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any

from app.core.children import die_with_parent
from app.jobs.base import (
    IdempotencyConflict,
    Job,
    JobBackend,
    JobNotFound,
    JobStateError,
    QueueFull,
    body_hash,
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
CREATE TABLE IF NOT EXISTS artifacts (
    job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (job_id, name)
);
"""

_COLUMNS = (
    "id, kind, inputs, status, progress, attempts, max_attempts, created_at, updated_at, "
    "started_at, finished_at, expires_at, error, cancel_requested_at, idempotency_key, worker, "
    "(SELECT group_concat(name, char(31)) FROM artifacts WHERE job_id = jobs.id) AS names"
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
        lease_s: float = 10.0,
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.queue_bound, self.max_attempts = queue_bound, max_attempts
        self.time_limit_s, self.retention_s, self.lease_s = time_limit_s, retention_s, lease_s
        self._local = threading.local()
        self._supervisor: Supervisor | None = None
        self._workers = 0
        self._conn().executescript(SCHEMA)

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
            self._local.db = db
        return db

    @contextlib.contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        """A write transaction (``BEGIN IMMEDIATE``: the write lock is taken up front)."""
        db = self._conn()
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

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
        )

    def _get(self, db: sqlite3.Connection, job_id: str) -> Job:
        row = db.execute(f"SELECT {_COLUMNS} FROM jobs WHERE id = ? AND "
                         "(expires_at IS NULL OR expires_at >= ?)",
                         (job_id, time.time())).fetchone()
        if row is None:
            raise JobNotFound(f"no job {job_id}")
        return self._job(row)

    # -- the interface ----------------------------------------------------------------------

    def submit(
        self, kind: str, inputs: dict[str, Any], *, idempotency_key: str | None = None,
        fingerprint: Any = None, time_limit_s: float | None = None,
    ) -> tuple[Job, bool]:
        digest = body_hash(kind, inputs if fingerprint is None else fingerprint)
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

    def get(self, job_id: str) -> Job:
        return self._get(self._conn(), job_id)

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

    def cancel(self, job_id: str) -> Job:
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

    def delete(self, job_id: str) -> None:
        with self._tx() as db:
            job = self._get(db, job_id)
            if job.status == "running":
                raise JobStateError(job, f"job {job_id} is running: cancel it first")
            db.execute("DELETE FROM jobs WHERE id = ?", (job_id,))

    def result(self, job_id: str) -> Any:
        db = self._conn()
        job = self._get(db, job_id)
        row = db.execute("SELECT result FROM results WHERE job_id = ?", (job_id,)).fetchone()
        if job.status != "succeeded" or row is None:
            raise JobStateError(job, _no_result(job))
        return json.loads(row["result"])

    def artifact(self, job_id: str, name: str) -> bytes:
        db = self._conn()
        self._get(db, job_id)
        row = db.execute("SELECT data FROM artifacts WHERE job_id = ? AND name = ?",
                         (job_id, name)).fetchone()
        if row is None:
            raise JobNotFound(f"job {job_id} has no artifact {name!r}")
        return bytes(row["data"])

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


# -- worker processes -----------------------------------------------------------------------


def worker_main(path: str, options: dict[str, Any]) -> None:
    """Entry point of a worker process: claim jobs and run them until the parent goes away."""
    from app.jobs.runners import Cancelled, failure_reason, preload, run_job

    parent = int(options.get("parent") or os.getppid())
    die_with_parent(parent)  # SIGTERM ends it, Ctrl-C is the supervisor's, dies with it
    if options.get("preload"):
        preload()
    store = SqliteJobs(path, lease_s=options["lease_s"], retention_s=options["retention_s"])
    me = worker_id()
    state: dict[str, Any] = {"job": None, "flag": "ok"}
    lock = threading.Lock()
    beat = max(0.05, min(1.0, options["lease_s"] / 4))

    def heartbeat() -> None:
        while True:
            time.sleep(beat)
            if os.getppid() != parent:
                os._exit(3)  # the supervisor is gone: stop; the job's lease will lapse
            with lock:
                job = state["job"]
            if job is not None:
                try:
                    flag = store.heartbeat(job, me)
                except sqlite3.Error:
                    continue
                with lock:
                    if state["job"] == job:
                        state["flag"] = flag

    threading.Thread(target=heartbeat, daemon=True, name="heartbeat").start()
    idle = 0.01
    while True:
        if os.getppid() != parent:
            return
        if not store.has_queued():
            time.sleep(idle)
            idle = min(0.05, idle * 2)
            continue
        claimed = store.claim(me)
        if claimed is None:
            continue
        idle = 0.01
        job_id, kind, inputs = claimed
        with lock:
            state["job"], state["flag"] = job_id, "ok"
        last = [0.0]

        def progress(fraction: float, job_id: str = job_id, last: list[float] = last) -> None:
            now = time.monotonic()
            if now - last[0] >= 0.1 or fraction >= 1.0:
                last[0] = now
                try:
                    flag = store.heartbeat(job_id, me, fraction)
                except sqlite3.Error:  # progress is best effort; the job goes on
                    flag = "ok"
                with lock:
                    if state["flag"] == "ok":
                        state["flag"] = flag
            with lock:
                flag = state["flag"]
            if flag != "ok":
                raise Cancelled(flag)

        try:
            result, artifacts = run_job(kind, inputs, progress)
        except Cancelled as exc:
            if exc.args and exc.args[0] == "cancel":
                store.end(job_id, me, "cancelled", None)
        except Exception as exc:
            store.end(job_id, me, "failed", failure_reason(exc))
        else:
            try:
                store.finish(job_id, me, result, artifacts)
            except (TypeError, ValueError) as exc:
                store.end(job_id, me, "failed", f"the result is not JSON: {exc}")
        with lock:
            state["job"] = None


class Supervisor:
    """Keeps ``n`` worker processes running against one store, and enforces time limits."""

    def __init__(self, store: SqliteJobs, n: int, *, tick_s: float = 0.25,
                 cancel_grace_s: float = 2.0, preload: bool = True) -> None:
        self.store, self.n, self.tick_s, self.cancel_grace_s = store, n, tick_s, cancel_grace_s
        self._ctx = multiprocessing.get_context("spawn")
        self._procs: list[BaseProcess | None] = [None] * n
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._options = {"lease_s": store.lease_s, "retention_s": store.retention_s,
                         "preload": preload}
        self._lock = threading.Lock()

    @property
    def pids(self) -> list[int]:
        """The worker processes' ids."""
        return [p.pid for p in self._procs if p is not None and p.pid is not None]

    def _spawn(self, slot: int) -> None:
        options = {**self._options, "parent": os.getpid()}
        proc = self._ctx.Process(target=worker_main, args=(str(self.store.path), options),
                                 name=f"mitl-job-worker-{slot}", daemon=True)
        proc.start()
        self._procs[slot] = proc

    def _mine(self) -> dict[str, int]:
        return {worker_id(p.pid): k for k, p in enumerate(self._procs)
                if p is not None and p.pid is not None}

    def start(self, *, thread: bool = True) -> None:
        """Recover jobs left by a crash, start the workers and (by default) the monitor."""
        n = self.store.recover()
        if n:
            log.warning("recovered %d job(s) left running", n)
        for slot in range(self.n):
            self._spawn(slot)
        if thread:
            self._thread = threading.Thread(target=self.run, daemon=True, name="job-supervisor")
            self._thread.start()

    def run(self) -> None:
        """The monitor loop (until :meth:`stop`)."""
        last_recover = last_purge = 0.0
        while not self._stop.wait(self.tick_s):
            try:
                self.tick()
                now = time.monotonic()
                if now - last_recover >= min(self.store.lease_s / 2, 2.0):
                    last_recover = now
                    mine = self._mine()
                    self.store.recover(skip=mine.__contains__)
                if now - last_purge >= 60.0:
                    last_purge = now
                    self.store.purge()
            except Exception:  # pragma: no cover - keep supervising whatever happens
                log.exception("job supervisor tick failed")

    def _kill(self, slot: int) -> None:
        proc = self._procs[slot]
        if proc is not None:
            proc.kill()
            proc.join(5)

    def tick(self) -> None:
        """One round: replace dead workers, kill overrunning or cancelled jobs."""
        with self._lock:
            if self._stop.is_set():
                return
            for slot, proc in enumerate(self._procs):
                if proc is not None and not proc.is_alive():
                    wid = worker_id(proc.pid)
                    self.store.requeue_of(
                        wid, f"worker process {wid} died (exit code {proc.exitcode})")
                    self._spawn(slot)
            mine = self._mine()
            now = time.time()
            for row in self.store.running_of(list(mine)):
                slot = mine[row["worker"]]
                if now - row["started_at"] > row["time_limit_s"]:
                    self._kill(slot)
                    self.store.end(row["id"], row["worker"], "failed", "timeout")
                    log.warning("job %s killed: over its time limit of %g s", row["id"],
                                row["time_limit_s"])
                    self._spawn(slot)
                elif (row["cancel_requested_at"] is not None
                      and now - row["cancel_requested_at"] > self.cancel_grace_s):
                    self._kill(slot)
                    self.store.end(row["id"], row["worker"], "cancelled", None)
                    self._spawn(slot)

    def stop(self) -> None:
        """Stop the workers; their running jobs go back to the queue (attempt refunded)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)
        with self._lock:
            for proc in self._procs:
                if proc is not None:
                    proc.terminate()
            for proc in self._procs:
                if proc is not None:
                    proc.join(3)
                    if proc.is_alive():
                        proc.kill()
                        proc.join(3)
                    self.store.requeue_of(worker_id(proc.pid), "the worker was stopped",
                                          refund=True)
            self._procs = [None] * self.n
