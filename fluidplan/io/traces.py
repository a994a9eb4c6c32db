"""Paths read back from a ``paths.csv`` for drawing: :class:`Trace` and :func:`load_traces`.

A ``paths.csv`` (:mod:`fluidplan.io.paths_csv`) holds each reached path's poses
in the scenario's frame (``x, y, theta``) and in grid cells (``col, row``).
:func:`load_traces` turns it into :class:`Trace` objects in the grid frame
and checks that the file fits the potential it is to be drawn on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.grid import cells_of
from ..errors import InputError
from .paths_csv import read_paths_csv

__all__ = ["Trace", "load_traces"]


@dataclass(frozen=True, eq=False)
class Trace:
    """A path as poses to draw: grid-frame poses (``x`` = column, ``y`` = row, cells) and a name.

    What :func:`fluidplan.overlay.render_overlay` reads from a path, and what
    :func:`load_traces` reads back from a ``paths.csv``; a planner's
    :class:`~fluidplan.core.path.PlannedPath` has the same attributes.  ``theta``
    is in degrees, counter-clockwise on screen (``None``: from the motion);
    ``shape`` a :class:`~fluidplan.core.problem.Shape` in cells or ``None``;
    ``color`` an RGB triple or ``None`` for the palette's next colour;
    ``time`` the seconds at which the robot reaches each pose (paths.csv's
    ``time``), or ``None``.
    """

    name: str
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray | None = None
    shape: object = None
    status: str = "reached"
    color: tuple[int, int, int] | None = None
    time: np.ndarray | None = None

    @property
    def reached(self) -> bool:
        return self.status == "reached"


def load_traces(paths_file, potential, frame=None, shapes: dict | None = None,
                ) -> tuple[list[Trace], list[str]]:
    """Read ``paths.csv`` into :class:`Trace` objects and check it fits ``potential``.

    ``frame`` is the frame of the file's ``x, y, theta`` (the scenario's;
    default the potential's).  ``shapes`` maps path ids to shapes (cells).
    Raises :class:`InputError` naming the file when a pose lies off the
    potential's map or ``x, y`` disagree with ``col, row`` (a paths file of
    another map); returns warnings (e.g. poses on obstacles) with the traces.
    """
    table = read_paths_csv(paths_file)
    grid = potential.grid
    h, w = grid.shape
    frame = frame or potential.frame
    tol = 2.5e-3 * frame.cell_size
    shapes = shapes or {}
    traces, warnings = [], []
    for pid, cols in table.items():
        col, row = cols["col"], cols["row"]
        steps = cols["step"]
        bad = ~(np.isfinite(col) & np.isfinite(row))
        off = bad | (col < -0.5) | (col >= w - 0.5) | (row < -0.5) | (row >= h - 0.5)
        if off.any():
            j = int(np.argmax(off))
            raise InputError(f"path {pid!r} step {int(steps[j])}: pose col={col[j]:g}, "
                             f"row={row[j]:g} is off the potential's {w} x {h} map; was the "
                             "file planned on another map?", path=paths_file)
        fx, fy = frame.from_grid(col, row)
        miss = (np.abs(fx - cols["x"]) > tol + 1e-9 * np.abs(fx)) | (
            np.abs(fy - cols["y"]) > tol + 1e-9 * np.abs(fy))
        if miss.any():
            j = int(np.argmax(miss))
            raise InputError(f"path {pid!r} step {int(steps[j])}: x,y = {cols['x'][j]:g},"
                             f"{cols['y'][j]:g} does not match col,row = {col[j]:g},"
                             f"{row[j]:g} in the {frame.kind} frame of a {w} x {h} map; was "
                             "the file planned on another map?", path=paths_file)
        rc = cells_of(col, row)
        blocked = ~grid.free[rc]
        if blocked.any():
            j = int(np.argmax(blocked))
            warnings.append(f"{paths_file}: path {pid!r} step {int(steps[j])} lies on an "
                            f"obstacle (col={col[j]:g}, row={row[j]:g}); drawn anyway")
        theta = np.asarray(frame.theta_to_grid(cols["theta"]), dtype=np.float64)
        traces.append(Trace(name=pid, x=col, y=row, theta=theta, shape=shapes.get(pid),
                            time=np.asarray(cols["time"], dtype=np.float64)))
    return traces, warnings
