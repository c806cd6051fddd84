"""Pictures of a run by robots, rendered offscreen by MuJoCo (EGL, or OSMesa with
``MUJOCO_GL=osmesa``), like the paper's Fig. 2 (a close-up of the robots on the rod, and a
top view of the grid with the robots in it) and Fig. 5 (the run):

* :func:`stills`: the scene at chosen times (PNG) from a fixed overview camera that frames
  the whole workspace: the cells as floor tiles with their ids and labels, the obstacle cells
  as blocks, the object's trail so far, the time, region and transition written on it, and a
  close-up of the robots in a corner;
* :func:`top_view`: the grid from above with the object's whole trail and the robots at the end;
* :func:`grasps`: a close-up of the robots on the rod at the start;
* :func:`animation`: the run from the overview camera (with its close-up), as an animated
  WebP (full colour, lossy), at :data:`FPS` frames a second.

Light background, shadows, the robots in their own colours (:data:`sim.model.robots.COLOURS`).
Bounded: at most :data:`MAX_FRAMES` animation frames and :data:`MAX_STILLS` stills, at most
:data:`MAX_SIZE` pixels a side, at most :data:`MAX_TRAIL` trail segments; a 50 s run gives a
WebP of a few hundred kB.
"""

from __future__ import annotations

import io
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.errors import ParameterError
from sim.figures.replay import BLOCK_HEIGHT
from sim.model.kinematics import FloatArray
from sim.model.robots import GL_PROBLEM, engine
from sim.run.robots import RobotExecution

__all__ = ["FPS", "MAX_FRAMES", "MAX_SIZE", "MAX_STILLS", "MAX_TRAIL", "animation",
           "available", "grasps", "stills", "top_view"]

MAX_FRAMES = 120
"""Most frames in an animation."""
MAX_STILLS = 12
"""Most stills rendered at once."""
MAX_SIZE = 1024
"""Most pixels on a side of a picture."""
MAX_TRAIL = 240
"""Most segments of the object's trail drawn."""
FPS = 12
"""Frames a second of the animation."""
SHADOWS_ANIMATION = 0
"""Shadow map size of the animation's frames (0: none; software GL renders a frame with
shadows several times slower)."""

_FOVY = 45.0
_BACKGROUND = (0.80, 0.84, 0.88, 1.0)
_TRAIL = (0.35, 0.1, 0.45, 1.0)
_OBSTACLE = (0.55, 0.2, 0.2, 1.0)
_BLOCK_HEIGHT = BLOCK_HEIGHT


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


@dataclass(frozen=True)
class _Camera:
    """A free camera: ``lookat`` (None: the object's position), distance (m), azimuth and
    elevation (deg), as MuJoCo's ``mjvCamera``."""

    lookat: tuple[float, float, float] | None
    distance: float
    azimuth: float
    elevation: float

    def frame(self, lookat: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The eye, forward, right and up vectors."""
        az, el = math.radians(self.azimuth), math.radians(self.elevation)
        fwd = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        eye = lookat - self.distance * fwd
        right = np.cross(fwd, [0.0, 0.0, 1.0])
        if np.linalg.norm(right) < 1e-9:  # straight down: x to the right
            right = np.array([math.sin(az), -math.cos(az), 0.0])
        right /= np.linalg.norm(right)
        return eye, fwd, right, np.cross(right, fwd)


def _project(points: FloatArray, cam: _Camera, lookat: FloatArray, width: int,
             height: int) -> FloatArray:
    """Pixel coordinates (n, 2) of world points (n, 3) seen by ``cam`` (pinhole, fovy 45)."""
    eye, fwd, right, up = cam.frame(lookat)
    rel = np.atleast_2d(points) - eye
    depth = np.maximum(rel @ fwd, 1e-6)
    f = (height / 2) / math.tan(math.radians(_FOVY) / 2)
    return np.stack([width / 2 + f * (rel @ right) / depth,
                     height / 2 - f * (rel @ up) / depth], axis=1)


def _bounds(result: RobotExecution) -> tuple[FloatArray, FloatArray]:
    """The workspace's x-y lower and upper corners (m)."""
    ws = result.workspace
    lo = np.array([float(ws.origin[0]), float(ws.origin[1])])
    side = float(ws.side)
    return lo, lo + side * np.array([ws.cells[0], ws.cells[1]], dtype=np.float64)


def _overview(result: RobotExecution, width: int, height: int, elevation: float = -58.0,
              azimuth: float = 90.0) -> _Camera:
    """A fixed camera that frames the whole workspace (its corners within 94 % of the
    picture), looking at its centre."""
    lo, hi = _bounds(result)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (0.0, _BLOCK_HEIGHT)])
    distance = float(np.linalg.norm(hi - lo))
    for _ in range(60):
        cam = _Camera(tuple(centre), distance, azimuth, elevation)
        px = _project(corners, cam, centre, width, height)
        inside = (px[:, 0] >= 0.03 * width).all() and (px[:, 0] <= 0.97 * width).all() and \
            (px[:, 1] >= 0.1 * height).all() and (px[:, 1] <= 0.97 * height).all()
        if not inside:
            return _Camera(tuple(centre), distance / 0.95, azimuth, elevation)
        distance *= 0.95
    return _Camera(tuple(centre), distance, azimuth, elevation)


_CLOSE = _Camera(None, 1.9, 125.0, -32.0)
_INSET = 0.36
_TOP_ELEVATION = -90.0


class _Painter:
    """The renderer of one result: the model's visual options set for pictures (a light
    floor under the tiles, shadows, a slanted light), the obstacle blocks and the trail
    added to each scene as decor geoms."""

    def __init__(self, result: RobotExecution, width: int, height: int,
                 shadows: int = 2048, focus: FloatArray | None = None) -> None:
        if result.plant is None or result.frames is None or len(result.frames[0]) == 0:
            raise ParameterError("result", "has no recorded robot frames")
        if not (16 <= width <= MAX_SIZE and 16 <= height <= MAX_SIZE):
            raise ParameterError("size", f"must be at most {MAX_SIZE} x {MAX_SIZE}, got "
                                 f"{width} x {height}")
        self.mujoco = mujoco = engine()
        self.result = result
        self.m = m = result.plant.model
        lo, hi = _bounds(result)
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), width)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), height)
        m.vis.quality.shadowsize = shadows
        # the shadows' map spans the workspace, or 1.5 m around ``focus`` (a close-up)
        if focus is None:
            m.stat.center[:] = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.3]
            m.stat.extent = float(np.linalg.norm(hi - lo)) / 2
        else:
            m.stat.center[:] = focus
            m.stat.extent = 1.5
        if m.nlight:
            m.light_dir[0] = np.array([0.35, 0.45, -1.0]) / np.linalg.norm([0.35, 0.45, -1.0])
            if focus is not None:
                # a close-up: the light placed so that the shadow map's depth range holds the
                # robots (from the model's 6 m above, their shadows show acne)
                m.light_pos[0] = np.asarray(m.stat.center) - m.light_dir[0] * m.stat.extent
            m.light_castshadow[0] = 1 if shadows else 0
            m.light_diffuse[0] = [0.75, 0.75, 0.75]
            m.light_ambient[0] = [0.25, 0.25, 0.25]
        m.vis.headlight.diffuse[:] = [0.35, 0.35, 0.35]
        m.vis.headlight.ambient[:] = [0.15, 0.15, 0.15]
        self.d = mujoco.MjData(m)
        self.width, self.height = width, height
        self.renderer = mujoco.Renderer(m, height, width)
        # the close-up in a corner, rendered at its own size
        self.small = mujoco.Renderer(m, int(height * _INSET), int(width * _INSET))
        self.lo, self.hi = lo, hi
        ws = result.workspace
        obstacles = frozenset(result.settings.get("obstacles", ["obs"]))
        self.blocks = [(np.array([float(r.lower[0]), float(r.lower[1])]),
                        np.array([float(r.upper[0]), float(r.upper[1])]))
                       for r in ws.regions if r.labels & obstacles and
                       (ws.planar or float(r.lower[2]) <= 0.0)]
        self.cells = [(r.id, sorted(r.labels), np.array([float(r.lower[0]), float(r.lower[1])]),
                       np.array([float(r.upper[0]), float(r.upper[1])]),
                       bool(r.labels & obstacles))
                      for r in ws.regions if ws.planar or float(r.lower[2]) <= 0.0]
        s = result.samples
        self.trail_t = s.t
        self.trail_p = s.x[:, :3] if len(s) else np.zeros((0, 3))

    def close(self) -> None:
        self.renderer.close()
        self.small.close()

    def pose(self, t: float) -> None:
        """The robots and the object as recorded at (or just before) ``t``."""
        t_rec, qpos = self.result.frames  # type: ignore[misc]
        k = int(np.clip(np.searchsorted(t_rec, t, side="right") - 1, 0, len(t_rec) - 1))
        self.d.qpos[:] = qpos[k]
        self.mujoco.mj_forward(self.m, self.d)

    def _geom(self, scn: Any, kind: int, size: FloatArray, pos: FloatArray,
              rgba: tuple[float, float, float, float]) -> None:
        if scn.ngeom >= scn.maxgeom:
            return
        self.mujoco.mjv_initGeom(scn.geoms[scn.ngeom], kind, size, pos,
                                 np.eye(3).reshape(-1), np.array(rgba, dtype=np.float32))
        scn.ngeom += 1

    def _decor(self, scn: Any, t: float, trail: bool) -> None:
        mj = self.mujoco
        box = mj.mjtGeom.mjGEOM_BOX
        lo, hi = self.lo, self.hi
        c = (lo + hi) / 2
        span = float(np.linalg.norm(hi - lo))
        self._geom(scn, box, np.array([30 * span, 30 * span, 0.01]),
                   np.array([c[0], c[1], -0.03]), _BACKGROUND)
        for blo, bhi in self.blocks:
            bc, bh = (blo + bhi) / 2, (bhi - blo) / 2 * 0.96
            self._geom(scn, box, np.array([bh[0], bh[1], _BLOCK_HEIGHT / 2]),
                       np.array([bc[0], bc[1], _BLOCK_HEIGHT / 2]), _OBSTACLE)
        if not trail or len(self.trail_t) < 2:
            return
        n = int(np.searchsorted(self.trail_t, t, side="right"))
        pts = self.trail_p[:n]
        if len(pts) > MAX_TRAIL + 1:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_TRAIL + 1).astype(int)]
        for a, b in itertools.pairwise(pts):
            if scn.ngeom >= scn.maxgeom or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                continue
            if float(np.linalg.norm(b - a)) < 1e-6:
                continue
            g = scn.geoms[scn.ngeom]
            mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                            np.eye(3).reshape(-1), np.array(_TRAIL, dtype=np.float32))
            mj.mjv_connector(g, mj.mjtGeom.mjGEOM_CAPSULE, 0.03, a, b)
            scn.ngeom += 1

    def shoot(self, t: float, cam: _Camera, *, trail: bool = True,
              small: bool = False) -> tuple[FloatArray, FloatArray]:
        """The picture at ``t`` from ``cam`` (its RGB array; ``small``: at the inset's size)
        and the point looked at."""
        renderer = self.small if small else self.renderer
        self.pose(t)
        mv = self.mujoco.MjvCamera()
        lookat = np.array(cam.lookat) if cam.lookat is not None else self.d.qpos[0:3].copy()
        mv.lookat[:] = lookat
        mv.distance, mv.azimuth, mv.elevation = cam.distance, cam.azimuth, cam.elevation
        renderer.update_scene(self.d, mv)
        self._decor(renderer.scene, t, trail)
        return renderer.render().copy(), lookat


def _font(size: int) -> Any:
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def _labels(image: Any, painter: _Painter, cam: _Camera, lookat: FloatArray,
            size: int) -> None:
    """Each cell's id and labels, written on its tile (on the block of an obstacle)."""
    from PIL import ImageDraw

    draw = ImageDraw.Draw(image)
    font = _font(size)
    for rid, labels, lo, hi, blocked in painter.cells:
        z = _BLOCK_HEIGHT if blocked else 0.0
        corner = np.array([lo[0] + 0.12 * (hi[0] - lo[0]), lo[1] + 0.12 * (hi[1] - lo[1]), z])
        x, y = _project(corner[None, :], cam, lookat, image.width, image.height)[0]
        text = str(rid) + ("  " + " ".join(labels) if labels else "")
        if 0 <= x < image.width and 0 <= y < image.height:
            draw.text((x, y), text, font=font, anchor="lb",
                      fill=(255, 255, 255) if blocked else (40, 48, 56),
                      stroke_width=0 if blocked else 2, stroke_fill=(245, 246, 247))


def _where(result: RobotExecution, t: float) -> str:
    """``t = 25.00 s · region 9 (green) · transition 8 -> 9``."""
    s, ws = result.samples, result.workspace
    text = f"t = {t:.2f} s"
    if len(s):
        k = int(np.clip(np.searchsorted(s.t, t), 0, len(s) - 1))
        region = int(s.region[k])
        if region:
            labels = sorted(ws.region(region).labels)
            text += f" · region {region}" + (f" ({', '.join(labels)})" if labels else "")
        else:
            text += " · outside the grid"
    visits = result.visits
    for a, b in itertools.pairwise(visits):
        if float(a.time) <= t <= float(b.time):
            text += f" · transition {a.region} -> {b.region}"
            break
    if result.failure is not None and t >= result.failure.time - 1e-9:
        text += f" · stopped at {result.failure.time:.3g} s"
    return text


def _header(image: Any, text: str, size: int) -> None:
    from PIL import ImageDraw

    draw = ImageDraw.Draw(image, "RGBA")
    font = _font(size)
    box = draw.textbbox((10, 8), text, font=font)
    draw.rectangle((box[0] - 6, box[1] - 4, box[2] + 6, box[3] + 4), fill=(255, 255, 255, 215))
    draw.text((10, 8), text, font=font, fill=(20, 28, 36))


def _inset(image: Any, small: Any) -> None:
    """The close-up in the lower right corner, framed."""
    from PIL import ImageDraw

    w, h = small.width, small.height
    x, y = image.width - w - 8, image.height - h - 8
    image.paste(small, (x, y))
    ImageDraw.Draw(image).rectangle((x - 1, y - 1, x + w, y + h), outline=(60, 70, 80), width=2)


def _overview_frame(painter: _Painter, cam: _Camera, t: float, close: bool = True) -> Any:
    from PIL import Image

    img, lookat = painter.shoot(t, cam)
    image = Image.fromarray(img)
    size = max(11, image.height // 40)
    _labels(image, painter, cam, lookat, size)
    if close:
        near, _ = painter.shoot(t, _CLOSE, trail=False, small=True)
        _inset(image, Image.fromarray(near))
    _header(image, _where(painter.result, t), size + 2)
    return image


def _png(image: Any) -> bytes:
    buf = io.BytesIO()
    image.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def stills(result: RobotExecution, times: list[float] | None = None, *, width: int = 800,
           height: int = 600) -> dict[float, bytes]:
    """PNG images of the scene at ``times`` (s; default: the start, every switch, the end,
    at most :data:`MAX_STILLS`) from the overview camera, keyed by the recorded time shown."""
    assert result.frames is not None
    t_rec = result.frames[0]
    if times is None:
        times = sorted({0.0, *(float(v.time) for v in result.visits), float(t_rec[-1])})
        times = [t for t in times if t <= float(t_rec[-1]) + 1e-9] or [0.0]
        if len(times) > MAX_STILLS:
            times = [times[int(k)] for k in np.linspace(0, len(times) - 1, MAX_STILLS)]
    if len(times) > MAX_STILLS:
        raise ParameterError("times", f"at most {MAX_STILLS} stills, got {len(times)}")
    ts = np.clip(np.array(times, dtype=np.float64), t_rec[0], t_rec[-1])
    painter = _Painter(result, width, height)
    try:
        cam = _overview(result, width, height)
        return {float(t): _png(_overview_frame(painter, cam, float(t))) for t in ts}
    finally:
        painter.close()


def top_view(result: RobotExecution, *, width: int = 800, height: int = 800) -> bytes:
    """The grid from straight above (like the paper's Fig. 2b): the object's whole trail and
    the robots at the end of the recorded run (PNG)."""
    assert result.frames is not None
    t_end = float(result.frames[0][-1])
    painter = _Painter(result, width, height)
    try:
        cam = _overview(result, width, height, elevation=_TOP_ELEVATION, azimuth=90.0)
        return _png(_overview_frame(painter, cam, t_end, close=False))
    finally:
        painter.close()


def grasps(result: RobotExecution, t: float = 0.0, *, width: int = 800,
           height: int = 600) -> bytes:
    """A close-up of the robots holding the rod at ``t`` (like the paper's Fig. 2a; PNG)."""
    from PIL import Image

    assert result.frames is not None
    t_rec, qpos = result.frames
    k = int(np.clip(np.searchsorted(t_rec, t, side="right") - 1, 0, len(t_rec) - 1))
    painter = _Painter(result, width, height, focus=np.asarray(qpos[k][0:3]))
    try:
        img, _ = painter.shoot(t, _Camera(None, 1.5, 120.0, -28.0), trail=False)
        image = Image.fromarray(img)
        _header(image, _where(result, t) + " · close-up of the grasps", max(12, height // 38))
        return _png(image)
    finally:
        painter.close()


def animation(result: RobotExecution, *, frames: int | None = None, width: int = 560,
              height: int = 420) -> bytes:
    """An animated WebP of the whole run from the overview camera, with the close-up in a
    corner: ``frames`` (default 1.5 a simulated second, at least 24; at most
    :data:`MAX_FRAMES`) evenly spaced over the recorded time, played at :data:`FPS` a
    second, and the last frame held for a second."""
    assert result.frames is not None
    t_rec = result.frames[0]
    duration = float(t_rec[-1] - t_rec[0])
    if frames is None:
        frames = int(np.clip(round(1.5 * duration), 24, MAX_FRAMES))
    if not 2 <= frames <= MAX_FRAMES:
        raise ParameterError("frames", f"must be 2 to {MAX_FRAMES}, got {frames}")
    ts = np.linspace(float(t_rec[0]), float(t_rec[-1]), frames)
    painter = _Painter(result, width, height, shadows=SHADOWS_ANIMATION)
    try:
        cam = _overview(result, width, height)
        images: list[Any] = [_overview_frame(painter, cam, float(t)) for t in ts]
    finally:
        painter.close()
    step = round(1000 / FPS)
    buf = io.BytesIO()
    images[0].save(buf, format="WEBP", save_all=True, append_images=images[1:],
                   duration=[step] * (len(images) - 1) + [1000], loop=0, quality=70, method=2)
    return buf.getvalue()
