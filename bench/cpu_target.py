"""What a portable compiled cache costs: the compiled core built for this CPU against the same
core built for any CPU of the architecture (``NUMBA_CPU_NAME=generic``, as the Docker image does).

Run: ``python bench/cpu_target.py`` (``--rounds N``, ``--repeats N``, ``--case NAME``).
Each target gets its own empty cache directory; its build is timed (a cold process: the
imports, then :func:`sim.run.core.warm_up`, which compiles the core). Then, ``--rounds`` times,
one fresh process per target, alternating (so a change in the machine's load falls on both),
runs each case of ``bench/sim.py`` once to load the core and ``--repeats`` times timed; the
figures are the medians over all the timed runs of a target, and ``generic_over_host`` is
the median of each round's ratio (a ratio of two processes run back to back), of the CPU
time of the simulations (``process_time``: less sensitive than the wall time to other
processes sharing the cores) and of their wall time. Every timed run is checked to compile
nothing. Prints a table and writes ``bench/results/cpu_target.json``
with the load average and the versions of numba, llvmlite and numpy. All figures are warm
(the core loaded from its cache) except the ``build`` rows.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

CASES = ("paper gains", "N=16", "short moves")

CHILD = """
import json, sys, time
sys.path.insert(0, {root!r})
from bench.sim import cases, timed
from sim.run.caches import compilations
from sim.run.core import warm_up
watch = compilations()
build = warm_up()
built = watch.count
out = {{"build_s": build, "compiled_at_build": built, "walls": {{}}, "cpus": {{}}}}
for name, kw in cases("fastest").items():
    if name not in {cases!r}:
        continue
    timed(kw, "compiled", 1)
    before = watch.count
    walls, cpus, res = timed(kw, "compiled", {repeats})
    assert res.ok and watch.count == before, (name, watch.count - before)
    out["walls"][name] = walls
    out["cpus"][name] = cpus
from numba.core.registry import cpu_target
out["cpu"] = list(cpu_target.target_context.codegen().magic_tuple())[1]
print(json.dumps(out))
"""


def child(target: str, cache: str, cases: tuple[str, ...], repeats: int) -> dict[str, Any]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CPU")}
    env["MITL_SIM_CACHE_DIR"] = cache
    if target == "generic":
        env["NUMBA_CPU_NAME"] = "generic"
    code = CHILD.format(root=str(ROOT), cases=list(cases), repeats=repeats)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT, env=env)
    result: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    result["process_s"] = time.perf_counter() - t0
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--case", action="append", choices=CASES)
    ap.add_argument("--output", default="cpu_target.json")
    args = ap.parse_args()
    cases = tuple(args.case or CASES)
    targets = ("host", "generic")
    walls: dict[str, dict[str, list[float]]] = {t: {c: [] for c in cases} for t in targets}
    cpus: dict[str, dict[str, list[float]]] = {t: {c: [] for c in cases} for t in targets}
    ratios: dict[str, list[float]] = {c: [] for c in cases}
    wall_ratios: dict[str, list[float]] = {c: [] for c in cases}
    rows: list[dict[str, Any]] = []
    cpu: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        dirs = {t: str(Path(tmp) / t) for t in targets}
        for t in targets:  # the cold builds (one each)
            built = child(t, dirs[t], (), 1)
            assert built["compiled_at_build"] > 0, built
            cpu[t] = built["cpu"]
            rows.append({"case": f"build ({t})", "cpu": built["cpu"],
                         "build_s": built["build_s"], "process_s": built["process_s"],
                         "functions_compiled": built["compiled_at_build"]})
            print(f"build {t:<8} cpu {built['cpu']:<16} {built['build_s']:6.1f} s "
                  f"({built['compiled_at_build']} functions; process {built['process_s']:.1f} s)")
        for r in range(args.rounds):
            got = {t: child(t, dirs[t], cases, args.repeats) for t in targets}
            for t in targets:
                assert got[t]["compiled_at_build"] == 0, (t, got[t])
                for c in cases:
                    walls[t][c].extend(got[t]["walls"][c])
                    cpus[t][c].extend(got[t]["cpus"][c])
            for c in cases:
                ratios[c].append(statistics.median(got["generic"]["cpus"][c])
                                 / statistics.median(got["host"]["cpus"][c]))
                wall_ratios[c].append(statistics.median(got["generic"]["walls"][c])
                                      / statistics.median(got["host"]["walls"][c]))
            print(f"round {r + 1} (generic/host, cpu): "
                  + ", ".join(f"{c} {ratios[c][-1]:.3f}" for c in cases))
    print(f"{'case':<14} {'host cpu s':>10} {'generic cpu s':>14} {'generic/host':>13} "
          f"{'(wall)':>7}")
    for c in cases:
        host, gen = statistics.median(cpus["host"][c]), statistics.median(cpus["generic"][c])
        ratio, wall = statistics.median(ratios[c]), statistics.median(wall_ratios[c])
        rows.append({"case": c, "host_median_cpu_s": host, "generic_median_cpu_s": gen,
                     "host_median_wall_s": statistics.median(walls["host"][c]),
                     "generic_median_wall_s": statistics.median(walls["generic"][c]),
                     "runs_per_target": len(walls["host"][c]), "round_cpu_ratios": ratios[c],
                     "round_wall_ratios": wall_ratios[c], "generic_over_host": ratio,
                     "generic_over_host_wall": wall})
        print(f"{c:<14} {host:>10.3f} {gen:>14.3f} {ratio:>13.3f} {wall:>7.3f}")
    from bench.record import environment

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    out = ROOT / "bench" / "results" / args.output
    out.write_text(json.dumps({
        "benchmark": "cpu_target", **environment(), "load_average": load, "cpu_names": cpu,
        "rounds": args.rounds, "repeats": args.repeats, "rows": rows,
    }, indent=2) + "\n")
    print(f"load average {load}; wrote {out}")


if __name__ == "__main__":
    main()
