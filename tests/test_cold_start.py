"""What a cold start imports, read from ``sys.modules`` in a fresh interpreter: counts of
modules, not seconds, so the guard holds on any machine.

``import planner`` (and ``import planner.errors``) loads no layer of the planner; the command
line's ``plan``, ``verify`` and ``parse`` load no web stack and, of ``app``, only the modules
listed in :data:`CLI_APP_MODULES` (the committed list: a new import on that path fails here
until it is added, with a reason, or moved off the path).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

WEB_STACK = frozenset({"fastapi", "uvicorn", "starlette", "pydantic", "pydantic_core",
                       "pydantic_settings", "httpx", "anyio", "prometheus_client", "yaml"})
"""Never imported by ``import planner`` nor by the command line's plan, verify and parse."""

HEAVY = frozenset({"scipy", "matplotlib", "sim", "networkx", "numba"})
"""Not needed to plan a small workspace, verify or parse either (numpy is: the workspace and
its WTS are arrays; SciPy's C Dijkstra is loaded from ``distances.C_FROM`` regions on)."""

LARGE_ONLY = frozenset({"scipy"})
"""What a plan past ``distances.C_FROM`` regions adds to the small plan's modules: SciPy's C
Dijkstra and nothing else (no numba: its import costs no less than SciPy's,
``bench/startup.py``; no networkx, matplotlib or the simulator)."""

CLI_APP_MODULES = frozenset({
    "app",  # the package (its __version__ is read on first use only)
    "app.cli",  # the command line
    "app.bodies",  # the bodies checked in plain Python, the limits from the environment
    "app.services",  # the package of ...
    "app.services.convert",  # ... wire data to domain objects and back
    "app.services.plan_response",  # a plan's result as wire data
})
"""The only ``app`` modules the command line's plan, verify and parse import."""

PLANNER_ALONE = frozenset({"planner", "planner.errors", "planner.lazy"})

_DUMP = "import json, sys; print(json.dumps(sorted(sys.modules)))"


def _modules(code: str) -> set[str]:
    done = subprocess.run([sys.executable, "-c", f"{code}\n{_DUMP}"], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    return set(json.loads(done.stdout.splitlines()[-1]))


def _top(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


@pytest.mark.parametrize("code", ["import planner", "import planner.errors",
                                  "from planner.errors import PlannerError"])
def test_import_planner_loads_no_layer(code: str) -> None:
    mods = _modules(code)
    ours = {m for m in mods if _top({m}) & {"planner", "grammar", "app", "sim"}}
    assert ours <= PLANNER_ALONE, sorted(ours - PLANNER_ALONE)
    assert not _top(mods) & (WEB_STACK | HEAVY | {"numpy", "lark"})


def test_a_name_of_the_planner_loads_only_its_layer() -> None:
    mods = _modules("from planner import holds")
    assert "planner.logic.semantics" in mods
    assert not {m for m in mods if m.startswith(("planner.search", "planner.automata"))}
    assert not _top(mods) & (WEB_STACK | HEAVY | {"networkx"})


_CLI = """
import contextlib, io, json, os, sys, tempfile
from app.cli import main
folder = tempfile.mkdtemp()
word = os.path.join(folder, "word.json")
with open(word, "w") as fh:
    json.dump({"formula": "F[0,10] p", "word": [{"time": 0}, {"labels": ["p"], "time": 5}]}, fh)
with contextlib.redirect_stdout(io.StringIO()):
    codes = [main(["plan", "paper"]), main(["verify", word]), main(["parse", "G p"])]
assert codes == [0, 0, 0], codes
"""


def test_the_command_line_plans_without_the_web_stack() -> None:
    mods = _modules(_CLI)
    assert {"planner.search.planning", "grammar.parser"} <= mods  # it did plan and parse
    assert not _top(mods) & WEB_STACK, sorted(_top(mods) & WEB_STACK)
    assert not _top(mods) & HEAVY, sorted(_top(mods) & HEAVY)
    app = {m for m in mods if m == "app" or m.startswith("app.")}
    assert app <= CLI_APP_MODULES, f"new app modules on the CLI's path: {app - CLI_APP_MODULES}"


_LARGE = """
import contextlib, io, json, os, sys, tempfile
sys.path.insert(0, "bench")
from startup import body
from app.cli import main
from planner.search.distances import C_FROM
folder = tempfile.mkdtemp()
for name, n in (("small", 10), ("large", 240)):
    assert (n * n >= C_FROM) == (name == "large")
    path = os.path.join(folder, name + ".json")
    with open(path, "w") as fh:
        json.dump(body("W2", n), fh)
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["plan", path]) == 0
    print(json.dumps(sorted(sys.modules)))
"""


def test_a_large_plan_adds_scipy_and_nothing_else() -> None:
    """The command line's plan of W2 at N=10 loads no SciPy; the same process planning W2 at
    N=240 (57,600 regions) then loads SciPy's packages and no other heavy package."""
    done = subprocess.run([sys.executable, "-c", _LARGE], cwd=ROOT, capture_output=True,
                          text=True, check=True)
    small, both = (set(json.loads(line)) for line in done.stdout.splitlines()[-2:])
    assert not _top(small) & HEAVY, sorted(_top(small) & HEAVY)
    added = _top(both - small)
    assert "scipy" in added
    assert not added & (HEAVY - LARGE_ONLY), sorted(added & (HEAVY - LARGE_ONLY))
    assert not added & WEB_STACK


def test_the_guard_sees_the_web_stack() -> None:
    """The same check on the service's own path finds what it must keep out (the guard can
    fail)."""
    mods = _modules("import app.main")
    assert {"fastapi", "pydantic", "starlette"} <= _top(mods)
    assert {m for m in mods if m.startswith("app.")} - CLI_APP_MODULES
