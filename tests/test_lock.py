"""The lock files (``requirements/*.txt``, written by ``bash requirements/lock.sh``).

* every line pins one version with ``==`` and carries its hashes, so pip's
  ``--require-hashes`` installs the same files on every machine;
* the locks satisfy ``pyproject.toml``: each declared dependency is pinned, at a version its
  range admits, in the lock that should hold it (runtime: the dependencies and the
  ``distributed`` extra; test: those and the ``test`` extra);
* every distribution the code imports (read with :mod:`ast` from the project's sources) is
  pinned: the core packages' and ``app``'s imports in the runtime lock, the tests' and the
  benchmarks' in the test lock;
* the interpreter running the suite has the locked versions installed, so a green run is a
  statement about the lock and not about whatever the machine had.
"""

from __future__ import annotations

import ast
import importlib.metadata as md
import re
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
LOCKS = {"runtime": ROOT / "requirements" / "runtime.txt",
         "test": ROOT / "requirements" / "test.txt"}
PROJECT = {"grammar", "planner", "sim", "app", "tests", "bench"}
# Where each kind of import must be pinned: the service's code ships with the runtime lock.
SOURCES = {"runtime": ("grammar", "planner", "sim", "app"), "test": ("tests", "bench")}
PIN = re.compile(r"^(?P<name>[A-Za-z0-9][A-Za-z0-9._-]*)==(?P<version>[^\s;\\]+)"
                 r"\s*(?:;\s*(?P<marker>[^\\]+?))?\s*\\?$")


def _entries(lock: Path) -> list[tuple[str, Version, Marker | None, int]]:
    """``(name, version, marker, hashes)`` for each pinned distribution of a lock file."""
    out: list[tuple[str, Version, Marker | None, int]] = []
    lines = lock.read_text(encoding="utf-8").splitlines()
    for number, line in enumerate(lines, 1):
        if not line or line.startswith((" ", "#")):
            continue
        match = PIN.match(line)
        assert match, f"{lock.name}:{number}: not an exact pin: {line!r}"
        hashes = 0
        for follow in lines[number:]:
            if not follow.startswith("    --hash="):
                break
            hashes += 1
        marker = Marker(match["marker"]) if match["marker"] else None
        out.append((canonicalize_name(match["name"]), Version(match["version"]), marker, hashes))
    return out


def _applies(marker: Marker | None) -> bool:
    return marker is None or marker.evaluate()


def _pyproject() -> dict[str, list[Requirement]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    extras = project["optional-dependencies"]
    runtime = [Requirement(r) for r in [*project["dependencies"], *extras["distributed"]]]
    return {"runtime": runtime, "test": runtime + [Requirement(r) for r in extras["test"]]}


def _here(lock: str) -> dict[str, Version]:
    """The versions a lock pins for this interpreter and platform."""
    return {name: version for name, version, marker, _ in _entries(LOCKS[lock])
            if _applies(marker)}


@pytest.mark.parametrize("lock", sorted(LOCKS))
def test_every_line_is_an_exact_pin_with_hashes(lock: str) -> None:
    entries = _entries(LOCKS[lock])
    assert len(entries) > 20
    assert [name for name, _, _, hashes in entries if hashes == 0] == []
    assert {"setuptools", "wheel"} <= {name for name, *_ in entries}, \
        "the build backend of `pip install --no-build-isolation -e .` is locked too"


@pytest.mark.parametrize("lock", sorted(LOCKS))
def test_lock_satisfies_pyproject(lock: str) -> None:
    entries = _entries(LOCKS[lock])
    problems = []
    for req in _pyproject()[lock]:
        name = canonicalize_name(req.name)
        pinned = [(v, m) for n, v, m, _ in entries if n == name]
        if not pinned:
            problems.append(f"{req} is not in {LOCKS[lock].name}")
        problems += [f"{LOCKS[lock].name} pins {name}=={v}, outside {req}"
                     for v, _ in pinned if not req.specifier.contains(v, prereleases=True)]
    assert problems == [], "refresh with `bash requirements/lock.sh`:\n" + "\n".join(problems)


def test_the_runtime_lock_agrees_with_the_test_lock() -> None:
    test = _here("test")
    differ = {name: (str(v), str(test.get(name))) for name, v in _here("runtime").items()
              if test.get(name) != v}
    assert differ == {}, "the service must run the versions the suite tested"


def _imports(folder: str) -> set[str]:
    names: set[str] = set()
    for path in (ROOT / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - PROJECT - set(sys.stdlib_module_names)


@pytest.mark.parametrize("lock", sorted(SOURCES))
def test_every_imported_distribution_is_locked(lock: str) -> None:
    provides = md.packages_distributions()
    pinned = set(_here(lock)) | (set(_here("runtime")) if lock == "test" else set())
    problems = []
    for folder in SOURCES[lock]:
        for module in sorted(_imports(folder)):
            dists = {canonicalize_name(d) for d in provides.get(module, [])}
            if not dists:
                problems.append(f"{folder}/ imports {module!r}, which no installed "
                                "distribution provides")
            elif not dists & pinned:
                problems.append(f"{folder}/ imports {module!r} from {sorted(dists)}, "
                                f"not in {LOCKS[lock].name}")
    assert problems == [], "\n".join(problems)


def test_the_running_environment_is_the_lock() -> None:
    wrong = {}
    for name, version in _here("test").items():
        try:
            have = Version(md.version(name))
        except md.PackageNotFoundError:
            wrong[name] = (str(version), "missing")
            continue
        if have != version:
            wrong[name] = (str(version), str(have))
    assert wrong == {}, ("installed versions differ from requirements/test.txt (locked, "
                         "installed); install with the README's test command")
