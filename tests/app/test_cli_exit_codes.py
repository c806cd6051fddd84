"""The command line's exit status, the same for plan, verify, simulate and parse.

0 success (feasible, satisfied, parsed), 1 violated, 2 infeasible, 3 bad input, 4 undecided
(:data:`app.cli.EXIT_OK` ...): one test per status and command that can give it.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from app.cli import (
    EXIT_BAD_INPUT,
    EXIT_INFEASIBLE,
    EXIT_OK,
    EXIT_UNDECIDED,
    EXIT_VIOLATED,
    main,
)

ROOT = Path(__file__).resolve().parents[2]
LINE = {"cells": [3, 1], "l_hat": "1.5", "l0": "0.5", "labels": {"3": ["goal"]}}
WORD = [{"labels": [], "time": 0}, {"labels": ["p"], "time": 5}]
TWO = {"cells": [2, 1], "l_hat": "1.5", "l0": "0.5", "labels": {"2": ["goal"]}}
RUN = {"prefix": [{"region": 1, "time": "0"}],
       "cycle": [{"region": 2, "time": "5"}, {"region": 1, "time": "10"}], "period": "10"}
QUICK = {"plots": False, "sample_rate": 5}


def _run(tmp_path: Path, command: str, body: Any) -> int:
    path = tmp_path / "body.json"
    path.write_text(json.dumps(body))
    return main([command, str(path)])


def test_the_codes_are_distinct() -> None:
    codes = [EXIT_OK, EXIT_VIOLATED, EXIT_INFEASIBLE, EXIT_BAD_INPUT, EXIT_UNDECIDED]
    assert codes == [0, 1, 2, 3, 4]


def test_help_and_readme_document_them() -> None:
    out = subprocess.run([sys.executable, "-m", "app", "plan", "--help"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for code, word in ((0, "success"), (1, "violated"), (2, "infeasible"), (3, "bad input"),
                       (4, "undecided")):
        assert f"{code}  {word}" in out, word
        assert f"| {code} | {word}" in readme, word


# ---------------------------------------------------------------- plan

def test_plan_feasible_is_0(tmp_path: Path) -> None:
    body = {"workspace": LINE, "transitions": {"duration": "1"}, "formula": "F[0,10] goal"}
    assert _run(tmp_path, "plan", body) == EXIT_OK


def test_plan_infeasible_is_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    body = {"workspace": LINE, "transitions": {"duration": "5"}, "formula": "F[0,1] goal",
            "options": {"diagnose": False}}
    assert _run(tmp_path, "plan", body) == EXIT_INFEASIBLE
    assert json.loads(capsys.readouterr().out)["status"] == "infeasible"


@pytest.mark.parametrize("body", [
    {"workspace": LINE},  # no formula
    {"workspace": LINE, "formula": "F[0,1] goal", "colour": "red"},  # an unknown field
    {"workspace": {**LINE, "cells": [3, "1"]}, "formula": "F[0,1] goal"},  # strict types
    {"workspace": LINE, "formula": "F[0,1 goal"},  # a syntax error
    {"workspace": {**LINE, "l0": "-1"}, "formula": "F[0,1] goal"},  # refused workspace
])
def test_plan_bad_input_is_3(tmp_path: Path, body: Any,
                             capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(tmp_path, "plan", body) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.startswith("error: ")


def test_plan_unreadable_file_is_3(tmp_path: Path) -> None:
    (tmp_path / "body.json").write_text("{not json")
    assert main(["plan", str(tmp_path / "body.json")]) == EXIT_BAD_INPUT
    assert main(["plan", str(tmp_path / "missing.json")]) == EXIT_BAD_INPUT


def test_plan_over_a_budget_is_4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    body = {"workspace": LINE, "transitions": {"duration": "0.000001"},
            "formula": "F[0,50] goal"}
    assert _run(tmp_path, "plan", body) == EXIT_UNDECIDED
    assert "max_lattice_ticks" in capsys.readouterr().err


def test_a_bad_command_line_is_3_not_argparse_2() -> None:
    for argv in (["plan"], ["no-such-command"], ["parse", "p", "--max-depth", "x"]):
        done = subprocess.run([sys.executable, "-m", "app", *argv], cwd=ROOT,
                              capture_output=True, text=True)
        assert done.returncode == EXIT_BAD_INPUT, argv
        assert "error:" in done.stderr


def test_the_process_exits_with_the_status(tmp_path: Path) -> None:
    path = tmp_path / "body.json"
    path.write_text(json.dumps({"workspace": LINE, "transitions": {"duration": "5"},
                                "formula": "F[0,1] goal", "options": {"diagnose": False}}))
    done = subprocess.run([sys.executable, "-m", "app", "plan", str(path)], cwd=ROOT,
                          capture_output=True, text=True)
    assert done.returncode == EXIT_INFEASIBLE, done.stderr
    assert json.loads(done.stdout)["status"] == "infeasible"


# ---------------------------------------------------------------- verify

def test_verify_satisfied_is_0(tmp_path: Path) -> None:
    assert _run(tmp_path, "verify", {"formula": "F[0,10] p", "word": WORD,
                                     "loop": [{"time": 6}], "period": 2}) == EXIT_OK


def test_verify_violated_is_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(tmp_path, "verify", {"formula": "F[0,1] p", "word": WORD,
                                     "loop": [{"time": 6}], "period": 2}) == EXIT_VIOLATED
    assert json.loads(capsys.readouterr().out)["verdict"] == "violated"


def test_verify_undetermined_is_4(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    body = {"formula": "G p", "word": [{"labels": ["p"], "time": 0}]}  # finite: no verdict
    assert _run(tmp_path, "verify", body) == EXIT_UNDECIDED
    assert json.loads(capsys.readouterr().out)["verdict"] == "undetermined"


def test_verify_bad_input_is_3(tmp_path: Path) -> None:
    assert _run(tmp_path, "verify", {"formula": "F[0,10] p", "word": []}) == EXIT_BAD_INPUT
    assert _run(tmp_path, "verify", {"formula": "F[3,3] p", "word": WORD}) == EXIT_BAD_INPUT


# ---------------------------------------------------------------- parse

def test_parse_ok_is_0_and_bad_is_3(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["parse", "F[0,1] p"]) == EXIT_OK
    assert main(["parse", "F[0,1 p"]) == EXIT_BAD_INPUT
    assert "error:" in capsys.readouterr().err


# ---------------------------------------------------------------- simulate

def test_simulate_satisfied_is_0(tmp_path: Path) -> None:
    body = {"workspace": TWO, "run": RUN, "formula": "F[0,10] goal", "settings": QUICK}
    assert _run(tmp_path, "simulate", body) == EXIT_OK


def test_simulate_violated_is_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    body = {"workspace": TWO, "run": RUN, "formula": "F[0,1] goal", "settings": QUICK}
    assert _run(tmp_path, "simulate", body) == EXIT_VIOLATED
    assert json.loads(capsys.readouterr().out)["outcome"]["verdict"] == "violated"


def test_simulate_infeasible_is_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = {"workspace": LINE, "transitions": {"duration": "5"}, "formula": "F[0,1] goal",
            "options": {"diagnose": False}}
    assert _run(tmp_path, "simulate", {"plan": plan, "settings": QUICK}) == EXIT_INFEASIBLE
    assert "infeasible" in capsys.readouterr().err


def test_simulate_bad_input_is_3(tmp_path: Path) -> None:
    assert _run(tmp_path, "simulate", {"plan": {"workspace": LINE}}) == EXIT_BAD_INPUT
    assert _run(tmp_path, "simulate", {"workspace": TWO, "run": RUN, "formula": "F[0,1 goal",
                                       "settings": QUICK}) == EXIT_BAD_INPUT


def test_simulate_too_long_is_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # issue 31: the API refuses it with 422 (bad input), so the CLI says 3, not 4
    body = {"workspace": TWO, "run": RUN, "formula": "F[0,10] goal", "settings": QUICK,
            "max_duration_s": 1}
    assert _run(tmp_path, "simulate", body) == EXIT_BAD_INPUT
    assert "simulation-too-long" in capsys.readouterr().err


def test_a_bad_simulate_body_is_plain_words(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    # issue 31: pydantic's raw text ("For further information visit https://errors.pydantic
    # .dev/...", "input_value=...") was printed
    body = {"workspace": TWO, "run": RUN, "formula": "F[0,10] goal",
            "settings": {**QUICK, "sample_rate": "fast"}, "colour": "red"}
    assert _run(tmp_path, "simulate", body) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("error: the request is malformed:\n")
    assert "settings.sample_rate: " in err and "colour: " in err
    assert "pydantic" not in err and "input_value" not in err and "validation error" not in err


@pytest.mark.parametrize("name", ['a"b', "a}b", "a$b", "50%", "a\\b"])
def test_parse_of_any_name_prints_without_a_traceback(name: str) -> None:
    # issue 31: a proposition with " or } printed a raw traceback and exited 1 ("violated")
    quoted = "'" + name.replace("\\", "\\\\") + "'"
    done = subprocess.run([sys.executable, "-m", "app", "parse", f"F[0,3] {quoted}"],
                          cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == EXIT_OK, done.stderr
    assert "Traceback" not in done.stderr
    assert "latex:" in done.stdout


def test_an_unexpected_error_is_plain_words_and_4(monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    import app.cli as cli

    def boom(*_: object, **__: object) -> None:
        raise KeyError("no such thing")

    monkeypatch.setattr(cli, "facts", boom)
    assert main(["parse", "F p"]) == EXIT_UNDECIDED
    err = capsys.readouterr().err
    assert err.startswith("error: unexpected KeyError") and "Traceback" not in err


def test_simulate_says_what_was_simulated_of_a_stopped_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the paper's robots without feedforward leave the velocity funnel early (one
    # run, numerics fast: that exit is not converged in the step, docs/robots.md)
    body = {"workspace": {"cells": [4, 4], "l_hat": "1.5", "l0": "0.5"},
            "run": {"prefix": [{"region": 1, "time": 0}], "cycle": [{"region": 2, "time": 5}],
                    "period": 10},
            "initial": {"position": [1.6, 2.0, 0.44]}, "formula": "F[0,5] true",
            "settings": {**QUICK, "plant": "mujoco", "robots": "paper", "numerics": "fast"}}
    assert _run(tmp_path, "simulate", body) == EXIT_VIOLATED
    report = json.loads(capsys.readouterr().out)
    assert report["planned_time"] == 5.0
    assert 0.0 < report["simulated_time"] < 2.0  # the exit: 1.8 s at the 0.25 ms default


def test_the_robots_demo_is_the_printed_run_by_the_paper_robots() -> None:
    from app.cli import _parser, robots_demo_request
    from app.models.simulations import SimulationRequest

    body = SimulationRequest.model_validate(robots_demo_request())
    assert body.run is not None and [v.region for v in body.run.prefix] == \
        [1, 2, 3, 4, 5, 12, 13, 14, 11, 12, 5]
    s = body.settings
    assert (s.plant, s.robots, s.options.feedforward, s.plots) == ("mujoco", "paper", True, True)
    assert _parser().parse_args(["demo", "--robots"]).robots is True
