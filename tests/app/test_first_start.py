"""The first start says what it does, and the build step that spares it (``python -m app warm``).

* While a job worker's numba compiles the simulation core (an empty cache: a fresh install,
  an upgrade), ``/readyz``'s 503 says so with the time so far, and the log says so when it
  starts and when it ends, with the time it took (:class:`app.jobs.workers.Supervisor`).
* ``python -m app warm`` builds every compiled cache, as the Docker image does at build
  time, as its user (uid 10001); a later process with the same cache compiles nothing.

The slow test pays one real compile and reuses it: a server started on an empty cache (as
uid 10001 where the tests run as root) builds the core while /readyz and the log say so;
the warm step, as the same user, then finds the core and builds the rest; a fresh process
then runs jobs of both plants and compiles nothing.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from app.api.problems import ProblemError
from app.api.routes.health import readyz
from app.jobs.runners import COMPILING
from app.jobs.workers import Supervisor
from tests.app.conftest import free_port, stop

ROOT = Path(__file__).resolve().parents[2]
UID = 10001
"""The Dockerfile's user."""


def _supervisor() -> Supervisor:
    store: Any = SimpleNamespace(lease_s=10.0, retention_s=60.0, per_client=0, path="unused")
    sup = Supervisor(store, 1)
    sup._procs[0] = SimpleNamespace(pid=4242)  # type: ignore[assignment]
    sup._warmed[0] = threading.Event()
    sup._phases.shared[0] = [0.0, 0.0, 0.0]
    return sup


def test_readiness_and_log_say_while_a_worker_compiles(caplog: pytest.LogCaptureFixture) -> None:
    sup = _supervisor()
    assert sup.warming is None  # importing, loading: nothing worth saying
    sup._tell()
    assert not caplog.records
    phase = sup._phases.shared[0]
    phase[0] = time.time() - 34.2
    assert sup.warming == f"{COMPILING}: 34 s so far"
    with caplog.at_level("WARNING", logger="app.jobs"):
        sup._tell()
        sup._tell()  # said once
    assert [r.getMessage() for r in caplog.records] == [
        f"job worker 0 (pid 4242): {COMPILING}; /readyz answers 503 until it is done"]
    caplog.clear()
    phase[1], phase[2] = phase[0] + 41.4, 67
    assert sup.warming is None
    with caplog.at_level("WARNING", logger="app.jobs"):
        sup._tell()
        sup._tell()
    assert [r.getMessage() for r in caplog.records] == [
        "job worker 0 (pid 4242): compiled the simulation core in 41 s (67 functions); "
        "later starts load it from the cache"]


def test_ready_comes_after_the_log_says_the_compile_ended(
        caplog: pytest.LogCaptureFixture) -> None:
    sup = _supervisor()  # between two ticks of the monitor: nothing said yet
    now = time.time()
    sup._phases.shared[0][:] = [now - 30.0, now - 1.0, 5]
    assert not sup.ready
    sup._warmed[0].set()
    with caplog.at_level("WARNING", logger="app.jobs"):
        assert sup.ready
    said = [r.getMessage() for r in caplog.records]
    assert len(said) == 2 and "compiled the simulation core in 29 s (5 functions)" in said[1]


def test_an_rq_worker_logs_the_same_lines(caplog: pytest.LogCaptureFixture) -> None:
    import logging

    from app.jobs.runners import log_report

    report = log_report(logging.getLogger("app.jobs"), "RQ worker")
    with caplog.at_level("WARNING", logger="app.jobs"):
        report("compiling", 0.0, 0)
        report("compiled", 58.6, 67)
    assert [r.getMessage() for r in caplog.records] == [
        f"RQ worker: {COMPILING}",
        "RQ worker: compiled the simulation core in 59 s (67 functions); later starts load it "
        "from the cache"]


def test_the_readiness_problem_carries_the_phase() -> None:
    backend = SimpleNamespace(check=lambda: None, workers_ready=False,
                              workers_warming=f"{COMPILING}: 12 s so far")
    request: Any = SimpleNamespace(app=SimpleNamespace(state=SimpleNamespace(
        jobs=backend, planning_pool=None, warm_up=None)))
    with pytest.raises(ProblemError) as caught:
        readyz(request)
    assert caught.value.status == 503 and caught.value.kind == "warming-up"
    assert caught.value.detail == (
        "the job workers are warming up: compiling the simulation core (once per install): "
        "12 s so far")
    backend.workers_warming = None  # type: ignore[assignment]
    with pytest.raises(ProblemError) as caught:
        readyz(request)
    assert caught.value.detail == "the job workers are warming up"


def test_warm_exits_non_zero_when_a_cache_cannot_be_built(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from app.cli import main
    from sim.errors import SimulationError
    from sim.run import caches

    def broken(report: Any = None) -> list[caches.Built]:
        raise SimulationError("no writable directory for the compiled core's cache")

    monkeypatch.setattr(caches, "build", broken)
    assert main(["warm"]) == 1
    assert "no writable directory" in capsys.readouterr().err
    built = caches.Built("the MuJoCo law", "/x", 1.0, True, 18)
    loaded = caches.Built("the simulation core", "/y", 0.5, False)
    monkeypatch.setattr(caches, "build", lambda report=None: [loaded, built])
    assert main(["warm"]) == 0
    assert main(["warm", "--check"]) == 1  # something had to be built: the cache was not whole
    monkeypatch.setattr(caches, "build", lambda report=None: [loaded])
    assert main(["warm", "--check"]) == 0
    out = capsys.readouterr().out
    assert "built: the MuJoCo law" in out and "built: none (all loaded)" in out


# ---- the real thing: one compile of each cache, reused ------------------------------------

PROBE = ("import subprocess, sys; "
         "subprocess.run([sys.executable, '-c', 'import numba, fastapi, mujoco'], check=True)")


@functools.cache
def _as_user() -> tuple[list[str], dict[str, str]] | None:
    """How to run Python as uid 10001 (when the tests run as root and ``setpriv`` exists):
    the command and the environment it needs, or None. This interpreter first; if uid 10001
    may not run it (or the processes it starts: a venv whose base Python is under /root), the
    system's Python of the same version with this environment's packages on its path."""
    setpriv = shutil.which("setpriv")
    if os.geteuid() != 0 or not setpriv:
        return None
    user = [setpriv, "--reuid", str(UID), "--regid", str(UID), "--clear-groups"]
    path = {"PYTHONPATH": os.pathsep.join([str(ROOT), sysconfig.get_paths()["purelib"]])}
    same = shutil.which(f"python{sys.version_info.major}.{sys.version_info.minor}",
                        path="/usr/local/bin:/usr/bin")
    for exe, env in ((sys.executable, {}), (same, path)):
        if exe and subprocess.run([*user, exe, "-c", PROBE], cwd="/", env={**os.environ, **env},
                                  capture_output=True, check=False).returncode == 0:
            return [*user, exe], env
    return None


def _python() -> tuple[list[str], dict[str, str]]:
    return _as_user() or ([sys.executable], {})


@pytest.fixture
def base() -> Iterator[Path]:
    """A directory the user of :func:`_as_user` owns (pytest's own are root's, mode 0700)."""
    where = Path(tempfile.mkdtemp(prefix="mitl-first-start-"))
    if _as_user():
        os.chown(where, UID, UID)
    try:
        yield where
    finally:
        shutil.rmtree(where, ignore_errors=True)


def _env(base: Path) -> dict[str, str]:
    """The Dockerfile's cache settings, under ``base`` (CPU: this machine's)."""
    cache = base / "xdg" / "mitl-planner"
    return {"XDG_CACHE_HOME": str(base / "xdg"), "MITL_SIM_CACHE_DIR": str(cache),
            "NUMBA_CACHE_DIR": str(cache), "HOME": str(base), "MITL_DATA_DIR": str(base / "data"),
            "PYTHONDONTWRITEBYTECODE": "1", **_python()[1]}


def _run(args: list[str], env: dict[str, str], timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*_python()[0], *args], cwd=ROOT, text=True, capture_output=True,
                          env={**os.environ, **env}, timeout=timeout, check=False)


def _readyz(port: int) -> tuple[int, dict[str, Any]]:
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/readyz", timeout=5) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())
    except OSError:  # not listening yet
        return 0, {}


def _files(cache: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(cache)): (p.stat().st_mtime_ns, p.stat().st_size)
            for p in cache.rglob("*") if p.is_file()}


JOBS = """
import json
from sim.run.caches import compilations
watch = compilations()
from app.jobs.runners import preload
from app.jobs.simulation import simulate
from app.models.simulations import SimulationRequest
preload()
limits = {"max_formula_length": 10000, "max_formula_depth": 200, "max_grid_cells": 100,
          "plan_max_states": 10000, "plan_time_budget_s": 30.0, "max_simulation_seconds": 100.0}
for plant in ("lumped", "mujoco"):
    body = {"run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": 0.3}],
                    "period": 0.6},
            "workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5"},
            "initial": {"position": [1.6, 2.0, 0.44]}, "formula": "G[0,inf) !obs",
            "settings": {"sample_rate": 10, "plots": False, "plant": plant,
                         "options": {"feedforward": True}}}
    request = SimulationRequest.model_validate(body).model_dump()
    result, _ = simulate({"request": request, "limits": limits}, lambda fraction: None)
    assert ("robots" in result["execution"]) == (plant == "mujoco"), list(result["execution"])
print(json.dumps({"compiled": watch.count}))
"""
"""A worker's start and one small job of each plant, in a fresh process; prints how many
functions numba compiled."""


@pytest.mark.slow
def test_a_cold_start_says_it_compiles_and_the_warm_step_leaves_nothing_to_compile(
        base: Path) -> None:
    env = _env(base)
    cache = Path(env["MITL_SIM_CACHE_DIR"])
    # 1. A server on an empty cache: /readyz and the log say the core is being compiled.
    port = free_port()
    log_file = base / "server.log"
    with log_file.open("wb") as out:
        proc = subprocess.Popen(
            [*_python()[0], "-m", "app", "serve", "--port", str(port)], cwd=ROOT,
            stdout=out, stderr=subprocess.STDOUT,
            env={**os.environ, **env, "MITL_JOB_WORKERS": "1", "MITL_JOB_PRELOAD": "1",
                 "MITL_PLANNING_WARM_UP": "0"})
    said: list[str] = []
    try:
        deadline = time.monotonic() + 900  # a cold compile: 25 s idle, minutes under load
        while time.monotonic() < deadline:
            status, body = _readyz(port)
            if status == 200:
                break
            if status == 503:
                assert body["type"].endswith(":warming-up"), body
                said.append(body["detail"])
            assert proc.poll() is None, "the server exited"
            time.sleep(0.5)
        else:
            raise AssertionError(f"not ready in 900 s: {said[-3:]}")
    finally:
        stop(proc)
    log = log_file.read_text()
    compiling = [d for d in said if COMPILING in d]
    assert compiling and all(d.startswith("the job workers are warming up: ") for d in compiling)
    assert compiling[-1].endswith(" s so far"), compiling[-1]
    assert f"{COMPILING}; /readyz answers 503 until it is done" in log, log
    assert "compiled the simulation core in " in log and "functions); later starts" in log, log
    assert log.index(COMPILING) < log.index("compiled the simulation core in ")
    assert any(p.name.startswith("sim-core-") for p in cache.iterdir())
    # 2. The build step, as the image's user: the core is there; it builds the rest.
    first = _run(["-m", "app", "warm"], env, 900)
    assert first.returncode == 0, first.stdout + first.stderr
    lines = first.stdout.splitlines()
    assert lines[0].startswith("the simulation core: loaded from the cache in "), lines
    assert lines[1].startswith("the MuJoCo law: built ("), lines
    assert lines[2].startswith("the grammar's parser: "), lines
    assert lines[3].endswith("built: the MuJoCo law") or "the grammar's parser" in lines[3]
    if _as_user():
        assert {p.stat().st_uid for p in cache.rglob("*")} == {UID}
    before = _files(cache)
    # 3. A fresh process: nothing left to build, and the jobs of both plants compile nothing.
    check = _run(["-m", "app", "warm", "--check"], env, 300)
    assert check.returncode == 0, check.stdout + check.stderr
    assert check.stdout.splitlines()[-1].endswith("built: none (all loaded)"), check.stdout
    jobs = _run(["-c", JOBS], env, 300)
    assert jobs.returncode == 0, jobs.stdout + jobs.stderr
    assert json.loads(jobs.stdout.splitlines()[-1]) == {"compiled": 0}
    assert _files(cache) == before  # nothing written: no cache entry rebuilt or added
