"""The job store fails under the server: deleted, read-only, full disk, a worker killed.

Submissions answer 503 with Retry-After (never 202 for a job the store cannot keep, never
500), ``/readyz`` says so, workers back off instead of crash-looping, and every job answered
202 completes once the store works again. The read-only and full-disk cases need a small
tmpfs (root); they are skipped, with the reason, where it cannot be mounted.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.adversarial._ops_support import (
    descendants,
    free_port,
    get,
    logs,
    post,
    running,
    serve,
    wait_done,
    wait_for,
)


def _submit(port: int, n: int, seconds: float = 0.05) -> list[str]:
    ids = []
    for _ in range(n):
        status, _, job = post(port, "/v1/test-jobs", {"seconds": seconds})
        assert status == 202, (status, job)
        ids.append(job["id"])
    return ids


def _refused(port: int) -> dict[str, str]:
    """A submission answered 503 with Retry-After (not 202, not 500); its headers."""
    status, headers, body = post(port, "/v1/test-jobs", {"seconds": 0.05})
    assert status == 503, (status, body)
    assert body["type"] == "urn:mitl-planner:problem:jobs-unavailable", body
    assert int(headers["retry-after"]) >= 1
    return headers


def test_deleted_store_refuses_submissions_and_is_not_ready(tmp_path: Path) -> None:
    port, data = free_port(), tmp_path / "data"
    server = serve(data, port, tmp_path / "logs")
    with running(port, server):
        for job_id in _submit(port, 3):
            assert wait_done(port, job_id)["status"] == "succeeded"
        assert get(port, "/readyz")[0] == 200
        for name in ("jobs.sqlite", "jobs.sqlite-wal", "jobs.sqlite-shm"):
            with contextlib.suppress(FileNotFoundError):
                (data / name).unlink()
        for _ in range(5):
            _refused(port)
        status, headers, body = get(port, "/readyz")
        assert status == 503 and "deleted" in body["detail"], (status, body)
        assert int(headers["retry-after"]) >= 1


# -- a small tmpfs --------------------------------------------------------------------------


@contextlib.contextmanager
def tmpfs(where: Path, size: str = "3m") -> Iterator[Path]:
    """A tmpfs of ``size`` at ``where`` (skips the test when it cannot be mounted)."""
    where.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root (mount -t tmpfs -o size=3m)")
    out = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        pytest.skip(f"this machine does not allow a tmpfs mount: {out.stderr.strip()}")
    try:
        yield where
    finally:
        for _ in range(20):
            if subprocess.run(["umount", str(where)], capture_output=True,
                              check=False).returncode == 0:
                break
            time.sleep(0.5)
        else:
            subprocess.run(["umount", "-l", str(where)], capture_output=True, check=False)


def _remount(where: Path, mode: str) -> None:
    subprocess.run(["mount", "-o", f"remount,{mode}", str(where)], check=True,
                   capture_output=True)


def _fill(where: Path) -> Path:
    """Fill the file system of ``where`` to the last byte; the filler's path."""
    filler = where / "filler"
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        for size in (65536, 4096, 1):
            with contextlib.suppress(OSError):
                while os.write(fd, b"\0" * size):
                    pass
    finally:
        os.close(fd)
    return filler


def test_read_only_store_answers_503_and_loses_nothing(tmp_path: Path) -> None:
    """The data directory's file system is read-only when the server starts (a volume
    mounted read-only; Linux refuses to remount it while the store is open for writing);
    once it is writable and the server restarted, every accepted job is there."""
    port, logs_dir = free_port(), tmp_path / "logs"
    with tmpfs(tmp_path / "mnt") as mnt:
        server = serve(mnt / "data", port, logs_dir)
        with running(port, server):
            accepted = _submit(port, 3, seconds=0.05)
            accepted += _submit(port, 2, seconds=30.0)  # still queued or running at the stop
        _remount(mnt, "ro")
        try:
            server = serve(mnt / "data", port, logs_dir)
            with running(port, server):
                for _ in range(5):
                    _refused(port)
                status, headers, body = get(port, "/readyz")
                assert status == 503 and int(headers["retry-after"]) >= 1, (status, body)
                assert "Traceback" not in logs(logs_dir), logs(logs_dir)
        finally:
            _remount(mnt, "rw")
        server = serve(mnt / "data", port, logs_dir)
        with running(port, server):
            assert get(port, "/readyz")[0] == 200
            for job_id in accepted:
                status, _, job = get(port, f"/v1/jobs/{job_id}")
                assert status == 200, (status, job)
                assert job["status"] in ("queued", "running", "succeeded"), job


def test_full_disk_answers_503_workers_back_off_and_nothing_accepted_is_lost(
    tmp_path: Path,
) -> None:
    port, logs_dir = free_port(), tmp_path / "logs"
    with tmpfs(tmp_path / "mnt") as mnt:
        # no free-space margin: SQLite itself meets the full disk
        server = serve(mnt / "data", port, logs_dir, job_workers=2, store_min_free_bytes=0)
        with running(port, server):
            accepted = _submit(port, 5)
            # a running job when the disk fills: its result must wait, not vanish
            accepted += _submit(port, 1, seconds=2.0)
            filler = _fill(mnt)
            answers: list[int] = []
            retry_after = []
            for _ in range(40):
                status, headers, job = post(port, "/v1/test-jobs", {"seconds": 0.05})
                assert status in (202, 503), (status, job)
                answers.append(status)
                if status == 202:
                    accepted.append(job["id"])
                else:
                    retry_after.append(int(headers["retry-after"]))
            assert 503 in answers, answers
            assert min(retry_after) >= 1
            assert get(port, "/readyz")[0] == 503
            workers = descendants(server.pid)
            log_size = len(logs(logs_dir))
            time.sleep(5.0)
            # workers back off: none died and was replaced, the log grows by little
            assert workers <= descendants(server.pid), "a worker crashed while the disk was full"
            assert logs(logs_dir).count("Traceback") == 0, logs(logs_dir)
            assert len(logs(logs_dir)) - log_size < 5000
            filler.unlink()
            wait_for("ready again", lambda: get(port, "/readyz")[0] == 200, timeout=30)
            accepted += _submit(port, 3)
            for job_id in accepted:
                assert wait_done(port, job_id, timeout=90)["status"] == "succeeded", job_id


def test_worker_killed_mid_job_the_job_completes(tmp_path: Path) -> None:
    port = free_port()
    server = serve(tmp_path / "data", port, tmp_path / "logs", job_workers=1)
    with running(port, server):
        (job_id,) = _submit(port, 1, seconds=3.0)
        queued = _submit(port, 3)

        def running_job() -> bool:
            return bool(get(port, f"/v1/jobs/{job_id}")[2]["status"] == "running")

        wait_for("the job runs", running_job)
        for pid in descendants(server.pid):
            with contextlib.suppress(OSError):
                if b"multiprocessing" in Path(f"/proc/{pid}/cmdline").read_bytes():
                    os.kill(pid, signal.SIGKILL)
        job = wait_done(port, job_id, timeout=60)
        assert job["status"] == "succeeded" and job["attempts"] == 2, job
        for other in queued:
            assert wait_done(port, other)["status"] == "succeeded"
