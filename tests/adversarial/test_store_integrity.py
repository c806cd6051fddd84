"""A corrupted job store is detected at start (SQLite's ``quick_check``) and /readyz says so;
nothing is created over it (issue 20, case 8: a ``jobs.sqlite`` with damaged pages answered
/readyz 200). Loopback only."""

from __future__ import annotations

import json
import random
import sqlite3
from pathlib import Path

from app.jobs.embedded import SqliteJobs
from tests.adversarial._live import request, server


def _damage_an_index_page(path: Path) -> None:
    db = sqlite3.connect(path)
    (page_size,) = db.execute("PRAGMA page_size").fetchone()
    pages = [p for (name, p) in db.execute("SELECT name, pageno FROM dbstat ORDER BY pageno")
             if name.startswith("sqlite_autoindex_jobs")]
    db.close()
    data = bytearray(path.read_bytes())
    rng = random.Random(2)
    start = (pages[0] - 1) * page_size + 8  # keep the page's header, scramble its cells
    for k in range(start, start + page_size - 8):
        data[k] = rng.randrange(256)
    path.write_bytes(bytes(data))


def test_a_corrupt_store_is_detected_at_start(tmp_path: Path) -> None:
    store = SqliteJobs(tmp_path / "jobs.sqlite")
    for k in range(20):
        store.submit("test", {"echo": "x" * 3000}, idempotency_key=f"key-{k}")
    store.close()  # checkpointed: the pages are in the main file
    _damage_an_index_page(tmp_path / "jobs.sqlite")
    before = (tmp_path / "jobs.sqlite").read_bytes()
    with server(tmp_path, ready=False, enable_test_jobs=1) as url:
        ready = request(url, "GET", "/readyz")
        assert ready.status == 503, (ready.status, ready.body[:300])
        detail = json.loads(ready.body)["detail"]
        assert "corrupt (integrity check" in detail and "jobs.sqlite" in detail
        submitted = request(url, "POST", "/v1/test-jobs", b"{}")
        assert submitted.status == 503  # nothing accepted into a corrupt store
        assert request(url, "GET", "/healthz").status == 200  # the process still answers
    assert (tmp_path / "jobs.sqlite").read_bytes() == before  # left as it was
