"""Start-up benchmark: whole-process ``python -m app plan`` beside an empty interpreter.

Times, as whole processes (fork, interpreter start, imports, parse, plan, print, exit):

* ``python -c pass`` and ``python -c 'import numpy'``: the floor of any Python tool;
* ``python -c 'import planner'`` and ``python -m app parse p``: the package and the parser;
* ``python -m app plan body.json`` of the workloads of ``bench/plan.py`` as request bodies:
  W1 (``G F a & G F b & G F c & G !o``, objective prefix + 10 x cycle) and W2
  (``F[0,T] (a & F[0,T] (b & F[0,T] c))``, T = 4N, feasible) on N x N grids, N = 10, 20, 40.

Every command runs ``--repeats`` times, the commands interleaved (one round runs each once), so
that a change of the machine's load hits all of them alike; figures are medians. The bodies
are written to a temporary folder; the exit status of each plan is checked (0: feasible).

Run: ``python bench/startup.py [--repeats R] [--sizes 10,20,40]``. Prints a table and writes
``bench/results/startup.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--sizes", default="10,20,40")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "startup.json"))
    args = ap.parse_args(argv)
    py = sys.executable
    sizes = [int(s) for s in args.sizes.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        commands: dict[str, list[str]] = {
            "python -c pass": [py, "-c", "pass"],
            "python -c 'import numpy'": [py, "-c", "import numpy"],
            "python -c 'import planner'": [py, "-c", "import planner"],
            "python -m app parse p": [py, "-m", "app", "parse", "p"],
        }
        for workload in ("W1", "W2"):
            for n in sizes:
                path = Path(tmp) / f"{workload}-{n}.json"
                path.write_text(json.dumps(body(workload, n)))
                commands[f"plan {workload} N={n}"] = [py, "-m", "app", "plan", str(path)]
        for cmd in commands.values():
            _once(cmd)  # warm the file cache (and the parser's cache) once, untimed
        times: dict[str, list[float]] = {name: [] for name in commands}
        for _ in range(args.repeats):
            for name, cmd in commands.items():
                times[name].append(_once(cmd))
    floor = statistics.median(times["python -c pass"])
    rows = []
    print(f"{'command':<28} {'median s':>9} {'min s':>7} {'- pass s':>9}")
    for name, ts in times.items():
        med = statistics.median(ts)
        rows.append({"command": name, "median_s": round(med, 4), "min_s": round(min(ts), 4),
                     "above_python_s": round(med - floor, 4), "runs": [round(t, 4) for t in ts]})
        print(f"{name:<28} {med:9.3f} {min(ts):7.3f} {med - floor:9.3f}")
    out = {
        "bench": "startup",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()),
        "repeats": args.repeats,
        "results": rows,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
