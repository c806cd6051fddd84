"""Every benchmark writes the environment it ran in (``bench/record.py``) into its result.

Read with :mod:`ast`: a script in ``bench/`` that writes a result file must call
``environment()`` from ``bench.record``, so that each figure in ``bench/results/`` names the
interpreter, the machine's load and the versions it was measured with.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"
SCRIPTS = sorted(p for p in BENCH.glob("*.py") if p.name not in ("__init__.py", "record.py"))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_each_benchmark_records_its_environment(script: Path) -> None:
    tree = ast.parse(script.read_text(encoding="utf-8"))
    calls = {node.func.id for node in ast.walk(tree)
             if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    imports = {alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
               and node.module == "bench.record" for alias in node.names}
    assert "environment" in calls and "environment" in imports, \
        f"{script.name} writes results without bench.record.environment()"
