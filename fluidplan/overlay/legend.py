"""The legend (colour bar, unsolved hatch, path names) and where it goes; captions; fonts.

A legend is a list of small RGBA *blocks*: the colour bar of phi, then a block
of swatches (the unsolved hatch, the names of up to eight paths).  Inside the
map it goes in the place along the border that hides the least (no path and
no goal if possible, then as few free cells as possible; an integral image
makes each candidate place O(1)); below the map it goes in a white strip,
with an optional caption wrapped to the image's width.
"""

from __future__ import annotations

import numpy as np

from ..core.grid import cells_of
from .colour import HALO_RGB, UNSOLVED_RGB, colormap, path_color
from .raster import hatch

__all__ = ["font", "font_size", "legend_blocks", "busy_cells", "place_inside", "add_below",
           "add_caption"]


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

def legend_blocks(cs, unsolved: bool, traces, size) -> list:
    """The legend's blocks, small RGBA images: the colour bar, then the swatches.

    Parameters
    ----------
    cs:
        The :class:`~fluidplan.overlay.colour.ColorScale` drawn, or ``None``
        (no colour bar).
    unsolved:
        Whether unsolved free cells are hatched on the map (a swatch says so).
    traces:
        The paths drawn; the reached ones with poses are named if there are at
        most eight.
    size:
        ``(W, H)`` of the map image (sets the font size and the bar's width).
    """
    W, H = size
    fs = font_size(W, H)
    face = font(fs)
    text_w = _text_width(face)
    blocks = []
    if cs is not None:
        blocks.append(_colour_bar(cs, W, fs, face, text_w))
    rows = []
    if unsolved:
        rows.append(("hatch", "free, not solved (no goal)"))
    named = [(i, tr) for i, tr in enumerate(traces)
             if np.asarray(tr.x).size >= 2 and getattr(tr, "reached", True)]
    if 0 < len(named) <= 8:
        for i, tr in named:
            rows.append((path_color(tr, i), str(tr.name)[:24]))
    if rows:
        blocks.append(_swatches(rows, fs, face, text_w))
    return blocks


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
        else:
            cy = y + fs // 2 + 1
            d.line([(0, cy), (sw, cy)], fill=(*HALO_RGB, 255), width=5)
            d.line([(0, cy), (sw, cy)], fill=(*kind, 255), width=3)
        d.text((sw + 6, y), label, fill=(0, 0, 0, 255), font=face)
    return im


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


# -- inside the map ---------------------------------------------------------------------

def busy_cells(free, traces, potential) -> tuple[np.ndarray, np.ndarray]:
    """What a legend box would hide, per cell: ``(free, marks)``.

    ``free`` is the free mask as floats; ``marks`` counts the path samples
    there (every half cell), with a heavy weight on each start dot, goal and
    source, whose markers are wider than their cell.
    """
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
        r, c = cells_of(x, y)
        r, c = np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)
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


def place_inside(img, blocks, busy, k, *, force: bool):
    """``img`` with the legend ``blocks`` in a white box inside the map, or ``img`` unchanged.

    The box goes where it hides the least of ``busy`` (:func:`busy_cells`):
    corners first, then along the edges.  Unless ``force``, no box is drawn
    when it would cover more than half the map's width or height, or hide a
    path or a goal wherever it goes.
    """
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
