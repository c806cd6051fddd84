"""Job system benchmark: throughput of short jobs and the overhead per job, for both backends.

* Throughput: N test jobs of no work (``steps=1``, ``seconds=0``) submitted at once to the
  backend with 2 worker processes; jobs/s from the first submission to the last completion.
* Overhead per job: one short simulation (one 5 s transition of the paper's workspace, 10 Hz
  samples, no plots: they cost the same either way) called directly in-process, then as a job
  (submit, poll every 5 ms until it succeeded), R times interleaved; the overhead is the
  median of the paired differences, split into the time the worker spent on the job (its
  ``started_at`` to ``finished_at``) and the rest (queueing, claiming, storing, polling). The
  latency of an empty test job is the system's own floor.

The embedded backend runs in this process (SQLite in a temporary directory, the supervisor
and 2 spawned workers); the RQ backend uses a private ``redis-server`` on a free loopback
port and ``python -m app worker --processes 2`` (skipped when ``redis-server`` is missing).

Run: ``python bench/jobs.py [--jobs N] [--repeats R]``. Prints a table and writes
``bench/results/jobs.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.jobs.base import JobBackend  # noqa: E402
from bench.record import environment  # noqa: E402

WS = {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5",
      "labels": {"5": ["blue"], "14": ["green"], "6": ["obs"], "10": ["obs"]}}
SIMULATION = {
    "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 8, "time": 5}],
            "period": 10},
    "workspace": WS, "initial": {"position": ["1.6", "2", "0.44"]}, "formula": "G !obs",
    "settings": {"sample_rate": 10, "plots": False},
}


def _simulation_inputs() -> dict[str, Any]:
    from app.api.routes.plans import limits_of
    from app.core.config import Settings
    from app.models.simulations import SimulationRequest

    request = SimulationRequest.model_validate(SIMULATION).model_dump(mode="json")
    settings = Settings()
    limits = {**limits_of(settings), "max_simulation_seconds": settings.max_simulation_seconds}
    return {"request": request, "limits": limits}


def _wait(jobs: JobBackend, job_id: str, poll: float = 0.005, timeout: float = 300) -> None:
    deadline = time.monotonic() + timeout
    while (job := jobs.get(job_id)).status not in ("succeeded", "failed", "cancelled"):
        if time.monotonic() > deadline:
            raise TimeoutError(job_id)
        time.sleep(poll)
    if job.status != "succeeded":
        raise RuntimeError(f"job {job_id} {job.status}: {job.error}")


def _warm(jobs: JobBackend) -> None:
    """Wait until both workers are up (started, the simulation stack imported)."""
    ids = [jobs.submit("test", {"seconds": 0.3, "steps": 1})[0].id for _ in range(2)]
    for job_id in ids:
        _wait(jobs, job_id)


def throughput(jobs: JobBackend, n: int) -> dict[str, float]:
    """Submit ``n`` empty test jobs at once; jobs/s until the last one succeeded."""
    t0 = time.perf_counter()
    for k in range(n):
        jobs.submit("test", {"steps": 1, "echo": str(k)})
    submitted = time.perf_counter() - t0
    while jobs.list(status="succeeded", limit=1)[1] < n:
        time.sleep(0.01)
    total = time.perf_counter() - t0
    return {"jobs": n, "seconds": total, "jobs_per_s": n / total,
            "submissions_per_s": n / submitted}


def latency(jobs: JobBackend, kind: str, inputs: dict[str, Any], repeats: int) -> float:
    """Median seconds from submission to success, one job at a time."""
    return statistics.median(timed_job(jobs, kind, inputs)[0] for _ in range(repeats))


def timed_job(jobs: JobBackend, kind: str, inputs: dict[str, Any]) -> tuple[float, float]:
    """Seconds from submission to success, and the worker's own time on the job."""
    t0 = time.perf_counter()
    job, _ = jobs.submit(kind, inputs)
    _wait(jobs, job.id)
    total = time.perf_counter() - t0
    done = jobs.get(job.id)
    ran = (done.finished_at or 0.0) - (done.started_at or 0.0)
    return total, ran


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@contextmanager
def embedded(where: Path) -> Iterator[JobBackend]:
    """The embedded backend with a 2-process pool."""
    from app.jobs.embedded import SqliteJobs

    jobs = SqliteJobs(where / "jobs.sqlite", queue_bound=100_000)  # the directory is made
    jobs.start_pool(2)
    try:
        _warm(jobs)
        yield jobs
    finally:
        jobs.close()


@contextmanager
def distributed(where: Path) -> Iterator[JobBackend | None]:
    """The RQ backend on a private redis-server with ``python -m app worker`` (2 workers)."""
    exe = shutil.which("redis-server")
    if exe is None:
        yield None
        return
    from app.jobs.rq_backend import RqJobs

    port = _free_port()
    url = f"redis://127.0.0.1:{port}/0"
    redis = subprocess.Popen([exe, "--port", str(port), "--bind", "127.0.0.1", "--dir",
                              str(where), "--save", "", "--appendonly", "no"],
                             stdout=subprocess.DEVNULL)
    env = {**os.environ, "MITL_QUEUE_BACKEND": "rq", "MITL_REDIS_URL": url}
    log = open(where / "worker.log", "wb")  # noqa: SIM115 - closed below
    worker = subprocess.Popen([sys.executable, "-m", "app", "worker", "--processes", "2"],
                              cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        time.sleep(0.5)
        jobs = RqJobs(url, queue_bound=100_000)
        _warm(jobs)
        yield jobs
        jobs.close()
    finally:
        for proc in (worker, redis):
            proc.terminate()
            try:
                proc.wait(3)
            except subprocess.TimeoutExpired:
                proc.terminate()  # an RQ worker: the second signal is a cold shutdown
                try:
                    proc.wait(5)
                except subprocess.TimeoutExpired:
                    proc.kill()
        log.close()


def _direct_once(inputs: dict[str, Any]) -> float:
    from app.jobs.runners import run_job

    t0 = time.perf_counter()
    run_job("simulation", inputs, lambda f: None)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", type=int, default=300, help="jobs in the throughput run")
    ap.add_argument("--repeats", type=int, default=5, help="paired runs per overhead median")
    args = ap.parse_args()
    inputs = _simulation_inputs()
    _direct_once(inputs)  # warm: imports
    with tempfile.TemporaryDirectory(prefix="bench-jobs-") as tmp, \
            embedded(Path(tmp) / "embedded") as emb, distributed(Path(tmp)) as rq:
        backends = {"embedded": emb, "rq": rq}
        if rq is None:
            print("rq: skipped (redis-server is not installed)")
        rows: dict[str, dict[str, Any]] = {
            name: {"backend": name, **throughput(jobs, args.jobs),
                       "empty_job_latency_s": latency(jobs, "test", {"steps": 1}, 10)}
                for name, jobs in backends.items() if jobs is not None}
        direct: list[float] = []
        paired: dict[str, list[float]] = {name: [] for name in rows}
        ran: dict[str, list[float]] = {name: [] for name in rows}
        for _ in range(args.repeats):  # interleaved, so load changes hit all alike
            direct.append(_direct_once(inputs))
            for name in rows:
                jobs = backends[name]
                assert jobs is not None
                total, in_worker = timed_job(jobs, "simulation", inputs)
                paired[name].append(total)
                ran[name].append(in_worker)
    for name, row in rows.items():
        row["simulation_job_s"] = statistics.median(paired[name])
        row["overhead_per_job_s"] = statistics.median(
            j - d for j, d in zip(paired[name], direct, strict=True))
        row["in_worker_minus_direct_s"] = statistics.median(
            w - d for w, d in zip(ran[name], direct, strict=True))
        row["dispatch_s"] = statistics.median(
            j - w for j, w in zip(paired[name], ran[name], strict=True))
    baseline = statistics.median(direct)
    print(f"simulation called in-process: {baseline * 1000:.0f} ms "
          f"(median of {args.repeats}; one 5 s transition at 10 Hz)")
    print(f"{'backend':<10} {'jobs/s':>8} {'submit/s':>9} {'empty job':>10} "
          f"{'sim job':>9} {'overhead':>9} {'dispatch':>9} {'in worker':>10}")
    for r in rows.values():
        print(f"{r['backend']:<10} {r['jobs_per_s']:>8.1f} {r['submissions_per_s']:>9.0f} "
              f"{r['empty_job_latency_s'] * 1000:>8.1f}ms {r['simulation_job_s'] * 1000:>7.0f}ms "
              f"{r['overhead_per_job_s'] * 1000:>7.1f}ms {r['dispatch_s'] * 1000:>7.1f}ms "
              f"{r['in_worker_minus_direct_s'] * 1000:>+8.1f}ms")
    print("overhead = job latency - direct call (paired medians); dispatch = latency - the "
          "worker's time on the job; in worker = the worker's time - direct call")
    out = {"benchmark": "jobs", **environment(),
           "cpus": os.cpu_count(), "workers": 2, "repeats": args.repeats,
           "direct_simulation_s": baseline, "backends": list(rows.values())}
    results = ROOT / "bench" / "results"
    results.mkdir(parents=True, exist_ok=True)
    (results / "jobs.json").write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
