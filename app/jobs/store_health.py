"""The embedded store's health: a deleted, replaced, read-only or full store is *unavailable*.

SQLite keeps writing to a database file that was deleted (unlinked) while open, and its
errors (``OperationalError: database or disk is full``, ``attempt to write a readonly
database``) are not the client's fault. So the store checks that its path still names the
file it opened (:class:`FileIdentity`), that the disk has room (:func:`free_bytes`), and
turns SQLite's errors into :class:`~app.jobs.base.BackendUnavailable` (:func:`guarded`): the
API answers 503 with ``Retry-After``, never 202 for a job it cannot keep, never 500.
Workers that meet these errors back off (:class:`Backoff`) instead of crash-looping.

>>> b = Backoff(first_s=0.5, cap_s=4.0)
>>> [b.next() for _ in range(5)]
[0.5, 1.0, 2.0, 4.0, 4.0]
>>> b.reset(); b.next()
0.5
"""

from __future__ import annotations

import contextlib
import functools
import os
import sqlite3
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from app.jobs.base import BackendUnavailable

__all__ = ["RESERVE_BYTES", "Backoff", "FileIdentity", "free_bytes", "guarded",
           "integrity_problem", "keep_reserve", "unavailable"]

RESERVE_BYTES = 512 << 10
"""Size of the store's reserve file: room for the journal of a few deletes and cancels on a
full disk."""

_F = TypeVar("_F", bound=Callable[..., Any])

FULL_RETRY_S = 30
OTHER_RETRY_S = 5


def unavailable(exc: sqlite3.Error, path: Path | str) -> BackendUnavailable:
    """The :class:`BackendUnavailable` that a SQLite error of the store means."""
    text = str(exc)
    if "full" in text:
        return BackendUnavailable(f"the job store's disk is full ({path}: {text}); nothing "
                                  "was stored", retry_after=FULL_RETRY_S)
    if "readonly" in text or "read-only" in text:
        return BackendUnavailable(f"the job store is read-only ({path}: {text}); nothing "
                                  "was stored", retry_after=OTHER_RETRY_S)
    return BackendUnavailable(f"the job store cannot be used ({path}: {text})",
                              retry_after=OTHER_RETRY_S)


def is_store_error(exc: BaseException) -> bool:
    """Whether ``exc`` is the store failing (not a constraint or a programming error)."""
    return isinstance(exc, sqlite3.OperationalError) or type(exc) is sqlite3.DatabaseError


def guarded(fn: _F) -> _F:
    """A method of the store whose SQLite failures become :class:`BackendUnavailable`."""

    @functools.wraps(fn)
    def wrapper(self: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return fn(self, *args, **kwargs)
        except sqlite3.Error as exc:
            if is_store_error(exc):
                self.drop_connection()
                raise unavailable(exc, self.path) from None
            raise

    return wrapper  # type: ignore[return-value]


class FileIdentity:
    """The device and inode of the file a path named when it was opened."""

    def __init__(self, path: Path) -> None:
        self.path = path
        st = os.stat(path)
        self.key = (st.st_dev, st.st_ino)

    def problem(self) -> str | None:
        """Why the path no longer names that file (deleted, replaced), or None."""
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return f"the job store {self.path} was deleted while the server ran"
        except OSError as exc:
            return f"the job store {self.path} cannot be reached: {exc}"
        if (st.st_dev, st.st_ino) != self.key:
            return f"the job store {self.path} was replaced by another file while the server ran"
        return None

    def check(self) -> None:
        """Raise :class:`BackendUnavailable` (restart needed) unless the file is the same."""
        reason = self.problem()
        if reason is not None:
            raise BackendUnavailable(reason + "; restart the server (jobs accepted since were "
                                     "refused)", retry_after=OTHER_RETRY_S)


def free_bytes(path: Path) -> int:
    """Bytes available to this user on the file system of ``path``."""
    st = os.statvfs(path)
    return st.f_bavail * st.f_frsize


class Backoff:
    """Exponential delays, capped: ``first_s``, twice that, ... up to ``cap_s``."""

    def __init__(self, first_s: float = 0.1, cap_s: float = 5.0) -> None:
        self.first_s, self.cap_s = first_s, cap_s
        self._next = first_s

    def next(self) -> float:
        """The delay to wait now (and double the next one)."""
        delay = self._next
        self._next = min(self.cap_s, self._next * 2)
        return delay

    def reset(self) -> None:
        """Back to the first delay (after a success)."""
        self._next = self.first_s

    @property
    def failing(self) -> bool:
        """Whether the last attempt failed."""
        return self._next != self.first_s


def integrity_problem(path: Path) -> str | None:
    """Why the SQLite file at ``path`` is corrupt (``PRAGMA quick_check``, or not a database
    at all), or ``None`` (also when it does not exist yet, or another process holds it)."""
    if not path.exists():
        return None
    try:
        db = sqlite3.connect(path, timeout=30.0, isolation_level=None)
        try:
            rows = db.execute("PRAGMA quick_check(5)").fetchall()
        finally:
            db.close()
        problems = [str(r[0]) for r in rows if r[0] != "ok"]
    except sqlite3.DatabaseError as exc:
        if isinstance(exc, sqlite3.OperationalError) and "locked" in str(exc):
            return None  # busy, not corrupt
        problems = [str(exc)]
    if not problems:
        return None
    return (f"the job store {path} is corrupt (integrity check: {'; '.join(problems)[:300]}); "
            "it was left as it is: stop the server, move it away (or restore a backup) and "
            "start again")


def keep_reserve(reserve: Path, min_free: int) -> None:
    """Make the reserve file (:data:`RESERVE_BYTES`) when it is missing and the disk has room
    for it and ``min_free`` bytes more (best effort)."""
    if reserve.exists():
        return
    try:
        if free_bytes(reserve.parent) < 2 * RESERVE_BYTES + min_free:
            return
        with open(reserve, "wb") as f:
            f.write(b"\0" * RESERVE_BYTES)
            f.flush()
            os.fsync(f.fileno())
    except OSError:
        with contextlib.suppress(OSError):
            reserve.unlink()
