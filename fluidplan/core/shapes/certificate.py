"""The circumscribed-disc certificate: where that disc travels, the robot does too.

A rigid robot whose footprint lies within ``Rc`` of its reference point fits
in *every* heading wherever a disc of radius ``Rc`` fits.  So wherever such a
disc travels from the start to the goal, the robot travels too, turning as it
likes: it turns on the spot to the first segment's heading at the start, runs
each segment of the disc's path in its direction, turns on the spot at each
vertex, and keeps its last heading at the goal.  Anyone can check it with a
distance transform: every point of the path keeps more than ``Rc`` from the
walls.

The pose lattice (:mod:`.footprint`) is coarser than the map, so its search
can miss a passage the disc passes; this certificate closes that gap, and the
planner and ``check`` both use it where the lattice finds no path.
"""

from __future__ import annotations

import numpy as np

from ..clearance import ClearanceMap
from ..grid import wrap_degrees
from ..problem import Endpoint
from ..tracing.route import disc_moves, route_costs, route_successor
from ..tracing.tighten import MARGIN, Keep, centre, resample_poses, tighten

__all__ = ["DiscCertificate"]


class DiscCertificate:
    """The disc of radius ``rc`` (cells) routed to ``goal`` on ``cmap``'s map.

    One route from the goal serves every start (built on first use); the
    route prefers ``clearance`` beyond ``rc``, as the point planner's does.
    """

    def __init__(self, cmap: ClearanceMap, goal: Endpoint, rc: float, clearance: float = 0.0):
        self.cmap = cmap
        self.goal = goal
        self.rc = float(rc)
        self.clearance = float(clearance)
        self._succ: np.ndarray | None = None

    @property
    def need(self) -> float:
        """What every point of a certified path keeps (cells): more than the radius."""
        return self.rc + MARGIN

    def _clearance(self, x: float, y: float) -> float:
        return float(np.asarray(self.cmap.points(np.array([x]), np.array([y]))).ravel()[0])

    def _route(self) -> np.ndarray | None:
        if self._succ is None:
            solved = self.cmap.field > self.need
            gr, gc = self.goal.cell
            if not solved[gr, gc] or self._clearance(self.goal.x, self.goal.y) <= self.need:
                self._succ = np.zeros(0, dtype=np.int64)
            else:
                cost = route_costs(self.cmap.field, self.rc, self.clearance)
                self._succ, _ = route_successor(solved, [(gr, gc)], cost,
                                                disc_moves(self.cmap, self.rc))
        return self._succ if self._succ.size else None

    def path(self, x: float, y: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The disc's path from ``(x, y)`` to the goal (grid frame), or None where there is
        none: every segment of it keeps more than ``rc`` from the walls."""
        succ = self._route()
        if succ is None or self._clearance(x, y) <= self.need:
            return None
        w = self.cmap.field.shape[1]
        r, c = int(np.floor(y + 0.5)), int(np.floor(x + 0.5))
        h = self.cmap.field.shape[0]
        if not (0 <= r < h and 0 <= c < w):
            return None
        if not self.cmap.segments_clear(x, y, float(c), float(r), self.need).all():
            return None
        gr, gc = self.goal.cell
        seq = [r * w + c]
        while succ[seq[-1]] >= 0 and len(seq) <= succ.size:
            seq.append(int(succ[seq[-1]]))
        if seq[-1] != gr * w + gc:
            return None
        cells = np.array(seq, dtype=np.float64)
        xs = np.concatenate([[x], cells % w, [self.goal.x]])
        ys = np.concatenate([[y], cells // w, [self.goal.y]])
        if not self.cmap.segments_clear(xs[-2], ys[-2], xs[-1], ys[-1], self.need).all():
            xs, ys = xs[:-1], ys[:-1]
        keep = Keep(self.cmap, self.rc, self.rc + self.clearance)
        (xs,), (ys,) = centre(keep, [xs], [ys])
        (xs,), (ys,) = tighten(self.cmap.obstacles, [xs], [ys], keep, relax=True)
        return xs, ys

    def poses(self, x: float, y: float, theta: float | None, spacing: float | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The robot's poses along :meth:`path` (headings in degrees, grid frame): a turn
        on the spot before each segment, the segment in its heading, ``spacing`` apart
        (cells, and along a turn for the farthest point ``rc`` out) if given."""
        got = self.path(x, y)
        if got is None:
            return None
        xs, ys = got
        step = np.hypot(np.diff(xs), np.diff(ys)) > 0
        at = np.concatenate([[True], step])
        px, py = xs[at], ys[at]
        seg = np.degrees(np.arctan2(-np.diff(py), np.diff(px)))
        heading = float(seg[0]) if theta is None and seg.size else \
            float(0.0 if theta is None else theta)
        ox, oy, oth = [px[0]], [py[0]], [heading]
        for i, h in enumerate(seg):
            if wrap_degrees(h - oth[-1]) != 0:       # turn on the spot, then move
                ox.append(px[i])
                oy.append(py[i])
                oth.append(float(h))
            else:                                    # the same heading, to the last bit
                h = oth[-1]
            ox.append(px[i + 1])
            oy.append(py[i + 1])
            oth.append(float(h))
        out = np.array(ox), np.array(oy), np.array(oth)
        if spacing:
            out = resample_poses(*out, spacing, self.rc)
        return out
