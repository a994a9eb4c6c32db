"""The layers of an overlay, bottom to top: map, potential, contours, flow, robots, paths.

The raster layers (map, potential, contours) paint a ``(H k, W k, 3)`` uint8
canvas in place; the vector layers (flow arrows, footprints, path lines and
markers) draw on the Pillow image made from it, and their number is bounded,
so a 2048 x 2048 map renders in seconds.  A grid point ``(x, y)`` (``x`` =
column, ``y`` = row, cell centres at integers) is drawn at pixel
``((x + 0.5) k, (y + 0.5) k)``.

A footprint is placed with :func:`fluidplan.core.shapes.footprint.polygon_at`, the
planner's own placement; it is imported here once, and the figure builder and
the tests take it from this module, so its move to ``core/shapes`` changes one
line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.flow import velocity
from ..core.grid import wrap_degrees
from ..core.shapes.footprint import polygon_at  # the overlay's one import of it
from .colour import (
    FREE_RGB,
    HALO_RGB,
    INFLATED,
    INFLATED_RGB,
    OCCUPIED_RGB,
    UNKNOWN_RGB,
    UNSOLVED_RGB,
    ColorScale,
    colormap,
    path_color,
)
from .raster import block_mean, hatch, smooth_field, upsample

__all__ = ["ColourField", "map_canvas", "colour_field", "draw_potential", "draw_contours",
           "draw_flow", "draw_robots", "draw_paths", "footprint_poses", "polygon_at"]


# -- pixels -----------------------------------------------------------------------------

def _to_px(x, y, k) -> list[tuple[float, float]]:
    xs = (np.asarray(x, dtype=np.float64) + 0.5) * k
    ys = (np.asarray(y, dtype=np.float64) + 0.5) * k
    return list(zip(xs.tolist(), ys.tolist(), strict=True))


def _line_width(k: int) -> int:
    return max(1, int(round(0.34 * k)))


# -- raster layers ----------------------------------------------------------------------

def map_canvas(state: np.ndarray, k: int, *, show: bool) -> np.ndarray:
    """The canvas at ``k`` pixels per cell: white, with the map's cells if ``show``.

    ``state`` holds 0 (free, white), 1 (occupied, near black), 2 (unknown,
    grey) and 3 (free, but within the robot's radius of a wall: light grey;
    see :func:`~fluidplan.overlay.on_map`) per cell.  Returns a C-contiguous
    ``(H k, W k, 3)`` uint8 array.
    """
    canvas = np.empty(state.shape + (3,), dtype=np.uint8)
    canvas[:] = FREE_RGB
    if show:
        canvas[state == 1] = OCCUPIED_RGB
        canvas[state == 2] = UNKNOWN_RGB
        canvas[state == INFLATED] = INFLATED_RGB
    return np.ascontiguousarray(upsample(canvas, k))


@dataclass(frozen=True, eq=False)
class ColourField:
    """phi as colour positions at every pixel, shared by the potential and contour layers.

    Attributes
    ----------
    scale:
        The :class:`~fluidplan.overlay.colour.ColorScale` from phi to [0, 1].
    t:
        ``(H k, W k)`` float32 colour positions, bilinear between cell centres.
    solved:
        ``(H k, W k)`` bool: the pixels of solved cells.
    """

    scale: ColorScale
    t: np.ndarray
    solved: np.ndarray


def colour_field(phi: np.ndarray, solved: np.ndarray, scale: ColorScale, k: int) -> ColourField:
    """phi on the solved cells through ``scale``, at ``k`` pixels per cell."""
    t_cells = np.where(solved, scale(np.where(solved, phi, scale.lo)), np.nan)
    return ColourField(scale, smooth_field(t_cells, solved, k), upsample(solved, k))


def draw_potential(canvas: np.ndarray, field: ColourField, unsolved: np.ndarray,
                   k: int) -> None:
    """phi in the colour map on the solved pixels; ``unsolved`` free cells hatched in red."""
    canvas[field.solved] = colormap(field.t[field.solved])
    if unsolved.any():
        un_px = upsample(unsolved, k)
        stripes = hatch(canvas.shape[:2], max(4, k))
        canvas[un_px & stripes] = UNSOLVED_RGB[1]
        canvas[un_px & ~stripes] = UNSOLVED_RGB[0]


def draw_contours(canvas: np.ndarray, field: ColourField, levels: int, k: int, *,
                  over_potential: bool) -> None:
    """Equipotential lines (Fig. 2): where phi, in ``levels`` equal colour steps, changes.

    Over the potential a line darkens bright colours and lightens dark ones,
    so it shows on every part of the map; alone, a line takes the colour of
    its level, as in Fig. 2.  From 6 pixels per cell up lines are 2 pixels wide.
    """
    levels = max(2, int(levels))
    t, solved_px = field.t, field.solved
    q = np.minimum(np.floor(t * levels), levels - 1).astype(np.int16)
    edge = np.zeros(t.shape, dtype=bool)
    edge[:, :-1] |= (q[:, :-1] != q[:, 1:]) & solved_px[:, 1:]
    edge[:-1, :] |= (q[:-1, :] != q[1:, :]) & solved_px[1:, :]
    edge &= solved_px
    if k >= 6:
        from scipy import ndimage

        edge = ndimage.binary_dilation(edge, structure=np.ones((2, 2), dtype=bool))
        edge &= solved_px
    if over_potential:
        px = canvas[edge].astype(np.float32)
        lum = px @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
        dark = (lum > 110)[:, None]
        out = np.where(dark, px * 0.25, px + (255 - px) * 0.55)
        canvas[edge] = np.rint(out).astype(np.uint8)
    else:
        canvas[edge] = colormap(np.clip(np.floor(t[edge] * levels) / (levels - 1), 0, 1) * 0.9)


# -- flow arrows ------------------------------------------------------------------------

def draw_flow(img, phi, solved, k, spacing_px, *, light: bool) -> int:
    """Arrows of the velocity ``-grad phi`` (Eqs. 4 and 12), one per block of cells (Fig. 1).

    Each arrow follows its block's mean velocity (:func:`fluidplan.core.flow.velocity`
    over the solved cells), its length growing with the square root of the
    speed, so the order of the speeds shows without the fast cells at a sink
    hiding all the others.  Blocks are about ``spacing_px`` pixels (default
    28) and widened to draw at most about 6000 arrows.  ``light`` draws white
    arrows with a dark outline (over the potential).  Returns the number drawn.
    """
    from PIL import ImageDraw

    h, w = phi.shape
    target = 28.0 if spacing_px is None else max(2.0, float(spacing_px))
    kb = max(1, int(round(target / k)))
    kb = max(kb, int(math.ceil(math.sqrt(h * w / 6000.0))))
    u, v = velocity(phi)
    weight = solved.astype(np.float64)
    ub, vb = block_mean(u, weight, kb), block_mean(v, weight, kb)
    bh, bw = ub.shape
    # the arrow of a block sits at its centre, and only over a solved cell
    cr = np.minimum(np.arange(bh) * kb + kb // 2, h - 1)
    cc = np.minimum(np.arange(bw) * kb + kb // 2, w - 1)
    on = solved[np.ix_(cr, cc)]
    mag = np.hypot(ub, vb)
    good = on & (mag > 0)
    if not good.any():
        return 0
    # length grows with the square root of the speed, up to the 95th percentile: the
    # order of the magnitudes shows without the fast cells at a sink hiding the rest
    ref = float(np.quantile(mag[good], 0.95))
    ref = ref if ref > 0 else float(mag[good].max())
    cell_px = kb * k
    length = np.sqrt(np.minimum(mag / ref, 1.0)) * 0.85 * cell_px
    cy = (np.arange(bh) * kb + kb / 2.0) * k
    cx = (np.arange(bw) * kb + kb / 2.0) * k
    fg = (250, 250, 250) if light else (20, 20, 20)
    bg = (20, 20, 20) if light else None
    d = ImageDraw.Draw(img)
    width = 1 if cell_px < 36 else 2
    rows, cols = np.nonzero(good)
    drawn = 0
    for i, j in zip(rows.tolist(), cols.tolist(), strict=True):
        L = float(length[i, j])
        x0, y0 = float(cx[j]), float(cy[i])
        if L < 3.0:
            continue  # too slow to show a direction
        ux, uy = ub[i, j] / mag[i, j], vb[i, j] / mag[i, j]
        tail = (x0 - ux * L / 2, y0 - uy * L / 2)
        tip = (x0 + ux * L / 2, y0 + uy * L / 2)
        head = min(max(2.5, 0.38 * L), 0.3 * cell_px + 2)
        base = (tip[0] - ux * head, tip[1] - uy * head)
        half = 0.45 * head
        tri = [tip, (base[0] - uy * half, base[1] + ux * half),
               (base[0] + uy * half, base[1] - ux * half)]
        if bg is not None:
            d.line([tail, base], fill=bg, width=width + 2)
        d.line([tail, base], fill=fg, width=width)
        d.polygon(tri, fill=fg, outline=bg)
        drawn += 1
    return drawn


# -- robots -----------------------------------------------------------------------------

def footprint_poses(x, y, theta, spacing: float, max_count: int = 60) -> np.ndarray:
    """Poses ``(x, y, theta)`` about ``spacing`` cells of arc length apart along a path.

    The first and the last pose are always included.  Between two poses the
    position moves on the straight segment and theta turns the short way
    round, in proportion (so a long straight move shows several footprints, a
    turn on the spot none in between).  At most ``max_count`` poses: the
    spacing widens on long paths.  Returns an ``(n, 3)`` array.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    th = np.asarray(theta, dtype=np.float64)
    n = x.size
    if n == 0:
        return np.zeros((0, 3))
    if n == 1:
        return np.array([[x[0], y[0], th[0]]])
    seg = np.hypot(np.diff(x), np.diff(y))
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    spacing = max(float(spacing), total / max(max_count - 1, 1), 1e-9)
    count = int(math.floor(total / spacing + 1e-9))
    s = np.arange(count + 1) * spacing
    if total - s[-1] < 0.5 * spacing and s.size > 1:
        s = s[:-1]  # no footprint crowding the last one
    s = np.concatenate([s, [total]])
    # the segment each sample falls in (the last one that starts at or before it)
    i = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, n - 2)
    f = np.where(seg[i] > 0, (s - arc[i]) / np.where(seg[i] > 0, seg[i], 1.0), 1.0)
    f = np.clip(f, 0.0, 1.0)
    dth = wrap_degrees(th[i + 1] - th[i])
    out = np.stack([x[i] + f * (x[i + 1] - x[i]), y[i] + f * (y[i + 1] - y[i]),
                    th[i] + f * dth], axis=1)
    out[0] = (x[0], y[0], th[0])
    out[-1] = (x[-1], y[-1], th[-1])
    return out


def _headings(tr) -> np.ndarray:
    x = np.asarray(tr.x, dtype=np.float64)
    y = np.asarray(tr.y, dtype=np.float64)
    theta = getattr(tr, "theta", None)
    th = (np.full(x.size, np.nan) if theta is None
          else np.asarray(theta, dtype=np.float64).reshape(-1))
    if th.size != x.size:
        th = np.full(x.size, np.nan)
    if np.isnan(th).any() and x.size >= 2:
        dx, dy = np.diff(x), np.diff(y)
        mov = np.degrees(np.arctan2(-dy, dx))
        mov = np.concatenate([mov, mov[-1:]])
        th = np.where(np.isnan(th), mov, th)
    return np.nan_to_num(th, nan=0.0)


def draw_robots(img, traces, k, spacing):
    """The footprints of shaped robots along their paths (Figs. 19-20), translucent.

    Poses are :func:`footprint_poses` about ``spacing`` cells apart (default
    1.2 x the footprint's circumradius), at most 60 per path and about 4000
    in all; the first and last are drawn darker.  Returns ``(image, count)``.
    """
    from PIL import Image, ImageDraw

    shaped = [(i, tr) for i, tr in enumerate(traces)
              if getattr(tr, "shape", None) is not None and np.asarray(tr.x).size]
    if not shaped:
        return img, 0
    layer = Image.new("RGBA", img.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(layer)
    per_path = max(2, min(60, 4000 // len(shaped)))
    width = max(1, k // 4)
    drawn = 0
    for i, tr in shaped:
        outline = np.asarray(tr.shape.outline(), dtype=np.float64)
        x = np.asarray(tr.x, dtype=np.float64)
        y = np.asarray(tr.y, dtype=np.float64)
        theta = _headings(tr)
        radius = float(np.max(np.hypot(outline[:, 0], outline[:, 1])))
        step = spacing if spacing is not None else 1.2 * radius
        poses = footprint_poses(x, y, theta, max(step, 0.5), per_path)
        drawn += len(poses)
        r, g, b = path_color(tr, i)
        for n, (px_, py_, th_) in enumerate(poses.tolist()):
            poly = polygon_at(outline, px_, py_, th_)
            pts = _to_px(poly[:, 0], poly[:, 1], k)
            end = n in (0, len(poses) - 1)
            d.polygon(pts, fill=(r, g, b, 120 if end else 45))
            d.line(pts + pts[:1], fill=(*HALO_RGB, 255), width=width + (2 if k >= 4 else 0))
            d.line(pts + pts[:1], fill=(r, g, b, 255), width=width)
    out = Image.alpha_composite(img.convert("RGBA"), layer)
    return out.convert("RGB"), drawn

# -- paths ------------------------------------------------------------------------------

def draw_paths(d, potential, traces, k) -> None:
    """Each reached path in its colour over a dark halo, with its start and the end markers.

    A start is a filled dot (none beyond 500 paths), an unreached start a
    cross; the goal (sink S-) is a target ring and, in the point model, each
    source (S+) a ring with a plus.  ``d`` is a :class:`PIL.ImageDraw.ImageDraw`.
    """
    lw = _line_width(k)
    halo = k >= 3
    many = len(traces) > 500
    for i, tr in enumerate(traces):
        x = np.asarray(tr.x, dtype=np.float64)
        y = np.asarray(tr.y, dtype=np.float64)
        if x.size < 2 or not getattr(tr, "reached", True):
            continue
        pts = _to_px(x, y, k)
        if halo:
            d.line(pts, fill=HALO_RGB, width=lw + 2, joint="curve")
        d.line(pts, fill=path_color(tr, i), width=lw, joint="curve")
    r = max(2.0, 1.1 * lw + 1.5)
    for i, tr in enumerate(traces):
        x = np.asarray(tr.x, dtype=np.float64)
        if x.size == 0:
            start = getattr(tr, "start", None)
            if start is None:
                continue
            sx, sy = _to_px([start[0]], [start[1]], k)[0]
        else:
            sx, sy = _to_px(x[:1], np.asarray(tr.y, dtype=np.float64)[:1], k)[0]
        if not getattr(tr, "reached", True):
            c = max(3.0, r + 1)
            for dx in (-c, c):
                d.line([(sx - c, sy - dx), (sx + c, sy + dx)], fill=HALO_RGB, width=lw + 2)
                d.line([(sx - c, sy - dx), (sx + c, sy + dx)], fill=(255, 40, 40), width=lw)
        elif not many:
            d.ellipse([sx - r, sy - r, sx + r, sy + r], fill=path_color(tr, i),
                      outline=HALO_RGB, width=1)
    # the goal (S-) and, in the point model, the sources (S+)
    R = max(3.0, 1.8 * lw + 2.5)
    for s in getattr(potential, "sinks", ()):
        gx, gy = _to_px([s.x], [s.y], k)[0]
        d.ellipse([gx - R, gy - R, gx + R, gy + R], fill=(255, 255, 255), outline=HALO_RGB,
                  width=max(1, lw))
        q = max(1.0, R * 0.4)
        d.ellipse([gx - q, gy - q, gx + q, gy + q], fill=HALO_RGB)
    if getattr(potential, "source_model", "") == "point":
        for s in getattr(potential, "sources", ()):
            sx, sy = _to_px([s.x], [s.y], k)[0]
            d.ellipse([sx - R, sy - R, sx + R, sy + R], fill=(255, 255, 255),
                      outline=HALO_RGB, width=max(1, lw))
            q = R * 0.6
            d.line([(sx - q, sy), (sx + q, sy)], fill=HALO_RGB, width=max(1, lw))
            d.line([(sx, sy - q), (sx, sy + q)], fill=HALO_RGB, width=max(1, lw))
