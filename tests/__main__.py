"""The whole test suite: ruff (lint), mypy (strict on the core packages), the compiled caches
(``python -m app warm``), pytest.

Run as ``python -m tests``; extra arguments go to pytest. Exits non-zero on the
first failing step, and prints what each step took.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

STEPS: list[tuple[str, list[str]]] = [
    ("ruff", [sys.executable, "-m", "ruff", "check", "."]),
    ("mypy", [sys.executable, "-m", "mypy", "grammar", "planner", "sim", "app", "bench"]),
    # The compiled caches once, before the servers of the tests start their workers (each would
    # otherwise wait on the build lock while one compiles: a minute on a fresh install).
    ("warm", [sys.executable, "-m", "app", "warm"]),
    # worksteal: an idle worker takes queued tests from the busy one, so the long ones at the
    # end of a file do not leave a core idle.
    ("pytest", [sys.executable, "-m", "pytest", "-n", os.environ.get("TEST_WORKERS", "2"),
                "--dist", "worksteal"]),
]


def main(argv: list[str]) -> int:
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for name, cmd in STEPS:
        if name == "pytest":
            cmd = cmd + argv
        if name == "mypy":
            cmd = cmd[:3] + [d for d in cmd[3:] if os.path.isdir(os.path.join(root, d))]
        started = time.monotonic()
        print(f"== {name}: {' '.join(cmd[2:])}", flush=True)
        code = subprocess.call(cmd, cwd=root)
        print(f"== {name}: exit {code} in {time.monotonic() - started:.1f} s", flush=True)
        if code != 0:
            return code
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
