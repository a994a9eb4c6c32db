"""An overlay as SVG: the map as an embedded raster, the paths as vector polylines.

The raster (a PNG, base64 in an ``<image>``) holds the layers that are
pictures of cells: the map, the potential, the contours, the flow arrows and
the robots' footprints.  Over it, in the same pixel coordinates (a grid
point ``(x, y)`` at ``((x - col0 + 0.5) K, (y - row0 + 0.5) K)``, as in the
PNG), each reached path is one ``<polyline class="path">`` over a dark halo
``<polyline class="halo">``, its start a circle, an unreached start a cross,
the goal a ring; the legend is text, its colour bar a gradient.  The legend
goes where the PNG's would (:func:`~fluidplan.overlay.legend_for`).
"""

from __future__ import annotations

import base64
import io
from collections.abc import Iterable
from dataclasses import dataclass
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from .colour import HALO_RGB, PALETTE, UNSOLVED_RGB, colormap, path_color
from .layers import _line_width, draw_paths, draw_robots
from .legend import PAD, _fmt, font_size, key_rows, legend_size

__all__ = ["SvgOverlay", "render_svg"]


@dataclass(frozen=True, eq=False)
class SvgOverlay:
    """What :func:`render_svg` drew: the document and, as in
    :class:`~fluidplan.overlay.Overlay`, the size, scale, layers, box and legend."""

    text: str
    width: int
    height: int
    scale: int
    layers: tuple[str, ...]
    color_scale: str | None
    arrows: int
    footprints: int
    box: object
    legend: str


def _rgb(c) -> str:
    return f"rgb({int(c[0])},{int(c[1])},{int(c[2])})"


def _pts(x, y, k) -> str:
    xs = (np.asarray(x, dtype=np.float64) + 0.5) * k
    ys = (np.asarray(y, dtype=np.float64) + 0.5) * k
    return " ".join(f"{a:.2f},{b:.2f}" for a, b in zip(xs.tolist(), ys.tolist(), strict=True))


def _png_base64(img) -> str:
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=False, compress_level=6)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def render_svg(potential, paths: Iterable = (), *, scale: int | None = None, layers=None,
               color_scale: str = "auto", legend: str = "auto", crop: bool = True,
               contour_levels: int = 15, arrow_spacing: float | None = None,
               footprint_spacing: float | None = None) -> SvgOverlay:
    """Draw a potential and its paths as an SVG document (arguments as
    :func:`~fluidplan.overlay.render_overlay`'s)."""
    from PIL import Image, ImageDraw

    from . import draw_base, legend_for, scene

    sc = scene(potential, paths, scale, layers, legend, crop)
    k = sc.k
    img, cs, arrows = draw_base(sc, color_scale, contour_levels, arrow_spacing)
    footprints = 0
    if sc.shows("robots"):
        img, footprints = draw_robots(img, sc.traces, k, footprint_spacing)
    marks = np.zeros((img.height, img.width), dtype=bool)
    if sc.shows("paths"):   # the pixels the PNG's paths would cover: where no legend goes
        probe = Image.new("RGB", img.size, (0, 0, 0))
        draw_paths(ImageDraw.Draw(probe), sc.potential, sc.traces, k)
        marks = np.any(np.asarray(probe) != 0, axis=2)
    blocks, spot = legend_for(sc, cs, legend, marks)
    W, H = img.size
    out_h = H
    legend_at = None
    if spot == "below":
        bw, bh = legend_size(blocks)
        legend_at, out_h = (2, H + 4), H + bh + 8
    elif spot is not None:
        legend_at = spot
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="{W}" '
             f'height="{out_h}" viewBox="0 0 {W} {out_h}">',
             '<rect width="100%" height="100%" fill="white"/>',
             f'<image id="map" x="0" y="0" width="{W}" height="{H}" '
             f'href="data:image/png;base64,{_png_base64(img)}"/>']
    if sc.shows("paths"):
        parts.append(_paths(sc, k))
    where = "none"
    if legend_at is not None:
        parts.append(_legend(sc, cs, blocks, legend_at, (W, H)))
        where = "below" if spot == "below" else "inside"
    parts.append("</svg>")
    return SvgOverlay("\n".join(parts) + "\n", W, out_h, k, sc.layers,
                      None if cs is None else cs.kind, arrows, footprints, sc.box, where)


def _paths(sc, k: int) -> str:
    lw = _line_width(k)
    out = ['<g id="paths" fill="none" stroke-linejoin="round" stroke-linecap="round">']
    many = len(sc.traces) > 500
    for i, tr in enumerate(sc.traces):
        c = _rgb(path_color(tr, i))
        name = quoteattr(str(tr.name))
        if tr.reached and tr.x.size >= 2:
            pts = _pts(tr.x, tr.y, k)
            if k >= 3:
                out.append(f'<polyline class="halo" data-path-id={name} points="{pts}" '
                           f'stroke="{_rgb(HALO_RGB)}" stroke-width="{lw + 2}"/>')
            out.append(f'<polyline class="path" data-path-id={name} points="{pts}" '
                       f'stroke="{c}" stroke-width="{lw}"/>')
    r = max(2.0, 1.1 * lw + 1.5)
    for i, tr in enumerate(sc.traces):
        if tr.x.size:
            sx, sy = (float(tr.x[0]) + 0.5) * k, (float(tr.y[0]) + 0.5) * k
        elif tr.start is not None:
            sx, sy = (tr.start[0] + 0.5) * k, (tr.start[1] + 0.5) * k
        else:
            continue
        if not tr.reached:
            c = max(3.0, r + 1)
            d = (f"M{sx - c:.2f},{sy - c:.2f} L{sx + c:.2f},{sy + c:.2f} "
                 f"M{sx - c:.2f},{sy + c:.2f} L{sx + c:.2f},{sy - c:.2f}")
            out.append(f'<path class="unreached" data-path-id={quoteattr(str(tr.name))} '
                       f'd="{d}" stroke="rgb(255,40,40)" stroke-width="{lw}"/>')
        elif not many:
            out.append(f'<circle class="start" cx="{sx:.2f}" cy="{sy:.2f}" r="{r:.2f}" '
                       f'fill="{_rgb(path_color(tr, i))}" stroke="{_rgb(HALO_RGB)}"/>')
    R = max(3.0, 1.8 * lw + 2.5)
    for s in sc.potential.sinks:
        gx, gy = (s.x + 0.5) * k, (s.y + 0.5) * k
        out.append(f'<circle class="goal" cx="{gx:.2f}" cy="{gy:.2f}" r="{R:.2f}" '
                   f'fill="white" stroke="{_rgb(HALO_RGB)}" stroke-width="{max(1, lw)}"/>')
        out.append(f'<circle cx="{gx:.2f}" cy="{gy:.2f}" r="{max(1.0, 0.4 * R):.2f}" '
                   f'fill="{_rgb(HALO_RGB)}"/>')
    out.append("</g>")
    return "\n".join(out)


def _legend(sc, cs, blocks, at, size) -> str:
    """The legend in SVG at ``at`` (its box's top-left pixel): a colour-bar gradient with
    its title and ticks, then one row per swatch, as text."""
    W, H = size
    fs = font_size(W, H)
    bw, bh = legend_size(blocks)
    x0, y0 = at
    out = [f'<g id="legend" font-family="DejaVu Sans, sans-serif" font-size="{fs}" '
           f'transform="translate({x0},{y0})">',
           f'<rect width="{bw}" height="{bh}" fill="white" fill-opacity="0.88" '
           'stroke="rgb(60,60,60)"/>']
    y = PAD
    if cs is not None:
        bar_w = int(np.clip(0.26 * W, 90, 16 * fs))
        bar_h = max(8, fs - 2)
        stops = "".join(f'<stop offset="{t:.3f}" stop-color="{_rgb(colormap(np.array(t)))}"/>'
                        for t in np.linspace(0, 1, 9).tolist())
        title = cs.label + "  (0 at the goal)" if cs.lo == 0 else cs.label
        out.append(f'<defs><linearGradient id="phi">{stops}</linearGradient></defs>')
        out.append(f'<text x="{PAD}" y="{y + fs - 2}">{escape(title)}</text>')
        out.append(f'<rect x="{PAD}" y="{y + fs + 4}" width="{bar_w}" height="{bar_h}" '
                   'fill="url(#phi)" stroke="black"/>')
        for t, anchor in ((0.0, "start"), (0.5, "middle"), (1.0, "end")):
            ty = y + fs + 4 + bar_h + 3 + fs - 2
            out.append(f'<text x="{PAD + t * (bar_w - 1):.1f}" y="{ty}" text-anchor="{anchor}">'
                       f'{escape(_fmt(float(cs.inverse(t))))}</text>')
        y += blocks[0].height + 8
    rows = []
    if sc.shows("potential") and bool((sc.free & ~sc.solved).any()):
        rows.append(("hatch", "free, not solved (no goal)"))
    rows += key_rows(sc.traces if sc.shows("paths") else [])
    sw = fs + 6
    for n, (kind, label) in enumerate(rows):
        ry = y + n * (fs + 5)
        cy = ry + fs // 2 + 1
        if kind == "hatch":
            out.append(f'<rect x="{PAD}" y="{ry + 1}" width="{sw}" height="{fs - 1}" '
                       f'fill="{_rgb(UNSOLVED_RGB[1])}" stroke="black"/>')
        elif kind == "cross":
            c, cx = fs // 2 - 1, PAD + sw // 2
            out.append(f'<path d="M{cx - c},{cy - c} L{cx + c},{cy + c} M{cx - c},{cy + c} '
                       f'L{cx + c},{cy - c}" stroke="rgb(255,40,40)" stroke-width="2"/>')
        elif kind == "many":
            step = max(2, sw // 4)
            for j, x in enumerate(range(0, sw, step)):
                out.append(f'<line x1="{PAD + x}" y1="{cy}" x2="{PAD + min(sw, x + step)}" '
                           f'y2="{cy}" stroke="{_rgb(PALETTE[j])}" stroke-width="3"/>')
        else:
            out.append(f'<line x1="{PAD}" y1="{cy}" x2="{PAD + sw}" y2="{cy}" '
                       f'stroke="{_rgb(kind)}" stroke-width="3"/>')
        out.append(f'<text x="{PAD + sw + 6}" y="{ry + fs - 2}">{escape(label)}</text>')
    out.append("</g>")
    return "\n".join(out)
