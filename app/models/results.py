"""The result of a simulation job (``GET /v1/jobs/{id}/result``), as a schema.

The route sends the stored JSON as it is (it can be megabytes); these models document it and
a test validates real results against them. Numbers that were not finite (a diverged error)
are ``null``.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from app.models.base import Out
from app.models.jobs import JobOutcome
from app.models.plans import PlanResponse

Num = float | None
"""A number, ``null`` where it was not finite."""


class VerdictOut(Out):
    """One checked property, with its margin (positive when it holds)."""

    name: str = Field(..., description="'initial', 'funnel_s', 'funnel_v', 'tube', "
                      "'containment', 'arrival', 'obstacles', 'completed', ...")
    holds: bool
    status: Literal["holds", "fails", "undetermined"] = Field(
        ..., description="'undetermined': the run cannot judge it (no accepted step, or a "
        "transition a numerical failure left unfinished); never a violation.")
    margin: float | None = Field(..., description="How far from failing, in 'unit'; for a "
                                 "failed verdict its value where it first failed (<= 0); "
                                 "null when it does not apply.")
    unit: str = Field(..., description="'m', '1' (normalised errors), or '' (none).")
    at: float | None = Field(..., description="The worst instant (s); for a failed verdict, "
                             "where it first failed.")
    detail: str = Field(..., description="Where or what (the worst DOF, the regions, ...).")
    first_failure: float | None = Field(
        None, description="When it first failed (s); null while it holds.")


class MitlOut(Out):
    """The MITL verdict on the lasso word of the execution."""

    verdict: Literal["satisfied", "violated", "undetermined", "not checked"]
    formula: str | None = Field(..., description="The formula, in ASCII (null: no formula).")
    reason: str | None = Field(None, description="Why the verdict is undetermined.")
    reached: list[int | None] | None = Field(
        None, description="Per visit, the region reached (Definition 1), null when missed.")
    word: list[tuple[list[str], str]] | None = Field(
        None, description="The timed word judged: [labels, exact time] per position.")
    loop_start: int | None = Field(None, description="Index in 'word' where the loop starts.")
    period: str | None = Field(None, description="The loop's period (s), exact.")


class PeakInputOut(Out):
    """The largest input of one agent over the run."""

    agent: int
    name: str
    abs: list[float] = Field(..., description="max |u_i| per DOF (N, N m).")
    force_norm: float
    force_at: float | None
    moment_norm: float
    torque_norm: float
    until: float | None = Field(None, description="A failed run's peaks run up to its "
                                "failure, at this time (s); null: the whole run.")


class ForceRatioOut(Out):
    """How one agent's share of the load compares with its prescribed share."""

    agent: int
    expected: float
    min: float | None
    max: float | None
    max_deviation: float | None
    samples: int


class SolverTotalsOut(Out):
    """Solver work over the whole run."""

    steps: int
    nfev: int
    njev: int
    nlu: int
    outside_evaluations: int


class TransitionSolverOut(SolverTotalsOut):
    """Solver work on one transition."""

    wall_time: float


class FailureOut(Out):
    """Why the execution stopped early."""

    transition: int
    time: float = Field(..., description="When (s).")
    cause: Literal["infeasible start", "genuine", "numerical"]
    dof: str | None = Field(..., description="The worst normalised error's DOF.")
    xi: list[Num] = Field(..., description="Normalised errors [s; v] (12).")
    e: list[Num] = Field(..., description="Errors [s; v] (12).")
    rho: list[Num] = Field(..., description="Funnel radii [s; v] (12).")
    message: str
    solver: dict[str, Any] = Field(..., description="Solver settings and work.")
    advice: str | None = Field(None, description="What to do about it (a numerical "
                               "failure: tighten the tolerances, ...).")


class NumericsRunOut(Out):
    """One resolution of the convergence check."""

    label: str = Field(..., description="'rtol 1e-06, atol 1e-09' or 'dt 0.0005 s'.")
    outcome: str | None = None
    failed_verdict: str | None = None
    time: float | None = None
    steps: int | None = None
    wall_time: float | None = None
    failure: dict[str, Any] | None = None


class NumericsVerdictOut(Out):
    """A verdict at both resolutions: [run, refined] statuses, [run, refined, change]."""

    name: str
    status: list[str | None]
    margin: list[Num]
    first_failure: list[Num]
    converged: bool


class NumericsPeakOut(Out):
    """An agent's peaks at both resolutions: [run, refined, change, relative change]."""

    agent: int
    name: str
    judged: bool = Field(..., description="False for a failed run: its peaks run up to the "
                         "failure, reported but not judged.")
    until: list[Num]
    force_norm: list[float]
    torque_norm: list[float]
    converged: bool


class NumericsOut(Out):
    """The convergence check (settings.numerics)."""

    mode: Literal["checked", "fast"]
    status: Literal["converged", "not converged", "unchecked"]
    converged: bool | None
    moved: list[str] = Field(..., description="What moved beyond the bounds, in words.")
    run: NumericsRunOut
    refined: NumericsRunOut | None
    verdicts: list[NumericsVerdictOut]
    peaks: list[NumericsPeakOut]
    bounds: dict[str, float]
    duration: float | None = None


class SummaryOut(Out):
    """The run's verdicts and figures."""

    ok: bool = Field(..., description="Every verdict holds and MITL is not violated.")
    verdicts: list[VerdictOut]
    mitl: MitlOut
    peak_inputs: list[PeakInputOut]
    force_ratios: list[ForceRatioOut]
    net_wrench_residual: float | None
    max_abs_ez: float | None = Field(..., description="max |e_z| (m).")
    solver: SolverTotalsOut
    simulated_time: float = Field(..., description="Seconds simulated.")
    wall_time: float = Field(..., description="Seconds it took.")
    real_time_factor: float | None
    failure: FailureOut | None
    peaks_until: float | None = Field(None, description="A failed run's peaks run up to "
                                      "its failure, at this time (s).")
    numerics: NumericsOut | None = Field(None, description="The convergence check.")
    warnings: list[str] = Field(
        default_factory=list, description="Near misses worth a look (a funnel margin below "
        "1e-3), each naming a fix.")


class TransitionOut(Out):
    """One executed transition, ``from`` -> ``to`` over [t0, t1] (s)."""

    index: int
    from_: int = Field(..., alias="from", description="Region id.")
    to: int = Field(..., description="Region id.")
    t0: float
    t1: float
    completed: bool
    rho_s0: list[float] = Field(..., description="Pose funnel's start (6).")
    rho_v0: list[float] = Field(..., description="Velocity funnel's start (6).")
    solver: TransitionSolverOut
    verdicts: list[VerdictOut]


class SamplesOut(Out):
    """The traces at the sample rate: one row per time of ``t``."""

    t: list[float] = Field(..., description="Times (s).")
    p_O: list[list[Num]] = Field(..., description="Object position x, y, z (m).")
    eta_O: list[list[Num]] = Field(..., description="Object roll, pitch, yaw (rad, ZYX).")
    p_d: list[list[Num]] = Field(..., description="Desired position (m).")
    eta_d: list[list[Num]] = Field(..., description="Desired orientation (rad).")
    e_s: list[list[Num]]
    rho_s: list[list[Num]]
    xi_s: list[list[Num]]
    e_v: list[list[Num]]
    rho_v: list[list[Num]]
    xi_v: list[list[Num]]
    u: list[list[list[Num]]] = Field(..., description="Per agent, the inputs u_i (6) per row.")
    region: list[int] = Field(..., description="Region holding p_O (0: outside the grid).")
    transition: list[int] = Field(..., description="Index of the transition of each row.")


class ExecutionOut(Out):
    """The execution: verdicts, per-transition records, failure, settings, traces."""

    ok: bool
    summary: SummaryOut
    transitions: list[TransitionOut]
    failure: FailureOut | None
    settings: dict[str, Any] = Field(..., description="What the execution used: gains, "
                                     "options, solver, workspace, system, plan, ...")
    samples: SamplesOut | None = Field(..., description="Null when include_samples was off.")


class SimulationResult(Out):
    """The result of a simulation job."""

    plan: PlanResponse | None = Field(..., description="The plan made first (null when a run "
                                      "was given).")
    simulated_time: float = Field(..., description="Seconds of simulated time requested.")
    execution: ExecutionOut
    outcome: JobOutcome = Field(..., description="What the execution found (also on the job).")
    warnings: list[str] = Field(default_factory=list,
                                description="The execution's warnings (as in its summary).")
    plot_axes: dict[str, list[list[float]]] = Field(
        default_factory=dict, description="Per plot whose x axis is time (tracking, tube, "
        "inputs, funnels), each axes' box in the picture and its time range: [left, top, "
        "right, bottom, t_from, t_to] (fractions of the width and height from the top left; "
        "s); empty without plots.")
