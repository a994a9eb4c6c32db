"""The legend (colour bar, unsolved hatch, path names) and where it goes; captions; fonts.

A legend is a list of small RGBA *blocks*: the colour bar of phi, then a block
of swatches (the unsolved hatch, then a key of every path by name, or, beyond
:data:`MAX_KEYED` paths, of groups of them with a count).  Inside the map it
goes in the place that hides the fewest pixels of paths and markers, then the
fewest pixels of map content (free cells and the walls and shelves that bound
them), among places all over the image, corners first on a tie (integral
images make each candidate O(1)); below the map it goes in a white strip,
with an optional caption wrapped to the image's width.
"""

from __future__ import annotations

import numpy as np

from .colour import HALO_RGB, INFLATED_RGB, PALETTE, UNSOLVED_RGB, colormap, path_color
from .raster import hatch

__all__ = ["MAX_KEYED", "font", "font_size", "legend_blocks", "key_rows", "content_mask",
           "legend_size", "place_inside", "paste_inside", "stack", "add_below", "add_caption"]

#: Up to this many paths the legend names each one; beyond, two paths would share a
#: colour of the palette (so a key by name would be ambiguous) and it groups them by
#: outcome and robot shape, with a count.
MAX_KEYED = len(PALETTE)


def font(size: int):
    """Pillow's default font at ``size`` pixels (its fixed bitmap font without FreeType)."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError, ImportError, AttributeError):  # no FreeType: bitmap font
        return ImageFont.load_default()


def font_size(W: int, H: int) -> int:
    """The legend's font size for a ``W x H`` map image: 11 to 22 pixels."""
    return int(np.clip(min(W, H) // 50, 11, 22))


def _fmt(v: float) -> str:
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e4:
        return f"{v:.3g}"
    return f"{v:.2e}"


def _text_width(face):
    from PIL import Image, ImageDraw

    probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))

    def width(s: str) -> int:
        b = probe.textbbox((0, 0), s, font=face)
        return b[2] - b[0]

    return width


# -- the blocks -------------------------------------------------------------------------

def legend_blocks(cs, unsolved: bool, traces, size, *, inflated: bool = False) -> list:
    """The legend's blocks, small RGBA images: the colour bar, then the swatches.

    Parameters
    ----------
    cs:
        The :class:`~fluidplan.overlay.colour.ColorScale` drawn, or ``None``
        (no colour bar).
    unsolved:
        Whether unsolved free cells are hatched on the map (a swatch says so).
    traces:
        The paths drawn: keyed by :func:`key_rows`.
    size:
        ``(W, H)`` of the map image (sets the font size and the bar's width).
    inflated:
        Whether free cells within the robot's radius of a wall are drawn in
        their own grey (a swatch says so).
    """
    W, H = size
    fs = font_size(W, H)
    face = font(fs)
    text_w = _text_width(face)
    blocks = []
    if cs is not None:
        blocks.append(_colour_bar(cs, W, fs, face, text_w))
    rows = [("inflated", "free, within the robot's radius of a wall")] if inflated else []
    rows += [("hatch", "free, not solved (no goal)")] if unsolved else []
    rows += key_rows(traces)
    if rows:
        blocks.append(_swatches(rows, fs, face, text_w))
    return blocks


def _shape_name(shape) -> str:
    d = shape.describe()
    if d["type"] == "rectangle":
        return f"rectangle {d['length']:.3g} x {d['width']:.3g}"
    if d["type"] == "circle":
        return f"disc r {d['radius']:.3g}"
    return f"polygon of {len(d['points'])}"


def key_rows(traces) -> list[tuple]:
    """The key of the paths: ``(swatch, label)`` rows, ``swatch`` an RGB triple (a path's
    line), ``"cross"`` (an unreached start) or ``"many"`` (a group of paths).

    Up to :data:`MAX_KEYED` paths, one row per path: its name, and for an
    unreached start its status.  Beyond, one row per group: the reached paths
    by robot shape (cells) with their count, then the unreached starts by
    status with theirs.
    """
    traces = list(traces)
    if not traces:
        return []
    if len(traces) <= MAX_KEYED:
        return [(path_color(tr, i), str(tr.name)[:24]) if getattr(tr, "reached", True)
                else ("cross", f"{str(tr.name)[:24]}: {getattr(tr, 'status', 'not reached')}")
                for i, tr in enumerate(traces)]
    shapes: dict = {}
    failed: dict = {}
    for tr in traces:
        if getattr(tr, "reached", True):
            shape = getattr(tr, "shape", None)
            key = None if shape is None else shape.key
            name = "point robots" if shape is None else _shape_name(shape)
            shapes.setdefault(key, [name, 0])[1] += 1
        else:
            status = str(getattr(tr, "status", "not reached"))
            failed[status] = failed.get(status, 0) + 1
    rows = []
    for name, n in shapes.values():
        rows.append(("many", f"{n} reached ({name})" if len(shapes) > 1 or name !=
                     "point robots" else f"{n} paths reached"))
    for status, n in failed.items():
        rows.append(("cross", f"{n} {status}"))
    return rows


def _colour_bar(cs, W: int, fs: int, face, text_w):
    """The colour bar with its title and the phi of its two ends and its middle."""
    from PIL import Image, ImageDraw

    bw = int(np.clip(0.26 * W, 90, 16 * fs))
    bh = max(8, fs - 2)
    ticks = [0.0, 0.5, 1.0]
    labels = [_fmt(float(cs.inverse(t))) for t in ticks]
    title = cs.label + "  (0 at the goal)" if cs.lo == 0 else cs.label
    width = max(bw + text_w(labels[-1]) // 2 + 2, text_w(title)) + 4
    height = fs + 4 + bh + 3 + fs + 4
    im = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    d = ImageDraw.Draw(im)
    d.text((0, 0), title, fill=(0, 0, 0, 255), font=face)
    y0 = fs + 4
    bar = np.repeat(colormap(np.linspace(0, 1, bw))[None], bh, axis=0)
    im.paste(Image.fromarray(bar, "RGB"), (0, y0))
    d.rectangle([0, y0, bw - 1, y0 + bh - 1], outline=(0, 0, 0, 255))
    for t, lab in zip(ticks, labels, strict=True):
        x = int(round(t * (bw - 1)))
        d.line([(x, y0 + bh), (x, y0 + bh + 2)], fill=(0, 0, 0, 255))
        tw = text_w(lab)
        tx = 0 if t == 0 else (bw - tw if t == 1 else x - tw // 2)
        d.text((max(0, tx), y0 + bh + 3), lab, fill=(0, 0, 0, 255), font=face)
    return im


def _swatches(rows, fs: int, face, text_w):
    """One row per ``(kind, label)``: the hatch (``kind = "hatch"``) or a path's colour."""
    from PIL import Image, ImageDraw

    sw = fs + 6
    width = sw + 6 + max(text_w(t) for _, t in rows) + 2
    height = len(rows) * (fs + 5)
    im = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    d = ImageDraw.Draw(im)
    for n, (kind, label) in enumerate(rows):
        y = n * (fs + 5)
        if kind == "hatch":
            patch = np.empty((fs, sw, 3), dtype=np.uint8)
            stripes = hatch((fs, sw), 4)
            patch[stripes] = UNSOLVED_RGB[1]
            patch[~stripes] = UNSOLVED_RGB[0]
            im.paste(Image.fromarray(patch, "RGB"), (0, y + 1))
            d.rectangle([0, y + 1, sw - 1, y + fs], outline=(0, 0, 0, 255))
        elif kind == "inflated":
            d.rectangle([0, y + 1, sw - 1, y + fs], fill=(*INFLATED_RGB, 255),
                        outline=(0, 0, 0, 255))
        elif kind == "cross":
            c, cx, cy = fs // 2 - 1, sw // 2, y + fs // 2 + 1
            for dy in (-c, c):
                d.line([(cx - c, cy - dy), (cx + c, cy + dy)], fill=(*HALO_RGB, 255), width=4)
                d.line([(cx - c, cy - dy), (cx + c, cy + dy)], fill=(255, 40, 40, 255), width=2)
        elif kind == "many":  # a group: short strokes of the palette's first colours
            cy = y + fs // 2 + 1
            d.line([(0, cy), (sw, cy)], fill=(*HALO_RGB, 255), width=5)
            step = max(2, sw // 4)
            for j, x in enumerate(range(0, sw, step)):
                d.line([(x, cy), (min(sw, x + step), cy)], fill=(*PALETTE[j], 255), width=3)
        else:
            cy = y + fs // 2 + 1
            d.line([(0, cy), (sw, cy)], fill=(*HALO_RGB, 255), width=5)
            d.line([(0, cy), (sw, cy)], fill=(*kind, 255), width=3)
        d.text((sw + 6, y), label, fill=(0, 0, 0, 255), font=face)
    return im


def stack(blocks, gap: int = 8):
    """The blocks one above the other, ``gap`` pixels apart, as one RGBA image."""
    from PIL import Image

    width = max(b.width for b in blocks)
    height = sum(b.height for b in blocks) + gap * (len(blocks) - 1)
    out = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    y = 0
    for b in blocks:
        out.alpha_composite(b, (0, y))
        y += b.height + gap
    return out


# -- inside the map ---------------------------------------------------------------------

def _integral(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0] + 1, a.shape[1] + 1))
    out[1:, 1:] = np.cumsum(np.cumsum(a, axis=0), axis=1)
    return out


PAD = 6


def content_mask(free, k) -> np.ndarray:
    """Per pixel, whether it shows map content: a free cell, an obstacle or unknown cell
    next to one (the walls that bound the free space), or an obstacle that does not reach
    the image's edge (a shelf, a pillar, a block inside the building).  What is left is
    the land beyond the walls: the unknown border of a ROS map, the thick outside."""
    from scipy import ndimage

    free = np.asarray(free, dtype=bool)
    near = ndimage.binary_dilation(free, structure=np.ones((3, 3), dtype=bool))
    labels, _ = ndimage.label(~free)
    edge = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    outside = np.isin(labels, edge[edge > 0])
    cells = near | ~outside
    return np.repeat(np.repeat(cells, k, axis=0), k, axis=1)


def legend_size(blocks) -> tuple[int, int]:
    """``(width, height)`` of the legend's box (blocks stacked, with its padding)."""
    body = stack(blocks, 8)
    return body.width + 2 * PAD, body.height + 2 * PAD


def place_inside(blocks, marks, content, *, force: bool):
    """Where the legend's box goes inside the map: its top-left pixel, or ``None``.

    ``marks`` is the mask of the pixels of paths and markers, ``content`` that
    of map content (:func:`content_mask`), both of the map image's size.  Every
    place on a lattice of steps of about a quarter of the box over the whole
    image is scored by the path pixels it would hide, then the content pixels,
    then its distance to the nearest corner, and the least wins.  Unless
    ``force``, ``None`` (the caller puts the legend below the map) when the
    box is wider or taller than half the image or the best place still hides
    a pixel of a path or a marker.
    """
    bw, bh = legend_size(blocks)
    H, W = marks.shape
    if bw > W - 4 or bh > H - 4 or (not force and (bw > 0.5 * W or bh > 0.5 * H)):
        return None
    step_x, step_y = max(2, bw // 4), max(2, bh // 4)
    xs = np.unique(np.concatenate([np.arange(2, W - bw - 1, step_x), [W - bw - 2]]))
    ys = np.unique(np.concatenate([np.arange(2, H - bh - 1, step_y), [H - bh - 2]]))
    X, Y = np.meshgrid(xs, ys)

    def covered(mask):
        sat = _integral(mask.astype(np.float64))
        return sat[Y + bh, X + bw] - sat[Y, X + bw] - sat[Y + bh, X] + sat[Y, X]

    hidden, cover = covered(marks), covered(content)
    corner = np.minimum(X - 2, W - bw - 2 - X) + np.minimum(Y - 2, H - bh - 2 - Y)
    order = np.lexsort((X.ravel(), Y.ravel(), corner.ravel(), cover.ravel(), hidden.ravel()))
    best = order[0]
    if not force and hidden.ravel()[best] > 0:
        return None
    return int(X.ravel()[best]), int(Y.ravel()[best])


def paste_inside(img, blocks, spot):
    """``img`` with the legend ``blocks`` in a white box whose top-left pixel is ``spot``."""
    from PIL import Image, ImageDraw

    body = stack(blocks, 8)
    bw, bh = body.width + 2 * PAD, body.height + 2 * PAD
    box = Image.new("RGBA", (bw, bh), (255, 255, 255, 225))
    ImageDraw.Draw(box).rectangle([0, 0, bw - 1, bh - 1], outline=(60, 60, 60, 255))
    box.alpha_composite(body, (PAD, PAD))
    out = img.convert("RGBA")
    out.alpha_composite(box, spot)
    return out.convert("RGB")


# -- below the map ----------------------------------------------------------------------

def add_below(img, blocks, caption):
    """``img`` on top of a white strip holding the legend ``blocks`` and ``caption``.

    The blocks go in rows that fit the width; the caption (``\\n`` starts a
    paragraph) is wrapped to it.  The map part of the image is unchanged.
    """
    from PIL import Image, ImageDraw

    W, H = img.size
    pad, gap = 8, 24
    fs = font_size(W, H)
    face = font(fs + 1)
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
                if cur and probe.textbbox((0, 0), trial, font=face)[2] > W - 2 * pad:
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
        d.text((pad, y), line, fill=(0, 0, 0, 255), font=face)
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
    return add_below(image, [], caption)
