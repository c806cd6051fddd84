"""Verdicts in joint space, on what the ``"mujoco"`` plant recorded (:class:`JointRecord`).

Beside the task-space verdicts of :mod:`sim.verdicts.verify` (which judge the object's ball
``B(p_O, L_hat)``), these judge the robots themselves, at the record times:

* ``joint_limits``: every arm joint inside its range (the model's, :mod:`sim.model.robots`;
  the engine does not enforce them); margin = smallest distance to a limit (rad);
* ``manipulability``: the distance to a singularity, the smallest singular value of each
  robot's 6 x n_i Jacobian ``J_i`` (m or rad per unit joint motion; for ``n_i < 6`` the
  smallest of its ``n_i``), above :data:`SINGULAR`; margin = ``sigma_min - SINGULAR``;
* ``robot_collisions``: no two robots' bodies meet (each body as a capsule, a cylinder as
  the capsule around it, so the check is conservative); margin = the smallest clearance (m);
* ``obstacle_collisions``: no robot body enters a region labelled with an obstacle
  proposition (x-y when the grid is planar); margin = the smallest clearance (m), the
  capsule's axis sampled at 5 points;
* ``within_L_hat``: every body inside ``B(p_O, L_hat)``, the paper's assumption behind the
  partition; margin = ``L_hat`` minus the farthest body point's distance (m).

:func:`first_failure` says which robot failed first, when and why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.model.kinematics import FloatArray
from sim.verdicts.results import Verdict

__all__ = ["SINGULAR", "JointRecord", "first_failure", "joint_verdicts"]

SINGULAR = 0.01
"""Smallest singular value of ``J_i`` below which a robot counts as singular."""


@dataclass
class JointRecord:
    """At the record times ``t`` (n): joints ``q`` (n, N, n_i), ``sigma`` (n, N), the bodies'
    ``segments`` (n, G, 2, 3) with ``radii`` (G) and owners ``robot`` (G, 0-based), the
    object's positions ``p_O`` (n, 3); the arm joints' ``limits`` (n_i - 3, 2)."""

    t: FloatArray
    q: FloatArray
    sigma: FloatArray
    segments: FloatArray
    radii: FloatArray
    robot: np.ndarray
    p_o: FloatArray
    limits: FloatArray
    joint_names: tuple[str, ...]


def _segment_distance(a0: FloatArray, a1: FloatArray, b0: FloatArray,
                      b1: FloatArray) -> FloatArray:
    """Distance between segments ``[a0, a1]`` and ``[b0, b1]`` row by row (n, 3) -> (n)."""
    d1, d2, r = a1 - a0, b1 - b0, a0 - b0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - b * b
    safe_a, safe_e = np.where(a > 1e-12, a, 1.0), np.where(e > 1e-12, e, 1.0)
    s = np.where(denom > 1e-12, np.clip((b * f - c * e) / np.where(denom > 1e-12, denom, 1.0),
                                        0.0, 1.0), 0.0)
    s = np.where(a > 1e-12, s, 0.0)
    t = np.where(e > 1e-12, (b * s + f) / safe_e, 0.0)
    s = np.where(t < 0.0, np.clip(-c / safe_a, 0.0, 1.0), np.where(
        t > 1.0, np.clip((b - c) / safe_a, 0.0, 1.0), s))
    s = np.where(a > 1e-12, s, 0.0)
    t = np.clip(t, 0.0, 1.0)
    p = a0 + d1 * s[:, None]
    q = b0 + d2 * t[:, None]
    return np.asarray(np.linalg.norm(p - q, axis=1))


def _verdict(name: str, margins: FloatArray, t: FloatArray, unit: str, detail: str,
             who: np.ndarray) -> tuple[Verdict, tuple[float, int] | None]:
    """A verdict from per-time, per-robot margins (n, N): worst, first failure and its robot."""
    if margins.size == 0:
        return Verdict(name, True, None, unit, None, "nothing recorded"), None
    flat = margins.min(axis=1)
    k = int(np.argmin(flat))
    bad = np.flatnonzero(~(flat > 0.0))
    first = None
    if bad.size:
        row = int(bad[0])
        first = (float(t[row]), int(who[row, int(np.argmin(margins[row]))]))
    text = detail + (f"; first fails at t = {first[0]:.6g} s (robot {first[1] + 1})"
                     if first else "")
    return Verdict(name, not bad.size, float(flat[k]), unit, float(t[k]), text,
                   None if first is None else first[0]), first


def joint_verdicts(rec: JointRecord, *, obstacles: list[tuple[FloatArray, FloatArray]],
                   planar: bool, l_hat: float) -> tuple[list[Verdict], dict[str, object] | None]:
    """The joint-space verdicts and the first failure among them (see :func:`first_failure`).

    ``obstacles`` are the obstacle cells as boxes ``(lower, upper)`` over the grid's axes.
    """
    n, n_robots = rec.sigma.shape if rec.sigma.ndim == 2 else (0, 0)
    out: list[Verdict] = []
    firsts: list[tuple[float, int, str, str]] = []
    robots = np.broadcast_to(np.arange(n_robots), (n, n_robots))

    def add(v: Verdict, first: tuple[float, int] | None, why: str) -> None:
        out.append(v)
        if first is not None:
            firsts.append((first[0], first[1], v.name, why))

    arm = rec.q[:, :, 3:] if n else np.zeros((0, n_robots, 0))
    lo, hi = rec.limits[:, 0], rec.limits[:, 1]
    lim = np.minimum(arm - lo, hi - arm).min(axis=2) if arm.size else np.zeros((n, n_robots))
    worst_joint = ""
    if arm.size:
        k = np.unravel_index(int(np.argmin(np.minimum(arm - lo, hi - arm))), arm.shape)
        worst_joint = f"tightest: robot {k[1] + 1} joint {rec.joint_names[3 + k[2]]}"
    add(*_verdict("joint_limits", lim, rec.t, "rad", worst_joint, robots),
        "a joint reached its limit")
    add(*_verdict("manipulability", rec.sigma - SINGULAR, rec.t, "1",
                  f"smallest singular value of J_i above {SINGULAR:g}", robots),
        "its Jacobian lost rank (a singularity)")
    seg, rad, own = rec.segments, rec.radii, rec.robot
    pairs = [(a, b) for a in range(len(rad)) for b in range(a + 1, len(rad)) if own[a] != own[b]]
    if pairs and n:
        clear = np.stack([_segment_distance(seg[:, a, 0], seg[:, a, 1], seg[:, b, 0],
                                            seg[:, b, 1]) - rad[a] - rad[b]
                          for a, b in pairs], axis=1)
        who = np.broadcast_to(np.array([own[a] for a, _ in pairs]), clear.shape)
        add(*_verdict("robot_collisions", clear, rec.t, "m", "clearance between robots",
                      who), "its body met another robot's")
    else:
        out.append(Verdict("robot_collisions", True, None, "m", None, "a single robot"))
    dim = 2 if planar else 3
    if obstacles and n:
        pts = seg[:, :, 0, None, :] + np.linspace(0.0, 1.0, 5)[None, None, :, None] * (
            seg[:, :, 1, None, :] - seg[:, :, 0, None, :])  # (n, G, 5, 3)
        clear_o = np.full((n, len(rad)), np.inf)
        for lower, upper in obstacles:
            q = pts[..., :dim]
            gap = np.maximum(np.maximum(lower - q, q - upper), 0.0)
            d = np.sqrt((gap * gap).sum(axis=-1)).min(axis=2) - rad[None, :]
            clear_o = np.minimum(clear_o, d)
        add(*_verdict("obstacle_collisions", clear_o, rec.t, "m",
                      "clearance from the obstacle cells",
                      np.broadcast_to(own, clear_o.shape)), "its body entered an obstacle cell")
    else:
        out.append(Verdict("obstacle_collisions", True, None, "m", None, "no obstacle cells"))
    if n:
        far = np.maximum(np.linalg.norm(seg[:, :, 0] - rec.p_o[:, None], axis=2),
                         np.linalg.norm(seg[:, :, 1] - rec.p_o[:, None], axis=2)) + rad[None]
        add(*_verdict("within_L_hat", l_hat - far, rec.t, "m",
                      f"every body within L_hat = {l_hat:g} m of p_O",
                      np.broadcast_to(own, far.shape)), "its body left B(p_O, L_hat)")
    return out, first_failure(firsts)


def first_failure(firsts: list[tuple[float, int, str, str]]) -> dict[str, object] | None:
    """The earliest of ``(time, robot, verdict, why)``, as ``{"robot": 1-based, "time",
    "verdict", "why"}``; ``None`` when nothing failed."""
    if not firsts:
        return None
    t, robot, name, why = min(firsts, key=lambda f: (f[0], f[1]))
    return {"robot": robot + 1, "time": t, "verdict": name,
            "why": f"robot {robot + 1} failed first, at t = {t:.6g} s: {why} ({name})"}
