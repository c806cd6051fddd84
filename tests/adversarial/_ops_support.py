"""Helpers of the operational fault tests: a server process, its descendants, raw sockets.

Everything talks to 127.0.0.1 only; every wait is bounded.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    """A free TCP port on the loopback interface."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def server_env(data_dir: Path, **settings: Any) -> dict[str, str]:
    """The environment of a test server: no ``MITL_`` variable of this process, test jobs
    on, short leases, no preloading nor warm-up; ``settings`` as ``MITL_<NAME>``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("MITL_")}
    env.update({"MITL_DATA_DIR": str(data_dir), "MITL_ENABLE_TEST_JOBS": "1",
                "MITL_JOB_WORKERS": "1", "MITL_JOB_LEASE_S": "1", "MITL_JOB_PRELOAD": "0",
                "MITL_PLANNING_WARM_UP": "0", "MPLBACKEND": "Agg"})
    env.update({f"MITL_{k.upper()}": str(v) for k, v in settings.items()})
    return env


def start(args: list[str], env: dict[str, str], log_dir: Path) -> subprocess.Popen[bytes]:
    """``python <args>`` from the repository root; output to a log file in ``log_dir``."""
    log_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("wb", dir=log_dir, suffix=".log", delete=False) as log:
        return subprocess.Popen([sys.executable, *args], cwd=ROOT, env=env, stdout=log,
                                stderr=subprocess.STDOUT)


def logs(log_dir: Path) -> str:
    """What the processes started in ``log_dir`` printed (the last 6,000 characters)."""
    return "".join(p.read_text(errors="replace") for p in sorted(log_dir.glob("*.log")))[-6000:]


def serve(data_dir: Path, port: int, log_dir: Path, **settings: Any) -> subprocess.Popen[bytes]:
    """``python -m app serve`` on 127.0.0.1:``port``; returns once /healthz answers."""
    proc = start(["-m", "app", "serve", "--host", "127.0.0.1", "--port", str(port)],
                 server_env(data_dir, **settings), log_dir)
    deadline = time.monotonic() + 60
    while True:
        try:
            if get(port, "/healthz", timeout=2)[0] == 200:
                return proc
        except OSError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            stop(proc)
            raise AssertionError(f"the server did not start:\n{logs(log_dir)}")
        time.sleep(0.1)


def stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM, then SIGKILL after 15 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def request(port: int, method: str, path: str, body: Any = None, timeout: float = 10.0,
            headers: dict[str, str] | None = None) -> tuple[int, dict[str, str], Any]:
    """One HTTP request; ``(status, headers (lower-case), JSON body or bytes)``."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", data=data, method=method,
                                 headers={"content-type": "application/json",
                                          **(headers or {})})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            status, head, raw = r.status, dict(r.headers.items()), r.read()
    except urllib.error.HTTPError as e:
        status, head, raw = e.code, dict(e.headers.items()), e.read()
    head = {k.lower(): v for k, v in head.items()}
    try:
        return status, head, json.loads(raw)
    except ValueError:
        return status, head, raw


def get(port: int, path: str, timeout: float = 10.0) -> tuple[int, dict[str, str], Any]:
    return request(port, "GET", path, timeout=timeout)


def post(port: int, path: str, body: Any, timeout: float = 10.0) -> tuple[int, dict[str, str], Any]:
    return request(port, "POST", path, body, timeout=timeout)


def wait_for(what: str, check: Callable[[], Any], timeout: float = 30.0,
             every: float = 0.1) -> Any:
    """Poll ``check`` until it returns something true; fail naming ``what`` otherwise."""
    deadline = time.monotonic() + timeout
    while True:
        with contextlib.suppress(OSError):
            value = check()
            if value:
                return value
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not within {timeout:g} s")
        time.sleep(every)


def wait_done(port: int, job_id: str, timeout: float = 60.0) -> dict[str, Any]:
    """The job once it reached a final status."""

    def done() -> dict[str, Any] | None:
        status, _, job = get(port, f"/v1/jobs/{job_id}")
        assert status == 200, (status, job)
        return job if job["status"] in ("succeeded", "failed", "cancelled") else None

    job: dict[str, Any] = wait_for(f"job {job_id} ends", done, timeout, every=0.2)
    return job


# -- processes ----------------------------------------------------------------------------


def _stat(pid: int) -> tuple[int, int, str] | None:
    """``(ppid, pgid, state)`` of a process, or None when it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return int(fields[1]), int(fields[2]), fields[0]


def descendants(pid: int) -> set[int]:
    """Every living descendant of ``pid`` (walking /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            st = _stat(int(entry))
            if st is not None and st[2] not in ("Z", "X"):
                children.setdefault(st[0], []).append(int(entry))
    found: set[int] = set()
    todo = [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def alive(pids: set[int]) -> set[int]:
    """Those of ``pids`` that still run (zombies count as gone)."""
    return {p for p in pids if (st := _stat(p)) is not None and st[2] not in ("Z", "X")}


def in_group(pgid: int) -> set[int]:
    """Living processes of process group ``pgid``."""
    out = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            st = _stat(int(entry))
            if st is not None and st[1] == pgid and st[2] not in ("Z", "X"):
                out.add(int(entry))
    return out


def kill_all(pids: set[int]) -> None:
    """SIGKILL whatever of ``pids`` is left (clean-up after a failed test)."""
    for pid in alive(pids):
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)


# -- load ---------------------------------------------------------------------------------


class Trickle:
    """``n`` loopback connections that send an HTTP request a byte every ``every`` seconds
    (slowloris), for at most ``for_s`` seconds; records which the server closed."""

    def __init__(self, port: int, n: int, every: float = 0.5, for_s: float = 30.0,
                 body: bool = False) -> None:
        self.port, self.n, self.every, self.for_s, self.body = port, n, every, for_s, body
        self.socks: list[socket.socket] = []
        self.closed: set[int] = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _payload(self) -> bytes:
        if self.body:  # complete headers, then a body that never ends
            return (b"POST /v1/verify HTTP/1.1\r\nhost: x\r\ncontent-type: application/json\r\n"
                    b"content-length: 100000\r\n\r\n" + b" " * 100000)
        return b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-slow: " + b"a" * 100000

    def __enter__(self) -> Trickle:
        payload = self._payload()
        head = payload.index(b"\r\n\r\n") + 4 if self.body else 20
        for _ in range(self.n):
            s = socket.create_connection(("127.0.0.1", self.port), timeout=5)
            s.setblocking(False)
            s.sendall(payload[:head]) if self.body else s.send(payload[:head])
            self.socks.append(s)
        self._offset = head
        self._payload_bytes = payload
        self._thread.start()
        return self

    def _run(self) -> None:
        deadline = time.monotonic() + self.for_s
        offset = self._offset
        while not self._stop.wait(self.every) and time.monotonic() < deadline:
            byte = self._payload_bytes[offset: offset + 1]
            offset += 1
            for k, s in enumerate(self.socks):
                if k in self.closed:
                    continue
                try:
                    data = s.recv(65536)
                    if data == b"" or data.startswith(b"HTTP/1.1 4"):
                        self.closed.add(k)
                        continue
                except BlockingIOError:
                    pass
                except OSError:
                    self.closed.add(k)
                    continue
                try:
                    s.send(byte)
                except BlockingIOError:
                    pass
                except OSError:
                    self.closed.add(k)

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(10)
        for s in self.socks:
            with contextlib.suppress(OSError):
                s.close()


def healthz_ms(port: int, timeout: float = 30.0) -> float:
    """How long one GET /healthz took (milliseconds); fails on anything but 200."""
    started = time.perf_counter()
    status, _, body = get(port, "/healthz", timeout=timeout)
    assert status == 200, (status, body)
    return 1000 * (time.perf_counter() - started)


@contextlib.contextmanager
def running(port: int, proc: subprocess.Popen[bytes]) -> Iterator[int]:
    """Stop ``proc`` and whatever it started, whatever happens in the block."""
    root = proc.pid
    seen = descendants(root)
    try:
        yield port
    finally:
        seen |= descendants(root)
        stop(proc)
        kill_all(seen)
