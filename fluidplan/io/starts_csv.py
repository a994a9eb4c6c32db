"""Start lists in, path tables out.

Start CSV: a header naming the columns ``x,y[,theta][,name]`` (any order),
then one start per line in the scenario's frame.  ``goal_x,goal_y`` (both or
neither) and ``goal_theta`` give a start its own goal and the heading to end
in; a blank goal cell is the scenario's default goal.  A goal off the map (or,
without a goal tolerance, on an obstacle) is an error naming its line.  Non-numeric values,
missing columns and duplicate names are errors that give the line number.
Starts off the map or on an obstacle are *not* errors: the planner gives
them a status and plans every other start.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from ..core.grid import Frame
from ..core.problem import Robot
from ..errors import InputError, StartsError
from .files import STDIN, GiB, read_text
from .names import check_name
from .numbers import parse_number
from .points import goal_of

__all__ = ["read_starts", "parse_starts_text", "START_COLUMNS", "MAX_COORDINATE"]

START_COLUMNS = ("x", "y", "theta", "name", "goal_x", "goal_y", "goal_theta")
COLUMNS_TEXT = "x,y[,theta][,name][,goal_x,goal_y[,goal_theta]]"
#: The largest coordinate we accept (beyond it, frame conversions overflow float64).
MAX_COORDINATE = 1e15
#: The largest start list read (tens of millions of starts).
MAX_STARTS_BYTES = GiB


def _number(text: str, column: str, line: int, path) -> float:
    try:
        v = parse_number(text)      # ASCII decimals only: not "3_0", not Unicode digits
    except ValueError:
        raise StartsError(f"column {column!r} is not a number", path=path, line=line,
                          value=text) from None
    if not math.isfinite(v):
        raise StartsError(f"column {column!r} must be finite", path=path, line=line,
                          value=text)
    if abs(v) > MAX_COORDINATE:
        raise StartsError(f"column {column!r} must be at most {MAX_COORDINATE:g} in size",
                          path=path, line=line, value=text)
    return v


def parse_starts_text(text: str, frame: Frame, *, path=None, taken=(),
                      prefix: str = "start", grid=None, tolerance: float = 0.0) -> list[Robot]:
    """Parse start-CSV text into point robots in grid coordinates.

    ``grid``, when given, is the map each goal must lie on (free, unless a goal
    ``tolerance`` > 0 may move it)."""
    numbered = _numbered_rows(text, path)
    if not numbered:
        raise StartsError(f"start list is empty (expected a header {COLUMNS_TEXT})",
                          path=path)
    header_line, header = numbered[0]
    cols = [c.strip().lower() for c in header]
    for c in cols:
        if c not in START_COLUMNS:
            hint = " (is the header line missing?)" if _looks_numeric(c) else ""
            shown = c if len(c) <= 40 else c[:37] + "..."
            raise StartsError(f"unknown column {shown!r}; columns are {COLUMNS_TEXT}{hint}",
                              path=path, line=header_line)
    if len(set(cols)) != len(cols):
        raise StartsError("a column is named twice in the header", path=path, line=header_line)
    for need in ("x", "y"):
        if need not in cols:
            raise StartsError(f"missing column {need!r}; columns are {COLUMNS_TEXT}",
                              path=path, line=header_line)
    if ("goal_x" in cols) != ("goal_y" in cols) or ("goal_theta" in cols
                                                    and "goal_x" not in cols):
        raise StartsError("goal columns come as goal_x,goal_y[,goal_theta]", path=path,
                          line=header_line)
    index = {c: i for i, c in enumerate(cols)}
    names: dict[str, int] = {}
    taken = set(taken)
    out: list[Robot] = []
    for n, (line, row) in enumerate(numbered[1:], start=1):
        if len(row) != len(cols):
            raise StartsError(f"expected {len(cols)} values ({','.join(cols)}), found "
                              f"{len(row)}", path=path, line=line)
        x = _number(row[index["x"]].strip(), "x", line, path)
        y = _number(row[index["y"]].strip(), "y", line, path)
        theta = None
        if "theta" in index and row[index["theta"]].strip():
            theta = float(frame.theta_to_grid(
                _number(row[index["theta"]].strip(), "theta", line, path)))
        name = row[index["name"]].strip() if "name" in index else ""
        if not name:
            name = f"{prefix}{n}"
        try:
            check_name(name, "a start name")
        except InputError as exc:
            raise StartsError(exc.message, path=path, line=line, value=name) from None
        if name in names:
            raise StartsError(f"duplicate start name {name!r} (first on line {names[name]})",
                              path=path, line=line, value=name)
        if name in taken:
            raise StartsError(f"start name {name!r} is already a robot's name", path=path,
                              line=line, value=name)
        names[name] = line
        col, rowc = frame.to_grid(x, y)
        if not (math.isfinite(col) and math.isfinite(rowc)):
            raise StartsError("the start lies too far off the map to convert to cells",
                              path=path, line=line, value=[x, y])
        goal, goal_theta = _goal(row, index, frame, grid, tolerance, line, path)
        out.append(Robot(name=name, x=float(col), y=float(rowc), theta=theta, goal=goal,
                         goal_theta=goal_theta))
    return out


def _goal(row, index, frame: Frame, grid, tolerance: float, line: int, path):
    """A row's own goal ``(col, row)`` and heading (grid degrees), each ``None`` if blank."""
    if "goal_x" not in index:
        return None, None
    texts = {c: row[index[c]].strip() for c in ("goal_x", "goal_y", "goal_theta")
             if c in index}
    if not texts["goal_x"] and not texts["goal_y"]:
        if texts.get("goal_theta"):
            raise StartsError("goal_theta needs goal_x and goal_y on the same line",
                              path=path, line=line, value=texts["goal_theta"])
        return None, None
    for c in ("goal_x", "goal_y"):
        if not texts[c]:
            raise StartsError(f"column {c!r} is empty but the other goal column is not",
                              path=path, line=line)
    gx = _number(texts["goal_x"], "goal_x", line, path)
    gy = _number(texts["goal_y"], "goal_y", line, path)
    theta = None
    if texts.get("goal_theta"):
        theta = _number(texts["goal_theta"], "goal_theta", line, path)
    if grid is None:
        col, rowc = frame.to_grid(gx, gy)
        if not (math.isfinite(col) and math.isfinite(rowc)):
            raise StartsError("the goal lies too far off the map to convert to cells",
                              path=path, line=line, value=[gx, gy])
        goal = (float(col), float(rowc))
        return goal, None if theta is None else float(frame.theta_to_grid(theta))
    try:
        col, rowc, gth = goal_of(frame, grid, (gx, gy) if theta is None else (gx, gy, theta),
                                 tolerance=tolerance)
    except InputError as exc:
        raise StartsError(exc.message, path=path, line=line, value=[gx, gy]) from None
    return (col, rowc), gth


def _numbered_rows(text: str, path) -> list[tuple[int, list[str]]]:
    """The non-blank rows of CSV text, each with the line it starts on (1-based).

    Any line ending (LF, CRLF, CR) is accepted; a quoted field may span lines,
    so the line of a row is counted from the reader, not from the row's index.
    An unterminated quote is an error rather than a field running to the end.
    """
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    out = []
    line = 1
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as exc:
            raise StartsError(f"not valid CSV ({exc})", path=path, line=line) from None
        if any(c.strip() for c in row):
            out.append((line, row))
        line = reader.line_num + 1
    return out


def _looks_numeric(text: str) -> bool:
    try:
        parse_number(text)
        return True
    except ValueError:
        return False


def read_starts(path: str | Path, frame: Frame, *, taken=(), grid=None,
                tolerance: float = 0.0) -> list[Robot]:
    """Read a start CSV file (see the module docstring); ``-`` is standard input."""
    text = read_text(path, StartsError, "start list", limit=MAX_STARTS_BYTES,
                     allow_stdin=True)
    shown = "<stdin>" if str(path) == STDIN else path
    return parse_starts_text(text, frame, path=shown, taken=taken, grid=grid,
                             tolerance=tolerance)


