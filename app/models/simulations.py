"""Body of ``POST /v1/simulations``: a plan (planned first, or given) and how to simulate it."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, model_validator

from app.models.base import Strict
from app.models.plans import PAPER_PLAN_REQUEST, PlanRequest
from app.models.workspace import InitialIn, Name, Number, NumberText, WorkspaceIn

PerDof = Annotated[
    float | Annotated[list[float], Field(min_length=6, max_length=6)],
    Field(description="One number for every DOF, or six: x, y, z (m) and roll, pitch, yaw "
          "(rad; Euler angles roll-pitch-yaw, ZYX convention)."),
]

PlotFormat = Literal["png", "svg"]

PAPER_SIMULATION_REQUEST: dict[str, Any] = {
    "plan": PAPER_PLAN_REQUEST,
    "cycles": 1,
    "settings": {"sample_rate": 20, "seed": 0},
}


class VisitIn(Strict):
    """A visit of the run, as ``POST /v1/plans`` returns it (labels and centre are recomputed
    from the workspace; ``time_exact`` wins over ``time`` when both are given)."""

    region: int = Field(..., ge=1, description="Region id.")
    time: Number = Field(..., description="Time (s).")
    time_exact: NumberText | None = Field(None, description="The same time, exact.")
    labels: list[Name] | None = Field(None, description="Ignored (from the workspace).")
    center: list[float] | None = Field(None, description="Ignored (from the workspace).")


class RunIn(Strict):
    """A timed run: the prefix, then the cycle repeated every period (as in a plan)."""

    prefix: list[VisitIn] = Field(..., min_length=1, max_length=100_000)
    cycle: list[VisitIn] = Field(..., min_length=1, max_length=100_000)
    period: Number = Field(..., description="Seconds between copies of the cycle.")
    period_exact: NumberText | None = Field(None, description="The same period, exact.")


class GainsIn(Strict):
    """The prescribed-performance controller's gains; the defaults are the paper's."""

    rho_s0_position: float | None = Field(
        None, gt=0, description="rho_s0 on positions (m); none for the paper's rule rho_s0 = l0.")
    rho_s0_orientation: float = Field(
        0.5, gt=0, description="rho_s0 on orientations (rad, roll-pitch-yaw ZYX).")
    rho_s_inf: PerDof = 0.01
    l_s: PerDof = Field(1.0, description="Funnel decay rate l_s (1/s), one or six numbers.")
    g_s: PerDof = Field(0.1, description="Pose gain g_s (1/s), one or six numbers.")
    rho_v0_factor: float = Field(2.0, gt=1, description="rho_v0 = factor |e_v(t_j)| + offset.")
    rho_v0_offset: float = Field(0.1, gt=0, description="rho_v0 = factor |e_v(t_j)| + offset.")
    rho_v_inf: PerDof = 0.01
    l_v: PerDof = Field(1.0, description="Velocity funnel decay rate l_v (1/s).")
    g_v: float = Field(2.5, gt=0, description="Velocity gain g_v.")


class WrenchLimitIn(Strict):
    """Per-agent bounds, checked (a verdict) but never applied."""

    force: float | None = Field(None, gt=0, description="Bound on ||f_i|| (N); none: no bound.")
    torque: float | None = Field(None, gt=0, description="Bound on ||tau_i|| (N m).")


class ControllerOptionsIn(Strict):
    """Controller options **not in the paper**, all off by default."""

    feedforward: bool = Field(False, description="Not in the paper: x*_d_dot = x_d_dot - g_s "
                              "eps_s.")
    euclidean_funnel: bool = Field(False, description="Not in the paper: rho_s0 = l0 / sqrt(3) "
                                   "on positions, so that ||e|| < l0 really holds.")
    internal_force: list[float] | None = Field(
        None, min_length=6, max_length=6,
        description="Not in the paper: desired internal wrench f_int_d (6), which leaves G^T u "
        "unchanged.")
    wrench_limits: list[WrenchLimitIn] | None = Field(
        None, min_length=1, max_length=16,
        description="Not in the paper: per-agent wrench bounds, only checked.")


class ObjectIn(Strict):
    """The manipulated object (default: the paper's 0.4 m rod, 1 kg)."""

    mass: float = Field(..., ge=1e-6, le=1e6, description="kg, 1e-6 (a milligram) to 1e6: "
                        "MuJoCo refuses a body under 1e-15 kg, and a mass that small only "
                        "rounds away in the lumped equations.")
    inertia: list[float] = Field(..., min_length=3, max_length=3,
                                 description="Principal moments in the object frame (kg m^2), "
                                 "each 1e-12 to 1e6.")

    @model_validator(mode="after")
    def _inertia(self) -> ObjectIn:
        for k, v in enumerate(self.inertia):
            if not 1e-12 <= v <= 1e6:
                raise ValueError(f"object.inertia[{k}]: {v:g} kg m^2 is outside 1e-12 to 1e6")
        return self


class GraspIn(Strict):
    """Where and how an agent holds the object, in the object's frame (rigid grasp)."""

    offset: list[float] = Field(..., min_length=3, max_length=3,
                                description="Grasp point in the object frame (m).",
                                examples=[[0.2, 0.0, 0.0]])
    orientation: list[float] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], min_length=3, max_length=3,
        description="End-effector frame relative to the object frame: roll, pitch, yaw "
        "(rad; ZYX convention); |pitch| at most 1.2 rad (69 deg), clear of the 80 deg "
        "roll-pitch-yaw guard.", examples=[[0.0, 0.0, 3.141592653589793]])

    @model_validator(mode="after")
    def _clear_of_the_guard(self) -> GraspIn:
        if abs(self.orientation[1]) > MAX_GRASP_PITCH:
            raise ValueError(f"grasp.orientation: |pitch| = {abs(self.orientation[1]):g} rad is "
                             f"over {MAX_GRASP_PITCH:g} rad: the end effector would start near "
                             "the roll-pitch-yaw singularity (80 deg)")
        return self


MAX_GRASP_PITCH = 1.2
"""Largest ``|pitch|`` (rad) of a grasp's orientation (the kinematic guard is at 80 deg)."""


SHARE_TOLERANCE = 1e-9
"""The load shares must sum to 1 within this (floats: 0.1 + 0.2 + 0.7 is accepted)."""


class AgentIn(Strict):
    """One agent. Agents 1 to 3 default to the paper's (grasps at the rod's ends and centre,
    their masses); agents 4 to 16 copy the paper's third agent's masses and need a ``grasp``.
    Fields left out keep those defaults."""

    grasp: GraspIn | None = Field(None, description="Grasp on the object; default: the "
                                  "paper's agent of the same index (agents 1-3 only).")
    translational_mass: list[float] | None = Field(None, min_length=3, max_length=3,
                                                   description="kg, inertial x, y, z.")
    rotational_inertia: list[float] | None = Field(None, min_length=3, max_length=3,
                                                   description="kg m^2, principal.")
    gravity_mass: float | None = Field(None, ge=0, description="Weight carried (kg).")
    load_share: float | None = Field(
        None, ge=0, le=1, description="c_i, in [0, 1]; give it for every agent or for none "
        "(then the shares are equal); the shares sum to 1 within 1e-9.")

    @model_validator(mode="after")
    def _positive(self) -> AgentIn:
        for name in ("translational_mass", "rotational_inertia"):
            values = getattr(self, name)
            if values is not None and not all(v > 0 for v in values):
                raise ValueError(f"{name}: every entry must be > 0, got {values}")
        return self


def _check_agents(agents: list[AgentIn]) -> None:
    """The rules across agents: grasps beyond the paper's three, shares all-or-none, sum 1."""
    for k, agent in enumerate(agents):
        if k >= 3 and agent.grasp is None:
            raise ValueError(f"agents[{k}].grasp: required for agent {k + 1} (only the paper's "
                             "three agents have a default grasp)")
    shares = [a.load_share for a in agents]
    given = [k for k, v in enumerate(shares) if v is not None]
    if given and len(given) != len(agents):
        missing = [k for k, v in enumerate(shares) if v is None]
        raise ValueError(f"agents[{missing[0]}].load_share: give a load share for every agent "
                         "or for none (equal shares)")
    if given:
        total = sum(v for v in shares if v is not None)
        if abs(total - 1.0) > SHARE_TOLERANCE:
            raise ValueError(f"agents[].load_share: the load shares sum to {total:.12g}; they "
                             f"must sum to 1 (within {SHARE_TOLERANCE:g})")


class SimulationSettingsIn(Strict):
    """How to simulate: samples, timing law, gains, options, the disturbance seed, the plant."""

    sample_rate: float = Field(20.0, gt=0, le=1000, description="Samples per second (Hz).")
    profile: Literal["quintic", "cubic", "linear"] = Field(
        "quintic", description="Timing law of the desired trajectory along each transition.")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="Seed of the disturbances.")
    gains: GainsIn = Field(default_factory=GainsIn)
    options: ControllerOptionsIn = Field(default_factory=ControllerOptionsIn)
    object: ObjectIn | None = Field(None, description="Default: the paper's rod.")
    agents: list[AgentIn] | None = Field(
        None, min_length=1, max_length=16,
        description="The agents holding the object, 1 to 16. Left out: the paper's three "
        "with its load shares 0.5 / 0.35 / 0.15. Given: each agent's grasp, masses and load "
        "share (equal shares when none is given).",
        examples=[[{"grasp": {"offset": [-0.2, 0, 0]}},
                   {"grasp": {"offset": [0.2, 0, 0], "orientation": [0, 0, 3.141592653589793]}}]])
    obstacles: list[Name] | None = Field(
        None, description="Propositions whose regions must never be touched (the "
        "'obstacles' verdict). Default: those the formula forbids everywhere, i.e. p in a "
        "top-level invariant G !p or G (!p & !q ...); 'obs' when there is no formula.")
    max_input_force: float = Field(
        100.0, gt=0, description="Warn when an agent's peak force ||f_i|| is above this (N); "
        "only a warning, never applied.")
    include_samples: bool = Field(False, description="Include the sampled traces in the "
                                  "result (large: 50 + 6 N numbers per sample for N agents).")
    plots: bool = Field(True, description="Render the plots (workspace, tracking, tube, "
                        "inputs, funnels).")
    plot_formats: list[PlotFormat] = Field(
        default_factory=lambda: list[PlotFormat](["png"]), min_length=1, max_length=2,
        description="Formats of the plots: PNG by default; add 'svg' to get SVGs too.")
    plant: Literal["lumped", "mujoco"] = Field(
        "lumped", description="The plant: 'lumped' (the agents as task-space bodies, the "
        "paper's coupled equations, integrated by Radau) or 'mujoco' (the robots of "
        "'robots' and the object in the MuJoCo physics engine, grasps as welds, joint "
        "torques J_i^T u_i; adds the joint-space verdicts, the joint trajectories and, with "
        "'plots', scene_k.png stills and animation.gif).")
    robots: Literal["paper", "arm6"] = Field(
        "paper", description="With plant 'mujoco': 'paper' (the paper's mobile manipulator: "
        "a platform moving in x-y and yaw, two joints, three links; 5 actuated DOF) or "
        "'arm6' (a 6-joint arm on a holonomic base; 9 DOF).")
    timestep: float = Field(0.0005, ge=1e-5, le=0.01, description="With plant 'mujoco': "
                            "the engine's fixed step (s); the funnel is checked at every step.")

    @model_validator(mode="after")
    def _agents(self) -> SimulationSettingsIn:
        if self.agents is not None:
            _check_agents(self.agents)
        g = self.gains
        v_inf = max(g.rho_v_inf) if isinstance(g.rho_v_inf, list) else g.rho_v_inf
        if g.rho_v0_offset <= v_inf:
            raise ValueError(f"gains.rho_v0_offset: {g.rho_v0_offset:g} must exceed rho_v_inf "
                             f"({v_inf:g}): the velocity funnel starts above its limit "
                             "(rho_v0 > rho_v_inf)")
        limits = self.options.wrench_limits
        n = 3 if self.agents is None else len(self.agents)
        if limits is not None and len(limits) != n:
            raise ValueError(f"options.wrench_limits: {len(limits)} limits for {n} agents "
                             "(one per agent)")
        return self


class SimulationRequest(Strict):
    """A task to plan first (``plan``) or a run to execute (``run`` with its ``workspace``),
    the number of cycle repetitions, the simulation settings and a cap on simulated time."""

    model_config = ConfigDict(extra="forbid", strict=True,
                              json_schema_extra={"examples": [PAPER_SIMULATION_REQUEST]})

    plan: PlanRequest | None = Field(None, description="Plan this task, then simulate its run.")
    run: RunIn | None = Field(None, description="Or simulate this run (needs workspace).")
    workspace: WorkspaceIn | None = Field(None, description="The workspace of an explicit run.")
    initial: InitialIn | None = Field(
        None, description="Explicit run: the object's initial position (default: at rest at the "
        "centre of the first region).")
    formula: str | None = Field(None, description="Explicit run: the MITL task to verify the "
                                "execution against.")
    cycles: int = Field(1, ge=1, le=100_000, description="Copies of the cycle executed.")
    settings: SimulationSettingsIn = Field(default_factory=SimulationSettingsIn)
    max_duration_s: float | None = Field(
        None, gt=0, description="Refuse (or fail) a simulation longer than this (simulated s); "
        "at most the server's limit, which is also the default.")

    @model_validator(mode="after")
    def _one_source(self) -> SimulationRequest:
        if (self.plan is None) == (self.run is None):
            raise ValueError("give exactly one of 'plan' (a task to plan) and 'run'")
        if self.run is not None and self.workspace is None:
            raise ValueError("an explicit 'run' needs its 'workspace'")
        if self.plan is not None and (self.workspace or self.initial or self.formula):
            raise ValueError("with 'plan', the workspace, initial pose and formula are the "
                             "plan's: leave 'workspace', 'initial' and 'formula' out")
        return self
