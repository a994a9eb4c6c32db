"""A rigid footprint placed at poses of the (x, y, θ) lattice, and its exact clearance.

* **Poses live on a lattice** (:class:`Lattice`): positions every ``1/sub``
  cell, headings every ``360/K`` degrees.
* **Collision** is decided for the footprint grown by ``margin`` cells (a
  Minkowski sum with a square of half-size ``margin``): a cell is hit when its
  closed square meets the grown polygon.  In one lattice motion -- a
  translation step of at most ``√2/sub`` or a rotation by one heading step --
  every point of the robot stays within ``margin`` of where it is at one of the
  two end poses (half a translation step, or the chord ``2 R sin(Δθ/4)`` of a
  half rotation), so checking both end poses proves the whole motion, with the
  translation and the rotation interpolated in between, collision free.  No
  motion is ever output that was not proved this way.
* The margin is a small fraction of the robot's size (3.5% of its
  circumscribed radius, 4.5% where that buys a lattice on the cell centres),
  never below :data:`MIN_MARGIN` cells; the lattice is as coarse as that
  margin allows, so a robot of 0.8 m on a 3 cm map gets 72 headings on the
  cell centres and a 10-cell robot on a coarse map 72 headings on a
  quarter-cell lattice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .shape import Shape

__all__ = ["Lattice", "MIN_MARGIN", "MARGIN_FRACTION", "Footprint", "polygon_at",
           "cells_touching", "cells_touching_many", "footprint_clearance",
           "polygon_square_distance", "point_in_polygon", "inscribed_radius"]

#: The smallest margin (cells) kept around a footprint.
MIN_MARGIN = 0.2
#: The margin as a fraction of the robot's circumscribed radius (when larger).
MARGIN_FRACTION = 0.035
#: A large robot may trade a margin of up to this fraction of its radius for a lattice on
#: the cell centres alone (``sub = 1``, which needs a margin of at least √2/2 cells).
COARSE_FRACTION = 0.045
#: The finest position lattice: 4 positions per cell along each axis.
MAX_SUB = 4


@dataclass(frozen=True)
class Lattice:
    """The pose lattice of one shape: ``sub`` positions per cell, ``headings`` angles,
    and the ``margin`` (cells) that proves every lattice motion between two free poses."""

    sub: int
    headings: int
    margin: float

    @classmethod
    def for_radius(cls, radius: float) -> Lattice:
        """The coarsest lattice whose motions the margin covers, for a circumscribed radius."""
        r = max(float(radius), 0.5)
        margin = max(MARGIN_FRACTION * r, MIN_MARGIN)
        # half a diagonal step, sqrt(2) / (2 sub), within the margin
        sub = min(max(math.ceil(math.sqrt(2.0) / (2.0 * margin) - 1e-9), 1), MAX_SUB)
        if sub > 1 and COARSE_FRACTION * r >= math.sqrt(0.5):
            sub, margin = 1, COARSE_FRACTION * r
        margin = max(margin, math.sqrt(2.0) / (2.0 * sub))
        # the chord of half a heading step, 2 r sin(pi / (2 K)), within the margin
        k = math.pi / (2.0 * math.asin(min(margin / (2.0 * r), 1.0)))
        k = int(min(max(math.ceil(k / 8 - 1e-9) * 8, 16), 360))
        return cls(sub=sub, headings=k, margin=margin)

    @property
    def step(self) -> float:
        """The translation step, in cells."""
        return 1.0 / self.sub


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


def cells_touching_many(polys: np.ndarray, half: float) -> list[np.ndarray]:
    """:func:`cells_touching` of each polygon of ``polys`` (``(m, vertices, 2)``), at once.

    The same tests, in the same floating-point operations, over the cells of one
    box round them all (a cell beyond a polygon's own box meets none of its tests).
    """
    polys = np.asarray(polys, dtype=np.float64)
    xmin, ymin = polys.min(axis=(0, 1))
    xmax, ymax = polys.max(axis=(0, 1))
    cols = np.arange(math.floor(xmin - half) - 1, math.ceil(xmax + half) + 2)
    rows = np.arange(math.floor(ymin - half) - 1, math.ceil(ymax + half) + 2)
    cc, rr = np.meshgrid(cols, rows)
    cx, cy = cc.ravel().astype(np.float64), rr.ravel().astype(np.float64)
    m, n = polys.shape[:2]
    vx, vy = polys[:, :, 0, None], polys[:, :, 1, None]        # (m, n, 1)
    hit = ((np.abs(vx - cx) <= half) & (np.abs(vy - cy) <= half)).any(axis=1)
    inside = np.zeros((m, cx.size), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(n):
            x1, y1 = polys[:, i, 0, None], polys[:, i, 1, None]
            x2, y2 = polys[:, (i + 1) % n, 0, None], polys[:, (i + 1) % n, 1, None]
            # a horizontal edge crosses no row (its quotient is never used)
            crosses = (y1 > cy) != (y2 > cy)
            xc = x1 + (cy - y1) * (x2 - x1) / (y2 - y1)
            inside ^= crosses & (xc > cx)
        hit |= inside
        for i in range(n):
            x1, y1 = polys[:, i, 0, None], polys[:, i, 1, None]
            x2, y2 = polys[:, (i + 1) % n, 0, None], polys[:, (i + 1) % n, 1, None]
            dx, dy = x2 - x1, y2 - y1
            lo = np.zeros((m, cx.size))
            hi = np.ones((m, cx.size))
            ok = np.ones((m, cx.size), dtype=bool)
            for p, q in ((-dx, x1 - (cx - half)), (dx, (cx + half) - x1),
                         (-dy, y1 - (cy - half)), (dy, (cy + half) - y1)):
                t = q / p
                ok &= (p != 0) | (q >= 0)
                lo = np.where(p < 0, np.maximum(lo, t), lo)
                hi = np.where(p > 0, np.minimum(hi, t), hi)
            hit |= ok & (lo <= hi)
    r, c = rr.ravel(), cc.ravel()
    return [np.stack([r[h], c[h]], axis=1).astype(np.int64) for h in hit]


class Footprint:
    """A shape's grown footprints on its pose lattice, cached by (phase, heading)."""

    def __init__(self, shape: Shape, lattice: Lattice | None = None) -> None:
        self.shape = shape
        self.outline = shape.outline()
        self.radius = shape.circumradius
        self.lattice = lattice or Lattice.for_radius(self.radius)
        self.K = self.lattice.headings
        self.sub = self.lattice.sub
        self.margin = self.lattice.margin
        self._cache: dict[tuple[int, int, int], np.ndarray] = {}

    def theta(self, k: int) -> float:
        """Heading ``k`` in degrees."""
        return (k % self.K) * 360.0 / self.K

    def heading_index(self, theta_deg: float) -> int:
        """The lattice heading nearest to ``theta_deg``."""
        return int(round((theta_deg % 360.0) * self.K / 360.0)) % self.K

    def cells_hit(self, px: int, py: int, k: int) -> np.ndarray:
        """Cells ``(drow, dcol)`` hit by the grown footprint at phase ``(px, py)``, heading ``k``.

        The position is ``(px / sub, py / sub)`` cells from the centre of cell ``(0, 0)``.
        """
        key = (px, py, k % self.K)
        off = self._cache.get(key)
        if off is None:
            poly = polygon_at(self.outline, px / self.sub, py / self.sub, self.theta(k))
            off = cells_touching(poly, 0.5 + self.margin)
            self._cache[key] = off
        return off

    def cells_hit_all(self, px: int, py: int, headings: int | None = None) -> list[np.ndarray]:
        """:meth:`cells_hit` of the headings ``0 .. headings - 1`` (all if None) at a phase."""
        ks = range(self.K if headings is None else headings)
        todo = [k for k in ks if (px, py, k) not in self._cache]
        if todo:
            polys = [polygon_at(self.outline, px / self.sub, py / self.sub, self.theta(k))
                     for k in todo]
            for k, off in zip(todo, cells_touching_many(np.stack(polys), 0.5 + self.margin),
                              strict=True):
                self._cache[(px, py, k)] = off
        return [self._cache[(px, py, k)] for k in ks]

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
    that the clearance is reported as ``reach``.  Poses are taken nearest the
    walls first, by a distance-transform bound (the footprint lies within its
    circumscribed disc, and a point's clearance is at least the centre distance
    of its cell, less half a diagonal and its offset); once that bound reaches
    the smallest exact clearance found, no further pose can be nearer.
    """
    h, w = free.shape
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    theta = np.asarray(theta, dtype=np.float64).ravel()
    if x.size != y.size or x.size != theta.size:
        raise ValueError("x, y and theta differ in length")
    if x.size == 0:
        return reach
    blocked = np.pad(~free, 1, constant_values=True)
    rad = float(np.hypot(outline[:, 0], outline[:, 1]).max())
    m = int(math.ceil(rad + reach)) + 2
    # a crop round the poses: squares beyond it are more than ``reach`` from every footprint
    c0 = max(int(math.floor(x.min())) - m, -1)
    c1 = min(int(math.ceil(x.max())) + m, w)
    r0 = max(int(math.floor(y.min())) - m, -1)
    r1 = min(int(math.ceil(y.max())) + m, h)
    crop = blocked[r0 + 1:r1 + 2, c0 + 1:c1 + 2]
    if not crop.any():
        return reach
    from scipy import ndimage

    edt = ndimage.distance_transform_edt(~crop)
    rr = np.clip(np.floor(y + 0.5).astype(np.int64) - r0, 0, crop.shape[0] - 1)
    cc = np.clip(np.floor(x + 0.5).astype(np.int64) - c0, 0, crop.shape[1] - 1)
    off = np.hypot(x - (cc + c0), y - (rr + r0))
    bound = edt[rr, cc] - math.sqrt(0.5) - off - rad
    best = reach
    for i in np.argsort(bound, kind="stable"):
        if bound[i] >= best:
            break
        poly = polygon_at(outline, x[i], y[i], theta[i])
        # squares farther than the best so far cannot lower it
        lo = np.floor(poly.min(axis=0) - best).astype(int)
        hi = np.ceil(poly.max(axis=0) + best).astype(int)
        a0, b0 = max(lo[0], -1), max(lo[1], -1)
        a1, b1 = min(hi[0], w), min(hi[1], h)
        sub = blocked[b0 + 1:b1 + 2, a0 + 1:a1 + 2]
        br, bc = np.nonzero(sub)
        if br.size == 0:
            continue
        d = polygon_square_distance(poly, (bc + a0).astype(float), (br + b0).astype(float))
        best = min(best, float(d.min()))
        if best <= 0.0:
            return 0.0
    return best


def polygon_square_distance(poly: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Exact distance from a polygon to each closed unit square centred at ``(bx, by)``.

    0 where they meet: a polygon vertex in the square, a square corner in the
    polygon, or an edge of one crossing an edge of the other.  Otherwise the
    two are apart and the distance is the smallest from a vertex of one to an
    edge of the other.
    """
    poly = np.asarray(poly, dtype=np.float64)
    bx = np.asarray(bx, dtype=np.float64)
    by = np.asarray(by, dtype=np.float64)
    n = len(poly)
    d = np.full(bx.size, np.inf)
    # polygon vertices to squares (0 when inside one)
    for vx, vy in poly:
        ex = np.maximum(np.abs(vx - bx) - 0.5, 0.0)
        ey = np.maximum(np.abs(vy - by) - 0.5, 0.0)
        d = np.minimum(d, np.hypot(ex, ey))
    corners = ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))
    for i in range(n):
        ax, ay = poly[i]
        qx, qy = poly[(i + 1) % n]
        ux, uy = qx - ax, qy - ay
        ll = ux * ux + uy * uy
        for ox, oy in corners:
            px_, py_ = bx + ox, by + oy
            t = np.clip(((px_ - ax) * ux + (py_ - ay) * uy) / ll, 0.0, 1.0)
            d = np.minimum(d, np.hypot(px_ - (ax + t * ux), py_ - (ay + t * uy)))
        # the edge crossing the square (Liang-Barsky): they meet
        lo = np.zeros(bx.size)
        hi = np.ones(bx.size)
        ok = np.ones(bx.size, dtype=bool)
        for p, q in ((-ux, ax - (bx - 0.5)), (ux, (bx + 0.5) - ax),
                     (-uy, ay - (by - 0.5)), (uy, (by + 0.5) - ay)):
            if p == 0:
                ok &= q >= 0
            else:
                t = q / p
                if p < 0:
                    lo = np.maximum(lo, t)
                else:
                    hi = np.minimum(hi, t)
        d[ok & (lo <= hi)] = 0.0
    # a square corner (or the whole square) inside the polygon: they meet
    for ox, oy in corners:
        d[point_in_polygon(poly, bx + ox, by + oy)] = 0.0
    return d


def inscribed_radius(outline: np.ndarray) -> float:
    """Radius of the largest disc about the body origin inside the polygon (0 if outside)."""
    pts = np.asarray(outline, dtype=np.float64)
    if not point_in_polygon(pts, np.zeros(1), np.zeros(1))[0]:
        return 0.0
    a, b = pts, np.roll(pts, -1, axis=0)
    e = b - a
    t = np.clip(-(a * e).sum(axis=1) / (e * e).sum(axis=1), 0.0, 1.0)
    foot = a + t[:, None] * e
    return float(np.hypot(foot[:, 0], foot[:, 1]).min())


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
