"""A live uvicorn server on a free loopback port, for tests that go through real HTTP."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@contextmanager
def live_server(data_dir: Path, ready: bool = True, **env: str) -> Iterator[str]:
    """Start ``uvicorn app.main:app`` on 127.0.0.1; yield its base URL once ``/readyz``
    answers 200 (``ready``; else once ``/healthz`` does: for a server that is meant never to
    be ready, such as one over a corrupt store); stop it."""
    port = free_port()
    # The server's own settings, whatever an earlier test put in this process's environment
    # (tests/app/conftest.py turns job workers off for in-process apps).
    environ = {k: v for k, v in os.environ.items() if not k.startswith("MITL_")}
    environ.update({"MITL_DATA_DIR": str(data_dir), "MITL_JOB_WORKERS": "2",
                    "MPLBACKEND": "Agg", **env})
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "app.main:app", "--host", "127.0.0.1",
         "--port", str(port), "--log-level", "warning"],
        cwd=ROOT, env=environ, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        probe = "/readyz" if ready else "/healthz"
        while True:
            if proc.poll() is not None:
                out = proc.stdout.read().decode() if proc.stdout else ""
                raise RuntimeError(f"the server exited with {proc.returncode}:\n{out}")
            try:
                # Ready, not only alive: its planning and job workers have warmed up, and its
                # own warm-up request no longer holds a planning slot.
                with urllib.request.urlopen(url + probe, timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f"the server did not answer {probe} 200 within 120 s")
            time.sleep(0.2)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()

def slow_plan(n: int = 70) -> dict[str, Any]:
    """W1 of bench/plan.py on an n x n grid: a plan that takes seconds at n = 70."""

    def rid(x: int, y: int) -> int:
        return 1 + x + n * y

    labels: dict[str, list[str]] = {str(rid(n - 1, 0)): ["a"], str(rid(n - 1, n - 1)): ["b"],
                                    str(rid(0, n - 1)): ["c"]}
    for y in range(1, n - 1):
        labels[str(rid(n // 2, y))] = ["o"]
    return {
        "workspace": {"cells": [n, n], "l_hat": "0", "l0": "0.5", "numbering": "row-major",
                      "labels": labels},
        "transitions": {"duration": "1"},
        "formula": "G F a & G F b & G F c & G !o",
        "options": {"objective": "weighted", "alpha": "10"},
    }
