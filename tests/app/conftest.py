"""Shared fixtures of the API tests; the job system's helpers.

Every app the tests build stores its jobs in a temporary directory and starts no job worker
unless a test asks for them (``job_app``), so a TestClient elsewhere never spawns workers
or writes ``./data``.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MITL_DATA_DIR", tempfile.mkdtemp(prefix="mitl-test-data-"))
os.environ.setdefault("MITL_JOB_WORKERS", "0")
# The planning workers start at their first call, not with every app a test builds (each would
# spawn and warm two processes); tests/app/test_warm_start.py turns the warm-up on.
os.environ.setdefault("MITL_PLANNING_WARM_UP", "0")

ROOT = Path(__file__).resolve().parents[2]
TERMINAL = ("succeeded", "failed", "cancelled")


def free_port() -> int:
    """A free TCP port on the loopback interface."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def settings_env(data_dir: Path, **settings: Any) -> dict[str, str]:
    """``MITL_*`` variables for a job-system test: test jobs on, short leases."""
    env = {"MITL_DATA_DIR": str(data_dir), "MITL_ENABLE_TEST_JOBS": "1",
           "MITL_JOB_WORKERS": "2", "MITL_JOB_LEASE_S": "1", "MITL_JOB_PRELOAD": "0"}
    env.update({f"MITL_{k.upper()}": str(v) for k, v in settings.items()})
    return env


@contextmanager
def job_app(data_dir: Path, **settings: Any) -> Iterator[Any]:
    """A TestClient of an app built with these settings (its worker pool running)."""
    from fastapi.testclient import TestClient

    from app.core.config import get_settings
    from app.main import create_app

    with pytest.MonkeyPatch.context() as mp:
        for key, value in settings_env(data_dir, **settings).items():
            mp.setenv(key, value)
        get_settings.cache_clear()
        try:
            with TestClient(create_app()) as client:
                yield client
        finally:
            get_settings.cache_clear()


def wait_job(client: Any, job_id: str, until: tuple[str, ...] = TERMINAL,
             timeout: float = 30.0, progress: float | None = None) -> dict[str, Any]:
    """Poll ``GET /v1/jobs/{id}`` until the status is in ``until`` (and progress reached)."""
    deadline = time.monotonic() + timeout
    while True:
        job: dict[str, Any] = client.get(f"/v1/jobs/{job_id}").json()
        if job.get("status") in until and (progress is None or job["progress"] >= progress):
            return job
        if time.monotonic() > deadline:
            raise AssertionError(f"job {job_id} never reached {until}: {job}")
        time.sleep(0.05)


@pytest.fixture(scope="session")
def redis_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A private redis-server on a free loopback port (skips only if the binary is missing)."""
    exe = shutil.which("redis-server")
    if exe is None:
        pytest.skip("redis-server is not installed (apt-get install -y redis-server); "
                    "the RQ backend tests need it")
    pytest.importorskip("rq", reason="pip install rq redis (the 'test' extra has them)")
    port = free_port()
    where = tmp_path_factory.mktemp("redis")
    proc = subprocess.Popen(
        [exe, "--port", str(port), "--bind", "127.0.0.1", "--dir", str(where), "--save", "",
         "--appendonly", "no", "--protected-mode", "yes"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    import redis

    conn = redis.Redis(port=port)
    deadline = time.monotonic() + 10
    while True:
        try:
            conn.ping()
            break
        except redis.exceptions.ConnectionError:
            if time.monotonic() > deadline or proc.poll() is not None:
                proc.kill()
                raise
            time.sleep(0.05)
    try:
        yield f"redis://127.0.0.1:{port}/0"
    finally:
        proc.terminate()
        proc.wait(10)


def spawn(args: list[str], env: dict[str, str]) -> subprocess.Popen[bytes]:
    """``python <args>`` from the repository root with ``env`` added; its output goes to
    ``<MITL_DATA_DIR>/<pid>.log`` (never to a pipe nobody reads)."""
    log_dir = Path(env.get("MITL_DATA_DIR", tempfile.gettempdir()))
    log_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("wb", dir=log_dir, suffix=".log", delete=False) as log:
        return subprocess.Popen([sys.executable, *args], cwd=ROOT, env={**os.environ, **env},
                                stdout=log, stderr=subprocess.STDOUT)


def stop(proc: subprocess.Popen[bytes]) -> None:
    """Terminate a process started by :func:`spawn`: SIGTERM, a second SIGTERM after 2 s
    (an RQ worker's cold shutdown), SIGKILL after 10 s."""
    for wait in (2, 8):
        if proc.poll() is not None:
            return
        proc.terminate()
        try:
            proc.wait(wait)
            return
        except subprocess.TimeoutExpired:
            pass
    proc.kill()
    proc.wait(5)
