"""What an execution's inputs did: peak norms per agent, the force ratios between agents, and
an independent check of the net wrench (:func:`sim.verdicts.verify.build_result` puts them in the
summary; the peaks come from the solver's steps and the samples together, so a 10 ms spike
after a switch is not missed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.control.controller import PPCController
from sim.model.kinematics import FloatArray, net_wrench
from sim.model.params import CoupledSystem
from sim.verdicts.results import Trace

__all__ = ["force_ratios", "net_wrench_check", "peaks"]


def peaks(tr: Trace, names: list[str]) -> list[dict[str, object]]:
    """Per agent: the largest ``|u_i|`` entries, ``||f_i||`` (and when), ``||m_i||`` and
    ``||tau_i||`` over the rows of ``tr``."""
    out = []
    for i, name in enumerate(names):
        u = tr.u[:, i, :]
        f, tq, m = (np.linalg.norm(u[:, :3], axis=1), np.linalg.norm(tr.torque[:, i], axis=1),
                    np.linalg.norm(u[:, 3:], axis=1))
        k = int(np.argmax(f)) if len(f) else 0
        out.append({"agent": i + 1, "name": name,
                    "abs": np.abs(u).max(axis=0) if len(u) else np.zeros(6),
                    "force_norm": float(f.max()) if len(f) else 0.0,
                    "force_at": float(tr.t[k]) if len(f) else None,
                    "moment_norm": float(m.max()) if len(m) else 0.0,
                    "torque_norm": float(tq.max()) if len(tq) else 0.0})
    return out


def force_ratios(tr: Trace, shares: FloatArray, tiny: float) -> list[dict[str, Any]]:
    """Agent ``i``'s force against agent 1's (expected ``c_i / c_1``) where agent 1's is not
    below ``tiny`` times its peak."""
    f1 = tr.u[:, 0, :3]
    n1 = np.linalg.norm(f1, axis=1)
    ok = n1 > tiny * max(float(n1.max()) if len(n1) else 0.0, 1e-300)
    out: list[dict[str, Any]] = []
    for i in range(1, tr.u.shape[1]):
        expect = float(shares[i] / shares[0])
        fi = tr.u[ok, i, :3]
        ratio = (fi * f1[ok]).sum(axis=1) / n1[ok] ** 2
        dev = np.linalg.norm(fi - expect * f1[ok], axis=1) / n1[ok]
        out.append({"agent": i + 1, "expected": expect,
                    "min": float(ratio.min()) if ratio.size else None,
                    "max": float(ratio.max()) if ratio.size else None,
                    "max_deviation": float(dev.max()) if dev.size else None,
                    "samples": int(ok.sum())})
    return out


def net_wrench_check(ctrl: PPCController, system: CoupledSystem,
                      samples: Trace) -> float | None:
    """``max |sum_i J_Oi^T u_i + g_v a| / max |g_v a|`` on up to 50 samples, at most 150
    grasp evaluations (independent of the controller's own algebra, and slow:
    :func:`sim.model.kinematics.net_wrench`; the internal-force term, when on, is in the null space
    of ``G^T`` and does not change it)."""
    if len(samples) == 0:
        return None
    count = min(50, max(5, 150 // ctrl.n), len(samples))
    idx = np.unique(np.linspace(0, len(samples) - 1, count).astype(int))
    worst, scale = 0.0, 0.0
    for k in idx:
        x = samples.x[k]
        got = net_wrench(x[:6], system.grasps, samples.u[k].reshape(-1))
        xi_v, rho_v = samples.xi_v[k], samples.rho_v[k]
        want = -ctrl.gains.g_v * 2.0 * np.arctanh(xi_v) * 2.0 / ((1.0 - xi_v**2) * rho_v)
        worst = max(worst, float(np.abs(got - want).max()))
        scale = max(scale, float(np.abs(want).max()))
    return worst / scale if scale > 0 else 0.0
