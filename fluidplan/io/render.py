"""Overlay images drawn with Pillow (no GUI, no display)."""

from __future__ import annotations

import numpy as np

from .atomic import atomic_write

__all__ = ["render_overlay", "save_png"]


def render_overlay(potential, paths=(), *, scale: int = 2, layers=None):
    """The map with every path drawn on it (a first, plain version)."""
    from PIL import Image, ImageDraw

    grid = potential.grid
    img = np.full(grid.shape + (3,), 255, dtype=np.uint8)
    img[grid.state == 1] = (40, 40, 40)
    img[grid.state == 2] = (150, 150, 160)
    im = Image.fromarray(img, "RGB").resize((grid.width * scale, grid.height * scale),
                                            Image.NEAREST)
    d = ImageDraw.Draw(im)
    for k, p in enumerate(paths):
        if not p.reached or p.x.size < 2:
            continue
        color = _PALETTE[k % len(_PALETTE)]
        pts = [((x + 0.5) * scale, (y + 0.5) * scale) for x, y in zip(p.x, p.y, strict=True)]
        d.line(pts, fill=color, width=max(1, scale // 2))
    return im


def save_png(image, target) -> None:
    with atomic_write(target, "wb") as fh:
        image.save(fh, format="PNG", optimize=False)


_PALETTE = [(230, 25, 75), (60, 180, 75), (0, 130, 200), (245, 130, 48), (145, 30, 180),
            (70, 240, 240), (240, 50, 230), (210, 245, 60), (0, 128, 128), (170, 110, 40)]
