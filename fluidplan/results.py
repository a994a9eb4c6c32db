"""Planned paths in the map's frame, and as a table.

The planner works in the grid frame (cells, degrees; :class:`~fluidplan.core.path.PlannedPath`).
A user works in the map's frame: metres and radians on a ROS map (the world frame), cells
and degrees on a plain image (the grid frame).  :class:`MapPath` is one planned path seen
in one frame, with the grid-frame path it came from beside it, so that a coordinate never
has to be guessed: ``x, y, theta`` are in :attr:`MapPath.frame`, ``col, row`` are always
cells.  :func:`paths_frame` is ``paths.csv`` as a pandas DataFrame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .core.grid import Frame
from .core.path import MOTIONS, PlannedPath, Status, turning_degrees
from .core.shapes.shape import Shape

__all__ = ["MapPath", "paths_frame", "missing_extra"]


def missing_extra(module: str, extra: str, what: str) -> ImportError:
    """The error for an optional dependency that is not installed, naming the extra."""
    return ImportError(f"{what} needs {module}, which is not installed: "
                       f"pip install 'fluidplan[{extra}]'")


@dataclass(frozen=True, eq=False)
class MapPath:
    """One start's planned path, in ``frame``.

    ``x``, ``y`` are in the frame's units (metres in the world frame, cells in the grid
    frame) and ``theta`` in its angle unit (radians counter-clockwise from +x in the world
    frame, REP-103; degrees counter-clockwise on screen in the grid frame), wrapped as
    ``paths.csv`` writes them.  ``col``, ``row`` are grid cells in every frame.  ``planned``
    is the planner's own grid-frame result.
    """

    planned: PlannedPath
    frame: Frame

    # -- what the frame does not change ---------------------------------------------------
    @property
    def name(self) -> str:
        return self.planned.name

    @property
    def status(self) -> Status:
        return self.planned.status

    @property
    def reason(self) -> str:
        """Why the start did not reach its goal (empty when it did)."""
        return self.planned.reason

    @property
    def reached(self) -> bool:
        return self.planned.reached

    @property
    def method(self) -> str:
        return self.planned.method

    @property
    def steps(self) -> int:
        return self.planned.steps

    @property
    def fallbacks(self) -> int:
        return self.planned.fallbacks

    @property
    def info(self) -> dict:
        return self.planned.info

    @property
    def phi(self) -> np.ndarray:
        """The potential at each pose."""
        return self.planned.phi

    @property
    def speed(self) -> np.ndarray:
        """The speed at each pose (Eq. 25, m/s in the world frame)."""
        return self.planned.speed

    @property
    def time(self) -> np.ndarray:
        """Seconds from the start to each pose."""
        return self.planned.time

    @property
    def travel_seconds(self) -> float:
        """The travel time along the path (its last pose's ``time``)."""
        t = self.planned.time
        return float(t[-1]) if self.reached and t.size else 0.0

    def motions(self) -> np.ndarray:
        """How the robot reaches each pose: 0 its start, 1 a move, 2 a turn on the spot."""
        return self.planned.motions()

    # -- grid cells, in every frame ---------------------------------------------------------
    @property
    def col(self) -> np.ndarray:
        """Grid column of each pose (cells, continuous)."""
        return self.planned.x

    @property
    def row(self) -> np.ndarray:
        """Grid row of each pose (cells, continuous, down the image)."""
        return self.planned.y

    # -- the frame's units ---------------------------------------------------------------
    @property
    def angle_unit(self) -> str:
        """``"radians"`` in the world frame, ``"degrees"`` in the grid frame."""
        return self.frame.angle_unit

    @property
    def length_unit(self) -> str:
        return "m" if self.frame.kind == "world" else "cells"

    @cached_property
    def _xy(self) -> tuple[np.ndarray, np.ndarray]:
        x, y = self.frame.from_grid(self.planned.x, self.planned.y)
        return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)

    @property
    def x(self) -> np.ndarray:
        return self._xy[0]

    @property
    def y(self) -> np.ndarray:
        return self._xy[1]

    @cached_property
    def theta(self) -> np.ndarray:
        return np.asarray(self.frame.theta_from_grid(self.planned.theta), dtype=np.float64)

    def _point(self, pt) -> tuple[float, float] | None:
        if pt is None:
            return None
        x, y = self.frame.from_grid(*pt)
        return float(x), float(y)

    @property
    def start(self) -> tuple[float, float]:
        return self._point(self.planned.start)  # type: ignore[return-value]

    @property
    def goal(self) -> tuple[float, float] | None:
        return self._point(self.planned.goal)

    @property
    def min_clearance(self) -> float:
        """The least distance from the path (its footprint, for a shaped robot) to a wall."""
        return float(self.frame.length_from_grid(self.planned.min_clearance))

    @property
    def shape(self) -> Shape | None:
        """The robot's footprint in the frame's units (``None`` for a point robot)."""
        shape = self.planned.shape
        if shape is None or self.frame.cell_size == 1.0:
            return shape
        return shape.scaled(self.frame.cell_size)

    def length(self) -> float:
        """Length of the polyline in the frame's units."""
        return float(self.frame.length_from_grid(self.planned.length()))

    def turning(self) -> float:
        """Total absolute change of the direction of motion, in the frame's angle unit."""
        deg = turning_degrees(self.planned.x, self.planned.y)
        return math.radians(deg) if self.angle_unit == "radians" else deg

    def in_frame(self, frame: Frame | str) -> MapPath:
        """The same path seen in another frame (``"grid"``, ``"world"`` or a :class:`Frame`)."""
        return MapPath(self.planned, _frame_like(self.frame, frame))

    def __repr__(self) -> str:
        return (f"MapPath(name={self.name!r}, status={self.status.value!r}, "
                f"steps={self.steps}, frame={self.frame.kind!r})")


def _frame_like(base: Frame, frame: Frame | str | None) -> Frame:
    """``frame`` as a :class:`Frame` of the map ``base`` is a frame of."""
    if frame is None:
        return base
    if isinstance(frame, Frame):
        return frame
    return Frame(frame, base.height, base.resolution, base.origin)


def paths_frame(paths):
    """The poses of the reached paths as a pandas DataFrame, with the columns of
    ``paths.csv`` (``path_id, step, x, y, theta, col, row, phi, speed, time, motion``):
    ``x, y, theta`` in each path's frame, ``col, row`` in cells; the values unrounded.

    ``paths``: :class:`MapPath` objects, as :func:`fluidplan.plan` returns them.  Needs
    pandas (``pip install 'fluidplan[pandas]'``).
    """
    try:
        import pandas as pd
    except ImportError:
        raise missing_extra("pandas", "pandas", "paths_frame") from None
    from .io.paths_csv import WRITTEN_COLUMNS

    done = [p for p in paths if p.reached and p.steps]
    for p in done:
        if not isinstance(p, MapPath):
            raise TypeError(f"paths_frame takes the paths fluidplan.plan returns, "
                            f"not {type(p).__name__}")

    def cat(get, dtype=np.float64):
        if not done:
            return np.zeros(0, dtype=dtype)
        return np.concatenate([np.asarray(get(p), dtype=dtype) for p in done])

    labels = np.array(MOTIONS, dtype=object)
    data = {
        "path_id": cat(lambda p: np.full(p.steps, p.name, dtype=object), object),
        "step": cat(lambda p: np.arange(p.steps), np.int64),
        "x": cat(lambda p: p.x), "y": cat(lambda p: p.y), "theta": cat(lambda p: p.theta),
        "col": cat(lambda p: p.col), "row": cat(lambda p: p.row), "phi": cat(lambda p: p.phi),
        "speed": cat(lambda p: p.speed), "time": cat(lambda p: p.time),
        "motion": cat(lambda p: labels[p.motions()], object),
    }
    return pd.DataFrame({c: data[c] for c in WRITTEN_COLUMNS})
