"""Start lists in, path tables out.

Start CSV: a header naming the columns ``x,y[,theta][,name]`` (any order),
then one start per line in the scenario's frame.  Non-numeric values,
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

__all__ = ["read_starts", "parse_starts_text", "START_COLUMNS", "MAX_COORDINATE"]

START_COLUMNS = ("x", "y", "theta", "name")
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
                      prefix: str = "start") -> list[Robot]:
    """Parse start-CSV text into point robots in grid coordinates."""
    numbered = _numbered_rows(text, path)
    if not numbered:
        raise StartsError("start list is empty (expected a header x,y[,theta][,name])",
                          path=path)
    header_line, header = numbered[0]
    cols = [c.strip().lower() for c in header]
    for c in cols:
        if c not in START_COLUMNS:
            hint = " (is the header line missing?)" if _looks_numeric(c) else ""
            shown = c if len(c) <= 40 else c[:37] + "..."
            raise StartsError(f"unknown column {shown!r}; columns are x,y[,theta][,name]{hint}",
                              path=path, line=header_line)
    if len(set(cols)) != len(cols):
        raise StartsError("a column is named twice in the header", path=path, line=header_line)
    for need in ("x", "y"):
        if need not in cols:
            raise StartsError(f"missing column {need!r}; columns are x,y[,theta][,name]",
                              path=path, line=header_line)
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
        out.append(Robot(name=name, x=float(col), y=float(rowc), theta=theta))
    return out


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


def read_starts(path: str | Path, frame: Frame, *, taken=()) -> list[Robot]:
    """Read a start CSV file (see the module docstring); ``-`` is standard input."""
    text = read_text(path, StartsError, "start list", limit=MAX_STARTS_BYTES,
                     allow_stdin=True)
    shown = "<stdin>" if str(path) == STDIN else path
    return parse_starts_text(text, frame, path=shown, taken=taken)


