"""Parameters of the coupled object-agent system: dataclasses, validation, the paper's rod.

Every parameter is checked on construction and a bad one raises
:class:`~sim.errors.ParameterError` naming the field. Units: m, kg, kg m^2, s, N, N m, rad.

Modelling assumptions (the paper gives no numbers, so the values in :func:`paper_rod_system`
are plausible choices, not the paper's):

* The object is a rigid body: mass, principal inertia in its own frame, weight.
* Agent ``i`` is a lumped task-space body at the grasp point ``p_Ei``, rigidly attached:
  a constant translational mass ``diag(a_i)`` along the inertial axes (anisotropic, as the
  bases move in x-y: x and y carry the platform, z only the arm), a rotational inertia that
  turns with the end effector (principal values in the ``E_i`` frame), and a weight
  ``m_g,i g`` at ``p_Ei`` (the platform's own weight rests on the floor).
* The agents' model error is viscous friction plus a bounded smooth term
  (:class:`SmoothUncertainty`); disturbances are sinusoidal wrenches
  (:class:`SinusoidalDisturbance`), amplitudes, frequencies and phases drawn from a seed.

>>> system = paper_rod_system(seed=0)
>>> system.load_shares, len(system.grasps)
((0.5, 0.35, 0.15), 3)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from sim.errors import ParameterError
from sim.model.kinematics import FloatArray, Grasp

__all__ = [
    "MAX_AGENTS",
    "STANDARD_GRAVITY",
    "Agent",
    "CoupledSystem",
    "RigidObject",
    "SinusoidalDisturbance",
    "SmoothUncertainty",
    "paper_rod_initial_state",
    "paper_rod_system",
]

MAX_AGENTS: int = 16
"""Most agents :func:`paper_rod_system` builds (the API's bound)."""

STANDARD_GRAVITY: float = 9.81
"""Gravitational acceleration (m/s^2), along ``-z`` of the inertial frame."""


def _array(values: object, n: int, name: str, *, low: float | None = None) -> FloatArray:
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be {n} numbers, got {values!r}") from None
    if arr.shape != (n,):
        raise ParameterError(name, f"must have {n} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"must be finite, got {arr.tolist()}")
    if low is not None and np.any(arr < low):
        raise ParameterError(name, f"must be >= {low} entrywise, got {arr.tolist()}")
    return arr


def _tuple(values: object, n: int, name: str, *, low: float | None = None) -> tuple[float, ...]:
    return tuple(float(v) for v in _array(values, n, name, low=low))


def _scalar(value: object, name: str, *, low: float = 0.0, strict: bool = False) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(name, f"must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < low or (strict and v == low):
        raise ParameterError(name, f"must be finite and {'>' if strict else '>='} {low}, got {v}")
    return v


def _positive3(obj: object, name: str) -> None:
    arr = _array(getattr(obj, name), 3, name)
    if np.any(arr <= 0.0):
        raise ParameterError(name, f"must be > 0 entrywise, got {arr.tolist()}")
    object.__setattr__(obj, name, tuple(float(v) for v in arr))


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """``w(t) = a . sin(Omega t + phi)``: a wrench ``[force (N); torque (N m)]``, inertial frame.

    ``amplitude`` (N, N m) and ``frequency`` (rad/s) are non-negative, ``phase`` in rad.

    >>> w = SinusoidalDisturbance.from_seed(7)
    >>> bool(np.all(np.abs(w(3.0)) <= np.array(w.amplitude)))
    True
    >>> w == SinusoidalDisturbance.from_seed(7)
    True
    """

    amplitude: tuple[float, ...] = (0.0,) * 6
    frequency: tuple[float, ...] = (0.0,) * 6
    phase: tuple[float, ...] = (0.0,) * 6

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _tuple(self.amplitude, 6, "amplitude", low=0.0))
        object.__setattr__(self, "frequency", _tuple(self.frequency, 6, "frequency", low=0.0))
        object.__setattr__(self, "phase", _tuple(self.phase, 6, "phase"))

    def __call__(self, t: float) -> FloatArray:
        """The wrench at time ``t`` (s)."""
        a, w, p = np.array(self.amplitude), np.array(self.frequency), np.array(self.phase)
        return np.asarray(a * np.sin(w * t + p))

    @classmethod
    def from_seed(
        cls,
        seed: int | np.random.SeedSequence | np.random.Generator,
        force_amplitude: tuple[float, float] = (0.3, 1.0),
        torque_amplitude: tuple[float, float] = (0.02, 0.05),
        frequency: tuple[float, float] = (0.5, 2.0),
    ) -> SinusoidalDisturbance:
        """Amplitudes, frequencies (rad/s) and phases drawn uniformly from the given ranges.

        Deterministic for an ``int`` or :class:`~numpy.random.SeedSequence` seed.
        """
        ranges = {"force_amplitude": force_amplitude, "torque_amplitude": torque_amplitude}
        for name, (lo, hi) in {**ranges, "frequency": frequency}.items():
            if not (0.0 <= lo <= hi and math.isfinite(hi)):
                raise ParameterError(name, f"needs 0 <= low <= high < inf, got {(lo, hi)}")
        rng = np.random.default_rng(seed)
        amp = np.concatenate([rng.uniform(*force_amplitude, 3), rng.uniform(*torque_amplitude, 3)])
        return cls(
            amplitude=tuple(amp),
            frequency=tuple(rng.uniform(*frequency, 6)),
            phase=tuple(rng.uniform(0.0, 2.0 * math.pi, 6)),
        )


@dataclass(frozen=True)
class SmoothUncertainty:
    """Bounded smooth model error of an agent: ``|force_k| <= |force_gain_k|`` and so on.

    Force ``force_gain . tanh(p_E_dot / speed_scale)`` (N, with m/s), torque
    ``torque_gain . tanh(omega / rate_scale)`` (N m, with rad/s), both in the inertial frame.
    Gains may have either sign; the scales must be positive.
    """

    force_gain: tuple[float, ...] = (0.0, 0.0, 0.0)
    torque_gain: tuple[float, ...] = (0.0, 0.0, 0.0)
    speed_scale: float = 0.1
    rate_scale: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "force_gain", _tuple(self.force_gain, 3, "force_gain"))
        object.__setattr__(self, "torque_gain", _tuple(self.torque_gain, 3, "torque_gain"))
        for name in ("speed_scale", "rate_scale"):
            object.__setattr__(self, name, _scalar(getattr(self, name), name, strict=True))


@dataclass(frozen=True)
class RigidObject:
    """The manipulated object: ``mass`` (kg), principal ``inertia`` in its frame (kg m^2).

    The principal moments must satisfy the triangle inequality, as for any real body.
    """

    mass: float
    inertia: tuple[float, ...]
    disturbance: SinusoidalDisturbance = field(default_factory=SinusoidalDisturbance)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _scalar(self.mass, "mass", strict=True))
        _positive3(self, "inertia")
        i = sorted(self.inertia)
        if i[0] + i[1] < i[2] * (1.0 - 1e-12):
            raise ParameterError("inertia", f"violates the triangle inequality: {self.inertia}")


@dataclass(frozen=True)
class Agent:
    """One agent as a lumped task-space body rigidly attached at its grasp.

    ``translational_mass`` (kg, inertial x, y, z), ``rotational_inertia`` (kg m^2, principal,
    ``E_i`` frame), ``gravity_mass`` (kg, weight carried at ``p_Ei``), ``linear_damping``
    (N s/m, inertial axes), ``angular_damping`` (N m s/rad), ``load_share`` ``c_i`` in
    ``[0, 1]`` (used by the controller; ``None`` for equal shares).
    """

    grasp: Grasp
    translational_mass: tuple[float, ...]
    rotational_inertia: tuple[float, ...]
    gravity_mass: float
    linear_damping: tuple[float, ...] = (0.0, 0.0, 0.0)
    angular_damping: float = 0.0
    uncertainty: SmoothUncertainty = field(default_factory=SmoothUncertainty)
    disturbance: SinusoidalDisturbance = field(default_factory=SinusoidalDisturbance)
    load_share: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.grasp, Grasp):
            raise ParameterError("grasp", f"must be a Grasp, got {type(self.grasp).__name__}")
        _positive3(self, "translational_mass")
        _positive3(self, "rotational_inertia")
        object.__setattr__(self, "gravity_mass", _scalar(self.gravity_mass, "gravity_mass"))
        damping = _tuple(self.linear_damping, 3, "linear_damping", low=0.0)
        object.__setattr__(self, "linear_damping", damping)
        angular = _scalar(self.angular_damping, "angular_damping")
        object.__setattr__(self, "angular_damping", angular)
        if self.load_share is not None:
            share = _scalar(self.load_share, "load_share")
            if share > 1.0:
                raise ParameterError("load_share", f"must be in [0, 1], got {share}")
            object.__setattr__(self, "load_share", share)


@dataclass(frozen=True)
class CoupledSystem:
    """The payload, its ``agents`` (at least one) and ``gravity`` (m/s^2).

    Load shares are all given or all ``None`` (equal shares); given ones must sum to 1.
    """

    payload: RigidObject
    agents: tuple[Agent, ...]
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        if not isinstance(self.payload, RigidObject):
            raise ParameterError("payload", "must be a RigidObject")
        agents = tuple(self.agents)
        if not agents or not all(isinstance(a, Agent) for a in agents):
            raise ParameterError("agents", "must be a non-empty sequence of Agent")
        object.__setattr__(self, "agents", agents)
        object.__setattr__(self, "gravity", _scalar(self.gravity, "gravity"))
        shares = [a.load_share for a in agents]
        if any(s is None for s in shares) and not all(s is None for s in shares):
            raise ParameterError("agents.load_share", "give a load share for every agent or none")
        total = sum(s for s in shares if s is not None)
        if shares[0] is not None and abs(total - 1.0) > 1e-9:
            raise ParameterError("agents.load_share", f"must sum to 1, got {total:.12g}")

    @property
    def grasps(self) -> tuple[Grasp, ...]:
        """The agents' grasps, in order."""
        return tuple(a.grasp for a in self.agents)

    @property
    def load_shares(self) -> tuple[float, ...]:
        """``c_i``; equal shares when none are given."""
        n = len(self.agents)
        return tuple(1.0 / n if a.load_share is None else a.load_share for a in self.agents)

    def conservative(self) -> CoupledSystem:
        """The same system without friction, model error or disturbances (energy-conserving)."""
        quiet = [
            replace(
                a,
                linear_damping=(0.0, 0.0, 0.0),
                angular_damping=0.0,
                uncertainty=SmoothUncertainty(),
                disturbance=SinusoidalDisturbance(),
            )
            for a in self.agents
        ]
        payload = replace(self.payload, disturbance=SinusoidalDisturbance())
        return replace(self, payload=payload, agents=tuple(quiet))


def paper_rod_system(seed: int | np.random.SeedSequence = 0, agents: int = 3) -> CoupledSystem:
    """The paper's three agents holding a 0.4 m rod; disturbances drawn from ``seed``.

    With ``agents`` other than 3 (1 to 16): the first ``min(agents, 3)`` are the paper's,
    the others copies of the paper's third (grasp at the centre, its masses and errors) with
    their own disturbances, and the load shares are equal (the paper's 0.5 / 0.35 / 0.15 only
    for its three). The first three agents' disturbances do not depend on ``agents``.

    >>> paper_rod_system(agents=2).load_shares
    (0.5, 0.5)

    From the paper: rod length 0.4 m, grasps at the ends ``(-0.2, 0, 0)``, ``(0.2, 0, 0)``
    and the centre, yaw offsets ``0, pi, -pi/2`` (the platforms face the rod from
    ``x = 1.06``, ``x = 2.14`` and ``y = 2.34``), load shares 0.5 / 0.35 / 0.15.
    Chosen here (the paper gives none): rod 1 kg as a 2 cm-radius cylinder; agent masses
    ``diag(6,6,2)``, ``diag(5,5,1.5)``, ``diag(4,4,1.2)`` kg with the z mass as the weight
    carried; wrist inertias ``(0.03,0.03,0.02)``, ``(0.025,0.025,0.015)``,
    ``(0.02,0.02,0.012)`` kg m^2; damping ``0.5 s^-1`` times the mass (N s/m) and
    ``0.05, 0.04, 0.03`` N m s/rad; model error up to 0.2 N (0.1 N in z) and 0.01 N m;
    disturbance amplitudes 0.3-1 N and 0.02-0.05 N m at 0.5-2 rad/s.

    >>> [a.load_share for a in paper_rod_system().agents]
    [0.5, 0.35, 0.15]
    """
    if not (isinstance(agents, int) and 1 <= agents <= MAX_AGENTS):
        raise ParameterError("agents", f"must be 1 to {MAX_AGENTS} agents, got {agents!r}")
    seeds = np.random.SeedSequence(seed) if isinstance(seed, int) else seed
    s_obj, *s_agents = seeds.spawn(1 + agents)
    radius, length, m = 0.02, 0.4, 1.0
    i_ax, i_tr = 0.5 * m * radius**2, m * (3.0 * radius**2 + length**2) / 12.0
    rod = RigidObject(m, (i_ax, i_tr, i_tr), SinusoidalDisturbance.from_seed(s_obj))
    unc = SmoothUncertainty(force_gain=(0.2, 0.2, 0.1), torque_gain=(0.01, 0.01, 0.01))
    specs = [
        ((-0.2, 0.0, 0.0), 0.0, (6.0, 6.0, 2.0), (0.03, 0.03, 0.02), 0.05, 0.5),
        ((0.2, 0.0, 0.0), math.pi, (5.0, 5.0, 1.5), (0.025, 0.025, 0.015), 0.04, 0.35),
        ((0.0, 0.0, 0.0), -math.pi / 2, (4.0, 4.0, 1.2), (0.02, 0.02, 0.012), 0.03, 0.15),
    ]
    specs = [specs[min(k, 2)] for k in range(agents)]
    equal = agents != 3
    members = tuple(
        Agent(
            grasp=Grasp(offset, (0.0, 0.0, yaw)),
            translational_mass=mass,
            rotational_inertia=inertia,
            gravity_mass=mass[2],
            linear_damping=tuple(0.5 * v for v in mass),
            angular_damping=damp,
            uncertainty=unc,
            disturbance=SinusoidalDisturbance.from_seed(s),
            load_share=None if equal else share,
            name=f"agent {n}",
        )
        for n, ((offset, yaw, mass, inertia, damp, share), s) in enumerate(
            zip(specs, s_agents, strict=True), start=1
        )
    )
    return CoupledSystem(rod, members)


def paper_rod_initial_state() -> FloatArray:
    """The paper's start: ``p_O = (1.6, 2, 0.44)`` m, ``eta_O = 0``, at rest."""
    return np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
