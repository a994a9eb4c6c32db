"""What a planning job is made of: sources, sinks, robots, shapes, options.

These are plain frozen values.  The scenario reader (:mod:`fluidplan.io.scenario`)
builds them from YAML; the Python API builds them directly.  All positions
here are in the *grid frame* (``x`` = column, ``y`` = row, floats) and all
lengths in cells; the user's frame lives in :class:`~fluidplan.core.grid.Frame`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, ModelError
from .grid import Frame, OccupancyGrid, nearest_cell

__all__ = [
    "Endpoint", "Shape", "Robot", "SolverOptions", "PlannerOptions", "SpeedOptions",
    "Problem", "SOURCE_MODELS", "SOLVERS", "PLANNERS", "check_balance",
]

SOURCE_MODELS = ("point", "distributed")
SOLVERS = ("auto", "multigrid", "mam", "sor", "direct")
PLANNERS = ("shortest", "sfm", "fdc", "streamline")


@dataclass(frozen=True)
class Endpoint:
    """A source S+ or sink S- of the seed's Eq. (7): a cell and a volume flow rate.

    ``rate`` is signed as in Eq. (1): positive for a source, negative for a sink.
    """

    x: float
    y: float
    rate: float

    @property
    def cell(self) -> tuple[int, int]:
        """``(row, col)`` of the cell holding the point."""
        return nearest_cell(self.x, self.y)


def check_balance(sources, sinks, *, tol: float = 1e-9) -> None:
    """Eq. (1)-(2): the rates of all sources and sinks must sum to zero."""
    total_in = math.fsum(s.rate for s in sources)
    total_out = math.fsum(s.rate for s in sinks)
    scale = max(abs(total_in), abs(total_out), 1e-300)
    if abs(total_in + total_out) > tol * scale:
        raise ModelError(
            f"source and sink rates must sum to zero (Eq. 2): sources give {total_in:g}, "
            f"sinks take {-total_out:g}", key="sources")


# -- shapes --------------------------------------------------------------------------

def _polygon_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _segments_cross(p1, p2, q1, q2) -> bool:
    """True if closed segments p1p2 and q1q2 intersect (touching included)."""
    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-12 else (1 if v > 0 else -1)

    def on_seg(a, b, c):
        return (min(a[0], b[0]) - 1e-12 <= c[0] <= max(a[0], b[0]) + 1e-12
                and min(a[1], b[1]) - 1e-12 <= c[1] <= max(a[1], b[1]) + 1e-12)

    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and on_seg(p1, p2, q1)) or (o2 == 0 and on_seg(p1, p2, q2))
            or (o3 == 0 and on_seg(q1, q2, p1)) or (o4 == 0 and on_seg(q1, q2, p2)))


def is_simple_polygon(points: np.ndarray) -> bool:
    """No two non-adjacent edges touch, and no repeated vertex."""
    n = len(points)
    for i in range(n):
        for j in range(i + 1, n):
            if np.allclose(points[i], points[j]):
                return False
    for i in range(n):
        a1, a2 = points[i], points[(i + 1) % n]
        for j in range(i + 1, n):
            if j == i or (j + 1) % n == i or (i + 1) % n == j:
                continue
            if _segments_cross(a1, a2, points[j], points[(j + 1) % n]):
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
    def inradius(self) -> float:
        """Radius of the largest disc about the origin inside the footprint (0 if none)."""
        if self.kind == "circle":
            return self.radius
        pts = self.outline()
        best = math.inf
        inside = _point_in_polygon(0.0, 0.0, pts)
        for i in range(len(pts)):
            best = min(best, _point_segment_distance(np.zeros(2), pts[i], pts[(i + 1) % len(pts)]))
        return best if inside else 0.0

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


def _point_in_polygon(x: float, y: float, pts: np.ndarray) -> bool:
    inside = False
    n = len(pts)
    for i in range(n):
        x1, y1 = pts[i]
        x2, y2 = pts[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if xc > x:
                inside = not inside
    return inside


def _point_segment_distance(p, a, b) -> float:
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0, 1))
    return float(np.hypot(*(p - (a + t * ab))))


# -- robots and options ----------------------------------------------------------------

@dataclass(frozen=True)
class Robot:
    """A start to plan from: a point robot, or a shaped one with a heading.

    ``x, y`` in the grid frame; ``theta`` in degrees in the grid frame
    (counter-clockwise on screen), or ``None`` when not given.
    """

    name: str
    x: float
    y: float
    theta: float | None = None
    shape: Shape | None = None

    @property
    def cell(self) -> tuple[int, int]:
        return nearest_cell(self.x, self.y)


@dataclass(frozen=True)
class SolverOptions:
    """How to solve the Poisson problem (scenario ``solver:``)."""

    method: str = "auto"
    tol: float = 1e-10
    omega: float | None = None      # SOR relaxation factor; None = the optimal estimate
    max_iter: int | None = None
    levels: int | None = None       # multigrid levels; None = as many as the grid allows
    stop: str = "residual"          # "residual" (||b - A phi|| / ||b||) or "update" (Eq. 26-27)
    mu: float | None = None         # the seed's update threshold, for stop="update"

    def __post_init__(self) -> None:
        if self.method not in SOLVERS:
            raise InputError(f"must be one of {', '.join(SOLVERS)}", key="solver.method",
                             value=self.method)
        if not (math.isfinite(self.tol) and 0 < self.tol < 1):
            raise InputError("must be a number between 0 and 1", key="solver.tol",
                             value=self.tol)
        if self.omega is not None and not (0 < self.omega < 2):
            raise InputError("must lie strictly between 0 and 2", key="solver.omega",
                             value=self.omega)
        if self.max_iter is not None and self.max_iter < 1:
            raise InputError("must be a positive integer", key="solver.max_iter",
                             value=self.max_iter)
        if self.levels is not None and self.levels < 1:
            raise InputError("must be a positive integer", key="solver.levels",
                             value=self.levels)
        if self.stop not in ("residual", "update"):
            raise InputError("must be 'residual' or 'update'", key="solver.stop",
                             value=self.stop)


@dataclass(frozen=True)
class PlannerOptions:
    """How to trace paths (scenario ``planner:``)."""

    method: str = "shortest"
    rho: float = 3.0                # Eq. (22): epsilon = |phi(P)| / (rho M)
    tighten: bool = True            # pull the traced path taut inside its corridor
    max_steps: int | None = None

    def __post_init__(self) -> None:
        if self.method not in PLANNERS:
            raise InputError(f"must be one of {', '.join(PLANNERS)}", key="planner.method",
                             value=self.method)
        if not (math.isfinite(self.rho) and self.rho > 0):
            raise InputError("must be a positive number", key="planner.rho", value=self.rho)


@dataclass(frozen=True)
class SpeedOptions:
    """Speed control of Eq. (25) (scenario ``speed:``), in frame units per time unit."""

    alpha: float = 1.0
    min: float = 0.05
    max: float = 1.0
    accel: float | None = None      # optional acceleration limit (frame units / time^2)

    def __post_init__(self) -> None:
        for key in ("alpha", "min", "max"):
            v = getattr(self, key)
            if not (math.isfinite(v) and 0 < v <= 1e15):
                raise InputError("must be a positive number up to 1e15", key=f"speed.{key}",
                                 value=v)
        if self.min > self.max:
            raise InputError("speed.min must not exceed speed.max", key="speed.min",
                             value=self.min)
        if self.accel is not None and not (math.isfinite(self.accel) and 0 < self.accel <= 1e15):
            raise InputError("must be a positive number", key="speed.accel", value=self.accel)


@dataclass(frozen=True)
class Problem:
    """A complete job: the map, the fluid model, and the robots to plan for."""

    grid: OccupancyGrid
    frame: Frame
    sinks: tuple[Endpoint, ...]
    sources: tuple[Endpoint, ...] = ()
    source_model: str = "distributed"
    solver: SolverOptions = field(default_factory=SolverOptions)
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    speed: SpeedOptions = field(default_factory=SpeedOptions)
    robots: tuple[Robot, ...] = ()
    explicit_sources: bool = False

    def __post_init__(self) -> None:
        if self.source_model not in SOURCE_MODELS:
            raise InputError(f"must be one of {', '.join(SOURCE_MODELS)}",
                             key="source_model", value=self.source_model)
        if not self.sinks:
            raise ModelError("at least one sink (goal) is needed", key="goal")
