"""``paths.csv`` and ``summary.csv`` (SPEC.md), written atomically.

``paths.csv``: one row per pose, ``path_id,step,x,y,theta,col,row,phi,speed,time``
with ``x, y, theta`` in the scenario's frame and ``col, row`` in grid cells.
``summary.csv``: one row per start,
``path_id,status,steps,length,min_clearance,start_x,start_y,goal_x,goal_y,seconds``
with lengths in frame units and ``seconds`` the travel time along the path
(Eq. 25's speeds integrated; the planner's own run time is in ``--json``).
Only reached paths have poses; the summary says why the others have none.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from ..core.grid import Frame
from ..core.path import MOTIONS, POSE_DECIMALS
from ..errors import InputError
from ._csvfmt import MAX_ABS, fixed_columns, join_columns, text_column
from .atomic import atomic_write
from .files import STDIN, GiB, read_text
from .names import csv_text, name_from_csv
from .numbers import parse_number

__all__ = ["PATH_COLUMNS", "WRITTEN_COLUMNS", "SUMMARY_COLUMNS", "write_paths_csv",
           "write_summary_csv", "summary_rows", "paths_csv_bytes", "read_paths_csv"]

PATH_COLUMNS = ("path_id", "step", "x", "y", "theta", "col", "row", "phi", "speed", "time")
#: What paths.csv writes: SPEC's columns, then how the robot reaches each pose (start,
#: move, or turn: a rotation on the spot).  A reader needs only the first ones.
WRITTEN_COLUMNS = PATH_COLUMNS + ("motion",)
SUMMARY_COLUMNS = ("path_id", "status", "steps", "length", "min_clearance", "start_x",
                   "start_y", "goal_x", "goal_y", "seconds", "reason")


#: The largest paths.csv read back (tens of millions of poses).
MAX_PATHS_BYTES = 2 * GiB
#: The columns that place a pose: a paths.csv must give them as finite numbers.
_POSE_COLUMNS = frozenset(("step", "x", "y", "theta", "col", "row"))


def _xy_decimals(frame: Frame) -> int:
    return int(np.clip(3 - math.floor(math.log10(frame.cell_size)), 3, 9))


def paths_csv_bytes(paths, frame: Frame) -> bytes:
    """The bytes of ``paths.csv`` for the reached paths (vectorised formatting)."""
    header = (",".join(WRITTEN_COLUMNS) + "\n").encode()
    done = [p for p in paths if p.reached and p.x.size]
    if not done:
        return header
    counts = [p.x.size for p in done]
    col = np.concatenate([p.x for p in done])
    row = np.concatenate([p.y for p in done])
    x, y = frame.from_grid(col, row)
    theta = frame.theta_from_grid(np.concatenate([p.theta for p in done]))
    theta_dec = 3 if frame.angle_unit == "degrees" else 6
    phi = np.concatenate([p.phi for p in done])
    speed = np.concatenate([p.speed for p in done])
    tm = np.concatenate([p.time for p in done])
    step = np.concatenate([np.arange(n) for n in counts])
    top = float(np.nanmax(np.abs(phi))) if np.isfinite(phi).any() else 1.0
    phi_dec = int(np.clip(12 - math.ceil(math.log10(max(top, 1e-300))), 6, 15))
    xy = _xy_decimals(frame)
    # the grid frame *is* col, row: format once
    same_xy = frame.kind == "grid" and xy == POSE_DECIMALS
    specs = [(step, 0), (col, POSE_DECIMALS), (row, POSE_DECIMALS), (theta, theta_dec),
             (phi, phi_dec), (speed, 6), (tm, 4)]
    if not same_xy:
        specs += [(x, xy), (y, xy)]
    for name, (values, dec) in zip(("step", "col", "row", "theta", "phi", "speed", "time", "x",
                                    "y"), specs, strict=False):
        _check_representable("paths.csv", name, values, dec, allow_nan=name == "phi")
    step_b, col_b, row_b, theta_b, phi_b, speed_b, tm_b, *xy_b = fixed_columns(specs)
    x_b, y_b = xy_b if xy_b else (col_b, row_b)
    labels = text_column(list(MOTIONS), [1] * len(MOTIONS))
    motion_b = labels[np.concatenate([p.motions() for p in done])]
    cols = [text_column([_csv_field(csv_text(p.name)) for p in done], counts),
            step_b, x_b, y_b, theta_b, col_b, row_b, phi_b, speed_b, tm_b, motion_b]
    return header + join_columns(cols)


#: What a value too large for a column most likely comes from, for the message.
_CAUSES = {"time": "the speeds (speed.min, speed.alpha) are too slow for this map",
           "seconds": "the speeds (speed.min, speed.alpha) are too slow for this map",
           "x": "the map's origin and resolution", "y": "the map's origin and resolution",
           "length": "the map's resolution"}


def _check_representable(what: str, column: str, values, decimals: int, *,
                         allow_nan: bool = False) -> None:
    """Refuse values a column cannot write as a plain decimal with ``decimals`` digits
    (non-finite, or too large for them): an input that validated must still not write
    ``nan`` or a number of hundreds of digits."""
    v = np.asarray(values, dtype=np.float64)
    limit = MAX_ABS / 10.0 ** decimals
    with np.errstate(invalid="ignore"):
        bad = (np.abs(v) >= limit) | (np.isinf(v) | (np.isnan(v) & (not allow_nan)))
    if bad.any():
        got = float(v[np.argmax(bad)])
        cause = _CAUSES.get(column)
        raise InputError(f"column {column!r} would hold {got:g}, which {what} cannot write "
                         f"(at most {limit:g} with {decimals} decimals)"
                         + (f"; check {cause}" if cause else ""), path=None)


def _csv_field(text: str) -> str:
    """``text`` as one CSV field: quoted (RFC 4180) when it holds a comma, quote or break."""
    if any(ch in text for ch in ',"\r\n') or text != text.strip():
        return '"' + text.replace('"', '""') + '"'
    return text


def write_paths_csv(target, paths, frame: Frame) -> None:
    try:
        data = paths_csv_bytes(paths, frame)
    except InputError as exc:
        raise exc.at(path=target) from None
    with atomic_write(target, "wb") as fh:
        fh.write(data)


def _fmt(v, decimals: int) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return f"{v:.{decimals}f}"


def summary_rows(paths, frame: Frame, default_goal=None) -> list[dict]:
    """One dict per path with the summary columns (frame units)."""
    rows = []
    xy = _xy_decimals(frame)
    for p in paths:
        sx, sy = (float(v) for v in frame.from_grid(*p.start))
        goal = p.goal if p.goal is not None else default_goal
        gx = gy = None
        if goal is not None:
            gx, gy = (float(v) for v in frame.from_grid(*goal))
        reached = p.reached
        rows.append({
            "path_id": p.name,
            "status": p.status,
            "steps": p.steps if reached else 0,
            "length": float(frame.length_from_grid(p.length())) if reached else 0.0,
            "min_clearance": (float(frame.length_from_grid(p.min_clearance))
                              if reached and math.isfinite(p.min_clearance) else None),
            "start_x": round(sx, xy), "start_y": round(sy, xy),
            "goal_x": None if gx is None else round(gx, xy),
            "goal_y": None if gy is None else round(gy, xy),
            # the robot's travel time along the path (the last pose's ``time``): a
            # property of the path, so the file is the same on every run
            "seconds": float(p.time[-1]) if reached and p.time.size else 0.0,
            "reason": "" if reached else p.reason,
        })
        rows[-1]["travel_seconds"] = rows[-1]["seconds"]
        # where a goal tolerance moved the goal: the goal as asked (goal_x, goal_y are
        # where the path went); JSON only, summary.csv keeps SPEC's columns
        asked = p.info.get("goal_requested")
        if asked is not None:
            ax, ay = (float(v) for v in frame.from_grid(*asked))
            asked = [round(ax, xy), round(ay, xy)]
        rows[-1]["goal_requested"] = asked
        rows[-1]["goal_moved"] = asked is not None
    return rows


def write_summary_csv(target, paths, frame: Frame, default_goal=None) -> list[dict]:
    rows = summary_rows(paths, frame, default_goal)
    xy = _xy_decimals(frame)
    for column, dec in (("length", xy), ("min_clearance", xy), ("seconds", 6)):
        values = [r[column] for r in rows if r[column] is not None]
        try:
            _check_representable("summary.csv", column, values, dec)
        except InputError as exc:
            raise exc.at(path=target) from None
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for r in rows:
        w.writerow([csv_text(r["path_id"]), r["status"], r["steps"], _fmt(r["length"], xy),
                    _fmt(r["min_clearance"], xy), _fmt(r["start_x"], xy),
                    _fmt(r["start_y"], xy), _fmt(r["goal_x"], xy), _fmt(r["goal_y"], xy),
                    _fmt(r["seconds"], 6), r["reason"]])
    with atomic_write(target, "w") as fh:
        fh.write(buf.getvalue())
    return rows


def read_paths_csv(path) -> dict[str, dict[str, np.ndarray]]:
    """Read a ``paths.csv`` back: ``{path_id: {column: array}}`` (for render and tests).

    ``-`` is standard input.  The file is read as the start list is: a regular
    file (:mod:`fluidplan.io.files`), UTF-8 with or without a byte-order mark,
    numbers in ASCII decimals only; a ``path_id`` neutralised against formula
    injection (:func:`fluidplan.io.names.csv_text`) reads back as the name.
    """
    text = read_text(path, InputError, "paths file", limit=MAX_PATHS_BYTES, allow_stdin=True)
    shown = "<stdin>" if str(path) == STDIN else path
    out: dict[str, dict[str, list]] = {}
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    try:
        header = next(reader, None)
        if header is None or [h.strip() for h in header][:len(PATH_COLUMNS)] != list(
                PATH_COLUMNS):
            raise InputError(f"not a paths.csv: the header must be {','.join(PATH_COLUMNS)}",
                             path=shown, line=1)
        n = reader.line_num + 1               # the line the next row starts on
        for row in reader:
            line, n = n, reader.line_num + 1  # a quoted field may span lines
            if not row:
                continue
            if len(row) < len(PATH_COLUMNS):
                raise InputError(f"expected {len(PATH_COLUMNS)} values", path=shown,
                                 line=line)
            d = out.setdefault(name_from_csv(row[0]), {c: [] for c in PATH_COLUMNS[1:]})
            for c, v in zip(PATH_COLUMNS[1:], row[1:], strict=False):
                try:
                    x = parse_number(v)
                except ValueError:
                    raise InputError(f"column {c!r} is not a number", path=shown,
                                     line=line, value=v) from None
                if c in _POSE_COLUMNS and not math.isfinite(x):
                    raise InputError(f"column {c!r} must be finite", path=shown,
                                     line=line, value=v)
                d[c].append(x)
    except csv.Error as exc:
        raise InputError(f"not valid CSV ({exc})", path=shown,
                         line=reader.line_num or None) from None
    return {k: {c: np.asarray(v) for c, v in d.items()} for k, d in out.items()}
