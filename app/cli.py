"""Command-line interface: ``python -m app parse FORMULA`` and friends.

>>> main(["parse", "G !obs & F[0,50] green"])  # doctest: +NORMALIZE_WHITESPACE
ascii:    G !obs & F[0,50] green
unicode:  □ ¬obs ∧ ◇[0,50] green
latex:    \\square \\neg \\mathsf{obs} \\land \\lozenge_{[0,50]} \\mathsf{green}
nnf:      G !obs & F[0,50] green
props:    green, obs
constant: 50
size:     6
depth:    1
untimed:  false
0
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from grammar import FormulaError, parse
from grammar.facts import facts
from grammar.normal_forms import nnf
from grammar.printers import STYLES, to_ascii, to_string

PAPER_FORMULA = "G[0,inf) !obs & F[0,50] (green & F[0,20] blue)"

EXIT_OK = 0
"""plan: feasible; verify and simulate: satisfied; parse: parsed."""
EXIT_VIOLATED = 1
"""verify: the word violates the formula; simulate: the execution violates a verdict."""
EXIT_INFEASIBLE = 2
"""plan and simulate: the task is infeasible (no run satisfies it)."""
EXIT_BAD_INPUT = 3
"""Bad input, nothing computed: an unreadable file, bad JSON, a body that breaks the API's
rules, a formula or workspace that is refused, a simulation longer than the limit of
simulated time (the API's 422), or a command line argparse rejects."""
EXIT_UNDECIDED = 4
"""No verdict: a budget ran out, the simulation could not run or its outcome is undetermined
(the numerics cannot decide), a finite word leaves the formula undetermined, or an
unexpected error."""

EXIT_CODES = f"""exit status (plan, verify, simulate, parse):
  {EXIT_OK}  success: feasible (plan), satisfied (verify, simulate), parsed (parse)
  {EXIT_VIOLATED}  violated: the word (verify) or the execution (simulate) fails the task
  {EXIT_INFEASIBLE}  infeasible: no run satisfies the task (plan, simulate)
  {EXIT_BAD_INPUT}  bad input: unreadable file, bad JSON or body, refused formula or workspace,
     simulation over the limit of simulated time, bad command line
  {EXIT_UNDECIDED}  undecided: a budget ran out, the simulation could not run or is
     undetermined (a solver stall, or not converged: simulate), a finite word leaves the
     formula undetermined (verify), or an unexpected error
"""

EPILOG = f"""examples:
  python -m app serve                       # the HTTP service on 127.0.0.1:8000
  python -m app serve --host 0.0.0.0 --port 9000
  python -m app openapi > openapi.yaml      # regenerate the committed OpenAPI document
  python -m app worker --processes 2        # job workers (MITL_QUEUE_BACKEND, MITL_DATA_DIR)
  python -m app warm                        # build the compiled caches (MITL_SIM_CACHE_DIR)
  python -m app plan paper                  # plan the paper's example, print JSON
  python -m app plan request.json           # a body as for POST /v1/plans
  python -m app simulate paper --out sim/   # plan and simulate the paper's example here
  python -m app demo --out demo-output      # the paper's example end to end, with plots
  python -m app demo --robots --out robots   # its printed run by the paper's robots (MuJoCo)
  python -m app verify word.json            # a body as for POST /v1/verify
  python -m app parse "{PAPER_FORMULA}"
  python -m app parse --json '$\\lozenge_{{[0,50]}} \\mathsf{{green}}$'
  echo 'p U[1,2) q' | python -m app parse -

""" + EXIT_CODES


class _ArgumentParser(argparse.ArgumentParser):
    """argparse, but a bad command line exits with :data:`EXIT_BAD_INPUT` (argparse's own
    status, 2, is :data:`EXIT_INFEASIBLE` here)."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    ap = _ArgumentParser(
        prog="python -m app",
        description="MITL planning service: command-line entry point.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "parse",
        help="parse an MITL formula and print it in every style, its NNF and facts",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("formula", help="the formula (ASCII, Unicode or LaTeX), or - to read stdin")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--max-length", type=int, default=10_000, help="length limit (characters)")
    p.add_argument("--max-depth", type=int, default=200, help="nesting depth limit")
    s = sub.add_parser("serve", help="run the HTTP service (uvicorn app.main:app, with the "
                       "limits of app.server: header and body timeouts, connection cap)",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("--host", help="interface to listen on (default: setting MITL_HOST)")
    s.add_argument("--port", type=int, help="port (default: setting MITL_PORT)")
    pl = sub.add_parser(
        "plan", help="plan an MITL task: a JSON body as for POST /v1/plans; prints the answer",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    pl.add_argument("request", help="a JSON file (- for stdin), or 'paper' for the paper's example")
    v = sub.add_parser(
        "verify", help="judge a timed word: a JSON body as for POST /v1/verify",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    v.add_argument("request", help="a JSON file, or - for stdin")
    w = sub.add_parser("worker", help="run job workers for the configured backend (embedded: "
                       "against MITL_DATA_DIR; rq: against MITL_REDIS_URL)")
    w.add_argument("--processes", type=int, help="worker processes (default: MITL_JOB_WORKERS)")
    sm = sub.add_parser(
        "simulate",
        help="simulate in this process: a JSON body as for POST /v1/simulations (no job); "
        "exit status as below",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sm.add_argument("request", help="a JSON file (- for stdin), or 'paper' for the paper's example")
    sm.add_argument("--out", help="write the result JSON and the plots to this folder")
    d = sub.add_parser(
        "demo", help="the paper's example end to end: plan, simulate, verdicts, plots",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    d.add_argument("--out", default="demo-output", help="folder for the plots and the result")
    d.add_argument("--robots", action="store_true",
                   help="the paper's printed run (50 s) executed by the paper's robots in MuJoCo "
                   "(feedforward on, which they need), with their pictures")
    wm = sub.add_parser(
        "warm", help="build (or load) every compiled cache: the simulation core, the MuJoCo "
        "law, the grammar's parser, where this install reads them (MITL_SIM_CACHE_DIR, else "
        "NUMBA_CACHE_DIR, else the user cache folder); exit 1 if one cannot be built",
        epilog="The Docker image runs it at build time, so a container compiles nothing.")
    wm.add_argument("--check", action="store_true",
                    help="exit 1 if anything had to be built (the caches were not complete)")
    o = sub.add_parser("openapi", help="print the OpenAPI document of the service as YAML")
    o.add_argument("--json", action="store_true", help="print JSON instead of YAML")
    return ap


def _cmd_parse(args: argparse.Namespace) -> int:
    text = sys.stdin.read() if args.formula == "-" else args.formula
    try:
        f = parse(text, max_length=args.max_length, max_depth=args.max_depth)
    except FormulaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    info = facts(f)
    try:
        out: dict[str, str] = {style: to_string(f, style) for style in STYLES}
        out["nnf"] = to_ascii(nnf(f))
    except ValueError as exc:  # a name no style can spell (a line break): refused, not a crash
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        print(
            json.dumps(
                {
                    **out,
                    "propositions": list(info.propositions),
                    "largest_constant": str(info.largest_constant),
                    "size": info.size,
                    "temporal_depth": info.temporal_depth,
                    "untimed": info.untimed,
                },
                ensure_ascii=False,
                indent=2,
            )
        )
        return 0
    for key, value in out.items():
        print(f"{key + ':':<9} {value}")
    print(f"{'props:':<9} {', '.join(info.propositions)}")
    print(f"{'constant:':<9} {info.largest_constant}")
    print(f"{'size:':<9} {info.size}")
    print(f"{'depth:':<9} {info.temporal_depth}")
    print(f"{'untimed:':<9} {str(info.untimed).lower()}")
    return 0


class _BadInput(Exception):
    """The request cannot be read: the message says which file and why."""


def _read_json(request: str) -> object:
    try:
        if request == "-":
            text = sys.stdin.read()
        else:
            with open(request, encoding="utf-8") as fh:
                text = fh.read()
        return json.loads(text)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _BadInput(f"{request}: {exc}") from None


def _cmd_body(args: argparse.Namespace) -> int:
    """``plan`` and ``verify``: check the body as the API does, answer as the API does.

    Only the domain packages are imported (the body is checked by :mod:`app.bodies`, in plain
    Python, with the rules of the API's models): no web stack, no pydantic.
    """
    from app.bodies import PAPER_PLAN_REQUEST, BodyError, limits, plan_body, verify_body
    from planner.errors import BudgetExceededError, PlannerError

    try:
        lim = limits()
    except BodyError as exc:
        print(f"error: a MITL_* setting is invalid:\n{exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        raw = PAPER_PLAN_REQUEST if args.request == "paper" and args.command == "plan" else (
            _read_json(args.request))
        body = plan_body(raw, lim) if args.command == "plan" else verify_body(raw, lim)
    except _BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BodyError as exc:
        print(f"error: the request is malformed:\n{exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from app.services.convert import run_plan, verify_word

    try:
        out = run_plan(body, lim) if args.command == "plan" else verify_word(body, lim)
    except BudgetExceededError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_UNDECIDED
    except (FormulaError, PlannerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(json.dumps(out, indent=2, ensure_ascii=False))
    if args.command == "plan":
        return EXIT_OK if out["status"] == "feasible" else EXIT_INFEASIBLE
    return {"satisfied": EXIT_OK, "violated": EXIT_VIOLATED}.get(out["verdict"], EXIT_UNDECIDED)


def robots_demo_request() -> dict[str, object]:
    """``demo --robots``: the paper's printed run, as the page's example has it, executed by
    the paper's robots in MuJoCo with feedforward (docs/robots.md: without it they leave the
    velocity funnel at once)."""
    from app.api.routes.examples import PRINTED_RUN_REQUEST

    settings = {**PRINTED_RUN_REQUEST["settings"], "plant": "mujoco", "robots": "paper",
                "options": {"feedforward": True}, "plots": True}
    return {**PRINTED_RUN_REQUEST, "settings": settings}


def _cmd_simulate(args: argparse.Namespace) -> int:
    """``simulate`` and ``demo``: run a simulation request in this process."""
    from pathlib import Path

    from pydantic import ValidationError

    from app.api.routes.plans import limits_of
    from app.core.config import get_settings
    from app.jobs.runner_types import JobFailed
    from app.jobs.simulation import Infeasible, simulate
    from app.models.simulations import PAPER_SIMULATION_REQUEST, SimulationRequest
    from planner.errors import BudgetExceededError, PlannerError

    request = getattr(args, "request", "paper")
    try:
        raw: object = robots_demo_request() if getattr(args, "robots", False) else \
            PAPER_SIMULATION_REQUEST if request == "paper" else _read_json(request)
    except _BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        body = SimulationRequest.model_validate(raw).model_dump()
    except ValidationError as exc:
        print(f"error: the request is malformed:\n{plain_errors(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    settings = get_settings()
    limits = {**limits_of(settings), "max_simulation_seconds": settings.max_simulation_seconds}
    shown = [-1]

    def progress(fraction: float) -> None:
        pct = int(100 * fraction)
        if pct // 10 != shown[0] // 10:
            shown[0] = pct
            print(f"  simulated {pct:3d}%", file=sys.stderr, flush=True)

    try:
        result, plots = simulate({"request": body, "limits": limits}, progress)
    except Infeasible as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except JobFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        # a run over the simulated-time limit is refused input (the API's 422), not a failure
        return EXIT_BAD_INPUT if str(exc).startswith("simulation-too-long:") else EXIT_UNDECIDED
    except BudgetExceededError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_UNDECIDED
    except (FormulaError, PlannerError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    summary = result["execution"]["summary"]
    report = {
        "ok": result["execution"]["ok"],
        "outcome": result["outcome"],
        "warnings": result["warnings"],
        "objective": (result.get("plan") or {}).get("objective"),
        "mitl": summary["mitl"]["verdict"] if isinstance(summary.get("mitl"), dict) else None,
        "verdicts": {v["name"]: v["holds"] for v in summary["verdicts"]},
        "numerics": _numerics_report(summary.get("numerics")),
        "peak_inputs": summary.get("peak_inputs"),
        # what was simulated (a stopped run stops early), and what the run asked for
        "simulated_time": summary["simulated_time"],
        "planned_time": result["simulated_time"],
        "real_time_factor": summary.get("real_time_factor"),
    }
    out_dir = getattr(args, "out", None)
    if out_dir:
        folder = Path(out_dir)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "result.json").write_text(json.dumps(result, indent=1) + "\n")
        for name, data in plots.items():
            (folder / name).write_bytes(data)
        report["written"] = sorted(["result.json", *plots])
        report["folder"] = str(folder)
    print(json.dumps(report, indent=2, ensure_ascii=False))
    return {"satisfied": EXIT_OK, "violated": EXIT_VIOLATED}.get(result["outcome"]["verdict"],
                                                                 EXIT_UNDECIDED)


def _numerics_report(check: object) -> object:
    """The convergence check in short: its status, the two resolutions, what moved."""
    if not isinstance(check, dict):
        return None
    refined = check.get("refined") or {}
    return {"status": check["status"], "run": (check.get("run") or {}).get("label"),
            "refined": refined.get("label"), "moved": check.get("moved", [])}


def _cmd_warm(args: argparse.Namespace) -> int:
    """``warm``: :func:`sim.run.caches.build`, one line per cache; exit 1 on a failure (or,
    with ``--check``, if anything had to be built)."""
    import time

    from sim.run.caches import build

    tic = time.perf_counter()
    try:
        done = build(lambda built: print(built, flush=True))
    except Exception as exc:
        print(f"error: a compiled cache could not be built: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return 1
    built = [b.name for b in done if b.built]
    print(f"{len(done)} caches ready in {time.perf_counter() - tic:.1f} s; "
          f"built: {', '.join(built) or 'none (all loaded)'}")
    return 1 if args.check and built else 0


def plain_errors(exc: Any, prefix: str = "") -> str:
    """A pydantic ``ValidationError`` in plain words: one line per error, ``where: what``
    (the API's problem ``errors`` say the same), without pydantic's input echo and links;
    with ``prefix`` (a setting's), the place is ``prefix`` + the field's name in capitals."""
    lines = []
    for e in exc.errors(include_url=False):
        where = ".".join(str(x) for x in e.get("loc", ())) or "(body)"
        if prefix:
            where = prefix + where.upper()
        msg = str(e.get("msg", "invalid")).removeprefix("Value error, ")
        lines.append(f"  {where}: {msg}")
    return "\n".join(lines)


def _cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from app.core.config import get_settings
    from app.server import uvicorn_options

    settings = get_settings()
    uvicorn.run(
        "app.main:app", host=args.host or settings.host, port=args.port or settings.port,
        log_level="info", **uvicorn_options(),
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Every error is answered in plain words on stderr with its documented status; an
    unexpected one (a bug) is :data:`EXIT_UNDECIDED` with its type and message, without a
    traceback unless ``MITL_CLI_TRACEBACK=1``.
    """
    args = _parser().parse_args(argv)
    try:
        return _dispatch(args)
    except Exception as exc:  # the last resort: never a raw traceback for the user
        if os.environ.get("MITL_CLI_TRACEBACK") == "1":
            raise
        if type(exc).__name__ == "ValidationError" and getattr(exc, "title", "") == "Settings":
            print(f"error: a MITL_* setting is invalid:\n{plain_errors(exc, prefix='MITL_')}",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"error: unexpected {type(exc).__name__}: {exc} (no verdict; set "
              "MITL_CLI_TRACEBACK=1 to see where)", file=sys.stderr)
        return EXIT_UNDECIDED


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "parse":
        return _cmd_parse(args)
    if args.command == "serve":
        return _cmd_serve(args)
    if args.command in ("plan", "verify"):
        return _cmd_body(args)
    if args.command in ("simulate", "demo"):
        return _cmd_simulate(args)
    if args.command == "worker":
        from app.core.config import get_settings
        from app.jobs import run_workers

        settings = get_settings()
        run_workers(settings, max(1, args.processes or settings.job_workers))
        return 0
    if args.command == "warm":
        return _cmd_warm(args)
    if args.command == "openapi":
        from app.openapi_doc import openapi_json, openapi_yaml

        print(openapi_json() if args.json else openapi_yaml(), end="")
        return 0
    raise AssertionError(args.command)  # pragma: no cover
