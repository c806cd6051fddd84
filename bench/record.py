"""What every benchmark records beside its figures: the interpreter, the machine and the
versions of the distributions the measured code runs on, read from the installed metadata,
with the digest of the lock they should come from (``requirements/test.txt``).

>>> env = versions()
>>> env["numpy"] == __import__("numpy").__version__
True
>>> len(lock_digest())
64
"""

from __future__ import annotations

import hashlib
import importlib.metadata as md
import os
import platform
from pathlib import Path
from typing import Any

LOCK = Path(__file__).resolve().parents[1] / "requirements" / "test.txt"
# The distributions whose speed or answers the benchmarks measure, directly or underneath.
MEASURED = ("numpy", "scipy", "numba", "llvmlite", "mujoco", "lark", "networkx", "matplotlib",
            "pillow", "fastapi", "starlette", "pydantic", "pydantic-core", "uvicorn", "h11",
            "rq", "redis", "spottl")


def versions() -> dict[str, str]:
    """``{distribution: version}`` of :data:`MEASURED` as installed (``"missing"`` if not)."""
    out = {}
    for name in MEASURED:
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = "missing"
    return out


def lock_digest() -> str:
    """SHA-256 of the test lock, so a result names the exact set of pins it ran on."""
    return hashlib.sha256(LOCK.read_bytes()).hexdigest() if LOCK.exists() else "no lock"


def environment() -> dict[str, Any]:
    """The block a result file carries: interpreter, machine, load, versions, lock."""
    return {"python": platform.python_version(), "machine": platform.machine(),
            "cpus": os.cpu_count(), "load_1min": round(os.getloadavg()[0], 2),
            "versions": versions(), "lock_sha256": lock_digest()}
