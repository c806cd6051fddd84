"""Desired trajectories of one transition: ``p_d`` along the segment between two region centres.

The paper asks for a smooth ``p_d`` with ``p_d(t0) = p_c(pi_j)``, ``p_d(t) = p_c(pi_j')`` for
``t >= t0 + dt`` and ``B(p_d(t), L_hat + l0)`` inside ``pi_j u pi_j'``; any monotone timing
law along the straight segment between adjacent centres meets that. The timing law is
``p_d = p_start + (p_end - p_start) s(tau)``, ``tau = (t - t0) / dt`` clamped to ``[0, 1]``:

* ``"quintic"`` (default, minimum jerk): ``s = 10 tau^3 - 15 tau^4 + 6 tau^5``; velocity and
  acceleration vanish at both ends, peak speed ``1.875 D / dt``;
* ``"cubic"``: ``s = 3 tau^2 - 2 tau^3``; zero end velocity, acceleration jumps;
* ``"linear"``: ``s = tau``; constant speed ``D / dt``, velocity jumps at the ends.

The desired orientation ``eta_d`` is constant (the paper's ``eta_d = 0``).

>>> seg = Segment((2.0, 2.0, 0.44), (2.0, 6.0, 0.44), t0=0.0, duration=5.0)
>>> x_d, v_d, a_d = seg(2.5)
>>> [round(float(v), 6) for v in x_d[:3]], round(float(v_d[1]), 6)
([2.0, 4.0, 0.44], 1.5)
>>> [round(float(v), 6) for v in seg(7.0)[0][:3]]
[2.0, 6.0, 0.44]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from sim.errors import ParameterError
from sim.model.kinematics import FloatArray

__all__ = ["PROFILES", "Profile", "Segment", "timing_law"]

Profile = Literal["quintic", "cubic", "linear"]
PROFILES: tuple[Profile, ...] = ("quintic", "cubic", "linear")
"""The accepted timing laws, default first."""


def timing_law(profile: Profile, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``s(tau)``, ``ds/dtau``, ``d2s/dtau2`` for ``tau`` clamped to ``[0, 1]`` (dimensionless).

    Outside ``[0, 1]`` the segment is at rest at its start or end: ``s`` is 0 or 1 and both
    derivatives are 0. At ``tau = 0`` and ``1`` themselves they are the profile's one-sided
    values from inside the segment (the linear profile's speed there is ``D / dt``): a
    transition integrated over its closed interval ``[t0, t0 + dt]`` meets no jump in
    ``x_d_dot`` at its ends (the funnel restarts at each switch with the new segment's).
    """
    raw = np.asarray(tau, dtype=np.float64)
    t = np.clip(raw, 0.0, 1.0)
    inside = (raw >= 0.0) & (raw <= 1.0)
    if profile == "quintic":
        s = t**3 * (10.0 - 15.0 * t + 6.0 * t**2)
        ds = 30.0 * t**2 * (1.0 - t) ** 2
        dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    elif profile == "cubic":
        s = t**2 * (3.0 - 2.0 * t)
        ds = 6.0 * t * (1.0 - t)
        dds = 6.0 - 12.0 * t
    elif profile == "linear":
        s = t.copy()
        ds = np.ones_like(t)
        dds = np.zeros_like(t)
    else:
        raise ParameterError("profile", f"must be one of {PROFILES}, got {profile!r}")
    return s, np.where(inside, ds, 0.0), np.where(inside, dds, 0.0)


def _point(values: object, name: str) -> FloatArray:
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"must be 3 finite numbers, got {values!r}")
    return arr


@dataclass(frozen=True)
class Segment:
    """The desired pose of one transition: ``start`` to ``end`` (m) over ``[t0, t0 + duration]``.

    ``eta`` is the constant desired orientation (rad); ``profile`` the timing law.
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    t0: float
    duration: float
    eta: tuple[float, float, float] = (0.0, 0.0, 0.0)
    profile: Profile = "quintic"
    _start: FloatArray = field(init=False, repr=False, compare=False)
    _delta: FloatArray = field(init=False, repr=False, compare=False)
    _eta: FloatArray = field(init=False, repr=False, compare=False)
    _eta6: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("start", "end", "eta"):
            arr = _point(getattr(self, name), name)
            object.__setattr__(self, name, (float(arr[0]), float(arr[1]), float(arr[2])))
        if not math.isfinite(self.t0):
            raise ParameterError("t0", f"must be finite, got {self.t0}")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ParameterError("duration", f"must be finite and > 0 s, got {self.duration}")
        if self.profile not in PROFILES:
            raise ParameterError("profile", f"must be one of {PROFILES}, got {self.profile!r}")
        object.__setattr__(self, "_start", np.array(self.start))
        object.__setattr__(self, "_delta", np.array(self.end) - np.array(self.start))
        object.__setattr__(self, "_eta", np.array(self.eta))
        object.__setattr__(self, "_eta6", np.concatenate([self._start, self._eta]))
        object.__setattr__(self, "_delta_t", tuple(float(v) for v in self._delta))

    @property
    def t1(self) -> float:
        """The arrival time ``t0 + duration`` (s)."""
        return self.t0 + self.duration

    def __call__(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``x_d``, ``x_d_dot``, ``x_d_ddot`` (6 each: m, rad; m/s, rad/s; m/s^2, rad/s^2)."""
        tau = (t - self.t0) / self.duration
        if tau < 0.0 or tau > 1.0:
            s, ds, dds = (0.0 if tau < 0.0 else 1.0), 0.0, 0.0
        elif self.profile == "quintic":
            s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
            ds = 30.0 * tau * tau * (1.0 - tau) ** 2
            dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        elif self.profile == "cubic":
            s, ds, dds = tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau), 6.0 - 12.0 * tau
        else:
            s, ds, dds = tau, 1.0, 0.0
        delta = self._delta
        pose, vel, acc = self._eta6.copy(), np.zeros(6), np.zeros(6)
        pose[:3] += s * delta
        vel[:3] = (ds / self.duration) * delta
        acc[:3] = (dds / self.duration**2) * delta
        return pose, vel, acc

    def scalar(self, t: float) -> tuple[list[float], list[float]]:
        """``x_d`` and ``x_d_dot`` at ``t`` (s) as plain lists of 6 floats (the fast path)."""
        tau = (t - self.t0) / self.duration
        if tau < 0.0 or tau > 1.0:
            s, ds = (0.0 if tau < 0.0 else 1.0), 0.0
        elif self.profile == "quintic":
            s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
            ds = 30.0 * tau * tau * (1.0 - tau) ** 2
        elif self.profile == "cubic":
            s, ds = tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)
        else:
            s, ds = tau, 1.0
        ds /= self.duration
        (x0, y0, z0), (dx, dy, dz) = self.start, self.__dict__["_delta_t"]
        return ([x0 + s * dx, y0 + s * dy, z0 + s * dz, *self.eta],
                [ds * dx, ds * dy, ds * dz, 0.0, 0.0, 0.0])

    def sample(self, times: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``x_d``, ``x_d_dot``, ``x_d_ddot`` at each of ``times`` (s), each of shape ``(n, 6)``."""
        t = np.asarray(times, dtype=np.float64)
        s, ds, dds = timing_law(self.profile, (t - self.t0) / self.duration)
        start, delta = np.array(self.start), np.array(self.end) - np.array(self.start)
        n = t.shape[0]
        pose, vel, acc = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
        pose[:, :3] = start + np.outer(s, delta)
        pose[:, 3:] = np.array(self.eta)
        vel[:, :3] = np.outer(ds / self.duration, delta)
        acc[:, :3] = np.outer(dds / self.duration**2, delta)
        return pose, vel, acc
