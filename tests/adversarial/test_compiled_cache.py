"""A compiled cache that heals (issue 31): numba's on-disk cache overwritten with garbage made
every simulation fail with ``UnpicklingError`` for good, and ``/readyz`` stayed 200.

Now an unreadable entry is discarded (logged) and numba builds the code again; a cache that
cannot be discarded makes ``/readyz`` answer 503 saying so. Each process here gets its own
cache directory (``MITL_SIM_CACHE_DIR``/``NUMBA_CACHE_DIR``); loopback only; bounded waits.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from tests.adversarial._live import request, server

ROOT = Path(__file__).resolve().parents[2]

TINY = """
from numba import njit

@njit(cache=True)
def twice(x):
    return 2 * x
"""


def _python(code: str, env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True,
                          text=True, timeout=120, env={**os.environ, **env})


def _garble(folder: Path) -> int:
    files = [p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc")]
    for p in files:
        p.write_bytes(b"\x80\x05garbage" + bytes(range(64)))  # the same garbage every run
    return len(files)


def test_garbage_in_a_numba_cache_is_discarded_and_rebuilt(tmp_path: Path) -> None:
    (tmp_path / "tiny.py").write_text(TINY)
    cache = tmp_path / "cache"
    env = {"NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    call = "import tiny; print(tiny.twice(21))"
    assert _python(call, env, tmp_path).stdout.split() == ["42"]
    assert _garble(cache) >= 2
    broken = _python(call, env, tmp_path)  # numba alone: the failure of the issue
    # numba fails on it (an UnpicklingError, or another decoding error for other garbage)
    assert broken.returncode != 0 and "Traceback" in broken.stderr, broken.stderr[-2000:]
    healed = _python(
        "import logging, sys; logging.basicConfig(stream=sys.stderr); from pathlib import Path;"
        "from sim.plants.compiled_cache import check;"
        f"print(len(check(Path({str(cache)!r}), 'tiny'))); {call}", env, tmp_path)
    assert healed.returncode == 0, healed.stderr
    removed, value = healed.stdout.split()
    assert int(removed) >= 2 and value == "42"
    assert "unreadable entry" in healed.stderr and "discarded" in healed.stderr
    # rebuilt: the next process loads it from the new cache
    assert _python(call, env, tmp_path).stdout.split() == ["42"]
    assert all(p.read_bytes()[:9] != b"\x80\x05garbage" for p in cache.rglob("*.nb?"))


def test_the_compiled_core_checks_its_cache_when_loaded(tmp_path: Path) -> None:
    from sim.run.core import _digest

    folder = tmp_path / f"sim-core-{_digest()}" / "run_0"
    folder.mkdir(parents=True)
    (folder / "core_radau.integrate-1.py311.nbi").write_bytes(b"garbage")
    (folder / "core_radau.integrate-1.py311.1.nbc").write_bytes(b"more garbage")
    out = _python("import logging, sys; logging.basicConfig(stream=sys.stderr); "
                  "import sim.run.core", {"MITL_SIM_CACHE_DIR": str(tmp_path)}, ROOT)
    assert out.returncode == 0, out.stderr
    assert "compiled core's compiled cache" in out.stderr and "discarded" in out.stderr
    assert not list(folder.iterdir())


def test_a_cache_that_cannot_be_discarded_makes_readyz_say_so(tmp_path: Path) -> None:
    from sim.run.core import _digest

    cache = tmp_path / "cache"
    # an entry numba cannot read and nobody can remove with unlink (it is a directory)
    (cache / f"sim-core-{_digest()}" / "run_0" / "core_radau.integrate-1.py311.1.nbc").mkdir(
        parents=True)
    with server(tmp_path / "data", ready=False, job_workers=1, job_preload=1,
                sim_cache_dir=str(cache)) as url:
        body: dict[str, str] = {}
        for _ in range(240):  # a bound, not a timing assertion: the worker preloads (~10 s)
            out = request(url, "GET", "/readyz")
            body = json.loads(out.body)
            if out.status == 503 and "compiled core" in body.get("detail", ""):
                break
            time.sleep(0.5)
        assert out.status == 503, body
        assert body["type"].endswith(":jobs-unavailable")
        assert "cannot be loaded or built" in body["detail"] and "cannot be removed" in body[
            "detail"], body
        assert out.headers.get("retry-after") == "30"
