"""Pictures of a run by robots, rendered offscreen by MuJoCo (EGL, or OSMesa with
``MUJOCO_GL=osmesa``): the scene at chosen times (PNG) and an animation of the run (GIF),
like the paper's Fig. 2b (the robots around the rod at the start) and Fig. 5 (the run).

Bounded: at most :data:`MAX_FRAMES` animation frames and :data:`MAX_STILLS` stills, at most
640 x 480 pixels (the animation at 320 x 240 by default): a 50 s run gives a GIF of a few
hundred kB. The camera looks down at 55 degrees on the object from 5 m, following it.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from sim.errors import ParameterError
from sim.model.kinematics import FloatArray
from sim.model.robots import GL_PROBLEM, engine
from sim.run.robots import RobotExecution

__all__ = ["MAX_FRAMES", "MAX_STILLS", "animation", "available", "stills"]

MAX_FRAMES = 60
"""Most frames in an animation."""
MAX_STILLS = 12
"""Most stills rendered at once."""


def available() -> str | None:
    """``None`` when offscreen rendering works here, else why not."""
    try:
        mujoco = engine()
        if GL_PROBLEM:
            return f"offscreen rendering is unavailable ({GL_PROBLEM[0]})"
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody>"
                                           "</mujoco>")
        with mujoco.Renderer(m, 8, 8) as r:
            r.update_scene(mujoco.MjData(m))
            r.render()
    except Exception as exc:  # any GL set-up failure means: no pictures here
        return f"offscreen rendering is unavailable ({type(exc).__name__}: {exc})"
    return None


def _frames(result: RobotExecution, times: FloatArray, width: int,
            height: int) -> list[FloatArray]:
    if result.plant is None or result.frames is None or len(result.frames[0]) == 0:
        raise ParameterError("result", "has no recorded robot frames")
    if not (16 <= width <= 640 and 16 <= height <= 480):
        raise ParameterError("size", f"must be at most 640 x 480, got {width} x {height}")
    mujoco = engine()
    m = result.plant.model
    d = mujoco.MjData(m)
    t_rec, qpos = result.frames
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 5.0, -55.0, 90.0
    out = []
    with mujoco.Renderer(m, height, width) as renderer:
        for t in times:
            k = int(np.clip(np.searchsorted(t_rec, t, side="right") - 1, 0, len(t_rec) - 1))
            d.qpos[:] = qpos[k]
            mujoco.mj_forward(m, d)
            cam.lookat[:] = d.qpos[0:3]
            renderer.update_scene(d, cam)
            out.append(renderer.render().copy())
    return out


def stills(result: RobotExecution, times: list[float] | None = None, *, width: int = 640,
           height: int = 480) -> dict[float, bytes]:
    """PNG images of the scene at ``times`` (s; default: the start, every switch, the end,
    at most :data:`MAX_STILLS`), keyed by the recorded time shown."""
    from PIL import Image

    assert result.frames is not None
    t_rec = result.frames[0]
    if times is None:
        times = sorted({0.0, *(float(v.time) for v in result.visits), float(t_rec[-1])})
        if len(times) > MAX_STILLS:
            times = [times[int(k)] for k in np.linspace(0, len(times) - 1, MAX_STILLS)]
    if len(times) > MAX_STILLS:
        raise ParameterError("times", f"at most {MAX_STILLS} stills, got {len(times)}")
    ts = np.clip(np.array(times, dtype=np.float64), t_rec[0], t_rec[-1])
    out = {}
    for t, img in zip(ts, _frames(result, ts, width, height), strict=True):
        buf = io.BytesIO()
        Image.fromarray(img).save(buf, format="PNG", optimize=True)
        out[float(t)] = buf.getvalue()
    return out


def animation(result: RobotExecution, *, frames: int = 40, width: int = 320,
              height: int = 240) -> bytes:
    """An animated GIF of the whole run: ``frames`` (at most :data:`MAX_FRAMES`) evenly
    spaced over the recorded time, played at 8 frames a second."""
    from PIL import Image

    if not 2 <= frames <= MAX_FRAMES:
        raise ParameterError("frames", f"must be 2 to {MAX_FRAMES}, got {frames}")
    assert result.frames is not None
    t_rec = result.frames[0]
    ts = np.linspace(float(t_rec[0]), float(t_rec[-1]), frames)
    images: list[Any] = [Image.fromarray(img).convert("P", palette=Image.Palette.ADAPTIVE,
                                                        colors=64)
                         for img in _frames(result, ts, width, height)]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=125,
                   loop=0, optimize=True)
    return buf.getvalue()
