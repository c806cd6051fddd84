"""Robot models for the physics-engine plant, and the MuJoCo scene (MJCF text) built from code.

A robot is a holonomic mobile platform (slides along the inertial x and y, a hinge about z:
``[x, y, yaw]``) carrying a serial arm; its end effector holds the object by a weld
constraint at the grasp point ``p_Ei = p_O + R_O r_i``. Two models:

* ``"paper"``: the paper's Section V robot, "two joints, three links and a mobile platform
  that is able to move along the x-y plane": ``q_i = [x, y, yaw, q_i1, q_i2]``, five
  actuated DOF (the paper's ``q_i in R^8`` also lists the platform's height, roll and pitch,
  which do not move). The three links are a column (0.10 m) and two arm links (0.3394 m,
  0.10 m); both joints pitch about the platform's lateral axis; ``q_i1`` is measured from
  the vertical, ``q_i2`` from the first arm link. At the paper's ``q_i1 = q_i2 = pi/4`` the
  end effector is 0.34 m ahead of the platform centre and 0.34 m above it, which is exactly
  where the paper puts them: platforms at ``x = 1.06``, ``x = 2.14`` and ``y = 2.34`` (height
  0.1 m) holding the rod at ``z = 0.44``.
* ``"arm6"``: the same platform with a 6-joint arm (shoulder yaw, shoulder pitch, elbow
  pitch, wrist roll, wrist pitch, wrist roll): ``n_i = 9 >= 6``, redundant, as the paper's
  theory assumes.

Where the paper is silent (chosen here): platform a 0.15 m-radius, 0.1 m-high disc of 4 kg
centred at ``z = 0.1`` m; column 0.5 kg; arm links 1.0 / 0.5 kg (paper) and 1.0 / 0.4 / 0.3 /
0.2 kg (arm6) as capsules of radius 0.03-0.02 m; joint damping 2 N s/m (slides), 0.5 N m s
(platform yaw) and 0.05 N m s (arm joints), armature 0.01; joint ranges (checked by a
verdict, not enforced by the engine) ``q_i1 in [-1.4, 1.4]``, ``q_i2 in [-2.6, 2.6]`` rad.
Bodies do not collide in the engine (contacts off): collisions are a verdict
(:mod:`sim.verdicts.joint_space`), so a run that would hit something shows where, rather
than being deflected.

Placement: robot ``i`` faces its grasp (platform yaw = the yaw of ``R_Ei``'s x axis) at the
model's stand-off; its arm joints solve the grasp height by inverse kinematics from the
model's nominal joint angles (the paper's ``pi/4, pi/4`` at ``z = 0.44``). A grasp out of
reach raises :class:`~sim.errors.ParameterError` naming the agent.

>>> scene = build_scene(paper_rod_system(), "paper", np.array([1.6, 2.0, 0.44, 0, 0, 0]))
>>> [[round(float(v), 4) for v in r.platform] for r in scene.robots]
[[1.06, 2.0, 0.0], [2.14, 2.0, 3.1416], [1.6, 2.34, -1.5708]]
>>> [round(float(v), 4) for v in scene.robots[0].q0[3:]]
[0.7854, 0.7854]
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.errors import ParameterError
from sim.model.kinematics import FloatArray, rotation
from sim.model.params import CoupledSystem, paper_rod_system

__all__ = ["MODELS", "ArmJoint", "RobotModel", "RobotPlacement", "Scene", "build_scene", "engine"]


_GL_BACKENDS = {"Linux": ("egl", "osmesa", "glx", "glfw"), "Darwin": ("cgl", "glfw"),
                "Windows": ("wgl", "glfw")}
_GL_OFF = ("disable", "disabled", "off", "false", "0")

GL_PROBLEM: list[str] = []
"""Why MuJoCo was imported without rendering (a ``MUJOCO_GL`` it does not know), if it was."""


def engine() -> Any:
    """The ``mujoco`` module, imported on first use; offscreen rendering through EGL unless
    ``MUJOCO_GL`` says otherwise (``osmesa``), set before the import as MuJoCo requires.

    A ``MUJOCO_GL`` MuJoCo does not know (``bogus``) made its import raise, and every MuJoCo
    job fail: the physics needs no rendering, so MuJoCo is then imported with rendering off
    and :data:`GL_PROBLEM` says why (the pictures are dropped with a warning)."""
    import platform
    import sys

    os.environ.setdefault("MUJOCO_GL", "egl")
    wanted = os.environ["MUJOCO_GL"]
    known = _GL_BACKENDS.get(platform.system(), ("glfw",))
    if "mujoco" not in sys.modules and wanted.lower().strip() not in (*known, *_GL_OFF, ""):
        GL_PROBLEM.append(f"MUJOCO_GL={wanted!r} is not a rendering backend MuJoCo knows "
                          f"(here: {', '.join(known)})")
        os.environ["MUJOCO_GL"] = "disable"
        try:
            import mujoco
        finally:
            os.environ["MUJOCO_GL"] = wanted
        return mujoco
    import mujoco

    return mujoco

PLATFORM_Z = 0.1
"""Height of the platforms' centres (m), the paper's ``p_c,i`` z."""


@dataclass(frozen=True)
class ArmJoint:
    """One arm joint and the link after it: ``axis`` in the link frame, ``link`` the vector
    from this joint to the next (link frame at zero angle, m), ``q0`` the nominal angle
    (rad), ``limits`` (rad), ``radius`` (m) and ``mass`` (kg) of the link's capsule."""

    name: str
    axis: tuple[float, float, float]
    link: tuple[float, float, float]
    q0: float
    limits: tuple[float, float]
    radius: float
    mass: float


@dataclass(frozen=True)
class RobotModel:
    """A platform (slides x, y and yaw) with a column and a serial arm."""

    name: str
    column: float  # height of the column from the platform centre to the first joint (m)
    arm: tuple[ArmJoint, ...]
    standoff: float  # horizontal distance from the platform centre to the end effector (m)
    platform_mass: float = 4.0
    platform_radius: float = 0.15
    column_mass: float = 0.5

    @property
    def dof(self) -> int:
        """Actuated joints: 3 of the platform plus the arm's."""
        return 3 + len(self.arm)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """``x``, ``y``, ``yaw`` then the arm's joints."""
        return ("x", "y", "yaw", *(j.name for j in self.arm))

    @property
    def limits(self) -> FloatArray:
        """Arm joint ranges (len(arm), 2), rad."""
        return np.array([j.limits for j in self.arm])


_Q = math.pi / 4
_UPPER = 0.24 * math.sqrt(2.0)  # at q1 = pi/4 it rises 0.24 m and reaches 0.24 m forward

PAPER = RobotModel("paper", 0.10, (
    ArmJoint("q1", (0.0, 1.0, 0.0), (0.0, 0.0, _UPPER), _Q, (-1.4, 1.4), 0.03, 1.0),
    ArmJoint("q2", (0.0, 1.0, 0.0), (0.0, 0.0, 0.10), _Q, (-2.6, 2.6), 0.025, 0.5),
), standoff=0.34)

ARM6 = RobotModel("arm6", 0.10, (
    ArmJoint("shoulder_yaw", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, (-2.8, 2.8), 0.03, 0.2),
    ArmJoint("shoulder", (0.0, 1.0, 0.0), (0.0, 0.0, _UPPER), _Q, (-1.4, 1.4), 0.03, 1.0),
    ArmJoint("elbow", (0.0, 1.0, 0.0), (0.0, 0.0, 0.06), 0.5, (-2.6, 2.6), 0.025, 0.4),
    ArmJoint("wrist_roll", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, (-2.8, 2.8), 0.02, 0.1),
    ArmJoint("wrist_pitch", (0.0, 1.0, 0.0), (0.0, 0.0, 0.05), 0.6, (-2.0, 2.0), 0.02, 0.2),
    ArmJoint("wrist_roll2", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, (-2.8, 2.8), 0.02, 0.1),
), standoff=0.34)

MODELS: dict[str, RobotModel] = {"paper": PAPER, "arm6": ARM6}
"""The robot models by name (``settings.robots``)."""


@dataclass(frozen=True)
class RobotPlacement:
    """Robot ``index`` (0-based) of a scene: its platform ``[x, y, yaw]`` and joints ``q0``
    at the start (the platform's three first)."""

    index: int
    model: RobotModel
    platform: FloatArray
    q0: FloatArray


@dataclass(frozen=True)
class Scene:
    """The MJCF text and where each robot stands at the start."""

    xml: str
    robots: tuple[RobotPlacement, ...]
    model: RobotModel


def _axis_angle_quat(axis: tuple[float, float, float], angle: float) -> tuple[float, ...]:
    s = math.sin(angle / 2.0)
    return (math.cos(angle / 2.0), axis[0] * s, axis[1] * s, axis[2] * s)


def _f(values: object) -> str:
    return " ".join(f"{float(v):.12g}" for v in values)  # type: ignore[attr-defined]


def _arm_xml(model: RobotModel, tag: str, q: FloatArray, with_ref: bool,
             gravcomp: float = 0.0) -> str:
    """The arm chain of robot ``tag`` drawn at the arm angles ``q`` (joint ``ref`` = ``q`` when
    ``with_ref``, so that the model's reference configuration is the start)."""
    out, close = [], []
    pos: tuple[float, float, float] = (0.0, 0.0, model.column)
    for k, j in enumerate(model.arm):
        quat = _axis_angle_quat(j.axis, float(q[k]))
        ref = f' ref="{float(q[k]):.12g}"' if with_ref else ""
        out.append(f'<body name="{tag}_{j.name}" pos="{_f(pos)}" quat="{_f(quat)}" '
                   f'gravcomp="{gravcomp:g}">'
                   f'<joint name="{tag}_{j.name}" type="hinge" axis="{_f(j.axis)}"{ref} '
                   f'damping="0.05" armature="0.01"/>')
        length = math.hypot(*j.link)
        if length > 0.0:
            out.append(f'<geom name="{tag}_{j.name}_link" type="capsule" fromto="0 0 0 '
                       f'{_f(j.link)}" size="{j.radius:g}" mass="{j.mass:g}"/>')
        else:
            out.append(f'<geom name="{tag}_{j.name}_link" type="sphere" size="{j.radius:g}" '
                       f'mass="{j.mass:g}"/>')
        close.append("</body>")
        pos = j.link
    out.append(f'<body name="{tag}_ee" pos="{_f(pos)}"><site name="{tag}_ee" size="0.01"/>'
               '</body>')
    return "".join(out) + "".join(reversed(close))


def _robot_xml(model: RobotModel, tag: str, platform: FloatArray, q: FloatArray,
               with_ref: bool, rgba: str, gravcomp: float = 0.0) -> str:
    x, y, yaw = (float(v) for v in platform)
    refs = (f' ref="{x:.12g}"', f' ref="{y:.12g}"', f' ref="{yaw:.12g}"') if with_ref else \
        ("", "", "")
    quat = _axis_angle_quat((0.0, 0.0, 1.0), yaw)
    return (
        f'<body name="{tag}" pos="{x:.12g} {y:.12g} {PLATFORM_Z:g}" quat="{_f(quat)}" '
        f'childclass="robot" gravcomp="{gravcomp:g}">'
        f'<joint name="{tag}_x" type="slide" axis="{_f((math.cos(yaw), -math.sin(yaw), 0))}"'
        f'{refs[0]} damping="2"/>'
        f'<joint name="{tag}_y" type="slide" axis="{_f((math.sin(yaw), math.cos(yaw), 0))}"'
        f'{refs[1]} damping="2"/>'
        f'<joint name="{tag}_yaw" type="hinge" axis="0 0 1"{refs[2]} damping="0.5"/>'
        f'<geom name="{tag}_platform" type="cylinder" size="{model.platform_radius:g} 0.05" '
        f'mass="{model.platform_mass:g}" rgba="{rgba}"/>'
        f'<geom name="{tag}_column" type="capsule" fromto="0 0 0 0 0 {model.column:g}" '
        f'size="0.03" mass="{model.column_mass:g}" rgba="{rgba}"/>'
        + _arm_xml(model, tag, q, with_ref, gravcomp) + "</body>"
    )


_HEADER = ('<mujoco model="{name}"><compiler angle="radian" autolimits="true"/>'
           '<option timestep="{dt:.9g}" gravity="0 0 -{g:.9g}" integrator="{integrator}">'
           '<flag contact="disable"/></option>'
           '<visual><global offwidth="640" offheight="480"/><quality shadowsize="0"/></visual>'
           '<default><default class="robot"><geom rgba="0.5 0.5 0.5 1"/></default></default>'
           '<worldbody><light pos="0 0 6" dir="0 0 -1" directional="true"/>')

COLOURS = ("0.15 0.35 0.85 1", "0.85 0.2 0.2 1", "0.15 0.65 0.25 1", "0.85 0.6 0.1 1",
           "0.55 0.25 0.75 1", "0.1 0.65 0.7 1")
"""The robots' colours (the paper's blue, red, green first)."""


def _ik(model: RobotModel, target: FloatArray) -> FloatArray | None:
    """Arm angles putting the end effector at ``target`` (platform frame, from its centre), by
    damped least squares from the nominal angles; ``None`` when it does not converge."""
    mujoco = engine()
    zero = np.zeros(3)
    xml = (_HEADER.format(name="ik", dt=0.001, g=0.0, integrator="Euler")
           + _robot_xml(model, "r", zero, np.zeros(len(model.arm)), False, COLOURS[0])
           + "</worldbody></mujoco>")
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    ee = m.body("r_ee").id
    q = np.array([j.q0 for j in model.arm])
    jacp = np.zeros((3, m.nv))
    goal = target + np.array([0.0, 0.0, PLATFORM_Z])
    for _ in range(200):
        d.qpos[3:] = q
        mujoco.mj_kinematics(m, d)
        err = goal - d.xpos[ee]
        if float(np.linalg.norm(err)) < 1e-10:
            return q
        mujoco.mj_comPos(m, d)
        mujoco.mj_jac(m, d, jacp, None, d.xpos[ee], ee)
        jac = jacp[:, 3:]
        q = q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(3), err)
    return None


def _heading(rot: FloatArray) -> float:
    """Yaw (rad) of a frame's x axis projected on the floor."""
    return math.atan2(float(rot[1, 0]), float(rot[0, 0]))


def build_scene(system: CoupledSystem, robots: str, pose: FloatArray, *,
                timestep: float = 0.001, integrator: str = "implicitfast",
                gravity_compensation: bool = False,
                decor: tuple[tuple[FloatArray, FloatArray, str], ...] = ()) -> Scene:
    """The MJCF of the object (a free body: the system's mass and inertia, drawn as a rod of
    the paper's 0.4 m along its x axis) at ``pose`` (``[p_O; eta_O]``) and one robot of model
    ``robots`` per agent, each welded at its grasp. Each robot has six actuators at its grasp
    point (site transmission, Cartesian in the world frame: force x, y, z, torque x, y, z), so
    the engine maps a wrench ``u`` to the joints as ``J_i^T u`` (its own Jacobian) and can
    treat the law's velocity feedback implicitly (:mod:`sim.plants.mujoco_plant`). With
    ``gravity_compensation`` the engine cancels the weight of the robots' own links (MuJoCo's
    ``gravcomp``: not in the paper, whose agents' dynamics are unknown to the controller).
    ``decor`` are visual-only boxes ``(centre, half-size, rgba)`` (the regions, for the
    pictures)."""
    if robots not in MODELS:
        raise ParameterError("robots", f"must be one of {sorted(MODELS)}, got {robots!r}")
    model = MODELS[robots]
    pose = np.asarray(pose, dtype=np.float64)
    r_o = rotation(pose[3:6])
    placements: list[RobotPlacement] = []
    bodies: list[str] = []
    welds: list[str] = []
    motors: list[str] = []
    for i, agent in enumerate(system.agents):
        g = agent.grasp
        p_e = pose[:3] + r_o @ np.array(g.offset)
        yaw = _heading(r_o @ g.rotation)
        height = float(p_e[2]) - PLATFORM_Z
        q_arm = _ik(model, np.array([model.standoff, 0.0, height]))
        if q_arm is None:
            raise ParameterError(
                f"agents[{i}].grasp", f"the {robots!r} robot cannot reach its grasp at "
                f"z = {p_e[2]:.4g} m (platform at z = {PLATFORM_Z:g} m, stand-off "
                f"{model.standoff:g} m)")
        base = p_e[:2] - model.standoff * np.array([math.cos(yaw), math.sin(yaw)])
        platform = np.array([base[0], base[1], yaw])
        placements.append(RobotPlacement(i, model, platform, np.concatenate([platform, q_arm])))
        tag = f"r{i + 1}"
        bodies.append(_robot_xml(model, tag, platform, q_arm, True, COLOURS[i % len(COLOURS)],
                                 1.0 if gravity_compensation else 0.0))
        welds.append(f'<weld body1="{tag}_ee" body2="object" solref="{2 * timestep:.9g} 1"/>')
        motors.extend(
            f'<general name="{tag}_u{k}" site="{tag}_ee" refsite="world" '
            f'gear="{_f(np.eye(6)[k])}" biastype="affine" biasprm="0 0 0"/>' for k in range(6))
    obj = system.payload
    inertia = _f(obj.inertia)
    quat = _f(_quat_of(r_o))
    xml = (
        _HEADER.format(name=f"rod-{robots}", dt=timestep, g=system.gravity,
                       integrator=integrator)
        + f'<body name="object" pos="{_f(pose[:3])}" quat="{quat}"><freejoint name="object"/>'
        f'<inertial pos="0 0 0" mass="{obj.mass:.12g}" diaginertia="{inertia}"/>'
        '<geom name="object" type="capsule" fromto="-0.2 0 0 0.2 0 0" size="0.02" '
        'rgba="0.05 0.05 0.05 1" mass="0"/></body>'
        + '<site name="world" pos="0 0 0" size="0.001"/>'
        + "".join(f'<geom type="box" pos="{_f(c)}" size="{_f(h)}" rgba="{rgba}" '
                  'contype="0" conaffinity="0" mass="0"/>' for c, h, rgba in decor)
        + "".join(bodies) + "</worldbody><equality>" + "".join(welds)
        + "</equality><actuator>" + "".join(motors) + "</actuator></mujoco>"
    )
    return Scene(xml, tuple(placements), model)


def _quat_of(rot: FloatArray) -> tuple[float, float, float, float]:
    """Unit quaternion ``(w, x, y, z)`` of a rotation matrix."""
    mujoco = engine()
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot).reshape(-1))
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def paper_scene(robots: str = "paper") -> Scene:
    """The paper's three agents and rod at ``p_O(0) = (1.6, 2, 0.44)``."""
    return build_scene(paper_rod_system(), robots, np.array([1.6, 2.0, 0.44, 0.0, 0.0, 0.0]))
