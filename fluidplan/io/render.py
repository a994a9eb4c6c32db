"""Overlay images of a potential and its paths, drawn with Pillow (no GUI, no display).

Layers, drawn bottom to top in this order whatever order they are asked in (only
the footprints go under the path lines):

``map``
    free (white), occupied (near black) and unknown (grey) cells.
``potential``
    phi on the solved cells in a perceptually uniform, viridis-like colour map
    (dark at the sink, bright far from it: the seed's Fig. 2 shading), on a
    linear, log or rank scale (:func:`color_scale`); free cells that were not
    solved (a free region without a sink) are hatched in red; a colour bar
    says what the colours mean.
``contours``
    equipotential lines (Fig. 2): where phi, quantised into equal steps of the
    colour scale, changes between neighbouring pixels.  A monotone scale keeps
    level sets, so the lines are true equipotentials on any scale.
``flow``
    arrows of the velocity ``-grad phi`` (Eqs. 4 and 12) on a sparse lattice
    (Fig. 1): one arrow per block of cells, along the block's mean velocity,
    its length growing with the square root of the speed (the order of the
    speeds shows without the fast cells at a sink hiding all the others).
``paths``
    each path in its own colour over a dark halo, its start a filled dot, an
    unreached start a cross; the goal (sink S-) a target ring, point sources
    (S+) a plus.
``robots``
    the footprint of shaped robots along their paths every few poses
    (Figs. 19-20), below the path lines.

A legend (the colour bar, the unsolved hatch, the names of up to eight paths)
goes in the map's emptiest corner when it fits there without hiding a path or
the goal, or in a strip below the map on request (``legend="below"``).

Pixel geometry: at ``scale`` K pixels per cell, cell ``(row, col)`` covers
pixels ``[row K, (row + 1) K) x [col K, (col + 1) K)``; a grid point ``(x, y)``
(``x`` = column, ``y`` = row, cell centres at integers) is drawn at pixel
``((x + 0.5) K, (y + 0.5) K)``.  Everything is vectorised with numpy except
the vector marks (arrows, paths, footprints), whose number is bounded, so a
2048 x 2048 map renders in seconds.  The same inputs give the same pixels and
:func:`save_png` writes them with fixed options: the same bytes every time.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..core.flow import velocity
from ..errors import InputError
from .atomic import atomic_write

__all__ = [
    "LAYERS", "DEFAULT_LAYERS", "SCALES", "Trace", "ColorScale", "parse_layers",
    "auto_scale", "color_scale", "colormap", "footprint", "footprint_poses",
    "render_overlay", "add_caption", "save_png", "load_traces", "MAX_PIXELS",
]

#: Every layer, in drawing order.
LAYERS = ("map", "potential", "contours", "flow", "paths", "robots")
#: What an overlay shows unless asked otherwise (SPEC: the map with the potential,
#: contours, flow arrows, every path and the footprints of shaped robots).
DEFAULT_LAYERS = LAYERS
#: Colour scales of the potential layer.
SCALES = ("auto", "linear", "log", "rank")
#: The largest image we agree to draw (pixels): 16384 x 16384.
MAX_PIXELS = 1 << 28

# -- colours ----------------------------------------------------------------------------

#: Nine evenly spaced stops of matplotlib's viridis (perceptually uniform, colour-blind
#: safe, monotone in lightness); interpolated to 256 entries below.
_VIRIDIS_STOPS = np.array([
    (0x44, 0x01, 0x54), (0x47, 0x2D, 0x7B), (0x3B, 0x52, 0x8B), (0x2C, 0x72, 0x8E),
    (0x21, 0x91, 0x8C), (0x28, 0xAE, 0x80), (0x5E, 0xC9, 0x62), (0xAD, 0xDC, 0x30),
    (0xFD, 0xE7, 0x25)], dtype=np.float64)
_LUT = np.stack([np.interp(np.linspace(0, 1, 256), np.linspace(0, 1, len(_VIRIDIS_STOPS)),
                           _VIRIDIS_STOPS[:, k]) for k in range(3)], axis=1)
LUT = np.rint(_LUT).astype(np.uint8)
LUT.setflags(write=False)

FREE_RGB = (255, 255, 255)
OCCUPIED_RGB = (46, 46, 52)
UNKNOWN_RGB = (158, 158, 170)
#: Unsolved free cells: diagonal stripes of these two colours.
UNSOLVED_RGB = ((250, 228, 228), (222, 120, 120))
HALO_RGB = (25, 25, 25)
#: Path colours: saturated, none of them pale (a thin path at 1-2 pixels per cell is
#: drawn without its dark halo and must still show on white), none in viridis's
#: yellow-green; each is drawn over a dark halo from 3 pixels per cell up.
PALETTE = ((255, 40, 40), (255, 140, 0), (225, 0, 225), (0, 150, 255), (255, 90, 170),
           (150, 0, 0), (175, 95, 0), (140, 60, 255), (205, 0, 85), (0, 90, 200))


def colormap(t: np.ndarray) -> np.ndarray:
    """``t`` in [0, 1] (NaN drawn as 0) -> ``uint8`` RGB of shape ``t.shape + (3,)``."""
    t = np.asarray(t)
    t = np.nan_to_num(t.astype(np.float32, copy=False), nan=0.0)
    idx = (np.clip(t, 0.0, 1.0) * np.float32(255) + np.float32(0.5)).astype(np.uint8)
    return LUT[idx]


# -- inputs -----------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Trace:
    """A path to draw: grid-frame poses (``x`` = column, ``y`` = row, cells) and a name.

    What :func:`render_overlay` reads from a path; a planner's
    :class:`~fluidplan.core.descent.Path` has the same attributes.  ``theta``
    is in degrees, counter-clockwise on screen (``None``: from the motion);
    ``shape`` a :class:`~fluidplan.core.problem.Shape` in cells or ``None``;
    ``color`` an RGB triple or ``None`` for the palette's next colour.
    """

    name: str
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray | None = None
    shape: object = None
    status: str = "reached"
    color: tuple[int, int, int] | None = None

    @property
    def reached(self) -> bool:
        return self.status == "reached"


def parse_layers(layers) -> tuple[str, ...]:
    """Layer names from ``"map,paths"``, a sequence of names, ``"all"`` or ``None``.

    Returns them in drawing order; raises :class:`InputError` (key ``--layers``)
    naming an unknown layer.
    """
    if layers is None:
        return DEFAULT_LAYERS
    items = layers.split(",") if isinstance(layers, str) else list(layers)
    names = []
    for item in items:
        name = str(item).strip().lower()
        if not name:
            continue
        if name == "all":
            names.extend(LAYERS)
        elif name not in LAYERS:
            raise InputError(f"unknown layer {name!r}; choose from {', '.join(LAYERS)} "
                             "(comma-separated) or all", key="--layers", value=str(item))
        else:
            names.append(name)
    if not names:
        raise InputError(f"no layer given; choose from {', '.join(LAYERS)}", key="--layers",
                         value=layers if isinstance(layers, str) else list(items))
    return tuple(n for n in LAYERS if n in names)


def auto_scale(shape: tuple[int, int]) -> int:
    """Pixels per cell for a map of ``shape``: about 1000 pixels along the longer side,
    between 1 and 8."""
    return int(min(8, max(1, 1000 // max(int(shape[0]), int(shape[1]), 1))))


def _check_scale(scale, shape) -> int:
    if scale is None:
        return auto_scale(shape)
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 1:
        raise InputError("must be a whole number of pixels per cell, at least 1",
                         key="--scale", value=scale)
    scale = int(scale)
    pixels = shape[0] * shape[1] * scale * scale
    if pixels > MAX_PIXELS:
        raise InputError(f"a {shape[1]} x {shape[0]} map at {scale} pixels per cell makes a "
                         f"{shape[1] * scale} x {shape[0] * scale} image, more than "
                         f"{MAX_PIXELS:,} pixels; use a smaller --scale",
                         key="--scale", value=scale)
    return scale


# -- the colour scale -------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class ColorScale:
    """A monotone map from phi to [0, 1]: ``linear``, ``log`` or ``rank``.

    ``log`` is ``log1p((phi - lo) / eps) / log1p((hi - lo) / eps)``: it spreads
    the low values (near the sink, where the distributed model's phi changes
    by orders of magnitude) and keeps the order.  ``rank`` is the empirical
    distribution of phi over the solved cells (histogram equalisation): every
    colour covers the same area.
    """

    kind: str
    lo: float
    hi: float
    eps: float = 1.0
    values: np.ndarray | None = None  # sorted phi (rank scale only)

    def __call__(self, phi) -> np.ndarray:
        phi = np.asarray(phi, dtype=np.float64)
        span = self.hi - self.lo
        if span <= 0:
            return np.where(np.isfinite(phi), 0.5, np.nan)
        if self.kind == "linear":
            t = (phi - self.lo) / span
        elif self.kind == "log":
            d = np.maximum(phi - self.lo, 0.0)
            t = np.log1p(d / self.eps) / math.log1p(span / self.eps)
        else:
            v = self.values
            flat = np.nan_to_num(phi.ravel(), nan=self.lo)
            # mid-rank of each value (ties share one colour); sorted queries search fast
            order = np.argsort(flat, kind="stable")
            q = flat[order]
            mid = (np.searchsorted(v, q, side="left")
                   + np.searchsorted(v, q, side="right")) / (2.0 * v.size)
            t = np.empty(flat.size)
            t[order] = mid
            t = t.reshape(phi.shape)
            t0 = (np.searchsorted(v, v[0], "right")) / (2.0 * v.size)
            t1 = (v.size + np.searchsorted(v, v[-1], "left")) / (2.0 * v.size)
            t = (t - t0) / max(t1 - t0, 1e-300)
            t = np.where(np.isfinite(phi), t, np.nan)
        return np.clip(t, 0.0, 1.0)

    def inverse(self, t) -> np.ndarray:
        """The phi of colour position ``t`` (for colour-bar labels)."""
        t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
        span = self.hi - self.lo
        if self.kind == "linear" or span <= 0:
            return self.lo + t * span
        if self.kind == "log":
            return self.lo + self.eps * np.expm1(t * math.log1p(span / self.eps))
        return np.quantile(self.values, t)

    @property
    def label(self) -> str:
        return "phi" if self.kind == "linear" else f"phi ({self.kind} scale)"


def _spread(t: np.ndarray) -> float:
    """How much of the colour range the middle 80% of the cells use."""
    q10, q90 = np.quantile(t, [0.1, 0.9])
    return float(q90 - q10)


def _entropy_bits(t: np.ndarray) -> float:
    """Entropy of the 256-colour histogram of ``t`` (8 bits: every colour equally used)."""
    hist = np.bincount(np.clip(np.rint(t * 255), 0, 255).astype(np.intp), minlength=256)
    p = hist[hist > 0] / t.size
    return float(-(p * np.log2(p)).sum())


def _readable(t: np.ndarray) -> bool:
    return _spread(t) >= 0.45 and _entropy_bits(t) >= 5.0


def color_scale(values: np.ndarray, kind: str = "auto") -> ColorScale:
    """The colour scale for the solved values ``values`` of phi.

    ``auto`` takes the first of linear, log and rank under which the middle
    80% of the cells span at least 45% of the colours and the cells use at
    least 32 colours' worth (5 bits of histogram entropy): a linear scale
    where it shows the whole map, log when a few cells (next to the sink or
    a point source) hold most of phi's range, rank when neither does.
    """
    if kind not in SCALES:
        raise InputError(f"must be one of {', '.join(SCALES)}", key="color_scale", value=kind)
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return ColorScale("linear", 0.0, 1.0)
    lo, hi = float(v.min()), float(v.max())
    span = hi - lo
    if span <= 0 or not math.isfinite(span):
        return ColorScale("linear", lo, hi)
    d = v - lo
    pos = d[d > 0]
    eps = max(float(np.quantile(pos, 0.01)) if pos.size else span, span * 1e-9)
    lin = ColorScale("linear", lo, hi)
    log = ColorScale("log", lo, hi, eps=eps)
    if kind == "linear":
        return lin
    if kind == "log":
        return log
    rank = ColorScale("rank", lo, hi, values=np.sort(v))
    if kind == "rank":
        return rank
    # subsample (deterministically) to keep the choice cheap on huge maps
    sample = v[:: max(1, v.size // 200_000)]
    if _readable(lin(sample)):
        return lin
    if _readable(log(sample)):
        return log
    return rank


_make_scale = color_scale


# -- flow -------------------------------------------------------------------------------

def _block_mean(a: np.ndarray, weight: np.ndarray, k: int) -> np.ndarray:
    h, w = a.shape
    bh, bw = -(-h // k), -(-w // k)
    pa = np.zeros((bh * k, bw * k))
    pw = np.zeros((bh * k, bw * k))
    pa[:h, :w] = a * weight
    pw[:h, :w] = weight
    s = pa.reshape(bh, k, bw, k).sum(axis=(1, 3))
    n = pw.reshape(bh, k, bw, k).sum(axis=(1, 3))
    return s / np.maximum(n, 1)


# -- robots -----------------------------------------------------------------------------

def footprint(outline: np.ndarray, x: float, y: float, theta_deg: float) -> np.ndarray:
    """A body-frame polygon placed at pose ``(x, y, theta)`` in grid coordinates.

    Body ``x`` points along the heading, body ``y`` to the robot's left; theta
    is counter-clockwise *on screen*, where rows grow downwards.  The heading
    on the grid is therefore ``(cos t, -sin t)`` (theta = 90 points toward row
    0) and the left ``(-sin t, -cos t)`` (at theta = 0, toward row 0), so body
    ``(bx, by)`` goes to ``(x + bx cos t - by sin t, y - bx sin t - by cos t)``.
    Returns ``(n, 2)`` columns ``(col, row)``.
    """
    pts = np.asarray(outline, dtype=np.float64)
    t = math.radians(float(theta_deg))
    c, s = math.cos(t), math.sin(t)
    bx, by = pts[:, 0], pts[:, 1]
    return np.stack([x + bx * c - by * s, y - bx * s - by * c], axis=1)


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
    dth = (th[i + 1] - th[i] + 180.0) % 360.0 - 180.0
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


# -- drawing helpers --------------------------------------------------------------------

def _upsample(a: np.ndarray, k: int) -> np.ndarray:
    if k == 1:
        return a
    return np.repeat(np.repeat(a, k, axis=0), k, axis=1)


def _interp_axis(a: np.ndarray, k: int, axis: int) -> np.ndarray:
    """Linear interpolation from cell centres to the centres of ``k`` pixels per cell."""
    n = a.shape[axis]
    if n == 1:
        return np.repeat(a, k, axis=axis)
    u = (np.arange(n * k, dtype=np.float64) + 0.5) / k - 0.5
    i0 = np.clip(np.floor(u).astype(np.intp), 0, n - 2)
    f = np.clip(u - i0, 0.0, 1.0).astype(np.float32)
    shape = [1, 1]
    shape[axis] = n * k
    f = f.reshape(shape)
    return np.take(a, i0, axis=axis) * (1 - f) + np.take(a, i0 + 1, axis=axis) * f


def _fill_nearest(t: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """``t`` with every unsolved cell given the value of its nearest solved cell."""
    if ok.all():
        return t
    from scipy import ndimage

    idx = ndimage.distance_transform_edt(~ok, return_distances=False, return_indices=True)
    return t[idx[0], idx[1]]


def _smooth_field(t_cells: np.ndarray, ok: np.ndarray, k: int) -> np.ndarray:
    """``t`` at every pixel: bilinear between cell centres (float32)."""
    t = np.where(ok, t_cells, 0.0).astype(np.float32)
    if k == 1:
        return t  # one pixel per cell: nothing to interpolate, unsolved pixels are masked
    t = _fill_nearest(t, ok)
    return _interp_axis(_interp_axis(t, k, 1), k, 0)


def _hatch(shape: tuple[int, int], period: int) -> np.ndarray:
    yy, xx = np.indices(shape)
    return ((xx + yy) // max(1, period // 2)) % 2 == 0


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError, ImportError, AttributeError):  # no FreeType: bitmap font
        return ImageFont.load_default()


def _font_size(W: int, H: int) -> int:
    return int(np.clip(min(W, H) // 50, 11, 22))


def _fmt(v: float) -> str:
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e4:
        return f"{v:.3g}"
    return f"{v:.2e}"


# -- the overlay ------------------------------------------------------------------------

def render_overlay(potential, paths: Iterable = (), *, scale: int | None = None,
                   layers=None, color_scale: str = "auto", legend: str = "auto",
                   caption: str | None = None, contour_levels: int = 15,
                   arrow_spacing: float | None = None,
                   footprint_spacing: float | None = None, info: dict | None = None):
    """Draw a potential and its paths; returns an RGB :class:`PIL.Image.Image`.

    Parameters
    ----------
    potential:
        A solved potential (``.phi``, ``.grid``, ``.sinks``, ``.sources``,
        ``.source_model``), e.g. :class:`fluidplan.api.Potential`.
    paths:
        Planner paths or :class:`Trace` objects (grid frame).
    scale:
        Pixels per cell, an integer >= 1; ``None`` = :func:`auto_scale`.  The
        map part of the image is exactly ``(W K) x (H K)`` pixels.
    layers:
        Names from :data:`LAYERS` (or ``"a,b"``); ``None`` = all of them.
    color_scale:
        ``auto``, ``linear``, ``log`` or ``rank`` (see :func:`color_scale`).
    legend:
        ``auto`` (inside the map, in its emptiest corner, when it fits and
        hides no path and no goal), ``inside`` (in that corner whatever it
        hides), ``below`` (in a strip added under the map, which makes the
        image taller), or ``none``.
    caption:
        Text for a strip below the map (wrapped to its width); the image
        grows taller by the strip.
    contour_levels:
        Number of equal steps of the colour scale between contours.
    arrow_spacing:
        Pixels between flow arrows (default about 28; widened so that at most
        about 6000 arrows are drawn).  An arrow's length grows with the square
        root of the mean speed of its block of cells.
    footprint_spacing:
        Cells of arc length between drawn footprints (default: 1.2 x the
        footprint's circumradius; at most 60 per path, 4000 in all).
    info:
        If a dict, filled with what was drawn: ``scale``, ``layers``,
        ``color_scale`` (the kind used, or ``None``), ``arrows``, ``footprints``.
    """
    from PIL import Image, ImageDraw

    names = parse_layers(layers)
    if legend not in ("auto", "inside", "below", "none"):
        raise InputError("must be auto, inside, below or none", key="legend", value=legend)
    grid = potential.grid
    h, w = grid.shape
    k = _check_scale(scale, (h, w))
    phi = np.asarray(potential.phi, dtype=np.float64)
    solved = np.isfinite(phi)
    state = np.asarray(grid.state)
    free = np.asarray(grid.free)
    traces = [p for p in paths]
    H, W = h * k, w * k

    canvas = np.empty((h, w, 3), dtype=np.uint8)
    canvas[:] = FREE_RGB
    if "map" in names:
        canvas[state == 1] = OCCUPIED_RGB
        canvas[state == 2] = UNKNOWN_RGB
    canvas = np.ascontiguousarray(_upsample(canvas, k))

    cs = None
    want_t = "potential" in names or "contours" in names
    if want_t:
        cs = _make_scale(phi[solved], color_scale)
        t_cells = np.where(solved, cs(np.where(solved, phi, cs.lo)), np.nan)
        t_px = _smooth_field(t_cells, solved, k)
        solved_px = _upsample(solved, k)
    if "potential" in names:
        canvas[solved_px] = colormap(t_px[solved_px])
        unsolved = free & ~solved
        if unsolved.any():
            un_px = _upsample(unsolved, k)
            stripes = _hatch((H, W), max(4, k))
            canvas[un_px & stripes] = UNSOLVED_RGB[1]
            canvas[un_px & ~stripes] = UNSOLVED_RGB[0]
    if "contours" in names:
        levels = max(2, int(contour_levels))
        q = np.minimum(np.floor(t_px * levels), levels - 1).astype(np.int16)
        edge = np.zeros((H, W), dtype=bool)
        edge[:, :-1] |= (q[:, :-1] != q[:, 1:]) & solved_px[:, 1:]
        edge[:-1, :] |= (q[:-1, :] != q[1:, :]) & solved_px[1:, :]
        edge &= solved_px
        if k >= 6:
            from scipy import ndimage

            edge = ndimage.binary_dilation(edge, structure=np.ones((2, 2), dtype=bool))
            edge &= solved_px
        if "potential" in names:
            # darken bright colours, lighten dark ones: visible on every part of the map
            px = canvas[edge].astype(np.float32)
            lum = px @ np.array([0.299, 0.587, 0.114], dtype=np.float32)
            dark = (lum > 110)[:, None]
            out = np.where(dark, px * 0.25, px + (255 - px) * 0.55)
            canvas[edge] = np.rint(out).astype(np.uint8)
        else:
            # contour lines alone take the colour of their level, as in Fig. 2
            canvas[edge] = colormap(np.clip(np.floor(t_px[edge] * levels) / (levels - 1),
                                            0, 1) * 0.9)

    img = Image.fromarray(canvas, "RGB")
    arrows = footprints = 0
    if "flow" in names:
        arrows = _draw_flow(img, phi, solved, k, arrow_spacing, light="potential" in names)
    if "robots" in names:
        img, footprints = _draw_robots(img, traces, k, footprint_spacing)
    if "paths" in names:
        _draw_paths(ImageDraw.Draw(img), potential, traces, k)

    below = []
    if legend != "none":
        blocks = _legend_blocks(cs,
                                bool("potential" in names and (free & ~solved).any()),
                                traces if "paths" in names else [], (W, H))
        if legend == "below":
            below = blocks
        elif blocks:
            busy = _busy_cells(free, traces if "paths" in names or "robots" in names else [],
                               potential)
            img = _legend_inside(img, blocks, busy, k, force=legend == "inside")
    if below or caption:
        img = _legend_below(img, below, caption)
    if info is not None:
        info.update({"scale": k, "layers": list(names),
                     "color_scale": None if cs is None else cs.kind, "arrows": arrows,
                     "footprints": footprints})
    return img


def _draw_flow(img, phi, solved, k, spacing_px, *, light: bool) -> int:
    from PIL import ImageDraw

    h, w = phi.shape
    target = 28.0 if spacing_px is None else max(2.0, float(spacing_px))
    kb = max(1, int(round(target / k)))
    kb = max(kb, int(math.ceil(math.sqrt(h * w / 6000.0))))
    u, v = velocity(phi)
    weight = solved.astype(np.float64)
    ub, vb = _block_mean(u, weight, kb), _block_mean(v, weight, kb)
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


def _color_of(tr, i: int) -> tuple[int, int, int]:
    c = getattr(tr, "color", None)
    return tuple(int(v) for v in c) if c is not None else PALETTE[i % len(PALETTE)]


def _to_px(x, y, k) -> list[tuple[float, float]]:
    xs = (np.asarray(x, dtype=np.float64) + 0.5) * k
    ys = (np.asarray(y, dtype=np.float64) + 0.5) * k
    return list(zip(xs.tolist(), ys.tolist(), strict=True))


def _line_width(k: int) -> int:
    return max(1, int(round(0.34 * k)))


def _draw_robots(img, traces, k, spacing):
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
        r, g, b = _color_of(tr, i)
        for n, (px_, py_, th_) in enumerate(poses.tolist()):
            poly = footprint(outline, px_, py_, th_)
            pts = _to_px(poly[:, 0], poly[:, 1], k)
            end = n in (0, len(poses) - 1)
            d.polygon(pts, fill=(r, g, b, 120 if end else 45))
            d.line(pts + pts[:1], fill=(*HALO_RGB, 255), width=width + (2 if k >= 4 else 0))
            d.line(pts + pts[:1], fill=(r, g, b, 255), width=width)
    out = Image.alpha_composite(img.convert("RGBA"), layer)
    return out.convert("RGB"), drawn


def _draw_paths(d, potential, traces, k) -> None:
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
        d.line(pts, fill=_color_of(tr, i), width=lw, joint="curve")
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
            d.ellipse([sx - r, sy - r, sx + r, sy + r], fill=_color_of(tr, i),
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


# -- legend -----------------------------------------------------------------------------

def _legend_blocks(cs, unsolved: bool, traces, size) -> list:
    """Small RGBA images: the colour bar, then swatches (unsolved cells, named paths)."""
    from PIL import Image, ImageDraw

    W, H = size
    fs = _font_size(W, H)
    font = _font(fs)
    blocks = []
    probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))

    def text_w(s):
        b = probe.textbbox((0, 0), s, font=font)
        return b[2] - b[0]

    if cs is not None:
        bw = int(np.clip(0.26 * W, 90, 16 * fs))
        bh = max(8, fs - 2)
        ticks = [0.0, 0.5, 1.0]
        labels = [_fmt(float(cs.inverse(t))) for t in ticks]
        title = cs.label + "  (0 at the goal)" if cs.lo == 0 else cs.label
        width = max(bw + text_w(labels[-1]) // 2 + 2, text_w(title)) + 4
        height = fs + 4 + bh + 3 + fs + 4
        im = Image.new("RGBA", (width, height), (0, 0, 0, 0))
        d = ImageDraw.Draw(im)
        d.text((0, 0), title, fill=(0, 0, 0, 255), font=font)
        y0 = fs + 4
        bar = np.repeat(colormap(np.linspace(0, 1, bw))[None], bh, axis=0)
        im.paste(Image.fromarray(bar, "RGB"), (0, y0))
        d.rectangle([0, y0, bw - 1, y0 + bh - 1], outline=(0, 0, 0, 255))
        for t, lab in zip(ticks, labels, strict=True):
            x = int(round(t * (bw - 1)))
            d.line([(x, y0 + bh), (x, y0 + bh + 2)], fill=(0, 0, 0, 255))
            tw = text_w(lab)
            tx = 0 if t == 0 else (bw - tw if t == 1 else x - tw // 2)
            d.text((max(0, tx), y0 + bh + 3), lab, fill=(0, 0, 0, 255), font=font)
        blocks.append(im)
    rows = []
    if unsolved:
        rows.append(("hatch", "free, not solved (no goal)"))
    named = [(i, tr) for i, tr in enumerate(traces)
             if np.asarray(tr.x).size >= 2 and getattr(tr, "reached", True)]
    if 0 < len(named) <= 8:
        for i, tr in named:
            rows.append((_color_of(tr, i), str(tr.name)[:24]))
    if rows:
        sw = fs + 6
        width = sw + 6 + max(text_w(t) for _, t in rows) + 2
        height = len(rows) * (fs + 5)
        im = Image.new("RGBA", (width, height), (0, 0, 0, 0))
        d = ImageDraw.Draw(im)
        for n, (kind, label) in enumerate(rows):
            y = n * (fs + 5)
            if kind == "hatch":
                patch = np.empty((fs, sw, 3), dtype=np.uint8)
                stripes = _hatch((fs, sw), 4)
                patch[stripes] = UNSOLVED_RGB[1]
                patch[~stripes] = UNSOLVED_RGB[0]
                im.paste(Image.fromarray(patch, "RGB"), (0, y + 1))
                d.rectangle([0, y + 1, sw - 1, y + fs], outline=(0, 0, 0, 255))
            else:
                cy = y + fs // 2 + 1
                d.line([(0, cy), (sw, cy)], fill=(*HALO_RGB, 255), width=5)
                d.line([(0, cy), (sw, cy)], fill=(*kind, 255), width=3)
            d.text((sw + 6, y), label, fill=(0, 0, 0, 255), font=font)
        blocks.append(im)
    return blocks


def _stack(blocks, gap: int):
    from PIL import Image

    width = max(b.width for b in blocks)
    height = sum(b.height for b in blocks) + gap * (len(blocks) - 1)
    out = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    y = 0
    for b in blocks:
        out.alpha_composite(b, (0, y))
        y += b.height + gap
    return out


def _busy_cells(free, traces, potential) -> tuple[np.ndarray, np.ndarray]:
    """What a legend box would hide, per cell: ``(free, marks)`` where ``marks``
    counts the path samples (every half cell), the goals and the sources there."""
    h, w = free.shape
    marks = np.zeros((h, w), dtype=np.float64)
    for tr in traces:
        x = np.asarray(tr.x, dtype=np.float64)
        y = np.asarray(tr.y, dtype=np.float64)
        if x.size == 0:
            continue
        if x.size > 1:  # densify long straight segments to half a cell
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
            s = np.arange(0.0, arc[-1] + 0.5, 0.5)
            x, y = np.interp(s, arc, x), np.interp(s, arc, y)
        r = np.clip(np.floor(y + 0.5).astype(np.intp), 0, h - 1)
        c = np.clip(np.floor(x + 0.5).astype(np.intp), 0, w - 1)
        np.add.at(marks, (r, c), 1.0)
        marks[max(0, r[0] - 1):r[0] + 2, max(0, c[0] - 1):c[0] + 2] += 25.0  # the start dot
    for e in tuple(getattr(potential, "sinks", ())) + tuple(getattr(potential, "sources", ())):
        r, c = e.cell
        for dr in (-2, -1, 0, 1, 2):  # the marker is wider than its cell
            for dc in (-2, -1, 0, 1, 2):
                if 0 <= r + dr < h and 0 <= c + dc < w:
                    marks[r + dr, c + dc] += 25.0
    return free.astype(np.float64), marks


def _integral(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0] + 1, a.shape[1] + 1))
    out[1:, 1:] = np.cumsum(np.cumsum(a, axis=0), axis=1)
    return out


def _window(sat: np.ndarray, r0: int, r1: int, c0: int, c1: int) -> float:
    return float(sat[r1, c1] - sat[r0, c1] - sat[r1, c0] + sat[r0, c0])


def _legend_inside(img, blocks, busy, k, *, force: bool):
    from PIL import Image, ImageDraw

    pad = 6
    body = _stack(blocks, 8)
    bw, bh = body.width + 2 * pad, body.height + 2 * pad
    W, H = img.size
    if bw > W - 4 or bh > H - 4 or (not force and (bw > 0.5 * W or bh > 0.5 * H)):
        return img
    # the place along the border that hides the least: no path and no goal if possible,
    # then as few free cells as possible; corners first, then along the edges
    free, marks = busy
    fh, fw = free.shape
    sum_marks, sum_free = _integral(marks), _integral(free)
    xs = [W - bw - 2, 2] + [int(x) for x in np.linspace(2, W - bw - 2, 9)[1:-1]]
    ys = [H - bh - 2, 2] + [int(y) for y in np.linspace(2, H - bh - 2, 7)[1:-1]]
    spots = [(x, y) for y in ys[:2] for x in xs[:2]]
    spots += [(x, y) for y in ys[:2] for x in xs[2:]] + [(x, y) for x in xs[:2] for y in ys[2:]]
    best = None
    for cx, cy in spots:
        c0, c1 = cx // k, min(fw, -(-(cx + bw) // k))
        r0, r1 = cy // k, min(fh, -(-(cy + bh) // k))
        score = (_window(sum_marks, r0, r1, c0, c1), _window(sum_free, r0, r1, c0, c1))
        if best is None or score < best[0]:
            best = (score, cx, cy)
    (hidden, _), x0, y0 = best
    if not force and hidden > 0:
        return img  # anywhere it would hide a path or the goal: no legend rather than that
    box = Image.new("RGBA", (bw, bh), (255, 255, 255, 225))
    ImageDraw.Draw(box).rectangle([0, 0, bw - 1, bh - 1], outline=(60, 60, 60, 255))
    box.alpha_composite(body, (pad, pad))
    out = img.convert("RGBA")
    out.alpha_composite(box, (x0, y0))
    return out.convert("RGB")


def _legend_below(img, blocks, caption):
    from PIL import Image, ImageDraw

    W, H = img.size
    pad, gap = 8, 24
    fs = _font_size(W, H)
    font = _font(fs + 1)
    lines = []  # rows of blocks that fit in the width
    row, used = [], 0
    for b in blocks:
        if row and used + gap + b.width > W - 2 * pad:
            lines.append(row)
            row, used = [], 0
        row.append(b)
        used += (gap if len(row) > 1 else 0) + b.width
    if row:
        lines.append(row)
    cap_h = 0
    wrapped = []
    if caption:
        probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
        for para in caption.split("\n"):
            words, cur = para.split(), ""
            for word in words:
                trial = f"{cur} {word}".strip()
                if cur and probe.textbbox((0, 0), trial, font=font)[2] > W - 2 * pad:
                    wrapped.append(cur)
                    cur = word
                else:
                    cur = trial
            wrapped.append(cur)
        cap_h = len(wrapped) * (fs + 6)
    strip_h = pad + cap_h + sum(max(b.height for b in r) + pad for r in lines) + pad // 2
    out = Image.new("RGBA", (W, H + strip_h), (255, 255, 255, 255))
    out.paste(img.convert("RGBA"), (0, 0))
    d = ImageDraw.Draw(out)
    y = H + pad
    for line in wrapped:
        d.text((pad, y), line, fill=(0, 0, 0, 255), font=font)
        y += fs + 6
    for r in lines:
        x = pad
        for b in r:
            out.alpha_composite(b, (x, y))
            x += b.width + gap
        y += max(b.height for b in r) + pad
    return out.convert("RGB")


def add_caption(image, caption: str):
    """``image`` with a white strip below it holding ``caption`` (wrapped to its width)."""
    return _legend_below(image, [], caption)


# -- files ------------------------------------------------------------------------------

def save_png(image, target) -> None:
    """Write ``image`` as PNG atomically (fixed options: the same pixels, the same bytes)."""
    with atomic_write(target, "wb") as fh:
        image.save(fh, format="PNG", optimize=False, compress_level=6)


def load_traces(paths_file, potential, frame=None, shapes: dict | None = None,
                ) -> tuple[list[Trace], list[str]]:
    """Read ``paths.csv`` into :class:`Trace` objects and check it fits ``potential``.

    ``frame`` is the frame of the file's ``x, y, theta`` (the scenario's;
    default the potential's).  ``shapes`` maps path ids to shapes (cells).
    Raises :class:`InputError` naming the file when a pose lies off the
    potential's map or ``x, y`` disagree with ``col, row`` (a paths file of
    another map); returns warnings (e.g. poses on obstacles) with the traces.
    """
    from .paths_csv import read_paths_csv

    table = read_paths_csv(paths_file)
    grid = potential.grid
    h, w = grid.shape
    frame = frame or potential.frame
    tol = 2.5e-3 * frame.cell_size
    shapes = shapes or {}
    traces, warnings = [], []
    for pid, cols in table.items():
        col, row = cols["col"], cols["row"]
        steps = cols["step"]
        bad = ~(np.isfinite(col) & np.isfinite(row))
        off = bad | (col < -0.5) | (col >= w - 0.5) | (row < -0.5) | (row >= h - 0.5)
        if off.any():
            j = int(np.argmax(off))
            raise InputError(f"path {pid!r} step {int(steps[j])}: pose col={col[j]:g}, "
                             f"row={row[j]:g} is off the potential's {w} x {h} map; was the "
                             "file planned on another map?", path=paths_file)
        fx, fy = frame.from_grid(col, row)
        miss = (np.abs(fx - cols["x"]) > tol + 1e-9 * np.abs(fx)) | (
            np.abs(fy - cols["y"]) > tol + 1e-9 * np.abs(fy))
        if miss.any():
            j = int(np.argmax(miss))
            raise InputError(f"path {pid!r} step {int(steps[j])}: x,y = {cols['x'][j]:g},"
                             f"{cols['y'][j]:g} does not match col,row = {col[j]:g},"
                             f"{row[j]:g} in the {frame.kind} frame of a {w} x {h} map; was "
                             "the file planned on another map?", path=paths_file)
        rc = np.floor(row + 0.5).astype(np.intp), np.floor(col + 0.5).astype(np.intp)
        blocked = ~grid.free[rc]
        if blocked.any():
            j = int(np.argmax(blocked))
            warnings.append(f"{paths_file}: path {pid!r} step {int(steps[j])} lies on an "
                            f"obstacle (col={col[j]:g}, row={row[j]:g}); drawn anyway")
        theta = np.asarray(frame.theta_to_grid(cols["theta"]), dtype=np.float64)
        traces.append(Trace(name=pid, x=col, y=row, theta=theta, shape=shapes.get(pid)))
    return traces, warnings
