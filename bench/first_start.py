"""The first start of the service, on an empty compiled cache and then on the cache it built.

Run: ``python bench/first_start.py [--workers N] [--output NAME]``. Starts ``python -m app serve``
(the default settings but the port, a temporary data directory and ``MITL_SIM_CACHE_DIR``, an
empty temporary directory) and times it to ``/readyz`` answering 200, noting what the 503s
said and the log's lines about compiling; then stops it and starts a second server on the same
cache (a later start: it loads). Then ``python -m app warm`` (the servers built the core; it
builds the MuJoCo law) and ``python -m app warm --check`` (nothing left to build), each in a
fresh process, are timed too. Each figure is one run (a cold build happens once per
install: there is nothing to repeat); the load average is recorded. Writes
``bench/results/first_start.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _readyz(port: int) -> tuple[int, str]:
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/readyz", timeout=5) as r:
            return r.status, ""
    except urllib.error.HTTPError as exc:
        return exc.code, str(json.loads(exc.read()).get("detail", ""))
    except OSError:
        return 0, ""


def serve(env: dict[str, str], log: Path, bound_s: float = 1200.0) -> dict[str, Any]:
    """One server from start to ``/readyz`` 200: seconds, what the 503s said, the log's lines
    about compiling."""
    port = _port()
    t0 = time.perf_counter()
    with log.open("wb") as out:
        proc = subprocess.Popen([sys.executable, "-m", "app", "serve", "--port", str(port)],
                                cwd=ROOT, env={**os.environ, **env}, stdout=out,
                                stderr=subprocess.STDOUT)
    said: list[str] = []
    listening = None
    try:
        while time.perf_counter() - t0 < bound_s:
            status, detail = _readyz(port)
            if status and listening is None:
                listening = time.perf_counter() - t0
            if status == 200:
                break
            if detail and (not said or said[-1] != detail):
                said.append(detail)
            if proc.poll() is not None:
                raise RuntimeError(f"the server exited: {log.read_text()}")
            time.sleep(0.25)
        else:
            raise RuntimeError(f"not ready in {bound_s} s")
        ready = time.perf_counter() - t0
    finally:
        proc.terminate()
        proc.wait(30)
    lines = [line for line in log.read_text().splitlines() if "compil" in line]
    compiled = [float(m.group(1)) for line in lines
                if (m := re.search(r"compiled the simulation core in (\d+) s", line))]
    compiling = [d for d in said if "compiling" in d]
    return {"ready_s": ready, "listening_s": listening, "readyz_details": said[:3] + said[-2:],
            "readyz_compiling_seen": len(compiling), "log_lines": lines,
            "compiled_s_per_worker": compiled}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, help="MITL_JOB_WORKERS (default: the setting's)")
    ap.add_argument("--output", default="first_start.json")
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        env = {"MITL_DATA_DIR": str(Path(tmp) / "data"),
               "MITL_SIM_CACHE_DIR": str(Path(tmp) / "cache")}
        if args.workers is not None:
            env["MITL_JOB_WORKERS"] = str(args.workers)
        for name in ("first start, empty cache", "second start, the cache it built"):
            row = {"case": name, **serve(env, Path(tmp) / f"{len(rows)}.log")}
            rows.append(row)
            print(f"{name:<34} ready in {row['ready_s']:6.1f} s (listening at "
                  f"{row['listening_s'] or 0:.1f} s); compiled per worker "
                  f"{row['compiled_s_per_worker']} s; /readyz said: {row['readyz_details'][-1:]}")
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "app", "warm"], cwd=ROOT, text=True,
                             capture_output=True, env={**os.environ, **env}, check=True)
        rows.append({"case": "python -m app warm after them", "wall_s": time.perf_counter() - t0,
                     "output": out.stdout.splitlines()})
        print(f"warm after them: {time.perf_counter() - t0:.1f} s\n{out.stdout}")
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "app", "warm", "--check"], cwd=ROOT,
                             text=True, capture_output=True, env={**os.environ, **env},
                             check=True)
        rows.append({"case": "python -m app warm --check, all built",
                     "wall_s": time.perf_counter() - t0, "output": out.stdout.splitlines()})
        print(f"warm --check: {time.perf_counter() - t0:.1f} s\n{out.stdout}")
    sys.path.insert(0, str(ROOT))
    from bench.record import environment

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    path = ROOT / "bench" / "results" / args.output
    path.write_text(json.dumps({"benchmark": "first_start", **environment(),
                                "load_average": load, "rows": rows}, indent=2) + "\n")
    print(f"load average {load}; wrote {path}")


if __name__ == "__main__":
    main()
