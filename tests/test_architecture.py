"""The shape of the code (``docs/architecture.md``), checked from the source files.

* imports run one way: ``grammar`` <- ``planner`` (``logic`` <- ``automata`` <- ``search``)
  <- ``sim`` <- ``app``, and the three core packages never import the web stack;
* inside ``sim``, its rooms import one way too: ``errors`` <- ``model`` <- (``control``,
  ``integrator``) <- (``plants``, ``verdicts``) <- ``run`` <- ``figures`` (:data:`SIM_ROOMS`),
  and no module sits outside a room but ``sim.errors`` and the entry points;
* no two modules import each other, not even lazily inside a function;
* no module of ``planner/``, ``sim/`` or ``app/`` is over 450 lines.

Imports are read with :mod:`ast` (every ``import`` statement, at any depth), so
nothing is imported to check them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("grammar", "planner", "sim", "app")
MAX_LINES = 450

# Lower layers first: a module may import its own layer and those before it.
LAYERS = ("grammar", "planner.errors", "planner.lazy", "planner.logic", "planner.automata",
          "planner.search", "planner", "sim", "app")
# The rooms of ``sim`` and the rooms each may import (besides its own): a DAG, lowest first.
# ``sim`` itself is its ``__init__`` and ``__main__`` (``python -m sim``), above every room.
SIM_ROOMS: dict[str, tuple[str, ...]] = {
    "sim.errors": (),
    "sim.model": ("sim.errors",),
    "sim.control": ("sim.errors", "sim.model"),
    "sim.integrator": ("sim.errors", "sim.model"),
    "sim.plants": ("sim.errors", "sim.model", "sim.control"),
    "sim.verdicts": ("sim.errors", "sim.model", "sim.control", "sim.integrator"),
    "sim.run": ("sim.errors", "sim.model", "sim.control", "sim.integrator", "sim.plants",
                "sim.verdicts"),
    "sim.figures": ("sim.errors", "sim.model", "sim.control", "sim.integrator", "sim.plants",
                    "sim.verdicts", "sim.run"),
}
SIM_FLAT = {"sim", "sim.__main__", "sim.errors"}
WEB = ("fastapi", "pydantic", "pydantic_settings", "starlette", "uvicorn", "httpx", "app")


def _modules() -> dict[str, Path]:
    out: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Every module named by an import statement of ``path`` (absolute names)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            out.add(module)
            out.update(f"{module}.{a.name}" for a in node.names)
    return out


IMPORTS = {name: _imports(name, path) for name, path in MODULES.items()}


def _internal(name: str) -> set[str]:
    return {m for m in IMPORTS[name] if m in MODULES and m != name}


def _layer(name: str) -> int:
    best = -1
    for i, prefix in enumerate(LAYERS):
        inside = name == prefix or name.startswith(prefix + ".")
        if inside and (best < 0 or len(prefix) > len(LAYERS[best])):
            best = i
    return best


def test_the_checker_sees_the_packages() -> None:
    assert {"planner.logic", "planner.automata", "planner.search", "sim", "app"} <= set(MODULES)
    assert len(MODULES) > 80


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_run_one_way(name: str) -> None:
    mine = _layer(name)
    upward = sorted(m for m in _internal(name) if _layer(m) > mine and m != "planner")
    # ``planner/__init__`` re-exports the public names: only ``sim`` and ``app`` use it.
    if mine < _layer("planner") and "planner" in _internal(name):
        upward.append("planner")
    assert not upward, f"{name} imports higher layers: {upward}"


def _room(name: str) -> str:
    """The room of a ``sim`` module: the longest :data:`SIM_ROOMS` key it is in, else ``sim``."""
    inside = [r for r in SIM_ROOMS if name == r or name.startswith(r + ".")]
    return max(inside, key=len, default="sim")


def test_the_sim_rooms_form_a_dag_lowest_first() -> None:
    rooms = list(SIM_ROOMS)
    for i, room in enumerate(rooms):
        assert set(SIM_ROOMS[room]) <= set(rooms[:i]), room
        for lower in SIM_ROOMS[room]:  # what a lower room may import, so may this one
            assert set(SIM_ROOMS[lower]) <= set(SIM_ROOMS[room]), (room, lower)


def test_every_sim_module_is_in_a_room() -> None:
    sim = {m for m in MODULES if m == "sim" or m.startswith("sim.")}
    assert set(SIM_ROOMS) - {"sim.errors"} <= sim, "a room has no package"
    flat = sorted(m for m in sim if _room(m) == "sim" and m not in SIM_FLAT)
    assert not flat, f"sim modules outside the rooms of SIM_ROOMS: {flat}"


@pytest.mark.parametrize("name", sorted(m for m in MODULES if m.startswith("sim.")))
def test_the_sim_rooms_import_one_way(name: str) -> None:
    mine = _room(name)
    allowed = {mine, *SIM_ROOMS.get(mine, SIM_ROOMS)}
    sim = {m for m in _internal(name) if m == "sim" or m.startswith("sim.")}
    against = sorted(m for m in sim if _room(m) not in allowed)
    assert not against, f"{name} (in {mine}) imports against the rooms' order: {against}"


@pytest.mark.parametrize("name", sorted(m for m in MODULES if not m.startswith("app")))
def test_the_core_never_imports_the_web_stack(name: str) -> None:
    web = sorted(m for m in IMPORTS[name] if m.split(".")[0] in WEB)
    assert not web, f"{name} imports {web}"


def test_no_two_modules_import_each_other() -> None:
    pairs = sorted((a, b) for a in MODULES for b in _internal(a)
                   if a < b and a in _internal(b))
    assert not pairs, f"modules importing each other: {pairs}"


@pytest.mark.parametrize("package", ["planner", "sim", "app"])
def test_modules_stay_under_450_lines(package: str) -> None:
    long = {name: n for name, path in MODULES.items() if name.split(".")[0] == package
            and (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


@pytest.mark.parametrize("package", sorted(
    name for name, path in MODULES.items()
    if path.name == "__init__.py" and name.split(".")[0] in ("grammar", "planner", "sim")))
def test_no_module_is_hidden_by_a_name_its_package_exports(package: str) -> None:
    """``import planner.search.planning as m`` must give the module: a package that
    re-exports a function named like one of its modules hides the module behind it."""
    import importlib

    pkg = importlib.import_module(package)
    hidden = sorted(
        child for child in MODULES
        if child.rpartition(".")[0] == package and hasattr(pkg, child.rpartition(".")[2])
        and getattr(pkg, child.rpartition(".")[2]) is not importlib.import_module(child))
    assert not hidden, f"{package} exports names that hide its modules: {hidden}"
