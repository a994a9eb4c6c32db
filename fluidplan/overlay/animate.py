"""An animation of every robot moving along its path by the ``time`` of its poses (GIF).

The picture under the robots is drawn once: the layers asked for (as in
:func:`~fluidplan.overlay.render_overlay`, cropped the same way) without the
path lines, each path's route in a pale tint of its colour, the goal and the
unreached starts' crosses, and the legend.  It is quantised once to a palette
that leaves room for the robots' own colours, so every frame shares one
palette: a robot is drawn in its path's exact colour (a footprint for a shaped
robot, a disc for robots of a radius, a dot for a point robot) over a dark
outline, behind it a trail of the last part of its way in tints that fade
with age.  Frames are drawn straight into the palette image, so a robot's
colour is never dithered away.

Frame ``i`` of ``n`` shows time ``T i / (n - 1)``, ``T`` the latest arrival;
before its first pose a robot waits at its start, after its last one at its
goal.  A path without times (a :class:`Trace` made by hand) moves at one cell
per second of arc length.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..core.grid import wrap_degrees
from ..errors import InputError
from .colour import HALO_RGB, path_color
from .layers import _headings, _line_width, _to_px, draw_paths, polygon_at
from .legend import add_below, paste_inside

__all__ = ["DEFAULT_FRAMES", "DEFAULT_FPS", "MAX_FRAMES", "MAX_FPS", "GIF_LAYERS", "Animation",
           "render_animation", "pose_at", "gif_scale"]

#: The layers of an animation unless asked otherwise: no shading and no arrows, which
#: would compete with the moving robots and weigh many times more in a GIF.
GIF_LAYERS = ("map", "contours", "paths", "robots")
#: Frames of an animation unless asked otherwise: 5 seconds at :data:`DEFAULT_FPS`.
DEFAULT_FRAMES = 60
DEFAULT_FPS = 12
#: At most this many frames (a GIF stores each one; 25 seconds at 20 fps), and fps.
MAX_FRAMES = 500
MAX_FPS = 50
#: The trail: the last sixth of the animation's time, in this many tints.
TRAIL_SHARE = 1.0 / 6.0
TRAIL_TINTS = (0.30, 0.50, 0.70, 0.85)   # share of the path colour (the rest white), old->new
ROUTE_TINT = 0.22
#: How long the last frame stays before the loop starts again (ms).
HOLD_MS = 1200
#: About this many pixels along the longer side of an animation at the default scale:
#: a GIF stores every frame, so it is drawn smaller than a still picture (about 1000).
GIF_PIXELS = 640


def gif_scale(shape: tuple[int, int]) -> int:
    """Pixels per cell of an animation of ``shape`` cells: about :data:`GIF_PIXELS`
    along the longer side, between 1 and 8."""
    return int(min(8, max(1, GIF_PIXELS // max(int(shape[0]), int(shape[1]), 1))))


@dataclass(frozen=True, eq=False)
class Animation:
    """What :func:`render_animation` drew.

    Attributes
    ----------
    frames:
        The frames, palette (``P``) images sharing one palette.
    times:
        The time each frame shows (the ``time`` of paths.csv, seconds).
    durations:
        How long each frame is shown (ms): ``1000 / fps`` to the 1/100 s that GIF
        stores, the last one :data:`HOLD_MS` longer.
    scale, layers, box, legend:
        As in :class:`~fluidplan.overlay.Overlay`.
    colors:
        The RGB a robot of each drawn path has in the frames, by path name.
    """

    frames: list
    times: np.ndarray
    durations: list[int]
    fps: int
    scale: int
    layers: tuple[str, ...]
    box: object
    legend: str
    colors: dict

    @property
    def size(self) -> tuple[int, int]:
        return self.frames[0].size


def _check_count(value, key: str, top: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not (
            1 <= value <= top):
        raise InputError(f"must be a whole number from 1 to {top}", key=key, value=value)
    return int(value)


def _times(tr) -> np.ndarray:
    """The time of each pose: the path's own, else one cell per second of arc length."""
    x, y = tr.x, tr.y
    t = tr.time
    if t is not None and t.size == x.size and np.all(np.isfinite(t)):
        return np.maximum.accumulate(t)
    if x.size < 2:
        return np.zeros(x.size)
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])


def pose_at(tr, times: np.ndarray, t: float) -> tuple[float, float, float]:
    """``(x, y, theta)`` of ``tr`` at time ``t`` (cells, degrees): linear between the poses
    around it, theta the short way round; at its start before, at its end after."""
    x, y = tr.x, tr.y
    th = _headings(tr)
    if x.size == 1 or t <= times[0]:
        return float(x[0]), float(y[0]), float(th[0])
    if t >= times[-1]:
        return float(x[-1]), float(y[-1]), float(th[-1])
    j = int(np.searchsorted(times, t, side="right")) - 1
    j = min(max(j, 0), x.size - 2)
    span = times[j + 1] - times[j]
    f = 0.0 if span <= 0 else (t - times[j]) / span
    dth = float(wrap_degrees(th[j + 1] - th[j]))
    return (float(x[j] + f * (x[j + 1] - x[j])), float(y[j] + f * (y[j + 1] - y[j])),
            float(th[j] + f * dth))


def _tint(rgb, share: float) -> tuple[int, int, int]:
    return tuple(int(round(share * c + (1.0 - share) * 255)) for c in rgb)


def _palette_image(base, extra: list[tuple[int, int, int]]):
    """``base`` quantised to the colours left after ``extra``, and the palette index of each
    of ``extra`` appended after them."""
    from PIL import Image

    room = 256 - len(extra)
    q = base.quantize(colors=room, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    used = q.getpalette()[:3 * room]
    n = len(used) // 3
    pal = used + [c for rgb in extra for c in rgb]
    pal += [0] * (768 - len(pal))
    index = {rgb: n + i for i, rgb in enumerate(extra)}
    # what is drawn in an extra colour (the legend's swatches) keeps it exactly
    rgb_px = np.asarray(base.convert("RGB"))
    idx = np.array(q, dtype=np.uint8)
    for rgb, i in index.items():
        idx[np.all(rgb_px == np.array(rgb, dtype=np.uint8), axis=2)] = i
    out = Image.fromarray(idx, "P")
    out.putpalette(pal)
    return out, index


def render_animation(potential, paths: Iterable = (), *, scale: int | None = None,
                     layers=None, color_scale: str = "auto", legend: str = "auto",
                     crop: bool = True, frames: int = DEFAULT_FRAMES, fps: int = DEFAULT_FPS,
                     radius: float = 0.0, contour_levels: int = 15,
                     arrow_spacing: float | None = None) -> Animation:
    """Animate every robot of ``paths`` moving by the time of its poses.

    Parameters
    ----------
    potential, paths, color_scale, legend, crop, contour_levels, arrow_spacing:
        As in :func:`~fluidplan.overlay.render_overlay`.
    layers:
        As there; ``None`` = :data:`GIF_LAYERS`.  The ``paths`` and ``robots``
        layers are what moves.
    scale:
        Pixels per cell; ``None`` = :func:`gif_scale` of the part drawn.
    frames:
        The number of frames, 1 to :data:`MAX_FRAMES`, evenly spread over the
        time from 0 to the latest arrival.
    fps:
        Frames per second of the playback, 1 to :data:`MAX_FPS`.
    radius:
        The radius (cells) of the robots without a shape: a disc of it, or a
        dot at 0.

    Raises
    ------
    InputError
        Keyed by the parameter at fault (``frames``, ``fps``, and those of
        :func:`~fluidplan.overlay.render_overlay`).
    """
    from PIL import Image, ImageDraw

    from . import crop_box, draw_base, legend_for, scene

    frames = _check_count(frames, "frames", MAX_FRAMES)
    fps = _check_count(fps, "fps", MAX_FPS)
    paths = list(paths)
    if scale is None:
        h, w = potential.grid.shape
        scale = gif_scale(crop_box(potential, paths).shape if crop else (h, w))
    sc = scene(potential, paths, scale, GIF_LAYERS if layers is None else layers, legend, crop,
               radius)
    k = sc.k
    img, cs, _ = draw_base(sc, color_scale, contour_levels, arrow_spacing)
    moving = sc.shows("paths", "robots")
    drawn = [(i, tr) for i, tr in enumerate(sc.traces)
             if moving and tr.reached and tr.x.size >= 1]
    lw = _line_width(k)
    d = ImageDraw.Draw(img)
    mask = Image.new("L", img.size, 0)
    dm = ImageDraw.Draw(mask)
    colours = {}
    for i, tr in drawn:
        colours[tr.name] = path_color(tr, i)
        pts = _to_px(tr.x, tr.y, k)
        if len(pts) >= 2:
            d.line(pts, fill=_tint(colours[tr.name], ROUTE_TINT), width=lw, joint="curve")
            dm.line(pts, fill=255, width=max(lw, int(2 * _body_radius(tr, k)) + 2))
    if moving:
        before = np.asarray(img).copy()
        draw_paths(d, sc.potential, [tr for tr in sc.traces if not tr.reached], k)
        marks = (np.asarray(mask) > 0) | np.any(np.asarray(img) != before, axis=2)
    else:
        marks = np.zeros((img.height, img.width), dtype=bool)
    blocks, spot = legend_for(sc, cs, legend, marks)
    where = "none"
    if spot == "below":
        img, where = add_below(img, blocks, None), "below"
    elif spot is not None:
        img, where = paste_inside(img, blocks, spot), "inside"
    extra = [HALO_RGB]
    for rgb in dict.fromkeys(colours.values()):
        extra += [rgb] + [_tint(rgb, s) for s in TRAIL_TINTS]
    extra = list(dict.fromkeys(extra))
    base, index = _palette_image(img, extra)
    times = [_times(tr) for _, tr in drawn]
    end = max((float(t[-1]) for t in times if t.size), default=0.0)
    at = np.linspace(0.0, end, frames) if frames > 1 else np.array([end])
    trail = TRAIL_SHARE * end
    out = []
    for t in at.tolist():
        frame = base.copy()
        fd = ImageDraw.Draw(frame)
        for (_, tr), tt in zip(drawn, times, strict=True):
            _draw_trail(fd, tr, tt, t, trail, k, lw, index, colours[tr.name])
        for (_, tr), tt in zip(drawn, times, strict=True):
            _draw_robot(fd, tr, tt, t, k, index, colours[tr.name])
        out.append(frame)
    durations = [10 * max(2, int(round(100.0 / fps)))] * len(out)   # GIF counts 1/100 s
    durations[-1] += HOLD_MS
    return Animation(out, at, durations, fps, k, sc.layers, sc.box, where, colours)


def _body_radius(tr, k: int) -> float:
    """The drawn robot's radius in pixels."""
    if tr.shape is not None:
        return float(tr.shape.circumradius) * k
    if tr.radius > 0:
        return tr.radius * k
    return max(4.0, 0.5 * k + 2.0)


def _draw_trail(d, tr, times, t, trail, k, lw, index, rgb) -> None:
    """The way ``tr`` went over ``[t - trail, t]`` in tints that fade with age."""
    if tr.x.size < 2 or trail <= 0 or t <= times[0]:
        return
    n = len(TRAIL_TINTS)
    for j, share in enumerate(TRAIL_TINTS):   # oldest (palest) first
        t0 = max(times[0], t - trail * (n - j) / n)
        t1 = max(times[0], t - trail * (n - j - 1) / n)
        if t1 <= t0:
            continue
        inner = (times > t0) & (times < t1)
        xs = [pose_at(tr, times, t0)[:2]] + list(zip(tr.x[inner], tr.y[inner], strict=True))
        xs.append(pose_at(tr, times, t1)[:2])
        pts = _to_px([p[0] for p in xs], [p[1] for p in xs], k)
        d.line(pts, fill=index[_tint(rgb, share)], width=max(2, lw + 1), joint="curve")


def _draw_robot(d, tr, times, t, k, index, rgb) -> None:
    """The robot of ``tr`` at time ``t``: footprint, disc or dot in its exact colour."""
    x, y, th = pose_at(tr, times, t)
    fill, edge = index[rgb], index[HALO_RGB]
    if tr.shape is not None:
        poly = polygon_at(np.asarray(tr.shape.outline(), dtype=np.float64), x, y, th)
        d.polygon(_to_px(poly[:, 0], poly[:, 1], k), fill=fill, outline=edge)
        return
    (cx, cy), = _to_px([x], [y], k)
    r = _body_radius(tr, k)
    d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=fill, outline=edge,
              width=1 if r < 6 else 2)
    if tr.radius > 0 and r >= 6:   # a disc shows its heading
        a = math.radians(th)
        d.line([(cx, cy), (cx + 0.9 * r * math.cos(a), cy - 0.9 * r * math.sin(a))],
               fill=edge, width=max(1, int(r // 6)))
