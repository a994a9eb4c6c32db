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

A legend (the colour bar, the unsolved hatch, the names of up to eight paths)
goes in the map's emptiest corner when it fits there without hiding a path or
the goal, or in a strip below the map on request (``legend="below"``).

The package: :mod:`.colour` (colour map, fixed colours, phi's colour scale),
:mod:`.raster` (cells to pixels), :mod:`.layers` (each layer),
:mod:`.legend` (legend, caption, fonts), and here :func:`render_overlay`, which
checks its arguments once and stacks the layers.  Pixel geometry: at ``scale``
K pixels per cell, cell ``(row, col)`` covers pixels
``[row K, (row + 1) K) x [col K, (col + 1) K)``.  The same inputs give the same
pixels; :func:`fluidplan.io.images.save_png` writes them as the same bytes.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..io.traces import Trace
from . import colour
from .colour import LUT, SCALES, ColorScale, colormap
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
from .legend import add_below, add_caption, busy_cells, legend_blocks, place_inside

if TYPE_CHECKING:  # Pillow is imported only when something is drawn
    from PIL.Image import Image

__all__ = [
    "LAYERS", "DEFAULT_LAYERS", "LEGENDS", "SCALES", "MAX_PIXELS", "LUT", "Overlay", "Trace",
    "ColorScale", "parse_layers", "auto_scale", "check_scale", "colormap", "footprint_poses",
    "render_overlay", "add_caption",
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
    """

    image: Image
    scale: int
    layers: tuple[str, ...]
    color_scale: str | None
    arrows: int
    footprints: int


@dataclass(frozen=True, eq=False)
class _Scene:
    """The checked inputs of one overlay: the potential's arrays, the layers, the paths."""

    potential: object
    layers: tuple[str, ...]
    k: int
    phi: np.ndarray
    solved: np.ndarray
    free: np.ndarray
    traces: list

    @property
    def size(self) -> tuple[int, int]:
        """``(W, H)`` of the map image in pixels."""
        return self.phi.shape[1] * self.k, self.phi.shape[0] * self.k

    def shows(self, *names: str) -> bool:
        return any(n in self.layers for n in names)


def _scene(potential, paths, scale, layers, legend) -> _Scene:
    names = parse_layers(layers)
    if legend not in LEGENDS:
        raise InputError("must be auto, inside, below or none", key="legend", value=legend)
    grid = potential.grid
    phi = np.asarray(potential.phi, dtype=np.float64)
    return _Scene(potential, names, check_scale(scale, grid.shape), phi, np.isfinite(phi),
                  np.asarray(grid.free), list(paths))


def render_overlay(potential, paths: Iterable = (), *, scale: int | None = None,
                   layers=None, color_scale: str = "auto", legend: str = "auto",
                   caption: str | None = None, contour_levels: int = 15,
                   arrow_spacing: float | None = None,
                   footprint_spacing: float | None = None) -> Overlay:
    """Draw a potential and its paths into an RGB image.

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
        ``auto``, ``linear``, ``log`` or ``rank`` (see
        :func:`~fluidplan.overlay.colour.color_scale`).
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

    Returns
    -------
    Overlay
        The image (``.image``, a :class:`PIL.Image.Image`) and what was drawn:
        the scale, the layers, the kind of colour scale, the numbers of arrows
        and footprints.

    Raises
    ------
    InputError
        Keyed by the parameter at fault (``scale``, ``layers``, ``legend``,
        ``color_scale``).
    """
    from PIL import Image, ImageDraw

    scene = _scene(potential, paths, scale, layers, legend)
    k = scene.k
    canvas = map_canvas(np.asarray(potential.grid.state), k, show=scene.shows("map"))
    cs = field = None
    if scene.shows("potential", "contours"):
        cs = colour.color_scale(scene.phi[scene.solved], color_scale)
        field = colour_field(scene.phi, scene.solved, cs, k)
    if scene.shows("potential"):
        draw_potential(canvas, field, scene.free & ~scene.solved, k)
    if scene.shows("contours"):
        draw_contours(canvas, field, contour_levels, k, over_potential=scene.shows("potential"))
    img = Image.fromarray(canvas, "RGB")
    arrows = footprints = 0
    if scene.shows("flow"):
        arrows = draw_flow(img, scene.phi, scene.solved, k, arrow_spacing,
                           light=scene.shows("potential"))
    if scene.shows("robots"):
        img, footprints = draw_robots(img, scene.traces, k, footprint_spacing)
    if scene.shows("paths"):
        draw_paths(ImageDraw.Draw(img), potential, scene.traces, k)
    img = _add_legend(img, scene, cs, legend, caption)
    return Overlay(img, k, scene.layers, None if cs is None else cs.kind, arrows, footprints)


def _add_legend(img, scene: _Scene, cs, legend: str, caption):
    """The legend inside the map or below it (see :func:`render_overlay`), and the caption."""
    below = []
    if legend != "none":
        unsolved = scene.shows("potential") and bool((scene.free & ~scene.solved).any())
        named = scene.traces if scene.shows("paths") else []
        blocks = legend_blocks(cs, unsolved, named, scene.size)
        if legend == "below":
            below = blocks
        elif blocks:
            hidden = scene.traces if scene.shows("paths", "robots") else []
            busy = busy_cells(scene.free, hidden, scene.potential)
            img = place_inside(img, blocks, busy, scene.k, force=legend == "inside")
    if below or caption:
        img = add_below(img, below, caption)
    return img
