"""``fluidplan bench robots``: real robots on real maps (issue 12, "Measure").

The product is used only as a user uses it, through whole ``fluidplan``
processes (``run SCENARIO``, ``solve MAP --goal``, ``plan --reuse``), and its
outputs (``--json``, ``paths.csv``) are judged here by the independent
oracles of :mod:`fluidplan.bench.oracles`, which share no code with the
planner.  Maps are read here too (ROS map_server YAML + PGM, MovingAI
``.map``), not with fluidplan's reader; the free mask fluidplan solved on
(``potential.npz``'s ``free``) is compared cell by cell with ours.

Robots (body frame: x forward, y left, metres; the pose names the centre)
    * ``AMR``: the 0.8 x 0.6 m rectangle, ``shape: {type: rectangle, length:
      0.8, width: 0.6}``;
    * ``L-cart``: an L within the same box, ``shape: {type: polygon, points:
      [[-0.4,-0.3],[0.4,-0.3],[0.4,0.3],[-0.1,0.3],[-0.1,0.1],[-0.4,0.1]]}``;
    * ``TB3``: TurtleBot3 discs, r = 0.105 m, as point starts with
      ``robot: {radius: 0.105}`` (or ``--robot-radius 0.105``).
    Both polygons have circumscribed radius 0.5 m about the pose point.

Problems (seeded)
    Per map, everything is drawn in the largest 4-connected free region:
    a goal at a cell centre with exact clearance >= 0.6 m (every robot fits
    there with 0.1 m to spare); point starts at cell centres with clearance
    >= 0.6 m (so each is admissible at every clearance the tables compare
    with the optimum: 0, the default 0.55 m from the centre, the TB3 radius); shaped
    starts at
    cell centres with a uniform random yaw, kept when the footprint at that
    pose is collision free (:func:`oracles.footprint.pose_clearance` > 0).  The
    3 shaped robots of table 2 start where their circumscribed disc fits (so
    the certificate below can apply); a further, untimed run of 6 (AMR and
    L-cart alternately, to a second goal, skipped when the timed shaped run
    took over ``SLOW_RUN`` s) adds robots half of which start anywhere their
    footprint fits.

1. Success
    Does the robot's circumscribed disc (radius ``R``) connect start and
    goal?  Decided on the half-cell lattice whose exact clearance
    :class:`oracles.clearance.ClearanceField` holds: **yes** when the start's
    and goal's lattice points are joined by 4-neighbour lattice steps through
    points of clearance >= R (a lattice step keeps the smaller clearance of
    its two ends, because every blocked square's edges lie on the half-cell
    lattice: that chain is a path of the disc); **no** when the disc does not
    fit at the start or goal, or when they lie in different 8-connected
    components of the points whose half-cell square can hold clearance >= R
    (clearance + sqrt(2)/4 >= R, the Lipschitz bound); **unknown** otherwise.
    Every "yes" robot must reach (target).  Every reached shaped path is
    checked pose by pose and motion by motion with
    :func:`oracles.footprint.check_motion` (the footprint, translation
    interpolated linearly and heading the short way between consecutive
    poses of ``paths.csv``); every reached disc path must have exact polyline
    clearance >= r (target: 0 violations).  Statuses and reasons of the rest
    are listed.
2. Shaped cost
    ``fluidplan run SCENARIO -o OUT --json -q`` with 3 shaped robots (AMR,
    L-cart, AMR) against the same command on the same scenario without the
    shapes (the same 3 starts as point robots); wall time, best of N runs,
    the two alternating (target <= 5x).
3. Fleet cost
    40 TB3 discs (``robot: {radius: 0.105}`` and a starts.csv) against the same
    scenario without ``robot:`` (target <= 1.5x), as in 2.
4. Clearance against a Nav2-style peer
    ``fluidplan solve MAP --goal --robot-radius 0.105`` once, then ``plan
    --reuse --starts`` at each ``--clearance`` (and without it: the default),
    beside :class:`oracles.nav2.Nav2Peer` with ``robot_radius=0.105`` (the
    same TB3 on both sides), inflation 0.55 m, cost_scaling_factor 3.  Exact
    minimum clearance of every polyline (fluidplan's as written in
    paths.csv, the peer's as it descends) by ``ClearanceField.polylines``;
    lengths of the polylines; the length ratio per start, its median
    (targets at the default: median clearance >= the peer's, median length
    ratio <= 1.03).
5. Length at a clearance against the exact optimum
    For c = 0 (``--clearance 0``), the default (no option) and a robot radius
    (``--robot-radius r --clearance 0``): each path's length over
    :class:`oracles.visibility.VisibilityOracle` at the same clearance, the
    exact optimum at c = 0 and the lower bound at c > 0 (strict against
    fluidplan).  Problems whose start or goal lacks the clearance, or that
    the oracle cannot answer within its node or time budget, are excluded
    and counted (targets: median <= 1.01, p95 <= 1.03 on every map).  On the
    ROS maps r = 0.105 m (TB3); on the MovingAI and generated maps (grid
    frame, cells) r = 1 cell and the default clearance is 0, so its row is
    the c = 0 row.

Data comes from a checkout: ``benchmarks/rosmaps/`` (Nav2 and TurtleBot maps,
see their READMEs) and ``benchmarks/movingai/``.  An installed wheel carries
no data; those tables are then skipped and say so (``--maps`` takes paths).
"""

from __future__ import annotations

import csv
import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from PIL import Image
from scipy import ndimage

from ..errors import InputError
from ..gallery import FAMILIES
from .common import (
    PACKAGE_ROOT,
    Log,
    checkout_dir,
    fluidplan_exe,
    run_process,
    save_map_png,
    summary_stats,
    workdir,
)
from .oracles.clearance import ClearanceField
from .oracles.footprint import check_motion, pose_clearance
from .oracles.nav2 import Nav2Peer
from .oracles.visibility import VisibilityOracle
from .report import Column, Section, Table, Target

__all__ = ["run", "ROS_MAPS", "MOVINGAI_MAPS", "GRID_FAMILIES", "ROS_DIR", "MOVINGAI_DIR",
           "read_ros_map", "read_movingai_map", "disc_connects", "AMR", "LCART",
           "TB3_RADIUS"]

# the checkout's data (beside the package, else in the current directory); from an
# installed wheel run elsewhere, the folders are absent and the bench says so
ROS_DIR = (checkout_dir("benchmarks", "rosmaps")
           or PACKAGE_ROOT / "benchmarks" / "rosmaps")
MOVINGAI_DIR = (checkout_dir("benchmarks", "movingai")
                or PACKAGE_ROOT / "benchmarks" / "movingai")
ROS_MAPS = ("warehouse", "depot", "willow-2010-02-18-0.10", "tb3_sandbox")
MOVINGAI_MAPS = ("den520d", "Berlin_0_256")
GRID_FAMILIES = tuple(FAMILIES)
FAMILY_SIZE = 256
#: The maze families run smaller unless a size is given: in winding corridors the
#: visibility oracle closes many nodes of a large graph (a 256² maze1 query exceeds its
#: budget, at 128² it takes about a second).
MAZE_SIZE = 128
QUICK_ROS = ("tb3_sandbox",)
QUICK_MOVINGAI = ("arena",)
QUICK_FAMILIES = ("rooms",)
QUICK_FAMILY_SIZE = 64
SEED = 12


@dataclass(frozen=True)
class Robot:
    name: str
    label: str
    polygon: tuple[tuple[float, float], ...]     # body frame, metres
    shape: dict                                  # the scenario's shape mapping

    @property
    def r_circ(self) -> float:
        return max(math.hypot(x, y) for x, y in self.polygon)


AMR = Robot("AMR", "AMR rectangle 0.8 x 0.6 m",
            ((-0.4, -0.3), (0.4, -0.3), (0.4, 0.3), (-0.4, 0.3)),
            {"type": "rectangle", "length": 0.8, "width": 0.6})
_L = ((-0.4, -0.3), (0.4, -0.3), (0.4, 0.3), (-0.1, 0.3), (-0.1, 0.1), (-0.4, 0.1))
LCART = Robot("L-cart", "L-cart in the same box", _L,
              {"type": "polygon", "points": [list(p) for p in _L]})
TB3_RADIUS = 0.105
#: The shaped-cost run: 3 shaped robots (the issue's mix without the disc).
SHAPED_TEAM = (AMR, LCART, AMR)
#: A further run, untimed, for more shaped robots in the success table.
EXTRA_TEAM = (AMR, LCART, AMR, LCART, AMR, LCART)
FLEET = 40
QUICK_FLEET = 4
GRID_STARTS = 16
QUICK_GRID_STARTS = 4
CLEARANCES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
QUICK_CLEARANCES = (0.0, 0.3)
START_CLEARANCE = 0.6            # m, point starts (ROS maps): > the default 0.55 m
GOAL_MARGIN = 0.1                # m beyond the circumscribed radius at the goal
GRID_RADIUS = 1.0                # cells, the "robot radius" row on grid-frame maps
REPEAT = 3                       # best of N, alternating
PAIR_BUDGET = 60.0               # s: best of REPEAT pairs while they fit in this
SLOW_RUN = 90.0                  # s: a shaped run slower than this: no further shaped run
RUN_TIMEOUT = 600.0              # s per fluidplan process (then killed, and said so)
ARC_SEGMENTS = 4                 # the oracle's polygon sides per quarter arc at c > 0
MAX_EXPANDED = 6000              # oracle nodes closed per search, at most ...
EXPANSION_WORK = 1e8             # ... and expanded x graph nodes at most this (~10 s)
ORACLE_BUDGET = 30.0             # s of oracle queries per (ROS map, c)
GRID_ORACLE_BUDGET = 10.0        # s of oracle queries per (grid map, c)
#: An exhaustive oracle search from the goal (answering every problem the budget left out)
#: is run when its graphs' nodes squared sum to at most this (a 128² 1-wide maze at c > 0:
#: 5e8, ~25 s)
FROM_GOAL_WORK = 6e8
MIN_COMPARED = 5                 # problems a map needs in table 5 to count for a target
CSV_TOL_M = 1e-5                 # paths.csv prints metres with 5 decimals


# -- maps ----------------------------------------------------------------------------------------

@dataclass
class BenchMap:
    """A map as this bench reads it: ``free[row, col]`` and its frame."""

    name: str
    kind: str                    # "ros", "movingai", "generated"
    path: Path | None            # what fluidplan reads (None until written, generated)
    free: np.ndarray
    res: float = 1.0             # metres per cell; 1 on grid-frame maps (units = cells)
    origin: tuple[float, float] = (0.0, 0.0)
    note: str = ""

    @property
    def world(self) -> bool:
        return self.kind == "ros"

    @property
    def unit(self) -> str:
        return "m" if self.world else "cells"

    def to_frame(self, col, row):
        """Grid (col, row) -> the frame fluidplan reads and writes on this map."""
        col = np.asarray(col, float)
        row = np.asarray(row, float)
        if not self.world:
            return col, row
        h = self.free.shape[0]
        return (self.origin[0] + (col + 0.5) * self.res,
                self.origin[1] + (h - row - 0.5) * self.res)

    def to_grid(self, x, y):
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if not self.world:
            return x, y
        h = self.free.shape[0]
        return ((x - self.origin[0]) / self.res - 0.5,
                h - 0.5 - (y - self.origin[1]) / self.res)


def read_ros_map(yaml_path: Path) -> BenchMap:
    """A ROS map_server map, read as map_server reads it (trinary; unknown is blocked)."""
    yaml_path = Path(yaml_path)
    try:
        meta = yaml.safe_load(yaml_path.read_text(encoding="utf-8"))
        img = np.asarray(Image.open(yaml_path.parent / meta["image"]).convert("L"), float)
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise InputError(f"cannot read the ROS map: {exc}", path=yaml_path) from None
    if str(meta.get("mode", "trinary")) not in ("trinary", "scale"):
        raise InputError("only trinary/scale ROS maps are supported here", path=yaml_path,
                         key="mode")
    origin = [float(v) for v in meta.get("origin", [0, 0, 0])]
    if len(origin) > 2 and abs(origin[2]) > 1e-12:
        raise InputError("a rotated map origin (yaw != 0) is not supported here",
                         path=yaml_path, key="origin")
    p = img / 255.0 if int(meta.get("negate", 0)) else (255.0 - img) / 255.0
    free = p < float(meta.get("free_thresh", 0.196))
    name = yaml_path.stem
    return BenchMap(name, "ros", yaml_path, free, float(meta["resolution"]),
                    (origin[0], origin[1]))


def read_movingai_map(path: Path) -> BenchMap:
    """A MovingAI ``.map`` (``.``, ``G``, ``S`` passable; anything else blocked)."""
    path = Path(path)
    lines = path.read_text(encoding="ascii", errors="replace").splitlines()
    head = {}
    k = 0
    while k < len(lines) and lines[k].strip().lower() != "map":
        f = lines[k].split()
        if len(f) == 2:
            head[f[0].lower()] = f[1]
        k += 1
    h, w = int(head["height"]), int(head["width"])
    rows = [ln.rstrip("\r\n")[:w].ljust(w, "@") for ln in lines[k + 1:k + 1 + h]]
    chars = np.array([list(r) for r in rows])
    free = np.isin(chars, list(".GS"))
    return BenchMap(path.name.removesuffix(".map"), "movingai", path, free)


def _largest_region(free: np.ndarray) -> np.ndarray:
    lab, n = ndimage.label(free)
    if n == 0:
        return np.zeros_like(free)
    big = int(np.argmax(np.bincount(lab.ravel())[1:])) + 1
    return lab == big


def _centre_clearance(fld: ClearanceField) -> np.ndarray:
    """Exact clearance (cells) of every cell centre: the field's half-cell lattice."""
    h, w = fld.shape
    return fld.lattice[3:2 * h + 3:2, 3:2 * w + 3:2]


def _draw(mask: np.ndarray, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``n`` distinct cells of ``mask`` at random, (cols, rows)."""
    cells = np.flatnonzero(mask)
    pick = cells[rng.choice(cells.size, size=min(n, cells.size), replace=False)]
    rows, cols = np.divmod(pick, mask.shape[1])
    return cols.astype(float), rows.astype(float)


# -- the disc certificate -----------------------------------------------------------------------

class DiscTest:
    """Does a disc of radius ``r`` (cells) connect two cell centres?  "yes"/"no"/"unknown".

    See the module docstring (1. Success): "yes" is a path of the disc along
    half-cell lattice steps, "no" a separation proven with the Lipschitz bound.
    """

    def __init__(self, fld: ClearanceField, r: float):
        lat = fld.lattice
        self.r = float(r)
        self.lat = lat
        self.yes, _ = ndimage.label(lat >= r - 1e-9)
        self.maybe, _ = ndimage.label(lat + math.sqrt(2) / 4 >= r - 1e-9,
                                      structure=np.ones((3, 3), bool))

    def __call__(self, s, g) -> str:
        (si, sj), (gi, gj) = ((round(2 * p[1]) + 3, round(2 * p[0]) + 3) for p in (s, g))
        if self.lat[si, sj] < self.r - 1e-9 or self.lat[gi, gj] < self.r - 1e-9:
            return "no"
        if self.yes[si, sj] == self.yes[gi, gj]:
            return "yes"
        if self.maybe[si, sj] != self.maybe[gi, gj]:
            return "no"
        return "unknown"


def disc_connects(free: np.ndarray, r: float, s, g) -> str:
    """The certificate for one disc (radius ``r`` cells) between cell centres ``s``, ``g``."""
    return DiscTest(ClearanceField(free), r)(s, g)


# -- running fluidplan --------------------------------------------------------------------------

def _fp(args: list[str]):
    return run_process(fluidplan_exe() + [str(a) for a in args], timeout=RUN_TIMEOUT)


def _err(res) -> str:
    if res.code == -9:
        return f"killed after {RUN_TIMEOUT:.0f} s"
    lines = [ln for ln in res.stderr.strip().splitlines() if ln.strip()]
    return f"exit {res.code}: {lines[-1] if lines else 'no message'}"


def _ok(res) -> bool:
    """The command ran (exit 0, or 3: some path did not reach) and printed its JSON."""
    return res.code in (0, 3) and "paths" in res.json()


def _write_starts(path: Path, m: BenchMap, cols, rows, names) -> None:
    xs, ys = m.to_frame(cols, rows)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["x", "y", "name"])
        for x, y, n in zip(xs.tolist(), ys.tolist(), names, strict=True):
            w.writerow([repr(x), repr(y), n])


def _write_scenario(path: Path, m: BenchMap, goal, *, robots=None, starts=None,
                    radius=None) -> Path:
    gx, gy = m.to_frame(*goal)
    doc = {"version": 1, "map": str(m.path), "goal": [float(gx), float(gy)]}
    if radius is not None:
        doc["robot"] = {"radius": float(radius)}
    if robots:
        doc["robots"] = robots
    if starts is not None:
        doc["starts"] = str(starts)
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def read_paths(path: Path, m: BenchMap) -> dict[str, np.ndarray]:
    """``paths.csv`` as ``{path_id: (n, 3) [col, row, theta_degrees]}`` in grid cells."""
    cols: dict[str, list] = {}
    with open(path, newline="", encoding="utf-8") as fh:
        rd = csv.DictReader(fh)
        for r in rd:
            cols.setdefault(r["path_id"], []).append(
                (float(r["x"]), float(r["y"]), float(r["theta"] or 0.0)))
    out = {}
    for k, v in cols.items():
        a = np.asarray(v, float)
        c, r = m.to_grid(a[:, 0], a[:, 1])
        th = np.degrees(a[:, 2]) if m.world else a[:, 2]
        out[k] = np.column_stack([c, r, th])
    return out


def _length(p: np.ndarray) -> float:
    return float(np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1])).sum()) if len(p) > 1 else 0.0


def _paired(make, root: Path, repeat: int, log: Log, label: str) -> dict:
    """Runs ``make["a"](out)`` and ``make["b"](out)`` alternately, ``repeat`` times.

    Keeps each one's fastest successful run and the outputs of its first.  A
    further pair runs only while the pairs so far and one more fit in
    ``PAIR_BUDGET`` seconds; a failing pair is not repeated.
    """
    best: dict = {"a": None, "b": None}
    first: dict = {}
    runs = 0
    spent = 0.0
    for i in range(max(repeat, 1)):
        order = ("a", "b") if i % 2 == 0 else ("b", "a")
        took = {}
        for k in order:
            out = root / f"{k}{i}"
            res = _fp(make[k](out))
            took[k] = res.seconds
            if i == 0:
                first[k] = (res, out)
            else:
                shutil.rmtree(out, ignore_errors=True)
            if _ok(res) and (best[k] is None or res.seconds < best[k].seconds):
                best[k] = res
        runs = i + 1
        spent += took["a"] + took["b"]
        log(f"robots: {label}: run {i + 1}: {took['a']:.2f} s vs {took['b']:.2f} s")
        if not (_ok(first["a"][0]) and _ok(first["b"][0])):
            break
        if spent * (i + 2) / (i + 1) > PAIR_BUDGET:
            break
    return {"best": best, "first": first, "runs": runs}


# -- one ROS map: success, shaped cost, fleet cost, the peer, the optimum -----------------------

@dataclass
class MapRun:
    m: BenchMap
    fld: ClearanceField
    goal: tuple[float, float]
    starts: tuple[np.ndarray, np.ndarray]
    info: dict = field(default_factory=dict)
    success: list = field(default_factory=list)      # one dict per robot
    shaped: dict | None = None
    fleet: dict | None = None
    peer: list = field(default_factory=list)
    length: list = field(default_factory=list)


def _prepare(m: BenchMap, n_starts: int, start_clearance: float, goal_clearance: float,
             seed: int):
    fld = ClearanceField(m.free)
    cc = _centre_clearance(fld)
    region = _largest_region(m.free)
    rng = np.random.default_rng(seed)
    note = ""
    gmask = region & (cc >= goal_clearance + 1e-6)
    if not gmask.any():
        gmask = region
        note = (f"no cell keeps {goal_clearance * m.res:g} {m.unit} at the goal; "
                "goal drawn from every free cell")
    gc, gr = _draw(gmask, 1, rng)
    goal = (float(gc[0]), float(gr[0]))
    smask = region & (cc >= start_clearance + 1e-6)
    smask[int(goal[1]), int(goal[0])] = False
    if smask.sum() < n_starts:
        smask = region.copy()
        smask[int(goal[1]), int(goal[0])] = False
        note = (note + "; " if note else "") + (
            f"fewer than {n_starts} cells keep {start_clearance * m.res:g} {m.unit}; "
            "starts drawn from every free cell")
    starts = _draw(smask, n_starts, rng)
    info = {"map": m.name, "kind": m.kind, "size": f"{m.free.shape[1]}x{m.free.shape[0]}",
            "resolution": m.res if m.world else None, "free_cells": int(m.free.sum()),
            "region_cells": int(region.sum()), "goal": list(map(float, m.to_frame(*goal))),
            "starts": len(starts[0]), "note": note or m.note}
    return MapRun(m, fld, goal, starts, info), region, cc, rng


def _compare_free(run: MapRun, npz: Path) -> None:
    try:
        with np.load(npz) as z:
            theirs = np.asarray(z["free"], bool)
    except (OSError, KeyError, ValueError) as exc:
        run.info["free_mismatch"] = f"unreadable: {exc}"
        return
    if theirs.shape != run.m.free.shape:
        run.info["free_mismatch"] = f"shape {theirs.shape} vs {run.m.free.shape}"
    else:
        run.info["free_mismatch"] = int((theirs != run.m.free).sum())


def _shaped_starts(run: MapRun, region, cc, team, rng, used: set, roomy) -> list[dict]:
    """A collision-free pose (cell centre, uniform yaw) per robot of ``team``.

    Robot ``k`` starts where its circumscribed disc fits (so the certificate can
    apply) when ``roomy(k)``, anywhere its footprint fits otherwise.
    """
    m = run.m
    out = []
    for k, robot in enumerate(team):
        poly = np.asarray(robot.polygon) / m.res
        where = region & (cc >= robot.r_circ / m.res + 1e-6) if roomy(k) else region
        if not where.any():
            where = region
        for _ in range(20):
            c, r = _draw(where, 256, rng)
            yaw = rng.uniform(-math.pi, math.pi, len(c))
            ok = pose_clearance(run.fld, poly, c, r, np.degrees(yaw)) > 0
            cand = [i for i in np.flatnonzero(ok) if (c[i], r[i]) not in used]
            if cand:
                i = cand[0]
                used.add((c[i], r[i]))
                out.append({"robot": robot, "name": f"{robot.name.lower()}{k + 1}",
                            "cell": (float(c[i]), float(r[i])), "yaw": float(yaw[i])})
                break
    return out


def _robot_items(m: BenchMap, poses: list[dict], shaped: bool) -> list[dict]:
    items = []
    for p in poses:
        x, y = m.to_frame(*p["cell"])
        item = {"name": p["name"], "start": [float(x), float(y), p["yaw"]]}
        if shaped:
            item["shape"] = yaml.safe_load(yaml.safe_dump(p["robot"].shape))  # no anchors
        items.append(item)
    return items


def _verify_shaped(run: MapRun, poses, doc, out: Path, tests: dict, goal) -> list[dict]:
    m = run.m
    rows = {r["path_id"]: r for r in doc.get("paths", [])}
    paths = read_paths(out / "paths.csv", m) if (out / "paths.csv").exists() else {}
    res = []
    for p in poses:
        robot = p["robot"]
        row = rows.get(p["name"], {})
        cert = tests[robot.r_circ](p["cell"], goal)
        rec = {"map": m.name, "robot": robot.name, "name": p["name"], "certificate": cert,
               "status": row.get("status", "missing"), "reason": row.get("reason", "")}
        pts = paths.get(p["name"])
        if rec["status"] == "reached" and pts is not None:
            chk = check_motion(run.fld, np.asarray(robot.polygon) / m.res, pts[:, 0],
                               pts[:, 1], pts[:, 2])
            rec["verified"] = bool(chk.ok)
            rec["violation"] = None if chk.ok else chk.describe()
            rec["min_clearance"] = float(chk.pose_clearance.min()) * m.res
            rec["ends_ok"] = _ends_ok(pts, p["cell"], goal, m)
        res.append(rec)
    return res


def _ends_ok(pts, start, goal, m: BenchMap) -> bool:
    tol = CSV_TOL_M / m.res * 2 if m.world else 1e-3
    s_ok = math.hypot(pts[0, 0] - start[0], pts[0, 1] - start[1]) <= tol
    g_ok = (abs(pts[-1, 0] - goal[0]) <= 0.5 + tol) and (abs(pts[-1, 1] - goal[1]) <= 0.5 + tol)
    return bool(s_ok and g_ok)


def _verify_discs(run: MapRun, names, cells, doc, out: Path, radius_cells, test) -> list:
    m = run.m
    rows = {r["path_id"]: r for r in doc.get("paths", [])}
    paths = read_paths(out / "paths.csv", m) if (out / "paths.csv").exists() else {}
    res = []
    reached = [n for n in names if rows.get(n, {}).get("status") == "reached" and n in paths]
    clr = dict(zip(reached, run.fld.polylines([paths[n][:, :2] for n in reached]),
                   strict=True)) if reached else {}
    tol = CSV_TOL_M / m.res
    for n, cell in zip(names, cells, strict=True):
        row = rows.get(n, {})
        rec = {"map": m.name, "robot": "TB3", "name": n, "certificate": test(cell, run.goal),
               "status": row.get("status", "missing"), "reason": row.get("reason", "")}
        if n in clr:
            ok = clr[n] >= radius_cells - tol
            rec["verified"] = bool(ok)
            rec["violation"] = None if ok else (
                f"path passes {clr[n] * m.res:.4f} m from a wall (< r = "
                f"{radius_cells * m.res:g} m)")
            rec["min_clearance"] = float(clr[n]) * m.res
            rec["ends_ok"] = _ends_ok(paths[n], cell, run.goal, m)
        res.append(rec)
    return res


def _ros_map(m: BenchMap, quick: bool, log: Log, tmp: Path, clearances) -> MapRun:
    t_map = time.perf_counter()
    n = QUICK_FLEET if quick else FLEET
    goal_clr = (AMR.r_circ + GOAL_MARGIN) / m.res
    run, region, cc, rng = _prepare(m, n, START_CLEARANCE / m.res, goal_clr, SEED)
    log(f"robots: {m.name}: {run.info['size']} at {m.res} m, region "
        f"{run.info['region_cells']:,} cells, goal ({run.info['goal'][0]:g}, "
        f"{run.info['goal'][1]:g}), {n} point starts")
    tests = {r: DiscTest(run.fld, r / m.res) for r in {AMR.r_circ, LCART.r_circ, TB3_RADIUS}}
    repeat = 1 if quick else REPEAT
    work = tmp / m.name
    work.mkdir(parents=True, exist_ok=True)
    _shaped_part(run, region, cc, rng, tests, work, quick, repeat, goal_clr, log)
    starts_csv, names = _fleet_part(run, tests, work, repeat, log)

    # 4. clearance against the Nav2-style peer, and 5. length against the optimum
    plans = _plans(run, work, starts_csv, names, log,
                   [(TB3_RADIUS, None)] + [(TB3_RADIUS, c) for c in clearances]
                   + [(0.0, 0.0), (0.0, None)])
    _peer(run, plans, names, clearances, log)
    default = plans.get((0.0, None), {}).get("clearance")
    settings = [("c = 0", 0.0, 0.0, 0.0)]
    if default is not None and default > 0:
        settings.append((f"default (c = {default:g} m)", 0.0, None, default))
    settings.append((f"robot radius {TB3_RADIUS:g} m (TB3), --clearance 0", TB3_RADIUS, 0.0,
                     TB3_RADIUS))
    run.length = _versus_optimum(run, plans, names, settings, ORACLE_BUDGET, "ROS", log)
    run.info["seconds"] = time.perf_counter() - t_map
    log(f"robots: {m.name}: done in {run.info['seconds']:.0f} s")
    return run


def _shaped_part(run: MapRun, region, cc, rng, tests, work: Path, quick, repeat, goal_clr,
                 log) -> None:
    """2. Shaped cost, and the success of these robots and of a further, untimed team."""
    m = run.m
    used: set = set()
    team = SHAPED_TEAM[:2] if quick else SHAPED_TEAM
    poses = _shaped_starts(run, region, cc, team, rng, used, lambda k: True)
    scen_s = _write_scenario(work / "shaped.yaml", m, run.goal,
                             robots=_robot_items(m, poses, True))
    scen_p = _write_scenario(work / "points.yaml", m, run.goal,
                             robots=_robot_items(m, poses, False))
    pr = _paired({"a": lambda out: ["run", scen_s, "-o", out, "--json", "-q"],
                  "b": lambda out: ["run", scen_p, "-o", out, "--json", "-q"]},
                 work / "shaped", repeat, log, f"{m.name} shaped vs points")
    fa, fa_out = pr["first"]["a"]
    fb = pr["first"]["b"][0]
    shaped = {"map": m.name, "robots": ", ".join(p["robot"].name for p in poses),
              "runs": pr["runs"], "shaped_s": _best_s(pr["best"]["a"]),
              "point_s": _best_s(pr["best"]["b"]), "shaped_mb": fa.max_rss_mb,
              "point_mb": fb.max_rss_mb,
              "shaped_counts": _counts(fa), "point_counts": _counts(fb),
              "error": None if _ok(fa) and _ok(fb) else "; ".join(
                  f"{k}: {_err(r)}" for k, r in (("shaped", fa), ("points", fb)) if not _ok(r))}
    if shaped["shaped_s"] and shaped["point_s"]:
        shaped["ratio"] = shaped["shaped_s"] / shaped["point_s"]
    elif fa.code == -9 and shaped["point_s"]:
        shaped["ratio_min"] = fa.seconds / shaped["point_s"]
        shaped["ratio_text"] = f"> {shaped['ratio_min']:.0f}x"
    run.shaped = shaped
    if _ok(fa):
        run.success += _verify_shaped(run, poses, fa.json(), fa_out, tests, run.goal)
        _compare_free(run, fa_out / "potential.npz")
    if not quick and fa.seconds > SLOW_RUN:
        run.info["note"] = "; ".join(v for v in (run.info["note"], (
            f"the {len(poses)}-robot shaped run took {fa.seconds:.0f} s, so the "
            f"{len(EXTRA_TEAM)} further shaped robots of the success table were not run")) if v)
        log(f"robots: {m.name}: shaped run slower than {SLOW_RUN:.0f} s: the further "
            "shaped robots are skipped")
    elif not quick:
        # more shaped robots for the success table: one untimed run, to a second goal
        gmask = region & (cc >= goal_clr + 1e-6)
        g2c, g2r = _draw(gmask, 1, rng)
        goal2 = (float(g2c[0]), float(g2r[0]))
        # robots 0, 1, 4, 5 (AMR, L-cart, AMR, L-cart) where the disc fits, 2, 3 anywhere
        more = _shaped_starts(run, region, cc, EXTRA_TEAM, rng, used,
                              lambda k: (k // 2) % 2 == 0)
        for p in more:
            p["name"] = "x" + p["name"]
        scen_x = _write_scenario(work / "extra.yaml", m, goal2,
                                 robots=_robot_items(m, more, True))
        t0 = time.perf_counter()
        rx = _fp(["run", scen_x, "-o", work / "extra", "--json", "-q"])
        log(f"robots: {m.name}: {len(more)} more shaped robots in {time.perf_counter() - t0:.1f}"
            f" s ({_counts(rx) or _err(rx)})")
        if _ok(rx):
            run.success += _verify_shaped(run, more, rx.json(), work / "extra", tests,
                                          goal2)
        else:
            run.info["extra_error"] = _err(rx)
    shutil.rmtree(work / "shaped", ignore_errors=True)
    shutil.rmtree(work / "extra", ignore_errors=True)


def _fleet_part(run: MapRun, tests, work: Path, repeat, log):
    """3. Fleet cost, and the success of the discs; returns the starts CSV and names."""
    m = run.m
    cols, rows = run.starts
    names = [f"s{i:02d}" for i in range(len(cols))]
    cells = list(zip(cols.tolist(), rows.tolist(), strict=True))
    starts_csv = work / "starts.csv"
    _write_starts(starts_csv, m, cols, rows, names)
    scen_d = _write_scenario(work / "discs.yaml", m, run.goal, starts=starts_csv,
                             radius=TB3_RADIUS)
    scen_q = _write_scenario(work / "fleet_points.yaml", m, run.goal, starts=starts_csv)
    pr = _paired({"a": lambda out: ["run", scen_d, "-o", out, "--json", "-q"],
                  "b": lambda out: ["run", scen_q, "-o", out, "--json", "-q"]},
                 work / "fleet", repeat, log, f"{m.name} {len(cols)} discs vs points")
    fa, fa_out = pr["first"]["a"]
    fb = pr["first"]["b"][0]
    fleet = {"map": m.name, "n": len(cols), "runs": pr["runs"],
             "disc_s": _best_s(pr["best"]["a"]), "point_s": _best_s(pr["best"]["b"]),
             "disc_mb": fa.max_rss_mb, "disc_counts": _counts(fa), "point_counts": _counts(fb),
             "error": None if _ok(fa) and _ok(fb) else "; ".join(
                 f"{k}: {_err(r)}" for k, r in (("discs", fa), ("points", fb)) if not _ok(r))}
    if fleet["disc_s"] and fleet["point_s"]:
        fleet["ratio"] = fleet["disc_s"] / fleet["point_s"]
    run.fleet = fleet
    if _ok(fa):
        run.success += _verify_discs(run, names, cells, fa.json(), fa_out,
                                     TB3_RADIUS / m.res, tests[TB3_RADIUS])
        if "free_mismatch" not in run.info:
            _compare_free(run, fa_out / "potential.npz")
    shutil.rmtree(work / "fleet", ignore_errors=True)
    return starts_csv, names


def _best_s(res) -> float | None:
    return None if res is None else res.seconds


def _counts(res) -> str:
    c = res.json().get("counts") if res is not None else None
    if not c:
        return ""
    return ", ".join(f"{v} {k}" for k, v in sorted(c.items()))


def _plans(run: MapRun, work: Path, starts_csv: Path, names, log, wanted) -> dict:
    """``solve`` once per radius, ``plan --reuse`` once per (radius, clearance).

    Returns ``{(radius, clearance or None): {"paths": {name: (n, 3)}, "rows": {...},
    "clearance": the clearance the plan used (frame units), "seconds": ...}}``; a
    failed command gives ``{"error": ...}``.
    """
    m = run.m
    out: dict = {}
    pots: dict = {}
    gx, gy = m.to_frame(*run.goal)
    for radius, clearance in wanted:
        if radius not in pots:
            npz = work / f"pot_r{radius:g}.npz"
            args = ["solve", m.path, f"--goal={float(gx)!r},{float(gy)!r}", "-o", npz, "-q"]
            if radius:
                args.append(f"--robot-radius={radius!r}")
            res = _fp(args)
            pots[radius] = npz if res.code == 0 else _err(res)
            log(f"robots: {m.name}: solve radius {radius:g}: {res.seconds:.1f} s"
                + ("" if res.code == 0 else f" ({_err(res)})"))
            if res.code == 0 and "free_mismatch" not in run.info:
                _compare_free(run, npz)
        npz = pots[radius]
        if not isinstance(npz, Path):
            out[(radius, clearance)] = {"error": f"solve: {npz}"}
            continue
        o = work / f"plan_r{radius:g}_c{clearance}"
        args = ["plan", "--reuse", npz, "--starts", starts_csv, "-o", o, "--json", "-q"]
        if clearance is not None:
            args.append(f"--clearance={clearance!r}")
        res = _fp(args)
        if not _ok(res):
            out[(radius, clearance)] = {"error": f"plan: {_err(res)}"}
            log(f"robots: {m.name}: plan r={radius:g} c={clearance}: {_err(res)}")
            continue
        doc = res.json()
        paths = read_paths(o / "paths.csv", m)
        rows = {r["path_id"]: r for r in doc["paths"]}
        out[(radius, clearance)] = {"paths": paths, "rows": rows, "seconds": res.seconds,
                                    "clearance": doc.get("clearance"),
                                    "counts": _counts(res)}
        shutil.rmtree(o, ignore_errors=True)
    return out


def _reached(plan: dict, name: str) -> bool:
    return plan.get("rows", {}).get(name, {}).get("status") == "reached" and \
        name in plan.get("paths", {})


def _peer(run: MapRun, plans: dict, names, clearances, log) -> None:
    m = run.m
    cols, rows = run.starts
    t0 = time.perf_counter()
    peer = Nav2Peer(m.free, m.res, robot_radius=TB3_RADIUS, field=run.fld)
    ppaths = peer.plan(np.column_stack([cols, rows]), (int(run.goal[0]), int(run.goal[1])))
    t_peer = time.perf_counter() - t0
    plen = {n: p.length_m for n, p in zip(names, ppaths, strict=True) if p.reached}
    pclr = [p.min_clearance_m for p in ppaths if p.reached]
    log(f"robots: {m.name}: Nav2-style peer {len(plen)}/{len(names)} reached in {t_peer:.1f} s")
    settings = [(None, "default")] + [(c, f"--clearance {c:g}") for c in clearances]
    for c, label in settings:
        plan = plans.get((TB3_RADIUS, c), {})
        row = {"map": m.name, "planner": f"fluidplan {label}", "setting": c}
        if "error" in plan or not plan:
            row["error"] = plan.get("error", "not run")
            run.peer.append(row)
            continue
        if c is None:
            row["planner"] = f"fluidplan default (c = {plan['clearance']:g} m)"
            row["default"] = True
            row["clearance_used"] = plan["clearance"]
        ok = [n for n in names if _reached(plan, n)]
        clr = run.fld.polylines([plan["paths"][n][:, :2] for n in ok]) * m.res if ok else []
        lens = {n: _length(plan["paths"][n]) * m.res for n in ok}
        ratios = [lens[n] / plen[n] for n in ok if n in plen and plen[n] > 0]
        row.update(_clr_len(len(ok), len(names), clr, list(lens.values()), ratios))
        row["seconds"] = plan["seconds"]
        run.peer.append(row)
    row = {"map": m.name, "planner": f"Nav2-style peer (r = {TB3_RADIUS:g} m, inflation "
                                     "0.55 m, k = 3)", "peer": True, "seconds": t_peer}
    row.update(_clr_len(len(plen), len(names), pclr, list(plen.values()), [1.0] * len(plen)))
    run.peer.append(row)


def _clr_len(ok, n, clr, lens, ratios) -> dict:
    c = np.asarray(clr, float)
    return {"reached": f"{ok}/{n}", "n_reached": ok,
            "clearance_median": float(np.median(c)) if c.size else None,
            "clearance_p10": float(np.percentile(c, 10)) if c.size else None,
            "clearance_min": float(c.min()) if c.size else None,
            "length_median": float(np.median(lens)) if lens else None,
            "ratio_median": float(np.median(ratios)) if ratios else None,
            "ratio_p95": float(np.percentile(ratios, 95)) if ratios else None}


def _answer(oracle: VisibilityOracle, ans: dict, names, cols, rows, goal, budget,
            exhaustive: bool) -> None:
    """The oracle's answer for every problem of ``names`` not yet answered, in ``ans``.

    A* per problem while the budget lasts (each search capped at ``ans["cap"]`` nodes).
    With ``exhaustive``, where that leaves problems out (the budget spent, or a search
    cut short: a maze, where A* expands most of the graph) and one exhaustive search
    from the goal costs at most :data:`FROM_GOAL_WORK`, that search answers all of them
    (:meth:`VisibilityOracle.from_goal`, the same optimum).
    """
    todo = []
    for n, col, rw in zip(names, cols.tolist(), rows.tolist(), strict=True):
        if n in ans["res"]:
            continue
        if ans["spent"] > budget:
            ans["res"][n] = "budget"
        else:
            t0 = time.perf_counter()
            ans["res"][n] = oracle.query((col, rw), goal, max_expanded=ans["cap"])
            ans["spent"] += time.perf_counter() - t0
        r = ans["res"][n]
        if r == "budget" or r.info.get("gave_up"):
            todo.append((n, col, rw))
    work = sum(float(len(gr.x)) ** 2 for gr in oracle.graphs.values())
    if not exhaustive or not todo or work > FROM_GOAL_WORK:
        return
    t0 = time.perf_counter()
    if "table" not in ans:
        ans["table"] = oracle.from_goal(goal)
    for n, col, rw in todo:
        ans["res"][n] = oracle.query_from(ans["table"], (col, rw))
    ans["spent"] += time.perf_counter() - t0
    ans["from_goal"] = len(todo)


def _versus_optimum(run: MapRun, plans: dict, names, settings, budget, group, log) -> list:
    """Per setting (label, radius, clearance option, c of the reference): length / optimum."""
    m = run.m
    cols, rows = run.starts
    g = run.goal
    out = []
    oracles: dict = {}
    answers: dict = {}
    for label, radius, clearance, c in settings:
        plan = plans.get((radius, clearance), {})
        row = {"group": group, "map": m.name, "setting": label, "c": c, "unit": m.unit,
               "problems": len(names)}
        if "error" in plan or not plan:
            row["error"] = plan.get("error", "not run")
            out.append(row)
            continue
        cc = c / m.res
        if c not in oracles:
            t0 = time.perf_counter()
            oracles[c] = VisibilityOracle(m.free, cc, arc_segments=ARC_SEGMENTS, field=run.fld)
            nodes = max(len(gr.x) for gr in oracles[c].graphs.values())
            answers[c] = {"build": time.perf_counter() - t0, "spent": 0.0, "res": {},
                          "cap": max(500, min(MAX_EXPANDED, int(EXPANSION_WORK / max(nodes, 1))))}
        ans = answers[c]
        # a disc's paths, as written, must keep its radius (to the CSV's precision on a ROS
        # map, to the float tolerance 1e-9 cells on a grid map, whose col, row are exact)
        keeps = None
        if radius > 0:
            done = [n for n in names if _reached(plan, n)]
            tol = CSV_TOL_M / m.res if m.world else 1e-9
            got = run.fld.polylines([plan["paths"][n][:, :2] for n in done]) if done else []
            keeps = int(sum(v < radius / m.res - tol for v in got))
        ratios, below = [], 0
        lacking = gave_up = unbudgeted = not_reached = unreachable = 0
        gaps = []
        _answer(oracles[c], ans, names, cols, rows, g, budget, exhaustive=group != "ROS")
        for n in names:
            r = ans["res"][n]
            if r == "budget":
                unbudgeted += 1
                continue
            if not r.reachable or r.info.get("gave_up") or not math.isfinite(r.lower):
                why = r.info.get("reason", "")
                if r.info.get("gave_up"):
                    gave_up += 1
                elif why.startswith("start or goal"):
                    lacking += 1
                else:
                    unreachable += 1
                continue
            if not _reached(plan, n):
                not_reached += 1
                continue
            ratio = _length(plan["paths"][n]) / r.lower
            ratios.append(ratio)
            gaps.append(r.gap)
            if ratio < 1 - max(r.gap, 0) - 1e-6:
                below += 1
        st = summary_stats(ratios)
        row.update({"compared": len(ratios), "lacking": lacking, "gave_up": gave_up,
                    "budget": unbudgeted, "oracle_unreachable": unreachable,
                    "not_reached": not_reached, "median": st["median"], "p95": st["p95"],
                    "max": st["max"], "min": min(ratios) if ratios else None, "below": below,
                    "gap_max": max(gaps) if gaps else None, "radius_violations": keeps,
                    "oracle_s": ans["spent"] + ans["build"], "ratios": ratios})
        row["excluded"] = lacking + gave_up + unbudgeted + unreachable
        out.append(row)
        log(f"robots: {m.name}: {label}: {len(ratios)} compared, median "
            f"{st['median'] or float('nan'):.4f}, p95 {st['p95'] or float('nan'):.4f} "
            f"(oracle {ans['spent']:.1f} s, {row['excluded']} excluded)")
    return out


# -- grid-frame maps: length against the optimum only ------------------------------------------

def grid_radius(centre_clearance: np.ndarray, region: np.ndarray) -> float:
    """The robot radius of a grid map's length row (cells): :data:`GRID_RADIUS`, unless no
    cell centre of the map's largest region keeps more than that -- then no disc of that
    radius fits at any goal (a 1-wide maze, whose centres keep 0.5, 0.71 at junctions), and
    the row measures the disc of half the median clearance of those centres (0.25 in a
    1-wide maze: half its corridors)."""
    cc = centre_clearance[region]
    if cc.size == 0 or (cc > GRID_RADIUS).any():
        return GRID_RADIUS
    return 0.5 * float(np.median(cc))


def _grid_map(m: BenchMap, quick: bool, log: Log, tmp: Path, group: str) -> MapRun:
    t_map = time.perf_counter()
    n = QUICK_GRID_STARTS if quick else GRID_STARTS
    run, region, cc, rng = _prepare(m, n, GRID_RADIUS, GRID_RADIUS, SEED)
    radius = grid_radius(cc, region)
    if radius != GRID_RADIUS:
        run.info["note"] = "; ".join(v for v in (run.info["note"], (
            f"no cell centre keeps more than {GRID_RADIUS:g} cell, so no disc of that radius "
            f"fits at any goal: robot radius {radius:g} cell instead")) if v)
    work = tmp / f"{group}-{m.name}"
    work.mkdir(parents=True, exist_ok=True)
    cols, rows = run.starts
    names = [f"s{i:02d}" for i in range(len(cols))]
    starts_csv = work / "starts.csv"
    _write_starts(starts_csv, m, cols, rows, names)
    plans = _plans(run, work, starts_csv, names, log,
                   [(0.0, 0.0), (0.0, None), (radius, 0.0)])
    default = plans.get((0.0, None), {}).get("clearance")
    settings = [("c = 0" + (" (= the default)" if default == 0 else ""), 0.0, 0.0, 0.0)]
    if default:
        settings.append((f"default (c = {default:g} cells)", 0.0, None, default))
    settings.append((f"robot radius {radius:g} cell, --clearance 0", radius, 0.0, radius))
    run.length = _versus_optimum(run, plans, names, settings,
                                 GRID_ORACLE_BUDGET, group, log)
    run.info["seconds"] = time.perf_counter() - t_map
    return run


# -- the bench ---------------------------------------------------------------------------------

def resolve_ros_maps(maps, default=ROS_MAPS) -> tuple[list[Path], str]:
    """ROS map YAMLs from names (in ``benchmarks/rosmaps/``) or paths; and a note.

    ``maps=None`` means ``default`` when the checkout's folder is there, and none (with
    the note saying why) when it is not.
    """
    if maps is None:
        if not ROS_DIR.is_dir():
            return [], (f"The ROS maps were not found ({ROS_DIR}): they ship with a checkout "
                        "of the repository (benchmarks/rosmaps/), not with an installed "
                        "wheel, so the ROS tables are skipped. Run from a checkout, or give "
                        "--maps PATH.yaml,...")
        maps = default
    out = []
    for name in maps:
        p = Path(name)
        if p.suffix in (".yaml", ".yml") or p.is_dir():
            if p.is_dir():
                p = p / f"{p.name}.yaml"
        else:
            p = ROS_DIR / name / f"{name}.yaml"
        if not p.is_file():
            raise InputError("ROS map not found (a name in benchmarks/rosmaps/ or a path to "
                             "its YAML)", path=p, key="--maps")
        out.append(p)
    return out, ""


def run(*, maps=None, movingai=None, families=None, size: int | None = None,
        quick: bool = False, log: Log | None = None) -> Section:
    """The whole bench; ``maps``, ``movingai``, ``families``: names (``()`` for none,
    ``None`` for the defaults); ``size``: side of the generated maps."""
    log = log or Log(quiet=True)
    t_start = time.perf_counter()
    notes = []
    given_size = size is not None
    size = size or (QUICK_FAMILY_SIZE if quick else FAMILY_SIZE)
    ros_paths, note = resolve_ros_maps(maps, QUICK_ROS if quick else ROS_MAPS)
    if note:
        notes.append(note)
        log(f"robots: {note}")
    mai_paths = []
    for name in movingai if movingai is not None else (
            QUICK_MOVINGAI if quick else MOVINGAI_MAPS):
        p = Path(name) if Path(name).suffix == ".map" else MOVINGAI_DIR / f"{name}.map"
        if p.is_file():
            mai_paths.append(p)
        elif movingai is None:              # a default map, absent: an installed wheel
            notes.append(f"The MovingAI map {p} was not found (it ships with a checkout, in "
                         "benchmarks/movingai/); skipped.")
        else:
            raise InputError("MovingAI map not found (a name in benchmarks/movingai/ or a "
                             ".map path)", path=p, key="--movingai")
    if families is None:
        families = QUICK_FAMILIES if quick else GRID_FAMILIES
    clearances = QUICK_CLEARANCES if quick else CLEARANCES
    runs: list[MapRun] = []
    with workdir() as tmp:
        for p in ros_paths:
            runs.append(_ros_map(read_ros_map(p), quick, log, tmp, clearances))
        for p in mai_paths:
            runs.append(_grid_map(read_movingai_map(p), quick, log, tmp, "MovingAI"))
        for fam in families:
            side = min(size, MAZE_SIZE) if fam.startswith("maze") and not given_size else size
            free = FAMILIES[fam](side, side, SEED)
            png = tmp / f"{fam}.png"
            save_map_png(png, free)
            m = BenchMap(f"{fam} {side}²", "generated", png, free)
            runs.append(_grid_map(m, quick, log, tmp, "generated"))
            log(f"robots: {fam} {side}²: done in {runs[-1].info['seconds']:.0f} s")
    sec = _section(runs, notes, quick, clearances)
    sec.extra["selection"] = {"ros": [p.stem for p in ros_paths],
                              "movingai": [p.stem for p in mai_paths],
                              "families": list(families), "size": size}
    sec.seconds = time.perf_counter() - t_start
    return sec


# -- tables --------------------------------------------------------------------------------------

def _fmt_counts(recs) -> str:
    c: dict = {}
    for r in recs:
        c[r["status"]] = c.get(r["status"], 0) + 1
    return ", ".join(f"{v} {k}" for k, v in sorted(c.items())) or "—"


def _success_rows(runs) -> list[dict]:
    out = []
    for run in runs:
        if not run.success:
            continue
        for robot in ("AMR", "L-cart", "TB3"):
            recs = [r for r in run.success if r["robot"] == robot]
            if not recs:
                continue
            yes = [r for r in recs if r["certificate"] == "yes"]
            rest = [r for r in recs if r["certificate"] != "yes"]
            reached = [r for r in recs if r["status"] == "reached"]
            checked = [r for r in reached if "verified" in r]
            bad = [r for r in checked if not r["verified"]]
            clr = [r["min_clearance"] for r in checked]
            out.append({
                "map": run.m.name, "robot": robot, "n": len(recs),
                "cert": "/".join(str(sum(1 for r in recs if r["certificate"] == k))
                                 for k in ("yes", "no", "unknown")),
                "yes": len(yes), "yes_reached": sum(1 for r in yes if r["status"] == "reached"),
                "yes_text": f"{sum(1 for r in yes if r['status'] == 'reached')}/{len(yes)}",
                "rest_text": _fmt_counts(rest) if rest else "—",
                "verified_text": f"{sum(1 for r in checked if r['verified'])}/{len(checked)}",
                "violations": len(bad), "ends_bad": sum(1 for r in checked if not r["ends_ok"]),
                "min_clearance": min(clr) if clr else None,
                "median_clearance": float(np.median(clr)) if clr else None,
                "examples": [f"{r['name']}: {r['violation']}" for r in bad[:3]]})
    return out


def _reason_rows(runs) -> list[dict]:
    seen: dict = {}
    for run in runs:
        for r in run.success:
            if r["status"] == "reached":
                continue
            key = (r["map"], r["robot"], r["certificate"], r["status"], r["reason"] or "—")
            seen[key] = seen.get(key, 0) + 1
    return [{"map": k[0], "robot": k[1], "certificate": k[2], "status": k[3], "reason": k[4],
             "count": v} for k, v in seen.items()]


def _section(runs: list[MapRun], notes, quick, clearances) -> Section:
    ros = [r for r in runs if r.m.kind == "ros"]
    maps_rows = [dict(r.info, free_mismatch=r.info.get("free_mismatch", "—")) for r in runs]
    t_maps = Table("Maps and problems", [
        Column("map", "map", "str", "left"), Column("kind", "kind", "str", "left"),
        Column("size", "cells", "str"), Column("resolution", "m/cell"),
        Column("region_cells", "largest region (cells)"), Column("goal", "goal", "str"),
        Column("starts", "point starts"), Column("free_mismatch", "cells read differently"),
        Column("seconds", "bench s", "s"), Column("note", "note", "str", "left")],
        [dict(r, goal="(" + ", ".join(f"{v:g}" for v in r["goal"]) + ")") for r in maps_rows],
        ["Every map is read by this bench itself (ROS: map_server trinary, unknown = "
         "blocked; MovingAI: '.', 'G', 'S' passable); 'cells read differently' compares "
         "that mask with the `free` array of the potential.npz fluidplan wrote (0 = the same "
         "map).", "Goal: a seeded cell centre of the largest 4-connected region with exact "
         "clearance >= 0.6 m on ROS maps (the 0.5 m circumscribed radius + 0.1 m), >= 1 cell "
         "on grid maps; point starts: clearance >= 0.6 m (ROS) or >= 1 cell (grid)."])

    srows = _success_rows(runs)
    t_succ = Table("1. Success: robots whose circumscribed disc connects start and goal", [
        Column("map", "map", "str", "left"), Column("robot", "robot", "str", "left"),
        Column("n", "robots"), Column("cert", "disc yes/no/unknown", "str"),
        Column("yes_text", "reached of 'yes'", "str"),
        Column("rest_text", "statuses of the others", "str", "left"),
        Column("verified_text", "reached paths proven free", "str"),
        Column("violations", "violations"), Column("ends_bad", "ends off start/goal"),
        Column("min_clearance", "min clearance m"),
        Column("median_clearance", "median clearance m")], srows, [
            f"Robots: AMR = rectangle 0.8 x 0.6 m; L-cart = polygon {list(map(list, _L))} m "
            f"(both circumscribed radius 0.5 m); TB3 = point starts with robot.radius "
            f"{TB3_RADIUS} m. Shaped robots: the "
            + ("2 of the quick shaped-cost run (AMR, L-cart)" if quick else
               f"{len(SHAPED_TEAM)} of the shaped-cost run (AMR, L-cart, AMR) plus "
               f"{len(EXTRA_TEAM)} more (AMR and L-cart alternately) in one untimed run to a "
               "second goal")
            + f"; TB3: the {QUICK_FLEET if quick else FLEET} discs of the fleet run. Scenario "
            "defaults otherwise (the default clearance). Each robot's start is a cell centre "
            "with a uniform random yaw where the footprint is collision free "
            "(oracles.footprint.pose_clearance > 0).",
            "disc yes/no/unknown: does the circumscribed disc (0.5 m; TB3 0.105 m) travel "
            "from start to goal? yes = a chain of 4-neighbour half-cell lattice points of "
            "exact clearance >= R joins them (each step keeps R, so it is a disc path: a "
            "certificate); no = the disc does not fit at the start or goal, or they are in "
            "different 8-connected components of the lattice points whose half-cell square "
            "could hold clearance R (clearance + sqrt(2)/4 >= R); unknown = neither. Only "
            "'yes' robots are required to reach.",
            "proven free: shaped paths by oracles.footprint.check_motion on the poses of "
            "paths.csv (every pose exact; each motion proven collision free with translation "
            "linear and heading the short way round); discs by the exact polyline clearance "
            f">= r (to {CSV_TOL_M:g} m, the CSV's precision). min/median clearance: of the "
            "footprint (shaped) or the path (discs), metres."])
    t_reason = Table("1b. Robots that did not reach: statuses and reasons", [
        Column("map", "map", "str", "left"), Column("robot", "robot", "str", "left"),
        Column("certificate", "disc", "str"), Column("status", "status", "str", "left"),
        Column("reason", "reason (summary.csv)", "str", "left"), Column("count", "robots")],
        _reason_rows(runs))

    shaped_rows = [r.shaped for r in ros if r.shaped]
    shaped_disp = [dict(r, ratio=r.get("ratio") or r.get("ratio_text"),
                        shaped_s=r["shaped_s"] or (f"> {RUN_TIMEOUT:.0f}" if r.get("ratio_text")
                                                   else None)) for r in shaped_rows]
    t_shaped = Table("2. Shaped cost: 3 shaped robots vs the same 3 starts as points", [
        Column("map", "map", "str", "left"), Column("robots", "robots", "str", "left"),
        Column("shaped_s", "shaped run s", "s"), Column("point_s", "point run s", "s"),
        Column("ratio", "shaped ÷ points", "x"), Column("runs", "runs each"),
        Column("shaped_mb", "shaped peak MB", "mb"), Column("point_mb", "points peak MB", "mb"),
        Column("shaped_counts", "shaped statuses", "str"),
        Column("error", "error", "str", "left")], shaped_disp, [
            "`fluidplan run SCENARIO -o OUT --json -q` (solve, plan, potential.npz, CSVs and "
            "overlay.png): wall time of the process, best of the runs, shaped and point runs "
            f"alternating, up to {REPEAT} pairs while they fit in {PAIR_BUDGET:.0f} s. The point "
            "scenario is the shaped one without the `shape:` keys."])
    fleet_rows = [r.fleet for r in ros if r.fleet]
    t_fleet = Table(f"3. Fleet cost: {FLEET if not quick else QUICK_FLEET} TB3 discs vs the "
                    "same starts as points", [
        Column("map", "map", "str", "left"), Column("n", "starts"),
        Column("disc_s", "discs run s", "s"), Column("point_s", "points run s", "s"),
        Column("ratio", "discs ÷ points", "x"), Column("runs", "runs each"),
        Column("disc_mb", "discs peak MB", "mb"),
        Column("disc_counts", "disc statuses", "str"),
        Column("point_counts", "point statuses", "str"), Column("error", "error", "str", "left")],
        fleet_rows, [f"The same scenario (goal + starts.csv) with and without `robot: "
                     f"{{radius: {TB3_RADIUS}}}`; measured as in table 2."])
    peer_rows = [dict(r) for run in ros for r in run.peer]
    t_peer = Table("4. Clearance against a Nav2-style peer (TB3, r = 0.105 m, on both sides)", [
        Column("map", "map", "str", "left"), Column("planner", "planner", "str", "left"),
        Column("reached", "reached", "str"),
        Column("clearance_median", "median min clearance m"),
        Column("clearance_p10", "p10 min clearance m"),
        Column("length_median", "median length m"),
        Column("ratio_median", "length ÷ peer (median)"),
        Column("ratio_p95", "length ÷ peer (p95)"), Column("seconds", "s", "s"),
        Column("error", "error", "str", "left")], peer_rows, [
            "fluidplan: `solve MAP.yaml --goal X,Y --robot-radius 0.105` once, then `plan "
            "--reuse --starts starts.csv [--clearance C]` (no --clearance = the default). "
            "Peer: oracles.nav2.Nav2Peer, robot_radius 0.105 m (lethal inside it), inflation "
            "0.55 m, cost_scaling_factor 3, NavFn-like descent of a fast-marching field.",
            "min clearance: exact distance from each polyline (fluidplan's paths.csv, the "
            "peer's path) to the nearest blocked square, by oracles.clearance; median (and "
            "10th percentile) over the reached starts. length ÷ peer: per start, over the "
            "starts both reached; s: the plan command (fluidplan) or costmap + field + "
            "descents (peer). A path's minimum includes its start, and the starts keep "
            f">= {START_CLEARANCE} m, so no planner's minimum exceeds its start's "
            "clearance."])
    lrows = [dict(r) for run in runs for r in run.length]
    for r in lrows:
        r.pop("ratios", None)
        r["excluded_text"] = (f"{r.get('lacking', 0)} / {r.get('oracle_unreachable', 0)} / "
                              f"{r.get('gave_up', 0) + r.get('budget', 0)}"
                              if "compared" in r else "—")
    t_len = Table("5. Length at a clearance ÷ the exact optimum (visibility oracle)", [
        Column("group", "maps", "str", "left"), Column("map", "map", "str", "left"),
        Column("setting", "fluidplan", "str", "left"), Column("problems", "problems"),
        Column("compared", "compared"),
        Column("excluded_text", "excluded: clearance / unreachable / budget", "str"),
        Column("not_reached", "fluidplan not reached"), Column("median", "median", "r4"),
        Column("p95", "p95", "r4"), Column("max", "max", "r4"),
        Column("below", "below the bound"),
        Column("radius_violations", "paths nearer a wall than r"),
        Column("gap_max", "oracle gap"), Column("oracle_s", "oracle s", "s"),
        Column("error", "error", "str", "left")], lrows, [
            "Each reached path's polyline length ÷ the Euclidean shortest path keeping the "
            "same clearance c (oracles.visibility): exact at c = 0; at c > 0 the oracle's "
            f"lower bound (arcs as inscribed polygons, {ARC_SEGMENTS} sides per quarter "
            "circle), so the ratio is strict against fluidplan; 'oracle gap' = the largest "
            "upper/lower - 1 of the brackets.",
            "Excluded: start or goal closer than c to a wall / the oracle finds no path "
            f"at c / not answered within its budget (at most {MAX_EXPANDED:,} nodes closed "
            f"per search, fewer on large graphs: expanded x nodes <= {EXPANSION_WORK:.0e}; "
            f"queries stop after {ORACLE_BUDGET:.0f} s per ROS map and c, "
            f"{GRID_ORACLE_BUDGET:.0f} s per grid map and c; the problems are in random "
            "order; on a grid map, what the budget leaves out is then answered by one "
            "exhaustive search from the goal, when its graphs' nodes squared sum to at most "
            f"{FROM_GOAL_WORK:.0e}: the same optimum, for a maze where A* expands most of "
            "the graph anyway). 'below the bound': ratio < 1 - gap, i.e. a path shorter "
            "than any path that keeps c (expected only for the soft default clearance, "
            "which yields where the space is narrower).",
            f"Settings: `--clearance 0`; the default (no option); `--robot-radius r "
            f"--clearance 0` with r = {TB3_RADIUS} m (ROS) or {GRID_RADIUS:g} cell (grid "
            "maps, where the default clearance is 0), but on a map where no cell centre keeps "
            f"more than {GRID_RADIUS:g} cell (no disc of it fits at any goal: the 1-wide "
            "maze, whose centres keep 0.5) half the median clearance of the centres (0.25 "
            "cell in the 1-wide maze). A disc keeps its radius closed: it may pass a gap "
            "exactly 2r wide, touching both sides, as the oracle's optimum does; every "
            "written path is checked to keep r to 1e-9 cells. ROS: the point starts of "
            "table 3; "
            f"grid maps: {GRID_STARTS} seeded starts and one goal each (MovingAI maps from "
            "benchmarks/movingai/, generated maps fluidplan.gallery.FAMILIES, seed "
            f"{SEED}, at {FAMILY_SIZE}² but the mazes at {MAZE_SIZE}² unless --size is given: "
            "in winding corridors the oracle's search is too costly at 256²). A map counts "
            f"for a target with at least {MIN_COMPARED} problems compared."])
    targets = _targets(ros, runs, srows, quick)
    intro = [
        "Issue 12's measures: shaped robots (the 0.8 x 0.6 m AMR and an L-cart in the same "
        "box) and TurtleBot3 discs on the four ROS maps at their own resolution (Nav2's "
        "warehouse 0.03 m, depot 0.05 m, Willow Garage 0.10 m, tb3_sandbox 0.05 m), plus "
        "length against the exact optimum on MovingAI and generated maps. fluidplan runs "
        "as whole `fluidplan` processes; every verdict comes from the independent oracles "
        "in fluidplan.bench.oracles (they share no code with the planner).",
    ] + notes
    rows = ([{"table": "maps", **r} for r in maps_rows]
            + [{"table": "success", **r} for r in srows]
            + [{"table": "reasons", **r} for r in t_reason.rows]
            + [{"table": "shaped", **r} for r in shaped_rows]
            + [{"table": "fleet", **r} for r in fleet_rows]
            + [{"table": "peer", **r} for r in peer_rows]
            + [{"table": "length", **r} for r in lrows])
    sec = Section("robots", "Robots on real maps: footprints, radius and clearance (issue 12)",
                  intro, [t_maps, t_succ, t_reason, t_shaped, t_fleet, t_peer, t_len], rows,
                  targets)
    sec.extra["robots"] = {"AMR": AMR.shape, "L-cart": LCART.shape,
                           "TB3": {"radius": TB3_RADIUS}}
    sec.extra["notes"] = notes
    return sec


def _per_map(items) -> str:
    return "; ".join(items) if items else "nothing measured"


def _targets(ros, runs, srows, quick) -> list[Target]:
    cmd = "fluidplan bench robots"
    verdict = (lambda ok: None) if quick else (lambda ok: ok)
    out = []
    if not ros:
        why = "no ROS maps (see the note above)"
        for name in ("success", "shaped cost", "fleet cost", "clearance vs Nav2 peer"):
            out.append(Target(f"robots: {name}", "—", why, None, cmd))
    else:
        yes = sum(r["yes"] for r in srows)
        yes_ok = sum(r["yes_reached"] for r in srows)
        per = [f"{r['map']} {r['robot']} {r['yes_text']}" for r in srows]
        out.append(Target("robots: every robot whose circumscribed disc connects start and "
                          f"goal reaches it (AMR, L-cart, TB3; {len(ros)} ROS maps)",
                          "all reach",
                          f"{yes_ok}/{yes} reached ({_per_map(per)})",
                          verdict(yes > 0 and yes_ok == yes and len(srows) > 0), cmd))
        nver = sum(int(r["verified_text"].split("/")[1]) for r in srows)
        bad = sum(r["violations"] for r in srows)
        ex = [e for r in srows for e in r["examples"]][:3]
        out.append(Target("robots: reached poses and motions that collide or are not proven "
                          "free (check_motion; discs: clearance >= r)", "0",
                          f"{bad} of {nver} reached paths" + (f" (e.g. {'; '.join(ex)})"
                                                              if ex else ""),
                          verdict(nver > 0 and bad == 0), cmd))
        sh = [r.shaped for r in ros if r.shaped]
        ok = all(s.get("ratio") is not None and s["ratio"] <= 5.0 for s in sh) and bool(sh)
        out.append(Target("robots: a run of 3 shaped robots costs ≤ 5x the same starts as "
                          "points (wall time)", "≤ 5x",
                          _per_map([f"{s['map']} {s['ratio']:.2f}x ({s['shaped_s']:.1f} s vs "
                                    f"{s['point_s']:.1f} s)" if s.get("ratio") else
                                    f"{s['map']} {s.get('ratio_text', 'failed')} "
                                    f"({s.get('error')})" for s in sh]),
                          verdict(ok), cmd))
        fl = [r.fleet for r in ros if r.fleet]
        ok = all(f.get("ratio") is not None and f["ratio"] <= 1.5 for f in fl) and bool(fl)
        out.append(Target(f"robots: {FLEET if not quick else QUICK_FLEET} TB3 discs cost ≤ 1.5x "
                          "the same starts as points", "≤ 1.5x",
                          _per_map([f"{f['map']} {f['ratio']:.2f}x" if f.get("ratio") else
                                    f"{f['map']} failed ({f.get('error')})" for f in fl]),
                          verdict(ok), cmd))
        cl, ln, ch, ok_c, ok_l, ok_ch = [], [], [], bool(ros), bool(ros), bool(ros)
        for run in ros:
            d = next((r for r in run.peer if r.get("default")), None)
            p = next((r for r in run.peer if r.get("peer")), None)
            if not d or not p or d.get("clearance_median") is None or \
                    p.get("clearance_median") is None:
                ok_c = ok_l = ok_ch = False
                cl.append(f"{run.m.name} not measured")
                continue
            cl.append(f"{run.m.name} {d['clearance_median']:.3f} vs {p['clearance_median']:.3f} m")
            ok_c &= d["clearance_median"] >= p["clearance_median"]
            ln.append(f"{run.m.name} {d['ratio_median']:.3f}x" if d.get("ratio_median")
                      else f"{run.m.name} —")
            ok_l &= d.get("ratio_median") is not None and d["ratio_median"] <= 1.03
            # the words: "with the clearance you choose" -- the default, else the
            # smallest --clearance of the table that meets both targets on this map
            good = [r for r in run.peer if not r.get("peer") and not r.get("error")
                    and r.get("clearance_median") is not None
                    and r["clearance_median"] >= p["clearance_median"]
                    and r.get("ratio_median") is not None and r["ratio_median"] <= 1.03]
            good.sort(key=lambda r: (not r.get("default"), r.get("setting") or 0.0))
            if good:
                g = good[0]
                name = "default" if g.get("default") else f"--clearance {g['setting']:g}"
                ch.append(f"{run.m.name} {name}: {g['clearance_median']:.3f} m, "
                          f"{g['ratio_median']:.3f}x")
            else:
                ok_ch = False
                ch.append(f"{run.m.name} none in the table")
        out.append(Target("robots: at the default clearance, fluidplan's median minimum "
                          "clearance ≥ the Nav2-style peer's", "≥ peer", _per_map(cl),
                          verdict(ok_c), cmd))
        out.append(Target("robots: at the default clearance, median length ≤ 1.03x the "
                          "Nav2-style peer's (per start)", "≤ 1.03x", _per_map(ln),
                          verdict(ok_l), cmd))
        out.append(Target("robots: a clearance (the default, else the smallest --clearance "
                          "of table 4) with median clearance ≥ the peer's and median length "
                          "≤ 1.03x", "one per map", _per_map(ch), verdict(ok_ch), cmd))
    # 5. per kind of setting, every map
    rows = [r for run in runs for r in run.length]
    for kind, label in (("c = 0", "c = 0"), ("default", "the default clearance"),
                        ("robot radius", "a robot radius")):
        sel = [r for r in rows if r["setting"].startswith(kind)]
        if kind == "default":
            sel = sel + [r for r in rows if r["setting"].startswith("c = 0 (= the default)")]
        if not sel:
            continue
        meas = [r for r in sel if (r.get("compared") or 0) >= MIN_COMPARED]
        fails = [r for r in meas if r["median"] > 1.01 or r["p95"] > 1.03]
        missing = [r for r in sel if (r.get("compared") or 0) < MIN_COMPARED]
        worst = max(meas, key=lambda r: (r["median"], r["p95"]), default=None)
        parts = [f"{len(meas) - len(fails)}/{len(sel)} maps within"]
        if worst:
            parts.append(f"worst median {worst['map']} {worst['median']:.4f} "
                         f"(p95 {worst['p95']:.4f})")
        if fails:
            parts.append("misses (median/p95): " + ", ".join(
                f"{r['map']} {r['median']:.3f}/{r['p95']:.3f}" for r in fails))
        if missing:
            parts.append(f"fewer than {MIN_COMPARED} problems answered on "
                         + ", ".join(r["map"] for r in missing))
        below = sum(r.get("below", 0) for r in sel)
        if below and kind != "default":       # the default yields by design; c = 0, r do not
            parts.append(f"{below} of {sum(r.get('compared', 0) for r in sel)} paths are "
                         "shorter than the bound, i.e. do not keep the clearance")
        viol = sum(r.get("radius_violations") or 0 for r in sel)
        if viol:
            parts.append(f"{viol} paths pass nearer a wall than the radius as written")
        text = "; ".join(parts)
        out.append(Target(f"robots: length at {label} ÷ the exact optimum at that clearance "
                          "(median ≤ 1.01, p95 ≤ 1.03 per map; ROS, MovingAI, generated)",
                          "≤ 1.01 / ≤ 1.03", text,
                          verdict(False if fails or viol else (True if meas and not missing
                                                               else None)), cmd))
    return out
