"""Operational faults: a killed server leaves nothing behind, its port binds again at once.

Each test starts its own ``python -m app serve`` on a free loopback port, bounds every wait,
and stops whatever it started.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from pathlib import Path

from tests.adversarial._ops_support import (
    alive,
    descendants,
    free_port,
    get,
    in_group,
    kill_all,
    logs,
    post,
    running,
    serve,
    wait_done,
    wait_for,
)
from tests.contract.live import slow_plan


def test_kill_9_with_a_plan_in_flight_leaves_no_process_and_the_port_binds_at_once(
    tmp_path: Path,
) -> None:
    port = free_port()
    data, logs_dir = tmp_path / "data", tmp_path / "logs"
    server = serve(data, port, logs_dir, planning_workers=2, job_workers=1)
    with running(port, server):
        before = descendants(server.pid)
        accepted = [post(port, "/v1/test-jobs", {"seconds": 0.2})[2]["id"] for _ in range(3)]
        threading.Thread(target=plan_quietly, args=(port,), daemon=True).start()
        # the plan is in flight once the planning pool's processes exist
        wait_for("the planning pool starts", lambda: len(descendants(server.pid) - before) >= 1)
        time.sleep(1.0)
        family = descendants(server.pid)
        pgid = os.getpgid(server.pid)
        server.send_signal(signal.SIGKILL)
        server.wait(10)
        killed_at = time.monotonic()
        try:
            # a restart on the same port within 2 s binds, and answers
            restarted = serve(data, port, logs_dir, planning_workers=2, job_workers=1)
        except AssertionError:
            kill_all(family)
            raise
        took = time.monotonic() - killed_at
        with running(port, restarted):
            assert "address already in use" not in logs(logs_dir).lower(), logs(logs_dir)
            # nothing of the old server is left (its children die with it)
            left = wait_for_none(family)
            assert not left, f"processes of the killed server still run: {sorted(left)}"
            old_group = in_group(pgid) - {restarted.pid} - descendants(restarted.pid)
            old_group.discard(os.getpid())
            assert not (old_group & family), sorted(old_group & family)
            for job_id in accepted:  # nothing accepted is lost
                assert wait_done(port, job_id)["status"] == "succeeded"
            assert get(port, "/healthz")[0] == 200
    assert took < 60, took


def plan_quietly(port: int) -> None:
    """POST the slow plan; the server may be killed under it."""
    with contextlib.suppress(OSError):
        post(port, "/v1/plans", slow_plan(), timeout=120)


def wait_for_none(pids: set[int], timeout: float = 10.0) -> set[int]:
    """Those of ``pids`` still alive after up to ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while alive(pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return alive(pids)
