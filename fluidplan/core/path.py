"""The result vocabulary: a planned path and how its start ended.

Every start of a batch ends with a :class:`Status` (as OMPL's planners end a
query with a ``PlannerStatus``): one bad start is a result, never an
exception.  Poses are in the grid frame (``x`` = column, ``y`` = row, cells);
``theta`` is in degrees, counter-clockwise on screen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .grid import wrap_degrees
from .problem import Robot

__all__ = ["Status", "PlannedPath", "failed_path", "turning_degrees", "MOTIONS",
           "POSE_DECIMALS"]

#: The names of :meth:`PlannedPath.motions`, as ``paths.csv`` writes them.
MOTIONS = ("start", "move", "turn")
#: The decimals of a pose's ``col, row`` in ``paths.csv``: point paths are valid as rounded
#: to them (:mod:`fluidplan.core.tracing.quantise`).
POSE_DECIMALS = 3


class Status(str, Enum):
    """How a start ended; the values are what ``summary.csv`` writes."""

    REACHED = "reached"
    UNREACHABLE = "unreachable"
    START_BLOCKED = "start_blocked"
    OFF_MAP = "off_map"
    STUCK = "stuck"
    NO_FEASIBLE_POSE = "no_feasible_pose"

    def __str__(self) -> str:
        return self.value

    __format__ = str.__format__


@dataclass(eq=False)
class PlannedPath:
    """One start's result: status, poses, and the profile along them.

    An unreached start has a single pose (its start) or the poses it got to,
    and ``reason`` says in a sentence why it did not reach its goal.
    """

    name: str
    status: Status
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    speed: np.ndarray
    time: np.ndarray
    start: tuple[float, float]
    goal: tuple[float, float] | None = None
    seconds: float = 0.0
    min_clearance: float = math.nan
    fallbacks: int = 0
    method: str = "sfm"
    shape: object = None
    reason: str = ""
    info: dict = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.status == Status.REACHED

    @property
    def steps(self) -> int:
        return int(self.x.size)

    def length(self) -> float:
        """Length of the polyline in cells."""
        if self.x.size < 2:
            return 0.0
        return float(np.hypot(np.diff(self.x), np.diff(self.y)).sum())

    def turning(self) -> float:
        """Total absolute heading change along the path, in degrees (smoothness)."""
        return turning_degrees(self.x, self.y)

    def motions(self) -> np.ndarray:
        """How the robot reaches each pose: 0 its start, 1 a move, 2 a turn on the spot."""
        out = np.ones(self.x.size, dtype=np.int8)
        if out.size:
            out[0] = 0
            # standing still: no move as far as float64 tells (a turn's interpolated
            # positions may differ in the last bits)
            still = np.hypot(np.diff(self.x), np.diff(self.y)) <= 1e-9
            out[1:][still & (wrap_degrees(np.diff(self.theta)) != 0)] = 2
        return out


def turning_degrees(x: np.ndarray, y: np.ndarray) -> float:
    """Total absolute change of the direction of motion along a polyline, in degrees.

    Steps of zero length (turns on the spot, repeated points) carry no direction.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.size < 3:
        return 0.0
    dx, dy = np.diff(x), np.diff(y)
    keep = np.hypot(dx, dy) > 1e-12
    ang = np.arctan2(-dy[keep], dx[keep])
    if ang.size < 2:
        return 0.0
    d = (np.diff(ang) + np.pi) % (2 * np.pi) - np.pi
    return float(np.degrees(np.abs(d).sum()))


def failed_path(robot: Robot, status: Status, method: str, reason: str, xs=None, ys=None
                ) -> PlannedPath:
    """The result of a start that did not reach its goal: its start, or the poses it got to."""
    x = np.array([robot.x]) if xs is None else np.asarray(xs, float)
    y = np.array([robot.y]) if ys is None else np.asarray(ys, float)
    n = x.size
    th = np.full(n, robot.theta if robot.theta is not None else 0.0)
    return PlannedPath(name=robot.name, status=status, x=x, y=y, theta=th,
                       phi=np.full(n, np.nan), speed=np.zeros(n), time=np.zeros(n),
                       start=(robot.x, robot.y), method=method, shape=robot.shape,
                       reason=reason)
