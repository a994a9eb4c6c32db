"""A rigid footprint placed at poses of the (x, y, θ) lattice, and its exact clearance.

* **Poses live on a lattice**: positions every ``1/SUB`` cell, headings every
  ``360/K`` degrees (``K`` grows with the robot, so that a rotation step moves
  no point of it along an arc longer than ``STEP`` cells).
* **Collision** is decided for the footprint grown by ``MARGIN`` cells (a
  Minkowski sum with a square): a cell is hit when its closed square meets
  the grown polygon.  In one lattice motion (a translation step of at most
  ``√2/SUB`` or a rotation step of arc at most ``STEP``) every point of the
  robot stays within ``max(√2/SUB, STEP) / 2 <= MARGIN`` of where it is at
  one of the two end poses, so checking both end poses proves the whole
  motion -- translation and rotation interpolated in between -- collision
  free.  No motion is ever output that was not proved this way.
"""

from __future__ import annotations

import math

import numpy as np

from .shape import Shape

__all__ = ["MARGIN", "SUB", "STEP", "Footprint", "polygon_at", "cells_touching",
           "orientation_count", "footprint_clearance", "point_in_polygon"]

#: Clearance kept around the footprint, in cells.
MARGIN = 0.2
#: Lattice positions per cell along each axis.
SUB = 4
#: Largest displacement of any robot point in one rotation step, in cells.
STEP = 0.4



def orientation_count(radius: float) -> int:
    """Headings on the lattice: enough that one step moves no point more than STEP."""
    k = math.ceil(2 * math.pi * max(radius, 0.5) / STEP)
    k = int(math.ceil(k / 8) * 8)
    return int(min(max(k, 16), 360))


def polygon_at(outline: np.ndarray, x: float, y: float, theta_deg: float) -> np.ndarray:
    """Body-frame outline -> grid coordinates at pose ``(x, y, θ)``.

    Body x points along θ (counter-clockwise on screen), body y to the left;
    grid y points down, so forward is ``(cos θ, -sin θ)`` and left
    ``(-sin θ, -cos θ)``.
    """
    t = math.radians(theta_deg)
    c, s = math.cos(t), math.sin(t)
    bx, by = outline[:, 0], outline[:, 1]
    return np.stack([x + bx * c - by * s, y - bx * s - by * c], axis=1)


def cells_touching(poly: np.ndarray, half: float) -> np.ndarray:
    """Offsets ``(drow, dcol)`` of cells whose square of half-size ``half`` meets ``poly``.

    A square meets a polygon iff a polygon vertex lies in it, its centre lies
    in the polygon (it is then inside), or an edge of the polygon crosses it.
    """
    xmin, ymin = poly.min(axis=0)
    xmax, ymax = poly.max(axis=0)
    cols = np.arange(math.floor(xmin - half) - 1, math.ceil(xmax + half) + 2)
    rows = np.arange(math.floor(ymin - half) - 1, math.ceil(ymax + half) + 2)
    cc, rr = np.meshgrid(cols, rows)
    cx, cy = cc.ravel().astype(np.float64), rr.ravel().astype(np.float64)
    hit = np.zeros(cx.size, dtype=bool)
    # vertices inside a square
    for vx, vy in poly:
        hit |= (np.abs(vx - cx) <= half) & (np.abs(vy - cy) <= half)
    # square centre inside the polygon
    hit |= point_in_polygon(poly, cx, cy)
    n = len(poly)
    # edges crossing a square: Liang-Barsky clip of each edge against every square
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        dx, dy = x2 - x1, y2 - y1
        lo = np.zeros(cx.size)
        hi = np.ones(cx.size)
        ok = np.ones(cx.size, dtype=bool)
        for p, q in ((-dx, x1 - (cx - half)), (dx, (cx + half) - x1),
                     (-dy, y1 - (cy - half)), (dy, (cy + half) - y1)):
            if p == 0:
                ok &= q >= 0
            else:
                t = q / p
                if p < 0:
                    lo = np.maximum(lo, t)
                else:
                    hi = np.minimum(hi, t)
        hit |= ok & (lo <= hi)
    return np.stack([rr.ravel()[hit], cc.ravel()[hit]], axis=1).astype(np.int64)


class Footprint:
    """A shape's grown footprints on the pose lattice, cached by (phase, heading)."""

    def __init__(self, shape: Shape, k: int | None = None, margin: float = MARGIN) -> None:
        self.shape = shape
        self.outline = shape.outline()
        self.radius = shape.circumradius
        self.K = k or orientation_count(self.radius + margin)
        self.margin = margin
        self._cache: dict[tuple[int, int, int], np.ndarray] = {}

    def theta(self, k: int) -> float:
        return (k % self.K) * 360.0 / self.K

    def heading_index(self, theta_deg: float) -> int:
        return int(round((theta_deg % 360.0) * self.K / 360.0)) % self.K

    def cells_hit(self, px: int, py: int, k: int) -> np.ndarray:
        """Cells hit by the grown footprint at sub-cell phase ``(px, py)``, heading ``k``."""
        key = (px, py, k % self.K)
        off = self._cache.get(key)
        if off is None:
            poly = polygon_at(self.outline, px / SUB, py / SUB, self.theta(k))
            off = cells_touching(poly, 0.5 + self.margin)
            self._cache[key] = off
        return off

    def offsets_at(self, x: float, y: float, theta_deg: float) -> tuple[np.ndarray, int, int]:
        """Cells hit at an arbitrary pose (not cached); returns offsets and the base cell."""
        cx, cy = math.floor(x), math.floor(y)
        poly = polygon_at(self.outline, x - cx, y - cy, theta_deg)
        return cells_touching(poly, 0.5 + self.margin), cy, cx


def footprint_clearance(free: np.ndarray, outline: np.ndarray, x, y, theta,
                        reach: float = 6.0) -> float:
    """Smallest distance (cells) from the footprint, over all poses, to an occupied square.

    Exact for each pose: the distance between a polygon and a square is the
    smallest vertex-to-edge distance between them (0 when they meet).  Only
    occupied cells within ``reach`` of the footprint are considered; beyond
    that the clearance is reported as ``reach``.
    """
    h, w = free.shape
    blocked = np.pad(~free, 1, constant_values=True)
    best = reach
    for px, py, pt in zip(x, y, theta, strict=True):
        poly = polygon_at(outline, px, py, pt)
        lo = np.floor(poly.min(axis=0) - reach).astype(int)
        hi = np.ceil(poly.max(axis=0) + reach).astype(int)
        c0, r0 = max(lo[0], -1), max(lo[1], -1)
        c1, r1 = min(hi[0], w), min(hi[1], h)
        sub = blocked[r0 + 1:r1 + 2, c0 + 1:c1 + 2]
        rr, cc = np.nonzero(sub)
        if rr.size == 0:
            continue
        by = (rr + r0).astype(float)
        bx = (cc + c0).astype(float)
        d = _poly_square_distance(poly, bx, by)
        best = min(best, float(d.min()))
        if best <= 0.0:
            return 0.0
    return best


def _poly_square_distance(poly: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Distance from a polygon to each unit square centred at ``(bx, by)``."""
    n = len(poly)
    d = np.full(bx.size, np.inf)
    # polygon vertices to squares
    for vx, vy in poly:
        ex = np.maximum(np.abs(vx - bx) - 0.5, 0.0)
        ey = np.maximum(np.abs(vy - by) - 0.5, 0.0)
        d = np.minimum(d, np.hypot(ex, ey))
    # square corners to polygon edges
    corners = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
    for i in range(n):
        ax, ay = poly[i]
        qx, qy = poly[(i + 1) % n]
        ux, uy = qx - ax, qy - ay
        ll = ux * ux + uy * uy
        for ox, oy in corners:
            px_, py_ = bx + ox, by + oy
            t = np.clip(((px_ - ax) * ux + (py_ - ay) * uy) / ll, 0.0, 1.0)
            d = np.minimum(d, np.hypot(px_ - (ax + t * ux), py_ - (ay + t * uy)))
    # overlap: a square centre inside the polygon, or touching (distance 0 already)
    d[point_in_polygon(poly, bx, by)] = 0.0
    return d


def point_in_polygon(poly: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Even-odd rule: which points ``(x, y)`` lie inside the polygon."""
    inside = np.zeros(x.size, dtype=bool)
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if y1 != y2:
            crosses = (y1 > y) != (y2 > y)
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            inside ^= crosses & (xc > x)
    return inside
