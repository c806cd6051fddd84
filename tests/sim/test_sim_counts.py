"""Speed guarded by counts, never by clocks: solver steps and evaluations of fixed runs against
committed bounds, and the compiled core's cache and selection.

The bounds are the counts measured when the compiled core landed (issue 18) plus 5 %; a change
that makes the integration take more steps, evaluations or factorisations fails here on any
machine. The lower bounds catch the other way to get fast: losing the stiffness of the paper's
gains (the position error riding its funnel within 4e-7) instead of integrating it.
"""

from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path

import pytest

from planner.search.run import TimedRun, Visit
from sim.integrator.solver import SolverSettings
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.run import core
from sim.run.checked import execute_checked
from sim.run.execute import execute

WS = paper_workspace()

# measured (compiled, paper gains, the fastest plan, 50 s): 5414 steps, 59802 evaluations,
# 3287 Jacobians, 12750 LU factorisations
PAPER_BOUNDS = {"steps": (4300, 5700), "nfev": (47000, 63000), "njev": (2600, 3460),
                "nlu": (10200, 13400)}
# measured (compiled, the same run checked: numerics="checked"): the single run keeps the counts
# above; the refined run at rtol 1e-7 / atol 1e-10 takes 12410 steps
CHECKED_BOUNDS = {"steps": (9900, 13100)}
# measured (reference, one 5 s transition 1 -> 8 with the paper's gains): 589 steps,
# 6217 evaluations, 333 Jacobians, 1286 LU factorisations
ONE_BOUNDS = {"steps": (470, 620), "nfev": (4970, 6530), "njev": (266, 350),
              "nlu": (1030, 1350)}


def test_the_paper_run_stays_within_its_counts() -> None:
    res = execute(paper_run("fastest", WS), WS, initial_state=paper_initial_state(),
                  formula=PAPER_FORMULA)
    assert res.ok and res.settings["solver"]["core"] == "compiled"
    counts = res.summary["solver"]
    for key, (low, high) in PAPER_BOUNDS.items():
        assert low <= counts[key] <= high, (key, counts[key])
    # the margin of the paper's gains is its own: the position error rides its funnel
    funnel_s = next(v for v in res.summary["verdicts"] if v["name"] == "funnel_s")
    assert 0.0 < funnel_s["margin"] < 1e-6


def test_the_checked_paper_run_stays_within_its_counts() -> None:
    res = execute_checked(paper_run("fastest", WS), WS, initial_state=paper_initial_state(),
                          formula=PAPER_FORMULA)
    check = res.summary["numerics"]
    assert check["status"] == "converged"
    for key, (low, high) in PAPER_BOUNDS.items():  # the run itself, as without the check
        assert low <= res.summary["solver"][key] <= high, (key, res.summary["solver"][key])
    assert check["run"]["steps"] == res.summary["solver"]["steps"]
    low, high = CHECKED_BOUNDS["steps"]
    assert low <= check["refined"]["steps"] <= high, check["refined"]["steps"]


def test_the_reference_path_stays_within_its_counts() -> None:
    run = TimedRun((Visit(1, Fraction(0), frozenset(), WS.region(1).center),),
                   (Visit(8, Fraction(5), frozenset(), WS.region(8).center),), Fraction(5))
    res = execute(run, WS, initial_state=paper_initial_state(), sample_rate=10.0,
                  solver=SolverSettings(core="reference"))
    assert res.ok
    counts = res.summary["solver"]
    for key, (low, high) in ONE_BOUNDS.items():
        assert low <= counts[key] <= high, (key, counts[key])


def test_only_the_default_integration_is_compiled() -> None:
    assert SolverSettings().compiled()
    assert not SolverSettings(core="reference").compiled()
    assert not SolverSettings(method="scipy-Radau").compiled()
    assert not SolverSettings(jacobian="plant").compiled()
    with pytest.raises(ValueError, match=r"solver\.core"):
        SolverSettings(core="fast")


def test_the_cache_directory_is_keyed_and_writable(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MITL_SIM_CACHE_DIR", str(tmp_path / "cache"))
    path = core.cache_dir()
    assert path.parent == tmp_path / "cache" and path.name.startswith("sim-core-")
    assert path.is_dir() and os.access(path, os.W_OK)
    # a base that cannot hold a directory (here a file: unwritable even for root) is skipped
    # for the next candidate
    blocked = tmp_path / "blocked"
    blocked.write_text("not a directory")
    monkeypatch.setenv("MITL_SIM_CACHE_DIR", str(blocked))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert core.cache_dir().parent == tmp_path / "numba"
    assert blocked.read_text() == "not a directory"


def test_an_edited_source_gets_a_new_cache(monkeypatch: pytest.MonkeyPatch) -> None:
    before = core._digest()
    monkeypatch.setattr(core, "_SOURCES", (*core._SOURCES, "run/core.py"))
    assert core._digest() != before


def test_the_cache_key_finds_every_compiled_source() -> None:
    """``_SOURCES`` names files relative to ``sim/``; each holds numba code or its constants."""
    root = Path(core.__file__).resolve().parents[1]
    assert {s.rpartition("/")[2] for s in core._SOURCES} == {
        "core_model.py", "core_radau.py", "radau.py"}
    for source in core._SOURCES:
        assert (root / source).is_file(), source
