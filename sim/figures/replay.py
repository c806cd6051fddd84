"""The recorded run of robots as data for a 3-D replay (the page's WebGL scene draws it).

:func:`replay_data` turns a :class:`~sim.run.robots.RobotExecution`'s recorded ``qpos``
into what a viewer needs and nothing else: each moving geom once (its shape, MuJoCo size
and colour) and, per frame, its world pose (position and unit quaternion ``w, x, y, z``);
the floor tiles and the obstacle blocks once; the cells with their ids and labels.
Bounded: at most :data:`MAX_REPLAY_FRAMES` frames (evenly thinned from the record), numbers
rounded to 0.1 mm and 1e-4, so a 50 s run of the paper's three robots is a few hundred kB.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.errors import ParameterError
from sim.model.robots import engine
from sim.run.robots import RobotExecution

__all__ = ["BLOCK_HEIGHT", "MAX_REPLAY_FRAMES", "replay_data"]

MAX_REPLAY_FRAMES = 400
"""Most frames in a replay."""
BLOCK_HEIGHT = 0.6
"""Height (m) of the block drawn on an obstacle cell."""

_SHAPES = {2: "sphere", 3: "capsule", 5: "cylinder", 6: "box", 4: "ellipsoid"}


def _round(values: Any, digits: int) -> list[Any]:
    out: list[Any] = np.round(np.asarray(values, dtype=np.float64), digits).tolist()
    return out


def replay_data(result: RobotExecution, frames: int = MAX_REPLAY_FRAMES) -> dict[str, Any]:
    """The replay of ``result`` (see the module): ``{"t": [...], "geoms": [{"shape", "size",
    "rgba"}], "pos": [frame][geom][3], "quat": [frame][geom][4], "static": [{"shape",
    "size", "rgba", "pos"}], "cells": [{"id", "labels", "lower", "upper", "obstacle"}],
    "block_height"}``."""
    if not 2 <= frames <= MAX_REPLAY_FRAMES:
        raise ParameterError("frames", f"must be 2 to {MAX_REPLAY_FRAMES}, got {frames}")
    if result.plant is None or result.frames is None or len(result.frames[0]) == 0:
        raise ParameterError("result", "has no recorded robot frames")
    mujoco = engine()
    m = result.plant.model
    d = mujoco.MjData(m)
    t_rec, qpos = result.frames
    pick = np.unique(np.linspace(0, len(t_rec) - 1, min(frames, len(t_rec))).astype(int))
    moving = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.geom_type[g] in _SHAPES]
    fixed = [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 and m.geom_type[g] in _SHAPES]
    pos = np.zeros((len(pick), len(moving), 3))
    quat = np.zeros((len(pick), len(moving), 4))
    q = np.zeros(4)
    for n, k in enumerate(pick):
        d.qpos[:] = qpos[k]
        mujoco.mj_kinematics(m, d)
        for j, g in enumerate(moving):
            pos[n, j] = d.geom_xpos[g]
            mujoco.mju_mat2Quat(q, d.geom_xmat[g])
            quat[n, j] = q
    ws = result.workspace
    obstacles = frozenset(result.settings.get("obstacles", ["obs"]))
    cells = [{"id": r.id, "labels": sorted(r.labels),
              "lower": [float(v) for v in r.lower[:2]], "upper": [float(v) for v in r.upper[:2]],
              "obstacle": bool(r.labels & obstacles)}
             for r in ws.regions if ws.planar or float(r.lower[2]) <= float(ws.origin[2])]
    static = [{"shape": _SHAPES[int(m.geom_type[g])], "size": _round(m.geom_size[g], 4),
               "rgba": _round(m.geom_rgba[g], 3), "pos": _round(m.geom_pos[g], 4)}
              for g in fixed]
    for c in cells:
        if c["obstacle"]:
            lo, hi = np.array(c["lower"]), np.array(c["upper"])
            half = (hi - lo) / 2 * 0.96
            static.append({"shape": "box", "size": _round([half[0], half[1], BLOCK_HEIGHT / 2], 4),
                           "rgba": [0.55, 0.2, 0.2, 1.0],
                           "pos": _round([*(lo + hi) / 2, BLOCK_HEIGHT / 2], 4)})
    return {
        "t": _round(t_rec[pick], 4),
        "geoms": [{"shape": _SHAPES[int(m.geom_type[g])], "size": _round(m.geom_size[g], 4),
                   "rgba": _round(m.geom_rgba[g], 3)} for g in moving],
        "pos": _round(pos, 4), "quat": _round(quat, 4),
        "static": static, "cells": cells, "block_height": BLOCK_HEIGHT,
    }
