"""Scenario YAML, version 1 (SPEC.md), read strictly.

Unknown keys, wrong types, out-of-range or non-finite numbers, and goals,
sinks, sources or robot starts off the map or on an obstacle are refused;
every error names the file, the key path and its line.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.grid import Frame
from ..core.problem import (
    SOURCE_MODELS,
    Endpoint,
    PlannerOptions,
    Problem,
    Robot,
    Shape,
    SolverOptions,
    SpeedOptions,
    check_balance,
)
from ..core.shapes.shape import MAX_POLYGON_VERTICES
from ..errors import InputError, MapError, ScenarioError
from .maps import MAP_MODES, LoadedMap, OccupancyOptions, load_map
from .names import check_name
from .points import check_point_on_map, goal_of
from .starts_csv import read_starts
from .yaml_lines import YamlDoc, load_yaml

__all__ = ["Scenario", "load_scenario", "check_point_on_map", "goal_of"]

TOP_KEYS = ("version", "map", "frame", "resolution", "origin", "occupancy", "goal", "sinks",
            "sources", "source_model", "solver", "planner", "speed", "robots", "starts", "robot",
            "goal_tolerance")
OCCUPANCY_KEYS = ("negate", "occupied_thresh", "free_thresh", "unknown", "mode")
SOLVER_KEYS = ("method", "tol", "omega", "max_iter", "levels", "stop", "mu")
PLANNER_KEYS = ("method", "rho", "tighten", "max_steps", "clearance", "spacing")
ROBOT_DEFAULT_KEYS = ("radius",)
SPEED_KEYS = ("alpha", "min", "max", "accel")
ROBOT_KEYS = ("name", "start", "shape", "goal")
ENDPOINT_KEYS = ("at", "rate")
#: No scenario number is larger than this in size (metres, cells, rates, iterations...):
#: beyond it, squares and coordinate conversions overflow float64.
MAX_MAGNITUDE = 1e15
#: The sizes a source's or sink's rate may have (only their ratios shape the flow).
RATE_RANGE = (1e-6, 1e6)
SHAPE_KEYS = {"rectangle": ("type", "length", "width"), "polygon": ("type", "points"),
              "circle": ("type", "radius")}


@dataclass(frozen=True)
class Scenario:
    """A scenario as loaded: the problem, the map it came from, and its point starts."""

    path: Path
    problem: Problem
    map: LoadedMap
    starts: tuple[Robot, ...] = ()
    starts_path: Path | None = None

    @property
    def grid(self):
        return self.problem.grid

    @property
    def frame(self) -> Frame:
        return self.problem.frame

    @property
    def all_starts(self) -> tuple[Robot, ...]:
        """Robots first, then the point starts of ``starts:``."""
        return self.problem.robots + self.starts


class _Reader:
    """Typed access to a YAML document that reports errors with key path and line."""

    def __init__(self, doc: YamlDoc) -> None:
        self.doc = doc

    def fail(self, message: str, key=(), value: Any = ..., cls=ScenarioError):
        kw = {} if value is ... else {"value": value}
        return self.doc.error(cls, message, tuple(key), **kw)

    def mapping(self, value, key, allowed) -> dict:
        if not isinstance(value, dict):
            raise self.fail("must be a mapping of keys", key, value)
        for k in value:
            if k not in allowed:
                raise self.fail(f"unknown key {k!r}; allowed: {', '.join(allowed)}",
                                tuple(key) + (k,))
        return value

    def number(self, value, key, *, positive=False, lo=None, hi=None, integer=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail("must be a number", key, value)
        if integer and not (isinstance(value, int) or float(value).is_integer()):
            raise self.fail("must be an integer", key, value)
        try:
            v = float(value)
        except OverflowError:           # an int too large for a float
            v = math.inf
        if not math.isfinite(v):
            raise self.fail("must be a finite number", key, value)
        if abs(v) > MAX_MAGNITUDE:
            raise self.fail(f"must be at most {MAX_MAGNITUDE:g} in size", key, value)
        if positive and v <= 0:
            raise self.fail("must be positive", key, value)
        if lo is not None and v < lo:
            raise self.fail(f"must be at least {lo:g}", key, value)
        if hi is not None and v > hi:
            raise self.fail(f"must be at most {hi:g}", key, value)
        return int(v) if integer else v

    def boolean(self, value, key, *, ros: bool = False) -> bool:
        """``true``/``false``; with ``ros`` also ``0``/``1``, as a ROS map YAML writes
        ``negate`` (anything else, ``2`` or ``"yes"``, is refused)."""
        if isinstance(value, bool):
            return value
        if ros and type(value) is int and value in (0, 1):
            return bool(value)
        raise self.fail("must be true or false" + (" (or 0/1)" if ros else ""), key, value)

    def string(self, value, key) -> str:
        if not isinstance(value, str):
            raise self.fail("must be a string", key, value)
        return value

    def choice(self, value, key, choices) -> str:
        if not isinstance(value, str) or value not in choices:
            raise self.fail(f"must be one of {', '.join(choices)}", key, value)
        return value

    def point(self, value, key, *, allow_theta=False) -> tuple[float, ...]:
        sizes = (2, 3) if allow_theta else (2,)
        form = "[x, y] or [x, y, theta]" if allow_theta else "[x, y]"
        if not isinstance(value, list) or len(value) not in sizes:
            raise self.fail(f"must be a point {form}", key, value)
        return tuple(self.number(v, tuple(key) + (i,)) for i, v in enumerate(value))


def _shape(rd: _Reader, value, key, cell_size: float) -> Shape:
    if not isinstance(value, dict):
        raise rd.fail("must be a mapping with a 'type'", key, value)
    kind = value.get("type")
    if kind not in SHAPE_KEYS:
        raise rd.fail("must be rectangle, polygon or circle", tuple(key) + ("type",), kind)
    rd.mapping(value, key, SHAPE_KEYS[kind])
    for k in SHAPE_KEYS[kind][1:]:
        if k not in value:
            raise rd.fail(f"a {kind} needs {k!r}", key)
    try:
        if kind == "rectangle":
            shape = Shape("rectangle",
                          length=rd.number(value["length"], tuple(key) + ("length",),
                                           positive=True),
                          width=rd.number(value["width"], tuple(key) + ("width",),
                                          positive=True))
        elif kind == "circle":
            shape = Shape("circle", radius=rd.number(value["radius"], tuple(key) + ("radius",),
                                                     positive=True))
        else:
            pts = value["points"]
            if not isinstance(pts, list):
                raise rd.fail("must be a list of [x, y] points", tuple(key) + ("points",), pts)
            if len(pts) > MAX_POLYGON_VERTICES:     # before a point of it is read
                raise rd.fail(f"a polygon may have at most {MAX_POLYGON_VERTICES} vertices; "
                              "simplify the outline", tuple(key) + ("points",), len(pts))
            pts = [rd.point(p, tuple(key) + ("points", i)) for i, p in enumerate(pts)]
            shape = Shape("polygon", points=pts)
    except ScenarioError:
        raise
    except InputError as exc:  # a rule of Shape itself (simple polygon, area...)
        sub = (exc.key or "").removeprefix("shape").lstrip(".")
        where = tuple(key) + tuple(p for p in sub.split(".") if p)
        raise rd.fail(exc.message, where, exc.value if exc.has_value else ...) from None
    return shape.scaled(1.0 / cell_size)


def _check_fits(rd: _Reader, shape: Shape, grid, key, frame: Frame) -> None:
    """Refuse a shape wider than the whole map: it fits nowhere, in no orientation.

    Its diameter (the largest distance between two of its points) exceeding the
    map's diagonal is certain proof, and usually a mistake of units (metres
    for cells, or the reverse).
    """
    pts = shape.outline()
    if shape.kind == "circle":
        diameter = 2.0 * shape.radius
    else:
        diameter = float(np.max(np.hypot(*(pts[:, None, :] - pts[None, :, :]).T)))
    diagonal = math.hypot(grid.width, grid.height)
    if diameter > diagonal:
        size = frame.length_from_grid(diameter)
        raise rd.fail(f"the shape is {size:g} across, more than the whole map's diagonal "
                      f"({frame.length_from_grid(diagonal):g}, {frame.kind} frame units): it "
                      "fits nowhere (are its units the frame's?)", key)


def _endpoints(rd: _Reader, value, key, grid, frame, sign: int) -> list[Endpoint]:
    if not isinstance(value, list) or not value:
        raise rd.fail("must be a non-empty list of {at: [x, y], rate: r}", key, value)
    out = []
    for i, item in enumerate(value):
        k = tuple(key) + (i,)
        rd.mapping(item, k, ENDPOINT_KEYS)
        if "at" not in item:
            raise rd.fail("needs 'at: [x, y]'", k)
        xy = rd.point(item["at"], k + ("at",))
        rate = rd.number(item.get("rate", 1.0), k + ("rate",))
        if rate == 0:
            raise rd.fail("rate must not be zero", k + ("rate",), rate)
        if not RATE_RANGE[0] <= abs(rate) <= RATE_RANGE[1]:
            raise rd.fail(f"a rate must lie between {RATE_RANGE[0]:g} and {RATE_RANGE[1]:g} in "
                          "size: the potential scales with the rates, and beyond them its "
                          "values and gradients leave what float64 and the CSVs resolve",
                          k + ("rate",), rate)
        if sign > 0 and rate < 0:
            raise rd.fail("a source's rate must be positive", k + ("rate",), rate)
        col, row = _on_map(rd, grid, frame, xy, k + ("at",), "point")
        out.append(Endpoint(col, row, sign * abs(rate)))
    return out


def _on_map(rd: _Reader, grid, frame, xy, key, what):
    try:
        return check_point_on_map(grid, frame, xy, what)
    except InputError as exc:
        raise rd.fail(exc.message, key, list(xy)) from None


def _load_map_for(rd: _Reader, data: dict, base: Path) -> tuple[LoadedMap, Frame]:
    if "map" not in data:
        raise rd.fail("missing required key 'map'")
    map_path = _file_path(rd, data["map"], ("map",), "the map file")
    if not map_path.is_absolute():
        map_path = Path(os.path.normpath(base / map_path))
    occ = rd.mapping(_section(rd, data, "occupancy"), ("occupancy",), OCCUPANCY_KEYS)
    overrides: dict[str, Any] = {}
    for k in ("occupied_thresh", "free_thresh"):
        if k in occ:
            overrides[k] = rd.number(occ[k], ("occupancy", k), lo=0.0, hi=1.0)
    if "negate" in occ:
        overrides["negate"] = rd.boolean(occ["negate"], ("occupancy", "negate"), ros=True)
    if "mode" in occ:
        overrides["mode"] = rd.choice(occ["mode"], ("occupancy", "mode"), MAP_MODES)
    if "unknown" in occ:
        overrides["unknown_is_free"] = (
            rd.choice(occ["unknown"], ("occupancy", "unknown"), ("obstacle", "free")) == "free")
    ft = overrides.get("free_thresh")
    ot = overrides.get("occupied_thresh")
    if ft is not None and ot is not None and ft > ot:
        raise rd.fail("free_thresh must not exceed occupied_thresh",
                      ("occupancy", "free_thresh"), ft)

    kind_is_ros = map_path.suffix.lower() in (".yaml", ".yml")
    resolution = origin = None
    if "resolution" in data:
        if kind_is_ros:
            raise rd.fail("a ROS map brings its own resolution; remove this key",
                          ("resolution",))
        resolution = rd.number(data["resolution"], ("resolution",), positive=True, lo=1e-9,
                               hi=1e9)
    if "origin" in data:
        if kind_is_ros:
            raise rd.fail("a ROS map brings its own origin; remove this key", ("origin",))
        o = data["origin"]
        if not isinstance(o, list) or len(o) != 3:
            raise rd.fail("must be [x, y, yaw]", ("origin",), o)
        origin = tuple(rd.number(v, ("origin", i)) for i, v in enumerate(o))
    try:
        loaded = load_map(map_path, OccupancyOptions(), overrides=overrides,
                          resolution=resolution, origin=origin or (0.0, 0.0, 0.0))
    except MapError as exc:
        if exc.path is None:
            exc.at(path=map_path)
        raise
    frame_kind = loaded.default_frame
    if "frame" in data:
        frame_kind = rd.choice(data["frame"], ("frame",), ("grid", "world"))
    if frame_kind == "world" and loaded.grid.resolution is None:
        raise rd.fail("frame: world on a plain image needs 'resolution' (metres per cell)",
                      ("frame",), "world")
    return loaded, Frame.for_grid(loaded.grid, frame_kind)


def _build(rd: _Reader, cls, section: str, kw: dict):
    """``cls(**kw)``; a limit it refuses is reported at the key's line in the scenario."""
    try:
        return cls(**kw)
    except InputError as exc:
        key = tuple((exc.key or section).split("."))
        raise rd.fail(exc.message, key, exc.value if exc.has_value else ...) from None


def _options(rd: _Reader, data: dict, frame: Frame):
    """The ``solver:``, ``planner:`` and ``speed:`` sections.

    The reader checks types (and that each section is a mapping); the limits of
    every value belong to the option classes of :mod:`fluidplan.core.problem`.
    Lengths are in frame units here and in cells there.
    """
    solver = rd.mapping(_section(rd, data, "solver"), ("solver",), SOLVER_KEYS)
    kw: dict[str, Any] = {}
    for k in ("method", "stop"):
        if k in solver:
            kw[k] = rd.string(solver[k], ("solver", k))
    for k in ("tol", "omega", "mu"):
        if k in solver:
            kw[k] = rd.number(solver[k], ("solver", k))
    for k in ("max_iter", "levels"):
        if k in solver:
            kw[k] = rd.number(solver[k], ("solver", k), integer=True)
    solver_opts = _build(rd, SolverOptions, "solver", kw)

    planner = rd.mapping(_section(rd, data, "planner"), ("planner",), PLANNER_KEYS)
    kw = {}
    if "method" in planner:
        kw["method"] = rd.string(planner["method"], ("planner", "method"))
    if "rho" in planner:
        kw["rho"] = rd.number(planner["rho"], ("planner", "rho"))
    if "tighten" in planner:
        kw["tighten"] = rd.boolean(planner["tighten"], ("planner", "tighten"))
    if "max_steps" in planner:
        kw["max_steps"] = rd.number(planner["max_steps"], ("planner", "max_steps"),
                                    integer=True)
    for k in ("clearance", "spacing"):
        if k in planner:
            kw[k] = rd.number(planner[k], ("planner", k)) / frame.cell_size
    planner_opts = _build(rd, PlannerOptions, "planner", kw)

    speed = rd.mapping(_section(rd, data, "speed"), ("speed",), SPEED_KEYS)
    kw = {k: rd.number(speed[k], ("speed", k)) for k in SPEED_KEYS if k in speed}
    speed_opts = _build(rd, SpeedOptions, "speed", kw)
    return solver_opts, planner_opts, speed_opts


def _section(rd: _Reader, data: dict, key: str) -> dict:
    """A top-level section: absent or null is the defaults, a mapping otherwise (``false``
    or ``0`` is a mistake, not "no options")."""
    value = data.get(key)
    return {} if value is None else value


def _file_path(rd: _Reader, value, key, what: str) -> Path:
    """A file named in the scenario: text without control characters (a NUL cannot name a
    file) and not blank; relative paths are resolved by the caller."""
    if not isinstance(value, str) or not value.strip():
        raise rd.fail(f"must be the path of {what}", key, value)
    bad = next((ch for ch in value if ord(ch) < 32 or ord(ch) == 127), None)
    if bad is not None:
        raise rd.fail(f"a file name must not hold control characters (U+{ord(bad):04X})",
                      key, value)
    return Path(value)


def _robots(rd: _Reader, data: dict, grid, frame: Frame, tolerance: float = 0.0
            ) -> list[Robot]:
    robots_raw = data.get("robots")
    robots_raw = [] if robots_raw is None else robots_raw
    if not isinstance(robots_raw, list):
        raise rd.fail("must be a list of robots", ("robots",), robots_raw)
    robots: list[Robot] = []
    names: dict[str, int] = {}
    for i, item in enumerate(robots_raw):
        k = ("robots", i)
        rd.mapping(item, k, ROBOT_KEYS)
        name = item.get("name", f"robot{i + 1}")
        try:
            check_name(name)
        except InputError as exc:
            raise rd.fail(exc.message, k + ("name",), name) from None
        if name in names:
            raise rd.fail(f"duplicate robot name {name!r} (also robots[{names[name]}])",
                          k + ("name",), name)
        names[name] = i
        if "start" not in item:
            raise rd.fail("a robot needs 'start: [x, y]' or '[x, y, theta]'", k)
        start = rd.point(item["start"], k + ("start",), allow_theta=True)
        col, row = _on_map(rd, grid, frame, start[:2], k + ("start",), "start")
        theta = None
        if len(start) == 3:
            theta = float(frame.theta_to_grid(start[2]))
        shape = None
        if "shape" in item and item["shape"] is not None:
            shape = _shape(rd, item["shape"], k + ("shape",), frame.cell_size)
            _check_fits(rd, shape, grid, k + ("shape",), frame)
        goal = goal_theta = None
        if item.get("goal") is not None:
            g = rd.point(item["goal"], k + ("goal",), allow_theta=True)
            try:
                gx, gy, goal_theta = goal_of(frame, grid, g, tolerance=tolerance)
            except InputError as exc:
                raise rd.fail(exc.message, k + ("goal",), list(g)) from None
            goal = (gx, gy)
        robots.append(Robot(name=name, x=col, y=row, theta=theta, shape=shape, goal=goal,
                            goal_theta=goal_theta))
    return robots


def load_scenario(path: str | Path, *, goal_tolerance: float | None = None) -> Scenario:
    """Read and validate a version-1 scenario; the map is loaded with it.

    ``goal_tolerance`` (frame units), when given, replaces the scenario's
    ``goal_tolerance`` (the command line's ``--goal-tolerance``)."""
    path = Path(path)
    doc = load_yaml(path, ScenarioError, "scenario")
    rd = _Reader(doc)
    data = doc.data
    if not isinstance(data, dict):
        raise rd.fail("a scenario must be a mapping of keys", (), type(data).__name__)
    rd.mapping(data, (), TOP_KEYS)
    if "version" not in data:
        raise rd.fail("missing required key 'version' (this reader knows version 1)")
    if type(data["version"]) is not int or data["version"] != 1:    # not 1.0, not true
        raise rd.fail("unsupported scenario version; this reader knows version 1",
                      ("version",), data["version"])
    loaded, frame = _load_map_for(rd, data, path.parent)
    grid = loaded.grid

    tolerance = 0.0
    if data.get("goal_tolerance") is not None:
        tolerance = rd.number(data["goal_tolerance"], ("goal_tolerance",), lo=0.0)
    if goal_tolerance is not None:
        tolerance = float(goal_tolerance)
    robots = _robots(rd, data, grid, frame, tolerance)

    starts: tuple[Robot, ...] = ()
    starts_path = None
    if "starts" in data:
        starts_path = _file_path(rd, data["starts"], ("starts",),
                                 "a CSV file with columns x,y[,theta][,name]"
                                 "[,goal_x,goal_y[,goal_theta]]")
        if not starts_path.is_absolute():
            starts_path = Path(os.path.normpath(path.parent / starts_path))
        starts = tuple(read_starts(starts_path, frame, taken=set(r.name for r in robots),
                                   grid=grid, tolerance=tolerance))

    if "goal" in data and "sinks" in data:
        raise rd.fail("give either 'goal' or 'sinks', not both", ("sinks",))
    default_theta = None
    if "goal" in data:
        xy = rd.point(data["goal"], ("goal",), allow_theta=True)
        try:
            col, row, default_theta = goal_of(frame, grid, xy, tolerance=tolerance)
        except InputError as exc:
            raise rd.fail(exc.message, ("goal",), list(xy)) from None
        sinks = [Endpoint(col, row, -1.0)]
    elif "sinks" in data:
        sinks = _endpoints(rd, data["sinks"], ("sinks",), grid, frame, -1)
    else:
        own = [r for r in robots + list(starts) if r.goal is not None]
        if not own or len(own) < len(robots) + len(starts):
            lacking = next((r.name for r in robots + list(starts) if r.goal is None), None)
            hint = (f" (robot {lacking!r} has no goal of its own)" if own and lacking
                    else "")
            raise rd.fail(f"missing 'goal: [x, y]' (or 'sinks:'), needed unless every robot "
                          f"and start has its own goal{hint}")
        sinks = [Endpoint(own[0].goal[0], own[0].goal[1], -1.0)]
    if default_theta is not None:       # the default goal's heading, for who has no goal
        robots = [r if r.goal is not None else replace(r, goal_theta=default_theta)
                  for r in robots]
        starts = tuple(r if r.goal is not None else replace(r, goal_theta=default_theta)
                       for r in starts)

    model = "distributed"
    if "source_model" in data:
        model = rd.choice(data["source_model"], ("source_model",), SOURCE_MODELS)
    sources: list[Endpoint] = []
    if "sources" in data:
        if model == "distributed":
            raise rd.fail("source_model: distributed spreads the sources over every free "
                          "cell; 'sources' applies to source_model: point", ("sources",))
        sources = _endpoints(rd, data["sources"], ("sources",), grid, frame, +1)
        try:
            check_balance(sources, sinks)
        except InputError as exc:
            raise rd.fail(exc.message, ("sources",)) from None

    solver_opts, planner_opts, speed_opts = _options(rd, data, frame)
    robot = rd.mapping(_section(rd, data, "robot"), ("robot",), ROBOT_DEFAULT_KEYS)
    radius = 0.0
    if "radius" in robot:
        radius = rd.number(robot["radius"], ("robot", "radius"), lo=0.0) / frame.cell_size
    try:
        problem = Problem(grid=grid, frame=frame, sinks=tuple(sinks), sources=tuple(sources),
                          source_model=model, solver=solver_opts, planner=planner_opts,
                          speed=speed_opts, robots=tuple(robots), robot_radius=radius,
                          goal_tolerance=tolerance / frame.cell_size)
    except InputError as exc:
        raise rd.fail(exc.message, tuple((exc.key or "").split(".")) if exc.key else ()) \
            from None
    return Scenario(path=path, problem=problem, map=loaded, starts=starts,
                    starts_path=starts_path)

