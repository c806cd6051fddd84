"""A live uvicorn server on a free loopback port, for tests that go through real HTTP."""

from __future__ import annotations

import os
import random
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
         "--port", str(port), "--log-level", "warning", "--no-proxy-headers"],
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

def slow_plan(n: int = 30, responses: int = 6, max_seconds: float = 15) -> dict[str, Any]:
    """A plan that holds its planning slot until its budget ``max_seconds`` runs out (422
    budget-exceeded): ``responses`` timed responses ``G (p_i -> F[0,3n+i] q_i)`` with their
    triggers recurrent, on an ``n x n`` grid. Their distinct deadlines make the clock zones
    multiply: at n = 30 with 6 responses the search stores 384,000 product states in 30 s
    with no end in sight, on an idle machine (since the free split's goal-directed cycle
    search, n = 20 with 4 responses answers feasible in 6.5 s, and n = 20 with 6 is still
    searching at 8 s). Small ``n`` and ``responses`` give a quick feasible plan."""
    rng = random.Random(1)
    labels: dict[str, list[str]] = {}
    for i in range(responses):
        for name in (f"p{i}", f"q{i}"):
            labels.setdefault(str(rng.randint(1, n * n)), []).append(name)
    formula = " & ".join([f"G (p{i} -> F[0,{3 * n + i}] q{i})" for i in range(responses)]
                         + [f"G F p{i}" for i in range(responses)])
    return {
        "workspace": {"cells": [n, n], "l_hat": "0", "l0": "0.5", "numbering": "row-major",
                      "labels": labels},
        "transitions": {"duration": "1"},
        "formula": formula,
        "options": {"max_seconds": max_seconds},
    }
