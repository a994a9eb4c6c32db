"""Overlay images of a potential and its paths, drawn with Pillow (no GUI, no display).

Layers, drawn bottom to top in this order whatever order they are asked in (only
the footprints go under the path lines):

``map``
    free (white), occupied (near black) and unknown (grey) cells.
``potential``
    phi on the solved cells in a perceptually uniform, viridis-like colour map
    (dark at the sink, bright far from it: the seed's Fig. 2 shading), on a
    linear, log or rank scale (:func:`~fluidplan.overlay.colour.color_scale`);
    free cells that were not solved (a free region without a sink) are hatched
    in red; a colour bar says what the colours mean.
``contours``
    equipotential lines (Fig. 2): where phi, quantised into equal steps of the
    colour scale, changes between neighbouring pixels.  A monotone scale keeps
    level sets, so the lines are true equipotentials on any scale.
``flow``
    arrows of the velocity ``-grad phi`` (Eqs. 4 and 12) on a sparse lattice
    (Fig. 1): one arrow per block of cells, along the block's mean velocity,
    its length growing with the square root of the speed.
``paths``
    each path in its own colour over a dark halo, its start a filled dot, an
    unreached start a cross; the goal (sink S-) a target ring, point sources
    (S+) a plus.
``robots``
    the footprint of shaped robots along their paths every few poses
    (Figs. 19-20), below the path lines.

By default the image is cropped to the free area (:func:`crop_box`: the
bounding box of the free cells, the paths and the goal, with a margin), so a
ROS map that is mostly unknown shows its building, not its border.

A legend (the colour bar, the unsolved hatch, a key of every path, or of
groups of paths beyond :data:`~fluidplan.overlay.legend.MAX_KEYED`) goes where
it hides the fewest path pixels, then the fewest pixels of map content
(:func:`~fluidplan.overlay.legend.place_inside`); when every place would hide
a path it goes in a strip below the map instead.

The package: :mod:`.colour` (colour map, fixed colours, phi's colour scale),
:mod:`.raster` (cells to pixels), :mod:`.layers` (each layer),
:mod:`.legend` (legend, caption, fonts), and here :func:`render_overlay`, which
checks its arguments once and stacks the layers.  Pixel geometry: at ``scale``
K pixels per cell, cell ``(row, col)`` covers pixels
``[row K, (row + 1) K) x [col K, (col + 1) K)``.  The same inputs give the same
pixels; :func:`fluidplan.io.images.save_png` writes them as the same bytes.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..core.problem import Endpoint
from ..errors import InputError
from ..io.traces import Trace
from . import colour
from .colour import INFLATED, LUT, SCALES, ColorScale, colormap
from .layers import (
    colour_field,
    draw_contours,
    draw_flow,
    draw_paths,
    draw_potential,
    draw_robots,
    footprint_poses,
    map_canvas,
)
from .legend import add_below, add_caption, content_mask, legend_blocks, place_inside

if TYPE_CHECKING:  # Pillow is imported only when something is drawn
    from PIL.Image import Image

__all__ = [
    "LAYERS", "DEFAULT_LAYERS", "LEGENDS", "SCALES", "MAX_PIXELS", "LUT", "Overlay", "Trace",
    "ColorScale", "parse_layers", "auto_scale", "check_scale", "colormap", "footprint_poses",
    "render_overlay", "add_caption", "crop_box", "crop_margin", "Box", "on_map",
]

#: Every layer, in drawing order.
LAYERS = ("map", "potential", "contours", "flow", "paths", "robots")
#: What an overlay shows unless asked otherwise (SPEC: the map with the potential,
#: contours, flow arrows, every path and the footprints of shaped robots).
DEFAULT_LAYERS = LAYERS
#: Where the legend goes (see :func:`render_overlay`).
LEGENDS = ("auto", "inside", "below", "none")
#: The largest image we agree to draw (pixels): 16384 x 16384.
MAX_PIXELS = 1 << 28


def parse_layers(layers) -> tuple[str, ...]:
    """Layer names from ``"map,paths"``, a sequence of names, ``"all"`` or ``None``.

    Returns them in drawing order; raises :class:`InputError` (key ``layers``)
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
                             "(comma-separated) or all", key="layers", value=str(item))
        else:
            names.append(name)
    if not names:
        raise InputError(f"no layer given; choose from {', '.join(LAYERS)}", key="layers",
                         value=layers if isinstance(layers, str) else list(items))
    return tuple(n for n in LAYERS if n in names)


def auto_scale(shape: tuple[int, int]) -> int:
    """Pixels per cell for a map of ``shape``: about 1000 pixels along the longer side,
    between 1 and 8."""
    return int(min(8, max(1, 1000 // max(int(shape[0]), int(shape[1]), 1))))


def check_scale(scale, shape) -> int:
    """``scale`` as pixels per cell for a map of ``shape`` (``None``: :func:`auto_scale`).

    Raises :class:`InputError` for anything but a whole number >= 1, and for a
    scale that would make an image of more than :data:`MAX_PIXELS` pixels.
    """
    if scale is None:
        return auto_scale(shape)
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 1:
        raise InputError("must be a whole number of pixels per cell, at least 1",
                         key="scale", value=scale)
    scale = int(scale)
    pixels = shape[0] * shape[1] * scale * scale
    if pixels > MAX_PIXELS:
        raise InputError(f"a {shape[1]} x {shape[0]} map at {scale} pixels per cell makes a "
                         f"{shape[1] * scale} x {shape[0] * scale} image, more than "
                         f"{MAX_PIXELS:,} pixels; use a smaller scale",
                         key="scale", value=scale)
    return scale


@dataclass(frozen=True)
class Box:
    """A window of the map in cells: rows ``[row0, row1)``, columns ``[col0, col1)``."""

    row0: int
    row1: int
    col0: int
    col1: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.row1 - self.row0, self.col1 - self.col0

    def as_list(self) -> list[int]:
        """``[col0, row0, col1, row1]``: x, y of the top-left cell and one past the last."""
        return [self.col0, self.row0, self.col1, self.row1]


#: The crop's margin around the free area: this share of the longer side of its bounding
#: box, and at least :data:`MIN_MARGIN` cells (see :func:`crop_margin`).
MARGIN_SHARE = 0.05
MIN_MARGIN = 3


def crop_margin(shape: tuple[int, int]) -> int:
    """The margin (cells) around a free area whose bounding box is ``shape``.

    5% of its longer side, so that the walls that bound the free space and a
    little of what lies beyond show as context at any map size, and at least
    3 cells, so that on a small map the bounding wall (one cell outside the
    free cells) and the goal's ring and the start dots, which are wider than
    their cell, are never cut by the image's edge.
    """
    return max(MIN_MARGIN, int(math.ceil(MARGIN_SHARE * max(int(shape[0]), int(shape[1])))))


class _OnMap:
    """A potential solved on a robot's configuration space, seen on the map as loaded."""

    def __init__(self, potential, grid, sinks):
        self._potential, self.grid, self.sinks = potential, grid, sinks

    def __getattr__(self, name):
        return getattr(self._potential, name)


def on_map(potential, map_grid=None, *, sinks=None):
    """``potential`` drawn over ``map_grid``, the map it was loaded from, with the goal
    markers of ``sinks`` (default: its own; e.g. every goal solved on the map).

    A potential solved for robots of a radius lives on their configuration
    space, whose blocked cells include every free cell within the radius of a
    wall.  The layers then draw the map's own walls, and those cells in a light
    grey (:data:`~fluidplan.overlay.colour.INFLATED_RGB`, keyed in the legend),
    rather than the inflated walls as if they were the map.  ``map_grid`` of
    ``None``, or the potential's own grid, keeps the potential's.
    """
    sinks = tuple(potential.sinks if sinks is None else sinks)
    if map_grid is None or map_grid is potential.grid:
        if sinks == tuple(potential.sinks):
            return potential
        return _OnMap(potential, potential.grid, sinks)
    state = np.array(map_grid.state, dtype=np.uint8)
    free = np.asarray(potential.grid.free, dtype=bool)
    if state.shape != free.shape:
        raise ValueError(f"map of {state.shape} cells under a potential of {free.shape}")
    state[(state == 0) & ~free] = INFLATED
    return _OnMap(potential, _Grid(state, free), sinks)


def crop_box(potential, paths: Iterable = (), margin: int | None = None) -> Box:
    """The part of ``potential``'s map worth drawing: the free area and the paths.

    The bounding box of the free cells (of the map's free cells, and of the
    cells the potential was solved on), of every pose of ``paths`` (a pose on
    an obstacle included) and of the goal and sources, grown by ``margin``
    cells on each side (default :func:`crop_margin`) and clipped to the map.
    """
    grid = potential.grid
    h, w = grid.shape
    state = np.asarray(grid.state)
    mask = np.asarray(grid.free, dtype=bool) | (state == 0) | (state == INFLATED)
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    if rows.size == 0:
        return Box(0, h, 0, w)
    r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
    points = [(e.x, e.y) for e in tuple(getattr(potential, "sinks", ()))
              + tuple(getattr(potential, "sources", ()))]
    for tr in paths:
        x = np.asarray(tr.x, dtype=np.float64)
        if x.size:
            y = np.asarray(tr.y, dtype=np.float64)
            points += [(float(x.min()), float(y.min())), (float(x.max()), float(y.max()))]
        elif getattr(tr, "start", None) is not None:
            points.append((float(tr.start[0]), float(tr.start[1])))
    for x, y in points:
        r, c = int(math.floor(y + 0.5)), int(math.floor(x + 0.5))
        r0, r1, c0, c1 = min(r0, r), max(r1, r + 1), min(c0, c), max(c1, c + 1)
    m = crop_margin((r1 - r0, c1 - c0)) if margin is None else max(0, int(margin))
    return Box(max(0, r0 - m), min(h, r1 + m), max(0, c0 - m), min(w, c1 + m))


@dataclass(frozen=True, eq=False)
class Overlay:
    """What :func:`render_overlay` drew.

    Attributes
    ----------
    image:
        The RGB :class:`PIL.Image.Image`.
    scale:
        Pixels per cell used.
    layers:
        The layers drawn, in drawing order.
    color_scale:
        The kind of colour scale used (``linear``, ``log`` or ``rank``), or
        ``None`` when neither the potential nor the contours were drawn.
    arrows, footprints:
        How many flow arrows and robot footprints were drawn.
    box:
        The part of the map drawn, in cells (:class:`Box`): the whole map
        without cropping.  Cell ``(row, col)`` of the map is at pixel
        ``((col - box.col0) K, (row - box.row0) K)`` of the image.
    legend:
        Where the legend went: ``inside``, ``below`` or ``none``.
    """

    image: Image
    scale: int
    layers: tuple[str, ...]
    color_scale: str | None
    arrows: int
    footprints: int
    box: Box = None  # type: ignore[assignment]
    legend: str = "none"


@dataclass(frozen=True, eq=False)
class _Grid:
    """The cropped map as the layers read it."""

    state: np.ndarray
    free: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.state.shape


@dataclass(frozen=True, eq=False)
class _Window:
    """A potential seen through a :class:`Box`: its arrays cut, its points moved."""

    phi: np.ndarray
    grid: _Grid
    sinks: tuple
    sources: tuple
    source_model: str


@dataclass(frozen=True, eq=False)
class Moved:
    """A path moved into a window: what the layers read of it, in the window's cells."""

    name: str
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray | None
    shape: object
    status: str
    color: tuple[int, int, int] | None
    start: tuple[float, float] | None
    time: np.ndarray | None
    radius: float = 0.0

    @property
    def reached(self) -> bool:
        return self.status == "reached"


def _moved(tr, box: Box, radius: float) -> Moved:
    start = getattr(tr, "start", None)
    if start is not None:
        start = (float(start[0]) - box.col0, float(start[1]) - box.row0)
    reached = getattr(tr, "reached", True)
    status = getattr(tr, "status", None) or ("reached" if reached else "not reached")
    if not reached and status == "reached":
        status = "not reached"
    time = getattr(tr, "time", None)
    return Moved(str(tr.name), np.asarray(tr.x, dtype=np.float64) - box.col0,
                 np.asarray(tr.y, dtype=np.float64) - box.row0, getattr(tr, "theta", None),
                 getattr(tr, "shape", None), status, getattr(tr, "color", None), start,
                 None if time is None else np.asarray(time, dtype=np.float64), radius)


def _endpoint(e, box: Box):
    return Endpoint(float(e.x) - box.col0, float(e.y) - box.row0, float(e.rate))


@dataclass(frozen=True, eq=False)
class _Scene:
    """The checked inputs of one overlay, cut to its box: the arrays, the layers, the paths."""

    potential: _Window
    layers: tuple[str, ...]
    k: int
    phi: np.ndarray
    solved: np.ndarray
    free: np.ndarray
    traces: list
    box: Box

    @property
    def size(self) -> tuple[int, int]:
        """``(W, H)`` of the map image in pixels."""
        return self.phi.shape[1] * self.k, self.phi.shape[0] * self.k

    def shows(self, *names: str) -> bool:
        return any(n in self.layers for n in names)


def scene(potential, paths, scale, layers, legend, crop=True, radius: float = 0.0) -> _Scene:
    """Check the arguments of an overlay and cut its inputs to the crop box (or the map)."""
    names = parse_layers(layers)
    if legend not in LEGENDS:
        raise InputError("must be auto, inside, below or none", key="legend", value=legend)
    grid = potential.grid
    paths = list(paths)
    h, w = grid.shape
    box = crop_box(potential, paths) if crop else Box(0, h, 0, w)
    rows, cols = slice(box.row0, box.row1), slice(box.col0, box.col1)
    phi = np.asarray(potential.phi, dtype=np.float64)[rows, cols]
    cut = _Grid(np.asarray(grid.state)[rows, cols], np.asarray(grid.free)[rows, cols])
    window = _Window(phi, cut, tuple(_endpoint(e, box) for e in getattr(potential, "sinks", ())),
                     tuple(_endpoint(e, box) for e in getattr(potential, "sources", ())),
                     getattr(potential, "source_model", ""))
    return _Scene(window, names, check_scale(scale, box.shape), phi, np.isfinite(phi),
                  cut.free, [_moved(tr, box, radius) for tr in paths], box)


def draw_base(sc: _Scene, color_scale: str = "auto", contour_levels: int = 15,
              arrow_spacing: float | None = None):
    """The map, potential, contours and flow layers of ``sc``: ``(image, colour scale,
    arrows)``."""
    from PIL import Image

    k = sc.k
    canvas = map_canvas(np.asarray(sc.potential.grid.state), k, show=sc.shows("map"))
    cs = field = None
    if sc.shows("potential", "contours"):
        cs = colour.color_scale(sc.phi[sc.solved], color_scale)
        field = colour_field(sc.phi, sc.solved, cs, k)
    if sc.shows("potential"):
        draw_potential(canvas, field, sc.free & ~sc.solved, k)
    if sc.shows("contours"):
        draw_contours(canvas, field, contour_levels, k, over_potential=sc.shows("potential"))
    img = Image.fromarray(canvas, "RGB")
    arrows = 0
    if sc.shows("flow"):
        arrows = draw_flow(img, sc.phi, sc.solved, k, arrow_spacing,
                           light=sc.shows("potential"))
    return img, cs, arrows


def render_overlay(potential, paths: Iterable = (), *, scale: int | None = None,
                   layers=None, color_scale: str = "auto", legend: str = "auto",
                   caption: str | None = None, contour_levels: int = 15,
                   arrow_spacing: float | None = None,
                   footprint_spacing: float | None = None, crop: bool = True) -> Overlay:
    """Draw a potential and its paths into an RGB image.

    Parameters
    ----------
    potential:
        A solved potential (``.phi``, ``.grid``, ``.sinks``, ``.sources``,
        ``.source_model``), e.g. :class:`fluidplan.api.Potential`.
    paths:
        Planner paths or :class:`Trace` objects (grid frame).
    scale:
        Pixels per cell, an integer >= 1; ``None`` = :func:`auto_scale` of the
        part drawn.  The map part of the image is exactly ``(W K) x (H K)``
        pixels for a drawn part of ``W x H`` cells.
    layers:
        Names from :data:`LAYERS` (or ``"a,b"``); ``None`` = all of them.
    color_scale:
        ``auto``, ``linear``, ``log`` or ``rank`` (see
        :func:`~fluidplan.overlay.colour.color_scale`).
    legend:
        ``auto`` (inside the map where it hides no path and the least of the
        map, else below it), ``inside`` (in the place that hides the least, whatever
        it hides), ``below`` (in a strip added under the map, which makes the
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
    crop:
        Draw only :func:`crop_box` (the free area, the paths and the goal,
        with a margin); ``False`` draws the whole map.

    Returns
    -------
    Overlay
        The image (``.image``, a :class:`PIL.Image.Image`) and what was drawn:
        the scale, the layers, the kind of colour scale, the numbers of arrows
        and footprints, the box of the map drawn and where the legend went.

    Raises
    ------
    InputError
        Keyed by the parameter at fault (``scale``, ``layers``, ``legend``,
        ``color_scale``).
    """
    from PIL import ImageDraw

    sc = scene(potential, paths, scale, layers, legend, crop)
    k = sc.k
    img, cs, arrows = draw_base(sc, color_scale, contour_levels, arrow_spacing)
    under = np.asarray(img).copy()
    footprints = 0
    if sc.shows("robots"):
        img, footprints = draw_robots(img, sc.traces, k, footprint_spacing)
    if sc.shows("paths"):
        draw_paths(ImageDraw.Draw(img), sc.potential, sc.traces, k)
    marks = np.any(np.asarray(img) != under, axis=2)   # the pixels of paths and markers
    img, where = _add_legend(img, sc, cs, legend, caption, marks)
    return Overlay(img, k, sc.layers, None if cs is None else cs.kind, arrows, footprints,
                   sc.box, where)


def legend_for(sc: _Scene, cs, legend: str, marks):
    """The legend's blocks of ``sc`` and where they go: ``(blocks, spot)``, ``spot`` the
    top-left pixel inside the map, ``"below"``, or ``None`` (no legend)."""
    if legend == "none":
        return [], None
    unsolved = sc.shows("potential") and bool((sc.free & ~sc.solved).any())
    inflated = sc.shows("map") and bool((np.asarray(sc.potential.grid.state) == INFLATED).any())
    named = sc.traces if sc.shows("paths") else []
    blocks = legend_blocks(cs, unsolved, named, sc.size, inflated=inflated)
    if not blocks:
        return [], None
    if legend == "below":
        return blocks, "below"
    content = content_mask(sc.free, sc.k)
    spot = place_inside(blocks, marks, content, force=legend == "inside")
    return blocks, ("below" if spot is None else spot)


def _add_legend(img, sc: _Scene, cs, legend: str, caption, marks):
    """The legend inside the map or below it (see :func:`render_overlay`), and the caption."""
    from .legend import paste_inside

    blocks, spot = legend_for(sc, cs, legend, marks)
    where = "none"
    below = []
    if spot == "below":
        below, where = blocks, "below"
    elif spot is not None:
        img, where = paste_inside(img, blocks, spot), "inside"
    if below or caption:
        img = add_below(img, below, caption)
    return img, where
