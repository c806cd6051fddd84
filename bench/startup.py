"""Start-up benchmark: whole-process ``python -m app plan`` beside an empty interpreter.

**Cold** figures: whole processes (fork, interpreter start, imports, parse, plan, print, exit),
each a fresh interpreter:

* ``python -c pass`` and ``python -c 'import numpy'``: the floor of any Python tool;
* ``python -c 'import scipy.sparse.csgraph'`` and ``python -c 'import numba'``: what a cold
  process pays before its first C Dijkstra (SciPy's) or before it can load a compiled one
  from numba's cache (the alternative the issue names); numba's import alone is no cheaper;
* ``python -c 'import planner'`` and ``python -m app parse p``: the package and the parser;
* ``python -m app plan body.json`` of the workloads of ``bench/plan.py`` as request bodies:
  W1 (``G F a & G F b & G F c & G !o``, objective prefix + 10 x cycle) and W2
  (``F[0,T] (a & F[0,T] (b & F[0,T] c))``, T = 4N, feasible) on N x N grids, N = 10, 20, 40,
  and W2 at N = 240 (57,600 regions: past ``distances.C_FROM``, so it loads SciPy).

**Warm** figures: the same bodies through ``app.cli.main(["plan", path])`` again in one
process that has already planned each once (imports paid, caches filled): what a long-lived
process (the service, a notebook) pays per plan.

The peers P_MAS_TG and PyTWTL are not installable here (no distribution on the package index
this machine reaches), so they are not rows; the floors above are the baselines.

Every command runs ``--repeats`` times, the commands interleaved (one round runs each once), so
that a change of the machine's load hits all of them alike; figures are medians. The bodies
are written to a temporary folder; the exit status of each plan is checked (0: feasible).

Then the service: ``--servers`` fresh ``python -m app serve`` processes, each timed to ``/readyz``
answering 200, then its first ``POST /v1/plans`` (the paper's example) against the median of the
next five.

Run: ``python bench/startup.py [--repeats R] [--sizes 10,20,40] [--servers S]``. Prints a table
and writes ``bench/results/startup.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from bench.record import environment  # noqa: E402

W1 = "G F a & G F b & G F c & G !o"


def body(workload: str, n: int) -> dict[str, Any]:
    """The ``POST /v1/plans`` body of W1 or W2 on the N x N grid of ``bench/plan.py``."""

    def rid(x: int, y: int) -> int:
        return 1 + x + n * y

    labels: dict[int, list[str]] = {rid(n - 1, 0): ["a"], rid(n - 1, n - 1): ["b"],
                                    rid(0, n - 1): ["c"]}
    if workload == "W1":
        for y in range(1, n - 1):
            labels.setdefault(rid(n // 2, y), []).append("o")
        formula, options = W1, {"objective": "weighted", "alpha": "10"}
    else:
        t = 4 * n
        formula, options = f"F[0,{t}] (a & F[0,{t}] (b & F[0,{t}] c))", {}
    return {
        "workspace": {"cells": [n, n], "l_hat": "0", "l0": "0.5", "numbering": "row-major",
                      "labels": {str(k): v for k, v in labels.items()}},
        "transitions": {"duration": "1"},
        "initial": {"region": 1},
        "formula": formula,
        "options": {**options, "diagnose": False},
    }


def _once(cmd: list[str]) -> float:
    started = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})
    took = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {done.returncode}: {done.stderr.decode()}")
    return took


_WARM = """
import contextlib, io, json, statistics, sys, time
from app.cli import main
bodies, repeats = json.loads(sys.argv[1]), int(sys.argv[2])
out = {}
for name, path in bodies.items():
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["plan", path]) == 0
    runs = []
    for _ in range(repeats):
        started = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            main(["plan", path])
        runs.append(time.perf_counter() - started)
    out[name] = runs
print(json.dumps(out))
"""


def _warm(bodies: dict[str, Path], repeats: int) -> dict[str, list[float]]:
    """Per body: ``repeats`` timings of ``app.cli.main(["plan", body])`` in one process, after
    one untimed plan of the same body (warm)."""
    done = subprocess.run([sys.executable, "-c", _WARM,
                           json.dumps({k: str(v) for k, v in bodies.items()}), str(repeats)],
                          cwd=ROOT, capture_output=True, text=True, check=True,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return {f"{k} (warm)": v for k, v in json.loads(done.stdout.splitlines()[-1]).items()}


def _post(url: str, body: dict[str, Any]) -> float:
    data = json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    started = time.perf_counter()
    with urllib.request.urlopen(req, timeout=120) as r:
        r.read()
        assert r.status == 200, r.status
    return time.perf_counter() - started


def server(repeats: int, next_calls: int = 5) -> dict[str, Any]:
    """Start ``python -m app serve`` (embedded jobs, 2 job workers, 2 planning workers), wait
    for ``/readyz`` to answer 200, then time the first ``POST /v1/plans`` (the paper's example)
    and the ``next_calls`` after it; ``repeats`` fresh servers, medians."""
    from app.bodies import PAPER_PLAN_REQUEST

    ready, first, after = [], [], []
    for _ in range(repeats):
        with socket.socket() as sock:
            sock.bind(("127.0.0.1", 0))
            port = sock.getsockname()[1]
        url = f"http://127.0.0.1:{port}"
        with tempfile.TemporaryDirectory() as data:
            env = {**os.environ, "MITL_DATA_DIR": data, "MITL_PORT": str(port)}
            started = time.perf_counter()
            proc = subprocess.Popen([sys.executable, "-m", "app", "serve"], cwd=ROOT, env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            try:
                while True:
                    if proc.poll() is not None or time.perf_counter() - started > 120:
                        raise SystemExit("the server did not become ready within 120 s")
                    try:
                        with urllib.request.urlopen(url + "/readyz", timeout=5) as r:
                            if r.status == 200:
                                break
                    except (urllib.error.URLError, ConnectionError, TimeoutError):
                        pass
                    time.sleep(0.05)
                ready.append(time.perf_counter() - started)
                first.append(_post(url + "/v1/plans", PAPER_PLAN_REQUEST))
                after.append(statistics.median(
                    _post(url + "/v1/plans", PAPER_PLAN_REQUEST) for _ in range(next_calls)))
            finally:
                proc.terminate()
                proc.wait(30)
    return {"servers": repeats, "ready_s": round(statistics.median(ready), 3),
            "first_plan_s": round(statistics.median(first), 4),
            "next_plans_s": round(statistics.median(after), 4),
            "first_over_next": round(statistics.median(first) / statistics.median(after), 2),
            "runs": {"ready_s": [round(t, 3) for t in ready],
                     "first_plan_s": [round(t, 4) for t in first],
                     "next_plans_s": [round(t, 4) for t in after]}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--sizes", default="10,20,40")
    ap.add_argument("--large", default="240", help="W2 sizes past distances.C_FROM")
    ap.add_argument("--servers", type=int, default=3, help="fresh servers timed (0: none)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "startup.json"))
    args = ap.parse_args(argv)
    load_start = list(os.getloadavg())
    py = sys.executable
    sizes = [int(s) for s in args.sizes.split(",")]
    large = [int(s) for s in args.large.split(",") if s]
    with tempfile.TemporaryDirectory() as tmp:
        commands: dict[str, list[str]] = {
            "python -c pass": [py, "-c", "pass"],
            "python -c 'import numpy'": [py, "-c", "import numpy"],
            "python -c 'import scipy.sparse.csgraph'": [py, "-c", "import scipy.sparse.csgraph"],
            "python -c 'import numba'": [py, "-c", "import numba"],
            "python -c 'import planner'": [py, "-c", "import planner"],
            "python -m app parse p": [py, "-m", "app", "parse", "p"],
        }
        bodies: dict[str, Path] = {}
        for workload, n in [*(("W1", n) for n in sizes), *(("W2", n) for n in sizes),
                            *(("W2", n) for n in large)]:
            path = Path(tmp) / f"{workload}-{n}.json"
            path.write_text(json.dumps(body(workload, n)))
            bodies[f"plan {workload} N={n}"] = path
            commands[f"plan {workload} N={n}"] = [py, "-m", "app", "plan", str(path)]
        for cmd in commands.values():
            _once(cmd)  # warm the file cache (and the parser's cache) once, untimed
        times: dict[str, list[float]] = {name: [] for name in commands}
        for _ in range(args.repeats):
            for name, cmd in commands.items():
                times[name].append(_once(cmd))
        warm = _warm(bodies, args.repeats)
    floor = statistics.median(times["python -c pass"])
    numpy_floor = statistics.median(times["python -c 'import numpy'"])
    rows = []
    print("cold: whole processes")
    print(f"{'command':<40} {'median s':>9} {'min s':>7} {'- pass s':>9} {'/ numpy':>8}")
    for name, ts in times.items():
        med = statistics.median(ts)
        rows.append({"command": name, "kind": "cold", "median_s": round(med, 4),
                     "min_s": round(min(ts), 4), "above_python_s": round(med - floor, 4),
                     "over_import_numpy": round(med / numpy_floor, 3),
                     "runs": [round(t, 4) for t in ts]})
        print(f"{name:<40} {med:9.3f} {min(ts):7.3f} {med - floor:9.3f} "
              f"{med / numpy_floor:8.2f}")
    print("warm: app.cli.main(['plan', body]) again in a process that planned it once")
    for name, ts in warm.items():
        med = statistics.median(ts)
        rows.append({"command": name, "kind": "warm", "median_s": round(med, 4),
                     "min_s": round(min(ts), 4), "runs": [round(t, 4) for t in ts]})
        print(f"{name:<40} {med:9.3f} {min(ts):7.3f}")
    served = server(args.servers) if args.servers else None
    if served:
        print(f"server: ready after {served['ready_s']:.2f} s; first POST /v1/plans "
              f"{served['first_plan_s']:.3f} s, the next {served['next_plans_s']:.3f} s "
              f"(ratio {served['first_over_next']:.2f})")
    out = {
        "bench": "startup",
        **environment(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": load_start,
        "repeats": args.repeats,
        "load_average_end": list(os.getloadavg()),
        "peers": "P_MAS_TG and PyTWTL: not installable here (no distribution found by pip); "
                 "the baselines are python -c pass and python -c 'import numpy'",
        "results": rows,
        "server": served,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
