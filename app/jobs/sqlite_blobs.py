"""Downloads from the embedded store: a result or artifact read in pieces with SQLite's
incremental BLOB I/O (``sqlite3_blob_open``), never whole.

Each download has a connection of its own; its open BLOB holds a read transaction, a
snapshot (WAL), so a job deleted or purged meanwhile is still read whole, and the value is
released when the download is closed.
"""

from __future__ import annotations

import contextlib
import sqlite3
from pathlib import Path

from app.jobs.base import Download

__all__ = ["open_blob"]


class _BlobDownload(Download):
    """A BLOB (or TEXT) value read in pieces; it holds its connection until closed."""

    def __init__(self, db: sqlite3.Connection, blob: sqlite3.Blob) -> None:
        self.db, self.blob, self.size = db, blob, len(blob)

    def read(self, offset: int, n: int) -> bytes:
        self.blob.seek(offset)
        return self.blob.read(n)

    def close(self) -> None:
        with contextlib.suppress(sqlite3.Error):
            self.blob.close()
        self.db.close()


def open_blob(path: Path, table: str, column: str, rowid: int) -> Download:
    """The value of ``table.column`` in row ``rowid`` of the store at ``path``, opened."""
    own = sqlite3.connect(path, timeout=30.0, isolation_level=None, check_same_thread=False)
    try:
        own.execute("PRAGMA busy_timeout=30000")
        return _BlobDownload(own, own.blobopen(table, column, rowid, readonly=True))
    except BaseException:
        own.close()
        raise
