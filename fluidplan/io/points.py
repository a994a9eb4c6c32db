"""Points given in a frame, placed on a map: goals and endpoints checked where they lie.

Shared by the scenario reader and the start list (a start list's goal columns are
checked as a scenario's goals are).
"""

from __future__ import annotations

import math

from ..core.grid import Frame, cell_of
from ..errors import InputError

__all__ = ["check_point_on_map", "goal_of"]


def check_point_on_map(grid, frame: Frame, xy, what: str, *, blocked_ok: bool = False
                       ) -> tuple[float, float]:
    """Convert a frame point to grid coordinates; raise if it is off the map or blocked
    (with ``blocked_ok``, a goal a tolerance may move, only off the map)."""
    col, row = (float(v) for v in frame.to_grid(xy[0], xy[1]))
    if not (math.isfinite(col) and math.isfinite(row)):
        raise InputError(f"{what} is off the map ({grid.width} x {grid.height} cells)",
                         value=list(xy))
    r, c = cell_of(col, row)
    if not grid.in_bounds(r, c):
        raise InputError(f"{what} is off the map ({grid.width} x {grid.height} cells)",
                         value=list(xy))
    if not grid.free[r, c] and not blocked_ok:
        raise InputError(f"{what} lies on an obstacle (cell col={c}, row={r})",
                         value=list(xy))
    return col, row


def goal_of(frame: Frame, grid, value, *, tolerance: float = 0.0, what: str = "goal"
            ) -> tuple[float, float, float | None]:
    """A goal ``(x, y)`` or ``(x, y, yaw)`` in ``frame`` -> grid ``(col, row, theta)``, the
    heading in grid degrees (``None`` when not given); off the map, or on an obstacle
    without a ``tolerance``, is an :class:`InputError`."""
    if len(value) not in (2, 3):
        raise InputError(f"{what} must be [x, y] or [x, y, yaw]", value=list(value))
    col, row = check_point_on_map(grid, frame, value[:2], what, blocked_ok=tolerance > 0)
    theta = float(frame.theta_to_grid(value[2])) if len(value) == 3 else None
    return col, row, theta
