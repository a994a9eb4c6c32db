"""Polygons rasterised onto the grid, and the seed's Fig. 1 map drawn with them."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ._common import (
    _block_border,
    _check_int,
    keep_largest_region,
)


# -- 7. figure 1 --------------------------------------------------------------
def fill_polygon(shape: tuple[int, int], vertices: Sequence[Sequence[float]]) -> np.ndarray:
    """Rasterise a polygon by the cell-centre-inside test.

    Parameters
    ----------
    shape : (int, int)
        ``(height, width)`` of the output.
    vertices : sequence of (x, y)
        Polygon vertices in grid coordinates, ``x`` = column, ``y`` = row,
        cell centres at integers; the polygon closes itself.

    Returns
    -------
    ndarray of bool, shape ``shape``
        ``True`` where the cell centre lies inside the polygon.

    Notes
    -----
    Even-odd rule with a ray towards ``+x`` (PNPOLY), evaluated for all cells
    of the polygon's bounding box at once, one edge at a time.  An edge counts
    for the rows ``y`` with ``min(y0, y1) <= y < max(y0, y1)`` and for the
    centres strictly left of it (half-open), so a centre exactly on the top or
    left boundary is in, on the bottom or right boundary out, and two polygons
    sharing an edge never both claim a centre on it.
    Self-intersecting polygons follow the even-odd rule.
    """
    height, width = (int(s) for s in shape)
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise ValueError("vertices must be a sequence of at least three (x, y) pairs")
    if not np.isfinite(v).all():
        raise ValueError("vertices must be finite")
    out = np.zeros((height, width), dtype=bool)
    x, y = v[:, 0], v[:, 1]
    r0, r1 = max(0, math.ceil(y.min())), min(height - 1, math.floor(y.max()))
    c0, c1 = max(0, math.ceil(x.min())), min(width - 1, math.floor(x.max()))
    if r0 > r1 or c0 > c1:
        return out
    rows = np.arange(r0, r1 + 1, dtype=np.float64)[:, None]
    cols = np.arange(c0, c1 + 1, dtype=np.float64)[None, :]
    inside = np.zeros((len(rows), cols.shape[1]), dtype=bool)
    for (x0, y0), (x1, y1) in zip(v, np.roll(v, -1, axis=0), strict=True):
        if y0 == y1:
            continue  # a horizontal edge is never crossed by a horizontal ray
        spans = (y0 > rows) != (y1 > rows)
        x_cross = x0 + (rows - y0) * (x1 - x0) / (y1 - y0)
        inside ^= spans & (cols < x_cross)
    out[r0:r1 + 1, c0:c1 + 1] = inside
    return out


#: The three obstacles of :func:`fig1`, in fractions of the room side (x, y).
FIG1_OBSTACLES = (
    ((0.14, 0.20), (0.42, 0.14), (0.26, 0.44)),  # triangle
    ((0.56, 0.24), (0.84, 0.16), (0.88, 0.44), (0.60, 0.48)),  # quadrilateral
    ((0.30, 0.62), (0.50, 0.56), (0.64, 0.72), (0.50, 0.88), (0.28, 0.80)),  # pentagon
)


def fig1(size: int = 64) -> np.ndarray:
    """A closed square room with three polygonal obstacles, after Fig. 1 of Li & Bui.

    Parameters
    ----------
    size : int
        Side of the square map in cells (at least 16).

    Returns
    -------
    ndarray of bool, shape (size, size)

    Notes
    -----
    A triangle, a quadrilateral and a pentagon, defined in fractions of the
    side and scaled with ``size``; rasterised with :func:`fill_polygon`.  The
    obstacles are at least ~0.07 of the side from each other and from the
    walls, so the free space is one region by construction; the largest
    4-connected component is kept anyway as a guard against rasterisation
    at small sizes.
    """
    size = _check_int("size", size, minimum=16)
    obstacles = np.zeros((size, size), dtype=bool)
    for poly in FIG1_OBSTACLES:
        # Fractions measure from the room's outer edge (x = -0.5) to the far edge.
        obstacles |= fill_polygon((size, size), np.asarray(poly) * size - 0.5)
    return keep_largest_region(_block_border(~obstacles))
