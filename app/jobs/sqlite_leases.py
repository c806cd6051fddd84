"""The embedded store's worker side: claims, leases, results, requeues and recovery.

A worker claims the oldest queued job with one ``UPDATE … WHERE id = (SELECT … LIMIT 1) AND
status = 'queued' RETURNING …`` and renews its lease while it runs; its writes (progress,
result) only apply while it still owns the job. A job whose worker is gone (its lease ran
out, or its process on this host is dead) goes back to the queue while attempts last, else
fails with the reason. Workers are named ``host:pid`` (:func:`worker_id`); the processes
themselves are in :mod:`app.jobs.workers`.
"""

from __future__ import annotations

import builtins
import json
import logging
import os
import socket
import sqlite3
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app.jobs.sqlite_store import SqliteStore

__all__ = ["HOST", "LeasedStore", "worker_id"]

log = logging.getLogger("app.jobs")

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


class LeasedStore(SqliteStore):
    """The SQLite job store with the transactions of its workers and their supervisor."""

    # -- the worker's side ------------------------------------------------------------------

    per_client = 0
    """Jobs one client may run at once (0: no cap); see :meth:`claim`."""

    @staticmethod
    def _running(db: sqlite3.Connection) -> dict[str | None, int]:
        """Running jobs per client (a few rows: at most one per worker)."""
        return dict(db.execute("SELECT client, count(*) FROM jobs WHERE status = 'running' "
                               "GROUP BY client").fetchall())

    def has_queued(self) -> bool:
        """Whether a job waits that :meth:`claim` would take (a cheap read, before trying
        to claim)."""
        db = self._conn()
        if self.per_client <= 0:
            return db.execute(
                "SELECT 1 FROM jobs WHERE status = 'queued' LIMIT 1").fetchone() is not None
        running = self._running(db)
        return any(running.get(client, 0) < self.per_client for (client,) in db.execute(
            "SELECT DISTINCT client FROM jobs WHERE status = 'queued'"))

    def _pick(self, db: sqlite3.Connection) -> str | None:
        """The queued job :meth:`claim` takes: the oldest job of the client running fewest
        (below :attr:`per_client`), the oldest first among equals; one index-only pass over
        the queue's clients (index ``jobs_by_client``)."""
        running = self._running(db)
        if not running:
            row = db.execute("SELECT id FROM jobs WHERE status = 'queued' "
                             "ORDER BY created_at, rowid LIMIT 1").fetchone()
            return None if row is None else str(row[0])
        cap = self.per_client if self.per_client > 0 else 1 << 30
        best: tuple[int, float] | None = None
        chosen: str | None = None
        for client, oldest in db.execute("SELECT client, min(created_at) FROM jobs "
                                         "WHERE status = 'queued' GROUP BY client"):
            busy = running.get(client, 0)
            if busy < cap and (best is None or (busy, oldest) < best):
                best, chosen = (busy, oldest), client
        if best is None:
            return None
        row = db.execute("SELECT id FROM jobs WHERE status = 'queued' AND client IS ? "
                         "ORDER BY created_at, rowid LIMIT 1", (chosen,)).fetchone()
        return None if row is None else str(row[0])

    def claim(self, worker: str) -> tuple[str, str, dict[str, Any]] | None:
        """Atomically take a queued job: ``(id, kind, inputs)``, or ``None``.

        Fair across clients (the ``client`` of the submission): the oldest job of the
        clients that run fewest jobs now, and never one of a client that runs
        :attr:`per_client` already (so another client's job, submitted later, finds a
        worker)."""
        now = time.time()
        with self._tx() as db:
            chosen = self._pick(db)
            if chosen is None:
                return None
            row = db.execute(
                "UPDATE jobs SET status = 'running', attempts = attempts + 1, worker = ?, "
                "lease_until = ?, started_at = ?, updated_at = ?, progress = 0, error = NULL "
                "WHERE id = ? AND status = 'queued' RETURNING id, kind, inputs",
                (worker, now + self.lease_s, now, now, chosen),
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
        """Store the result and mark the job succeeded (only while ``worker`` owns it).

        A result that the store's disk could never hold (twice its size, journal and file,
        over the file system's size less ``min_free_bytes``) fails the job with a reason
        starting ``disk:`` instead of waiting for room for good."""
        now = time.time()
        text = json.dumps(result, allow_nan=False, separators=(",", ":"))
        size = len(text) + sum(len(data) for data in artifacts.values())
        st = os.statvfs(self.path.parent)
        room = st.f_blocks * st.f_frsize - self.min_free_bytes
        if 2 * size > room:
            return self.end(job_id, worker, "failed",
                            f"disk: the result takes {size} bytes, more than the job store's "
                            f"disk can ever hold ({room // 2} bytes, with its journal); ask "
                            "for fewer samples or plots")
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
