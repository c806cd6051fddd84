"""``python -m sim``: run the paper's example and write its plots and results to a folder.

Runs the chosen plan (``fastest``: 1-8-9-16-15-14-11-12-5, or ``paper``: the paper's own
run, both closed by the cycle 12 -> 5) on the planar reading of the paper's workspace with
the paper's gains, prints the verdicts and figures, and writes ``workspace.png``,
``tracking.png``, ``tube.png``, ``inputs.png``, ``funnels.png``, ``preview.png`` and
``result.json`` (the summary and settings; ``--samples`` adds the 100 Hz traces).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sim.control.options import ControllerOptions
from sim.figures import plots
from sim.model.paper import PAPER_FORMULA, paper_initial_state, paper_run, paper_workspace
from sim.run.checked import NUMERICS, execute_checked
from sim.verdicts.outcome import outcome, warnings
from sim.verdicts.results import plain


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 when every verdict holds)."""
    ap = argparse.ArgumentParser(prog="python -m sim", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("sim-output"), help="output folder")
    ap.add_argument("--plan", choices=("fastest", "paper"), default="fastest")
    ap.add_argument("--cycles", type=int, default=1, help="copies of the cycle to execute")
    ap.add_argument("--feedforward", action="store_true", help="option not in the paper")
    ap.add_argument("--samples", action="store_true", help="include the traces in result.json")
    ap.add_argument("--numerics", choices=NUMERICS, default="checked",
                    help="checked (default): rerun at rtol and atol / 10 and say whether the "
                    "verdicts converged; fast: one run, unchecked")
    args = ap.parse_args(argv)
    ws = paper_workspace(planar=True)
    run = paper_run(args.plan, ws)

    shown = [-1]

    def progress(fraction: float) -> None:
        if int(20 * fraction) != shown[0]:
            shown[0] = int(20 * fraction)
            print(f"\r  simulated {100 * fraction:5.1f} %", end="", file=sys.stderr, flush=True)

    result = execute_checked(run, ws, initial_state=paper_initial_state(),
                             formula=PAPER_FORMULA, numerics=args.numerics,
                             options=ControllerOptions(feedforward=args.feedforward),
                             cycles=args.cycles, progress=progress)
    print(file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    figures = {
        "workspace.png": plots.workspace_image(ws, result),
        "preview.png": plots.workspace_image(ws),
        "tracking.png": plots.tracking_image(result),
        "tube.png": plots.tube_image(result),
        "inputs.png": plots.inputs_image(result),
        "funnels.png": plots.funnels_image(result),
    }
    for name, data in figures.items():
        (args.out / name).write_bytes(data)
    (args.out / "result.json").write_text(result.to_json(include_samples=args.samples))
    summary = result.summary
    for v in summary["verdicts"]:
        margin = "-" if v["margin"] is None else f"{v['margin']:.4g} {v['unit']}"
        state = {"holds": "holds", "fails": "FAILS"}.get(v["status"], v["status"])
        print(f"  {v['name']:<14} {state:<12} margin {margin}")
    print(f"  MITL: {summary['mitl']['verdict']}")
    for p in summary["peak_inputs"]:
        print(f"  {p['name']}: peak |force| {p['force_norm']:.4g} N, "
              f"|torque| {p['torque_norm']:.4g} N m")
    print(f"  {summary['simulated_time']:.0f} s simulated in {summary['wall_time']:.2f} s "
          f"({summary['real_time_factor']:.1f}x real time); solver "
          f"{json.dumps(plain(summary['solver']))}")
    if result.failure is not None:
        print(f"  FAILURE: {result.failure.cause} at t = {result.failure.time:.6g} s: "
              f"{result.failure.message}")
    check = summary["numerics"]
    runs = f" ({check['run']['label']} checked at {check['refined']['label']})" \
        if check.get("refined") else ""
    print(f"  numerics: {check['status']}{runs}"
          + "".join(f"\n    moved: {m}" for m in check["moved"]))
    for note in warnings(result):
        print(f"  WARNING: {note}")
    print(f"  outcome: {json.dumps(outcome(result))}")
    print(f"  wrote {', '.join(figures)} and result.json to {args.out}")
    return 0 if result.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
