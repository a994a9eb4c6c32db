"""A rigid robot's footprint in its body frame, and the polygon geometry it needs.

Body x points along the robot's heading, body y to its left; the body origin is
the point a pose names and the robot turns about (SPEC.md, "Shaped robots").
Lengths are in cells once the scenario reader has scaled them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError

__all__ = ["Shape", "is_simple_polygon", "MAX_POLYGON_VERTICES"]


def _polygon_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


#: The most vertices a polygon footprint may have.  A robot's outline needs tens; the
#: configuration space costs about 30 ms a vertex to build (256: ~10 s on a small map),
#: so a traced outline of thousands would take many minutes.  Validation itself is
#: vectorised (256 vertices: a few milliseconds).
MAX_POLYGON_VERTICES = 256
#: Rows of the pair tables compared at once (bounds their memory).
_ROWS = 256


def _orient(ax, ay, bx, by, cx, cy):
    """Sign of the turn a -> b -> c: 1 left, -1 right, 0 collinear (within 1e-12)."""
    v = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return np.where(np.abs(v) < 1e-12, 0, np.sign(v))


def _on_segment(ax, ay, bx, by, cx, cy):
    """c lies in the bounding box of segment a-b (for a collinear c: on the segment)."""
    return ((np.minimum(ax, bx) - 1e-12 <= cx) & (cx <= np.maximum(ax, bx) + 1e-12)
            & (np.minimum(ay, by) - 1e-12 <= cy) & (cy <= np.maximum(ay, by) + 1e-12))


def is_simple_polygon(points: np.ndarray) -> bool:
    """No two non-adjacent edges touch (closed segments), and no repeated vertex.

    Every pair of vertices and of edges is tested, vectorised over blocks of
    :data:`_ROWS` rows: quadratic work, but in numpy, so the
    :data:`MAX_POLYGON_VERTICES` a footprint may have take milliseconds.
    """
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    x, y = p[:, 0], p[:, 1]
    bx, by = np.roll(x, -1), np.roll(y, -1)          # edge i runs from p[i] to p[i + 1]
    j = np.arange(n)
    for lo in range(0, n, _ROWS):
        i = np.arange(lo, min(lo + _ROWS, n))[:, None]
        # a repeated vertex, judged as np.allclose(p[i], p[j]) is
        same = np.all(np.abs(p[i] - p[None, :, :]) <= 1e-8 + 1e-5 * np.abs(p[None, :, :]),
                      axis=-1)
        if np.any(same & (j[None, :] > i)):
            return False
        xi, yi, ui, vi = x[i], y[i], bx[i], by[i]
        xj, yj, uj, vj = x[None, :], y[None, :], bx[None, :], by[None, :]
        o1 = _orient(xi, yi, ui, vi, xj, yj)
        o2 = _orient(xi, yi, ui, vi, uj, vj)
        o3 = _orient(xj, yj, uj, vj, xi, yi)
        o4 = _orient(xj, yj, uj, vj, ui, vi)
        touch = (o1 != o2) & (o3 != o4)
        touch |= (o1 == 0) & _on_segment(xi, yi, ui, vi, xj, yj)
        touch |= (o2 == 0) & _on_segment(xi, yi, ui, vi, uj, vj)
        touch |= (o3 == 0) & _on_segment(xj, yj, uj, vj, xi, yi)
        touch |= (o4 == 0) & _on_segment(xj, yj, uj, vj, ui, vi)
        # each pair once, adjacent edges (sharing a vertex) excluded
        later = j[None, :] > i
        adjacent = (j[None, :] == i + 1) | ((i == 0) & (j[None, :] == n - 1))
        if np.any(touch & later & ~adjacent):
            return False
    return True


@dataclass(frozen=True, eq=False)
class Shape:
    """A rigid robot footprint in its body frame (x forward, y left), in cells.

    ``kind`` is ``"rectangle"`` (``length`` along x, ``width`` along y,
    centred on the origin), ``"polygon"`` (``points``, in order) or
    ``"circle"`` (``radius``).  The body origin is the point a pose names and
    the robot rotates about.
    """

    kind: str
    length: float = 0.0
    width: float = 0.0
    radius: float = 0.0
    points: np.ndarray | None = None

    def __post_init__(self) -> None:
        def bad(msg, key, value):
            raise InputError(msg, key=f"shape.{key}" if key else "shape", value=value)

        if self.kind == "rectangle":
            for key in ("length", "width"):
                v = getattr(self, key)
                if not (math.isfinite(v) and v > 0):
                    bad("must be a positive number", key, v)
        elif self.kind == "circle":
            if not (math.isfinite(self.radius) and self.radius > 0):
                bad("must be a positive number", "radius", self.radius)
        elif self.kind == "polygon":
            pts = None if self.points is None else np.asarray(self.points, dtype=np.float64)
            if pts is None or pts.ndim != 2 or pts.shape[1] != 2:
                bad("must be a list of [x, y] points", "points", self.points)
            if len(pts) < 3:
                bad("a polygon needs at least 3 points", "points", len(pts))
            if len(pts) > MAX_POLYGON_VERTICES:
                bad(f"a polygon may have at most {MAX_POLYGON_VERTICES} vertices; simplify "
                    "the outline", "points", len(pts))
            if not np.all(np.isfinite(pts)):
                bad("points must be finite numbers", "points", pts.tolist())
            if np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-9) < 2:
                bad("points are collinear: the polygon has no area", "points", pts.tolist())
            if not is_simple_polygon(pts):
                bad("polygon is not simple (its edges cross or touch)", "points",
                    pts.tolist())
            if abs(_polygon_area(pts)) < 1e-9:
                bad("the polygon has no area", "points", pts.tolist())
            if _polygon_area(pts) < 0:
                pts = pts[::-1].copy()  # counter-clockwise in the body frame
            pts.setflags(write=False)
            object.__setattr__(self, "points", pts)
        else:
            raise InputError("must be rectangle, polygon or circle", key="shape.type",
                             value=self.kind)

    def outline(self, circle_segments: int = 32) -> np.ndarray:
        """The footprint as a counter-clockwise polygon ``(n, 2)`` in the body frame.

        A circle becomes its circumscribed regular polygon (it contains the disc,
        so collision checks on it stay conservative).
        """
        if self.kind == "rectangle":
            a, b = self.length / 2.0, self.width / 2.0
            return np.array([[-a, -b], [a, -b], [a, b], [-a, b]], dtype=np.float64)
        if self.kind == "circle":
            k = circle_segments
            r = self.radius / math.cos(math.pi / k)
            t = (np.arange(k) + 0.5) * (2 * math.pi / k)
            return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        return np.asarray(self.points)

    @property
    def circumradius(self) -> float:
        """Distance from the body origin to the farthest footprint point."""
        if self.kind == "circle":
            return self.radius
        return float(np.max(np.hypot(*self.outline().T)))

    @property
    def min_width(self) -> float:
        """The smallest width of the footprint over all directions (rotating calipers).

        The minimum is reached with an edge of the convex hull flush, so the
        smallest extent perpendicular to a hull edge is exact.
        """
        if self.kind == "circle":
            return 2.0 * self.radius
        hull = _convex_hull(self.outline())
        best = math.inf
        for i in range(len(hull)):
            a, b = hull[i], hull[(i + 1) % len(hull)]
            e = b - a
            n = np.array([-e[1], e[0]]) / math.hypot(*e)
            proj = hull @ n
            best = min(best, float(proj.max() - proj.min()))
        return best

    def scaled(self, factor: float) -> Shape:
        """The same shape with every length multiplied by ``factor`` (frame -> cells)."""
        pts = None if self.points is None else np.asarray(self.points) * factor
        return Shape(self.kind, self.length * factor, self.width * factor,
                     self.radius * factor, pts)

    @property
    def key(self) -> tuple:
        """A hashable identity: two shapes with the same key have the same footprint."""
        d = self.describe()
        if d["type"] == "polygon":
            return ("polygon", tuple(tuple(p) for p in d["points"]))
        return tuple([d["type"]] + [d[k] for k in sorted(d) if k != "type"])

    def describe(self) -> dict:
        if self.kind == "rectangle":
            return {"type": "rectangle", "length": self.length, "width": self.width}
        if self.kind == "circle":
            return {"type": "circle", "radius": self.radius}
        return {"type": "polygon", "points": np.asarray(self.points).tolist()}


def _convex_hull(pts: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain: the convex hull, counter-clockwise, no repeated point."""
    p = sorted(map(tuple, np.asarray(pts, dtype=np.float64)))

    def half(points):
        out: list = []
        for q in points:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])
