"""Bodies of ``POST /v1/plans`` and ``POST /v1/verify``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from app.bodies import PAPER_PLAN_REQUEST as PAPER_PLAN_REQUEST  # re-exported
from app.models.base import Out, Strict, strict_with_examples
from app.models.workspace import InitialIn, Name, Number, TransitionsIn, WorkspaceIn


class PlanOptionsIn(Strict):
    """How to plan."""

    objective: Literal["auto", "completion", "weighted"] = Field(
        "auto",
        description="'completion': earliest completion time, then shortest cycle (needs every "
        "eventuality bounded or outside every G); 'weighted': prefix + alpha * cycle; "
        "'auto': completion when the formula allows it.",
    )
    alpha: Number = Field("1", description="Weight of the cycle's cost in 'weighted' (>= 0).")
    max_states: int | None = Field(None, ge=1, description="Budget: product states.")
    max_seconds: float | None = Field(None, gt=0, description="Budget: seconds.")
    diagnose: bool = Field(
        True,
        description="Explain an infeasible answer in 'diagnosis': the failing part, the "
        "earliest reach times and the minimal relaxations of the deadlines, found with more "
        "plan calls (at most 40, within the same time budget); false answers at once.",
    )


class PlanRequest(Strict):
    """A workspace, its transitions, the initial region and an MITL task."""

    model_config = strict_with_examples(PAPER_PLAN_REQUEST)

    workspace: WorkspaceIn
    transitions: TransitionsIn = Field(default_factory=TransitionsIn)
    initial: InitialIn = Field(default_factory=InitialIn)
    formula: str = Field(..., description="The MITL task; interval bounds in seconds.")
    options: PlanOptionsIn = Field(default_factory=PlanOptionsIn)


class VisitOut(Out):
    """The object in a region at a time."""

    region: int = Field(..., description="Region id.")
    time: float = Field(..., description="Time (s).")
    time_exact: str = Field(..., description="The same time, exact (a decimal or p/q).")
    labels: list[str] = Field(..., description="Propositions true in the region.")
    center: list[float] = Field(..., description="The region's centre (m), x, y, z.")


class RunOut(Out):
    """A timed run: the prefix, then the cycle repeated every period."""

    prefix: list[VisitOut]
    cycle: list[VisitOut]
    period: float = Field(..., description="Seconds between copies of the cycle.")
    period_exact: str


class ObjectiveOut(Out):
    """What was minimised and its value."""

    kind: Literal["completion", "weighted"]
    value: float
    value_exact: str
    description: str
    prefix_cost: float
    cycle_cost: float
    alpha: float | None = None
    completion_time: float | None = None


class CertificateOut(Out):
    """The exact evaluator's verdict on the run's lasso word."""

    verdict: Literal["satisfied"]
    checked_by: str


class PlanStatisticsOut(Out):
    """Sizes and times."""

    components: int = Field(..., description="Temporal subformulas (automaton components).")
    clocks: int
    acceptance_sets: int
    network_states: int = Field(..., description="Automaton states stepped on the fly.")
    product_states: int
    product_edges: int
    seconds: float


class ReachOut(Out):
    """How early a goal proposition can be reached from the start."""

    proposition: str
    time: float | None = Field(
        ..., description="Earliest time (s) at which a region labelled with it is entered, "
        "over regions that keep the propositional invariants (G !p); null: never.",
        examples=[25.0],
    )
    time_exact: str | None = Field(..., description="The same time, exact.")
    region: int | None = Field(..., description="The region reached first.")
    time_ignoring_invariants: float | None = Field(
        ..., description="The same earliest time (s) over every region."
    )


class ConjunctOut(Out):
    """Whether one top-level conjunct (not an invariant) is feasible."""

    conjunct: str = Field(..., description="The conjunct, in ASCII.")
    feasible_with_invariants: bool | None = Field(
        ..., description="Feasible together with the invariants G χ (null: not decided)."
    )
    feasible_alone: bool | None = Field(
        None, description="When not: feasible without the invariants (null: not decided)."
    )


class DeadlineOut(Out):
    """A finite upper bound whose widening weakens the task (F, U, X; G, R, WX negated)."""

    index: int
    subformula: str = Field(..., description="The subformula it bounds, in ASCII.")
    operator: str
    interval: str = Field(..., examples=["[0,20]"])
    bound: float = Field(..., description="The upper bound (s).")
    bound_exact: str


class RelaxedBoundOut(Out):
    """One deadline's bound in a relaxation."""

    deadline: int = Field(..., description="Index into 'deadlines'.")
    bound: float = Field(..., description="The relaxed (closed) upper bound (s).")
    bound_exact: str


class RelaxationOut(Out):
    """The least relaxation of one family that has a plan, and that plan."""

    kind: Literal["factor", "increase", "deadline"] = Field(
        ..., description="'factor': every deadline times 'value'; 'increase': every deadline "
        "plus 'value' s; 'deadline': only deadline 'deadline', raised to 'value' s.",
    )
    value: float = Field(..., examples=[1.25])
    value_exact: str
    deadline: int | None = None
    bounds: list[RelaxedBoundOut]
    formula: str = Field(..., description="The relaxed task, in ASCII.",
                         examples=["G !obs & F[0,25] green"])
    run: RunOut
    objective: ObjectiveOut


class WaitingOut(Out):
    """The plan once every region has a stay loop: the task needs waiting."""

    stay: float = Field(..., description="The stay loops' duration (s): transitions.stay.")
    stay_exact: str
    run: RunOut
    objective: ObjectiveOut


class DiagnosisSearchOut(Out):
    """What the diagnosis spent, and whether it finished within its caps."""

    plan_calls: int
    seconds: float
    max_calls: int
    max_seconds: float
    complete: bool = Field(..., description="False: the caps ran out; null fields are undecided.")
    stopped: str | None = Field(
        None, description="Why the search stopped early (a cap, or a plan call that failed)."
    )


class DiagnosisOut(Out):
    """Why the task is infeasible and what would make it feasible (see docs/relaxation.md)."""

    cause: Literal["completion", "waiting", "deadline", "invariants", "conjunct", "conflict",
                   "unknown"] = Field(
        ..., description="completion: a run satisfies the task but none completes it; "
        "waiting: feasible with stay loops; deadline: feasible without the deadlines; "
        "invariants: the invariants alone fail; conjunct: a conjunct fails with the "
        "invariants; conflict: each conjunct is feasible, not all together; unknown: the "
        "search ran out first.",
    )
    invariants: list[str] = Field(..., description="The top-level invariants G χ, in ASCII.")
    conjuncts: list[ConjunctOut]
    reach: list[ReachOut]
    deadlines: list[DeadlineOut]
    feasible_without_deadlines: bool | None = Field(
        ..., description="Whether the task is feasible with every deadline removed."
    )
    waiting: WaitingOut | None = None
    relaxations: list[RelaxationOut]
    alone_useless: list[int] = Field(
        ..., description="Deadlines whose relaxation alone (others kept) cannot help."
    )
    search: DiagnosisSearchOut


class PlanResponse(Out):
    """A plan (status 'feasible') or the reason there is none ('infeasible')."""

    status: Literal["feasible", "infeasible"]
    formula: str = Field(..., description="The task, printed in ASCII.")
    initial_region: int
    shape: Literal["deadline", "general"]
    run: RunOut | None = None
    objective: ObjectiveOut | None = None
    certificate: CertificateOut | None = None
    statistics: PlanStatisticsOut
    warnings: list[str]
    explanation: str | None = None
    obstacles: list[str] = Field(
        default_factory=list, description="The propositions the task forbids everywhere (p "
        "with !p a conjunct of a top-level invariant G χ): the regions labelled with one are "
        "obstacles, as the simulation's 'obstacles' verdict takes them by default.",
        examples=[["obs"]],
    )
    diagnosis: DiagnosisOut | None = Field(
        None, description="Infeasible answers: the failing part, reach times, minimal "
        "relaxations."
    )


class TimedLetter(Strict):
    """One position of a timed word."""

    labels: list[Name] = Field(default_factory=list, description="Propositions that hold.")
    time: Number = Field(..., description="Time stamp (s); the first is 0, then increasing.")


class VerifyRequest(Strict):
    """A timed word (finite, or a lasso: prefix then a loop repeated every period)."""

    model_config = strict_with_examples({
                "formula": "F[0,50] green",
                "word": [{"labels": [], "time": "0"}, {"labels": ["green"], "time": "25"}],
                "loop": [{"labels": [], "time": "30"}],
                "period": "5",
            })

    formula: str = Field(..., description="The MITL formula.")
    word: list[TimedLetter] = Field(..., min_length=1, max_length=100_000,
                                    description="The (prefix of the) word.")
    loop: list[TimedLetter] | None = Field(
        None, max_length=100_000,
        description="Positions repeated forever after the word (lasso); omit for a finite word.",
    )
    period: Number | None = Field(
        None, description="Lasso: time between copies of the loop (s); > the loop's span."
    )


class VerifyResponse(Out):
    """The verdict of the formula on the word."""

    verdict: Literal["satisfied", "violated", "undetermined"]
    kind: Literal["lasso", "finite"]
    formula: str
    explanation: str
