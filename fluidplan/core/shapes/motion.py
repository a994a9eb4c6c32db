"""A shaped robot's motion from its start pose to its goal: the seed's follow, then the search.

1. **The start.**  The robot's footprint at its start pose must be clear (its
   exact clearance, no margin).  Without a given heading, the lattice headings
   are tried, those facing along the path first.  The start joins the pose
   lattice at a nearby lattice pose whose connecting motion is verified
   exactly (:func:`motion_is_clear`), so a robot parked closer to a wall than
   the lattice margin still starts.
2. **The seed's follow** (:mod:`.follow`) of the global path down the shape's
   potential, with local lattice repairs.
3. **The complete search** (:func:`~.search.complete_search`) from the start
   where the follow gives up: it reaches the goal whenever the lattice holds a
   path, and otherwise proves there is none at this lattice's resolution.
4. **The goal.**  The path ends on the goal cell; it moves on to the goal point
   itself when that last motion is verified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..grid import wrap_degrees
from ..path import Status
from .cspace import ConfigurationSpace, lattice_cell
from .follow import PoseFollower, compress
from .footprint import footprint_clearance
from .search import SearchResult, complete_search, goal_distance

__all__ = ["Motion", "ShapeMotionPlanner", "motion_is_clear", "DELTA", "NOT_CONNECTED"]

#: Largest displacement (cells) of any robot point between two checked samples of a motion.
DELTA = 0.05
#: Why a robot whose start and goal lie in different regions of its configuration space
#: cannot reach: no path of cells where it fits in some heading joins them.
NOT_CONNECTED = ("start and goal not connected in the configuration space: the robot fits in "
                 "no heading somewhere between them")


def _searched(fp, found: SearchResult) -> str:
    """Why the complete search found no path, with the resolution it searched."""
    return (f"start and goal not connected in the configuration space at {fp.K} headings and "
            f"1/{fp.sub}-cell positions (the goal's region: {found.expansions:,} arcs of "
            "free headings)")


@dataclass
class Motion:
    """A shaped robot's poses (grid frame, degrees) and how its planning ended."""

    status: Status
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    reason: str = ""
    how: str = ""
    searches: int = 0
    bitmap_limited: int = 0
    expansions: int = 0


def motion_is_clear(free: np.ndarray, outline: np.ndarray, radius: float,
                    a: tuple[float, float, float], b: tuple[float, float, float],
                    delta: float = DELTA) -> bool:
    """Is the motion from pose ``a`` to ``b`` collision free?  (A proof, not a sample.)

    Translation is interpolated linearly and rotation the short way round.
    Samples are close enough that no point of the robot moves more than
    ``delta`` between two of them, and each must keep a clearance of at least
    ``delta / 2``: every point of the robot in between is within ``delta / 2``
    of where it is at a sample, so it meets no obstacle.
    """
    dth = wrap_degrees(b[2] - a[2])
    travel = math.hypot(b[0] - a[0], b[1] - a[1]) + math.radians(abs(dth)) * radius
    n = max(int(math.ceil(travel / delta)), 1)
    t = np.linspace(0.0, 1.0, n + 1)
    xs = a[0] + t * (b[0] - a[0])
    ys = a[1] + t * (b[1] - a[1])
    ths = a[2] + t * dth
    return footprint_clearance(free, outline, xs, ys, ths, reach=delta) >= delta / 2


class ShapeMotionPlanner:
    """Plans the motions of one shape on one map, given its configuration space.

    ``cost`` (per cell, ``>= 1``; see :func:`~.search.inflation_cost`) is the
    step cost of the complete search: a soft preference for clearance.
    """

    def __init__(self, cs: ConfigurationSpace, cost: np.ndarray | None = None) -> None:
        self.cs = cs
        self.fp = cs.fp
        self.cost = cost
        self.follower = PoseFollower(cs)

    # -- the start --------------------------------------------------------------------
    def start_pose(self, x: float, y: float, theta: float | None, toward: tuple[float, float]
                   ) -> tuple[float, tuple[int, int, int]] | str:
        """The start heading and the lattice pose it joins, or why there is none."""
        fp, cs = self.fp, self.cs
        if theta is None:
            face = math.degrees(math.atan2(-(toward[1] - y), toward[0] - x))
            steps = sorted(range(fp.K), key=lambda j: min(j, fp.K - j))
            headings = [face + j * 360.0 / fp.K for j in steps]
        else:
            headings = [theta]
        clear = [t for t in headings
                 if footprint_clearance(cs.free, fp.outline, [x], [y], [t], reach=1.0) > 0]
        if not clear:
            return ("no collision-free heading at the start" if theta is None
                    else "the footprint at the start pose overlaps an obstacle")
        for t in clear:
            joined = self._join(x, y, t)
            if joined is not None:
                return t, joined
        return ("the start pose is too close to an obstacle to join the pose lattice "
                f"(margin {fp.margin:.2f} cells)")

    def _join(self, x: float, y: float, theta: float) -> tuple[int, int, int] | None:
        """A free lattice pose near ``(x, y, theta)`` that the robot can move to."""
        fp, cs = self.fp, self.cs
        sub = fp.sub
        k0 = fp.heading_index(theta)
        fx, fy = int(math.floor(x * sub)), int(math.floor(y * sub))
        near = sorted(((fx + dx, fy + dy, (k0 + dk) % fp.K) for dx in (0, 1, -1, 2)
                       for dy in (0, 1, -1, 2) for dk in (0, 1, -1)),
                      key=lambda p: (math.hypot(p[0] / sub - x, p[1] / sub - y),
                                     abs(wrap_degrees(fp.theta(p[2]) - theta))))
        for ix, iy, k in near:
            if not cs.lattice_free(ix, iy, k):
                continue
            if motion_is_clear(cs.free, fp.outline, fp.radius, (x, y, theta),
                               (ix / sub, iy / sub, fp.theta(k))):
                return ix, iy, k
        return None

    def decide(self, start: tuple[float, float, float | None], goal_cell: tuple[int, int]
               ) -> tuple[Status, str]:
        """Whether the robot can reach ``goal_cell`` from ``start``, as :meth:`plan` decides it.

        The follow only ever finds lattice paths the complete search finds too,
        so the search alone gives the same answer without a potential.
        """
        sx, sy, st = start
        got = self.start_pose(sx, sy, st, (float(goal_cell[1]), float(goal_cell[0])))
        if isinstance(got, str):
            return Status.NO_FEASIBLE_POSE, got
        ix, iy = got[1][:2]
        if not np.isfinite(goal_distance(self.cs, goal_cell)[iy // self.fp.sub,
                                                              ix // self.fp.sub]):
            return Status.UNREACHABLE, NOT_CONNECTED
        found = complete_search(self.cs, got[1], goal_cell)
        if found.poses is None:
            return Status.UNREACHABLE, _searched(self.fp, found)
        return Status.REACHED, ""

    # -- the whole motion ---------------------------------------------------------------
    def plan(self, start: tuple[float, float, float | None], cells: list[tuple[int, int]],
             goal_xy: tuple[float, float], *, follow: bool = True, complete: bool = True
             ) -> Motion:
        """Poses from ``start`` to the goal: ``cells`` is the global path (goal cell last).

        The follow of ``cells`` first (unless ``follow=False``: the caller saw it fail);
        where it fails, the complete lattice search, or with ``complete=False`` a ``stuck``
        motion (the caller has another way to try first).
        """
        fp, cs = self.fp, self.cs
        sx, sy, st = start
        toward = cells[min(3, len(cells) - 1)][::-1] if len(cells) > 1 else goal_xy
        got = self.start_pose(sx, sy, st, (float(toward[0]), float(toward[1])))
        if isinstance(got, str):
            return Motion(Status.NO_FEASIBLE_POSE, np.array([sx]), np.array([sy]),
                          np.array([0.0 if st is None else st]), reason=got)
        theta, lattice_start = got
        motion = Motion(Status.REACHED, np.zeros(0), np.zeros(0), np.zeros(0), how="follow")
        followed, poses = False, []
        if follow:
            res = self.follower.follow(lattice_start, cells)
            motion.searches, motion.bitmap_limited = res.searches, res.bitmap_limited
            motion.expansions = res.expansions
            followed, poses = res.status == Status.REACHED, res.poses
        if not followed and not complete:
            motion.status, motion.reason = Status.STUCK, "the follow of the global path failed"
            motion.x, motion.y = np.array([sx]), np.array([sy])
            motion.theta = np.array([theta])
            return motion
        if not followed:
            found = complete_search(cs, lattice_start, cells[-1], self.cost)
            motion.expansions += found.expansions
            motion.searches += 1
            if found.poses is None:
                motion.status = Status.UNREACHABLE
                motion.reason = _searched(fp, found)
                motion.x, motion.y = np.array([sx]), np.array([sy])
                motion.theta = np.array([theta])
                return motion
            motion.how = "search"
            poses = found.poses[1:]
        sub = fp.sub
        out = [(sx, sy, theta)] + [(a / sub, b / sub, fp.theta(c))
                                   for a, b, c in [lattice_start] + poses]
        last = out[-1]
        end = (float(goal_xy[0]), float(goal_xy[1]), last[2])
        if (end[:2] != last[:2] and lattice_cell(*_lattice_xy(end, sub), sub) == cells[-1]
                and motion_is_clear(cs.free, fp.outline, fp.radius, last, end)):
            out.append(end)
        out = _dedupe(compress(out))
        motion.x = np.array([p[0] for p in out])
        motion.y = np.array([p[1] for p in out])
        motion.theta = np.array([p[2] for p in out])
        return motion


def _lattice_xy(pose, sub: int) -> tuple[int, int]:
    return int(round(pose[0] * sub)), int(round(pose[1] * sub))


def _dedupe(poses: list[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """Drop a pose equal to the one before it (the start may already be a lattice pose)."""
    out = [poses[0]]
    for p in poses[1:]:
        if (abs(p[0] - out[-1][0]) > 1e-12 or abs(p[1] - out[-1][1]) > 1e-12
                or abs(wrap_degrees(p[2] - out[-1][2])) > 1e-9):
            out.append(p)
    return out
