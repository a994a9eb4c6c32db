"""``fluidplan bench quality``: path quality on the MovingAI benchmark, beside its peers.

For every selected problem of every ``.scen`` file (by default the ones
bundled in ``benchmarks/movingai/``): load ``<scen minus .scen>`` with
fluidplan's own map reader, solve the potential once for the problem's goal,
and plan the problem's start with fluidplan's default method and (unless
``--methods`` says otherwise) every other method.  Beside it, in the same
process, on the same free mask:

``octile dijkstra``  scipy's Dijkstra from the goal on the 8-connected graph
                     without corner cutting, and its predecessor path: optimal
                     by construction; it must reproduce the published optimum.
``scikit-fmm``       fast-marching travel time from the goal (``skfmm.travel_time``
                     on the free mask), descended 8-neighbour steepest: the
                     geodesic peer (skipped when scikit-fmm is not installed).

Every path, fluidplan's and the peers', is judged by the same code here,
written independently of the planner: it must start at the start, end on the
goal cell, and no sampled point of any segment may lie in a blocked cell nor
pass a corner between two cells unless both are free (no corner cutting).
Length is the polyline length; clearance the smallest distance from a sampled
point to a blocked cell's edge; turning the sum of absolute heading changes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..api import plan, solve
from ..core.grid import Frame
from ..core.path import turning_degrees
from ..core.problem import Endpoint, PlannerOptions, Problem
from ..errors import InputError
from ..io.files import MiB, read_text
from ..io.maps import load_map
from . import peers
from .common import PACKAGE_ROOT, Log, checkout_dir, summary_stats
from .report import Column, Section, Table, Target

__all__ = ["run", "read_scen", "select_problems", "bundled_scen_files", "check_path",
           "path_metrics", "BUNDLED", "NOT_BUNDLED"]

#: The bundled MovingAI files in a checkout the package runs from.
BUNDLED = PACKAGE_ROOT / "benchmarks" / "movingai"
#: Why the default run cannot start from an installed wheel, and what to do.
NOT_BUNDLED = ("bench quality runs on the MovingAI scenarios of a source checkout "
               "(benchmarks/movingai/), which an installed wheel does not carry: run it "
               "from a checkout of the repository, or give --scen FILE.scen (with the map "
               "FILE beside it)")
METHODS = ("shortest", "descent", "sfm", "fdc", "streamline")
LONGEST = 2
STRATIFIED = 2
QUICK_FILES = ("arena.map.scen", "den312d.map.scen")


@dataclass(frozen=True)
class ScenProblem:
    scen: str
    map_name: str
    index: int
    bucket: int
    start: tuple[int, int]          # (x, y) = (col, row)
    goal: tuple[int, int]
    optimal: float
    precision: float                # absolute tolerance the printed length allows


# -- reading ------------------------------------------------------------------------------------

def _precision(text: str) -> float:
    """Half a unit in the last printed place, at least 1e-2 (6-significant-digit files)."""
    if "." in text:
        places = len(text.split(".", 1)[1])
        return max(0.5 * 10.0 ** (-places), 0.0)
    return 0.5


#: The largest .scen file read (the largest MovingAI ones are a few MiB).
MAX_SCEN_BYTES = 64 * MiB


def read_scen(path: Path) -> list[ScenProblem]:
    """All problems of a MovingAI ``.scen`` file (``version 1`` or ``1.0``, tab or space)."""
    path = Path(path)
    text = read_text(path, InputError, "scenario file", limit=MAX_SCEN_BYTES)
    lines = text.splitlines()
    if not lines or not lines[0].strip().lower().startswith("version"):
        raise InputError("not a MovingAI scenario file (no 'version' header)", path=path,
                         line=1)
    out = []
    for ln, line in enumerate(lines[1:], start=2):
        f = line.split()
        if not f:
            continue
        if len(f) != 9:
            raise InputError(f"expected 9 fields, got {len(f)}", path=path, line=ln)
        try:
            bucket = int(f[0])
            sx, sy, gx, gy = (int(v) for v in f[4:8])
            opt = float(f[8])
        except ValueError:
            raise InputError("bad number in a problem line", path=path, line=ln) from None
        out.append(ScenProblem(path.name, f[1], len(out), bucket, (sx, sy), (gx, gy), opt,
                               max(1e-2, _precision(f[8]) + 2e-6 * opt)))
    if not out:
        raise InputError("no problems in the scenario file", path=path)
    return out


def select_problems(problems: list[ScenProblem], longest: int = LONGEST,
                    stratified: int = STRATIFIED, seed: int = 0) -> list[ScenProblem]:
    """The ``longest`` longest problems, plus ``stratified`` more: the rest split into that
    many equal groups by optimal length, one drawn at random from each."""
    order = sorted(problems, key=lambda p: (-p.optimal, p.index))
    chosen = order[:longest]
    rest = sorted(order[longest:], key=lambda p: (p.optimal, p.index))
    rng = np.random.default_rng(seed)
    if stratified and rest:
        for group in np.array_split(np.arange(len(rest)), min(stratified, len(rest))):
            if group.size:
                chosen.append(rest[int(rng.choice(group))])
    return chosen


def bundled_scen_files() -> list[Path]:
    """The checkout's MovingAI scenarios (:func:`.common.checkout_dir`); none from a wheel."""
    folder = checkout_dir("benchmarks", "movingai")
    return sorted(folder.glob("*.scen")) if folder is not None else []


# -- independent path checks -------------------------------------------------------------------

#: Divisible by 2..6, so lattice corners of simple slopes are sampled exactly; the same
#: density as :func:`peers.segments_clear`, so a path the bench pulls taut passes this check.
_SAMPLES_PER_CELL = 60
_EPS = 1e-6


def _samples(x: np.ndarray, y: np.ndarray, per_cell: int = _SAMPLES_PER_CELL):
    """Points along the polyline, ``per_cell`` per unit length, both ends included."""
    if x.size < 2:
        return x.astype(float), y.astype(float)
    seg = np.hypot(np.diff(x), np.diff(y))
    # a multiple of per_cell per whole cell of length, so t = 1/2, 1/3, ... are sampled
    n = np.maximum(np.ceil(seg - 1e-9).astype(np.int64), 1) * per_cell
    base = np.repeat(np.arange(seg.size), n)
    start = np.repeat(np.cumsum(n) - n, n)
    t = (np.arange(base.size) - start) / n[base]
    px = x[base] + t * (x[base + 1] - x[base])
    py = y[base] + t * (y[base + 1] - y[base])
    return np.concatenate([px, x[-1:]]), np.concatenate([py, y[-1:]])


def check_path(free: np.ndarray, x: np.ndarray, y: np.ndarray, start, goal) -> str | None:
    """``None`` if the path is valid, else what is wrong with it.

    Cell ``(r, c)`` covers ``[c - 0.5, c + 0.5] x [r - 0.5, r + 0.5]``.  Every
    sampled point, nudged by ``±1e-6`` on both axes, must fall in free cells:
    a point on a cell edge needs both cells free, a point on a corner all four
    (so a diagonal step past a blocked cell fails: no corner cutting).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size == 0:
        return "empty path"
    if math.hypot(x[0] - start[0], y[0] - start[1]) > 1e-6:
        return "does not start at the start"
    if (round(x[-1]), round(y[-1])) != (goal[0], goal[1]):
        return "does not end on the goal cell"
    px, py = _samples(x, y)
    h, w = free.shape
    for ox in (-_EPS, _EPS):
        for oy in (-_EPS, _EPS):
            c = np.floor(px + ox + 0.5).astype(np.int64)
            r = np.floor(py + oy + 0.5).astype(np.int64)
            inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
            if not inside.all():
                return "leaves the map"
            if not free[r, c].all():
                return "touches a blocked cell or cuts a corner"
    return None


def path_metrics(free, cmap, x, y, start, goal) -> dict:
    """Validity, length, clearance (smallest and mean along the path) and turning."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    bad = check_path(free, x, y, start, goal)
    px, py = _samples(x, y, 4)
    clear = peers.point_clearance(cmap, px, py)
    return {"valid": bad is None, "problem": bad,
            "length": float(np.hypot(np.diff(x), np.diff(y)).sum()) if x.size > 1 else 0.0,
            "clearance": float(clear.min()), "mean_clearance": float(clear.mean()),
            "turning": turning_degrees(x, y)}


def _cells_xy(seq: np.ndarray, w: int):
    r, c = np.divmod(np.asarray(seq, np.int64), w)
    return c.astype(float), r.astype(float)


# -- the bench -------------------------------------------------------------------------------------

def _run_problem(prob: ScenProblem, loaded, free, cmap, methods, is_longest: bool
                 ) -> list[dict]:
    grid = loaded.grid
    frame = Frame.for_grid(grid, "grid")
    (sx, sy), (gx, gy) = prob.start, prob.goal
    base = {"scen": prob.scen, "map": prob.scen.removesuffix(".map.scen"),
            "index": prob.index, "bucket": prob.bucket, "optimal": prob.optimal,
            "start": [sx, sy], "goal": [gx, gy], "is_longest": is_longest}
    rows = []

    def add(method, seconds, x=None, y=None, status="reached", **extra):
        row = {**base, "method": method, "seconds": seconds, "status": status, **extra}
        if x is not None and status == "reached":
            m = path_metrics(free, cmap, x, y, (sx, sy), (gx, gy))
            row.update(m)
            row["ratio"] = m["length"] / prob.optimal if prob.optimal > 0 else 1.0
            row["success"] = m["valid"]
        else:
            row.update({"valid": False, "success": False})
        rows.append(row)

    # fluidplan: one solve for the goal, then each method on that potential
    problem = Problem(grid=grid, frame=frame, sinks=(Endpoint(float(gx), float(gy), -1.0),))
    t0 = time.perf_counter()
    sol = solve(problem)
    pot = sol.point
    t_solve = time.perf_counter() - t0
    for method in methods:
        # a new plan starts from nothing but the solution: its time includes every table
        t0 = time.perf_counter()
        path = plan(sol, [(float(sx), float(sy))], method=method)[0]
        t_plan = time.perf_counter() - t0
        add(f"fluidplan {method}", t_solve + t_plan, path.x, path.y, path.status,
            solve_seconds=t_solve, plan_seconds=t_plan,
            solve_iterations=pot.info["iterations"], solve_residual=pot.info["residual"])
    # octile Dijkstra from the goal: the optimum
    w = free.shape[1]
    t0 = time.perf_counter()
    dist, pred, _, _ = peers.dijkstra_from(free, (gy, gx))
    seq = peers.extract_paths(pred, np.array([sy * w + sx]))[0]
    t_dij = time.perf_counter() - t0
    d = float(dist[sy * w + sx])
    x, y = _cells_xy(seq, w)
    add("octile dijkstra", t_dij, x, y, "reached" if math.isfinite(d) else "unreachable",
        dijkstra_cost=d, matches_published=abs(d - prob.optimal) <= prob.precision)
    if math.isfinite(d):
        t0 = time.perf_counter()
        tx, ty = peers.taut(free, x, y)
        add("octile dijkstra + taut", t_dij + time.perf_counter() - t0, tx, ty)
    # scikit-fmm travel time, descended
    try:
        t0 = time.perf_counter()
        tt = peers.fmm_travel_time(free, (gy, gx))
        seq = peers.descend(tt, free, (gy, gx), np.array([[sy, sx]]))[0]
        t_fmm = time.perf_counter() - t0
        if seq is None:
            add("scikit-fmm descent", t_fmm, status="stuck")
        else:
            x, y = _cells_xy(seq, w)
            add("scikit-fmm descent", t_fmm, x, y)
    except peers.PeerMissing as exc:
        rows.append({**base, "method": "scikit-fmm descent", "skipped": str(exc)})
    return rows


def run(*, scen_files=None, methods=METHODS, longest: int = LONGEST,
        stratified: int = STRATIFIED, quick: bool = False, log: Log | None = None,
        missing_ok: bool = False) -> Section:
    """The quality bench on ``scen_files`` (the bundled ones by default).  Without bundled
    files (an installed wheel) it raises :data:`NOT_BUNDLED`, or with ``missing_ok``
    returns a section that says so (``bench all``)."""
    log = log or Log(quiet=True)
    t_start = time.perf_counter()
    default = PlannerOptions().method
    methods = tuple(dict.fromkeys([default, *methods]))
    if scen_files is None:
        files = bundled_scen_files()
        if quick:
            files = [f for f in files if f.name in QUICK_FILES] or files[:1]
        if not files:
            if not missing_ok:
                raise InputError(NOT_BUNDLED)
            log(f"quality: skipped: {NOT_BUNDLED}")
            return Section("quality", "Path quality on MovingAI problems",
                           [f"Skipped: {NOT_BUNDLED}."], [], [],
                           extra={"skipped": NOT_BUNDLED})
    else:
        files = [Path(f) for f in scen_files]
    if quick:
        longest, stratified = 1, 1
    rows: list[dict] = []
    for scen in files:
        problems = read_scen(scen)
        map_path = scen.with_suffix("")          # <scen minus .scen>
        if not map_path.exists():
            raise InputError(f"the map {map_path.name} of this scenario file is missing",
                             path=scen)
        loaded = load_map(map_path)
        free = np.asarray(loaded.grid.free, dtype=bool)
        cmap = peers.clearance_map(free)
        chosen = select_problems(problems, longest, stratified)
        log(f"quality: {scen.name}: {len(chosen)} of {len(problems)} problems "
            f"({free.shape[1]}x{free.shape[0]})")
        for k, prob in enumerate(chosen):
            for who, rc in (("start", prob.start), ("goal", prob.goal)):
                x, y = rc
                if not (0 <= y < free.shape[0] and 0 <= x < free.shape[1]) or not free[y, x]:
                    raise InputError(f"problem {prob.index}: the {who} ({x}, {y}) is not a "
                                     "free cell of the map", path=scen)
            rows.extend(_run_problem(prob, loaded, free, cmap, methods, k < longest))
        rows_here = [r for r in rows if r["scen"] == scen.name
                     and r["method"] == f"fluidplan {default}"]
        ok = sum(1 for r in rows_here if r.get("success"))
        log(f"quality: {scen.name}: fluidplan {default}: {ok}/{len(rows_here)} reached")
    sec = _section(rows, default, methods, files, longest, stratified, quick)
    sec.seconds = time.perf_counter() - t_start
    return sec


# -- tables --------------------------------------------------------------------------------

def _agg(rows: list[dict]) -> dict:
    done = [r for r in rows if not r.get("skipped")]
    if not done:
        return {"problems": 0, "skipped": rows[0].get("skipped") if rows else None}
    ok = [r for r in done if r.get("success")]
    ratio = summary_stats([r["ratio"] for r in ok])
    secs = summary_stats([r["seconds"] for r in done])
    return {"problems": len(done), "success": len(ok) / len(done),
            "success_text": f"{len(ok)}/{len(done)}",
            "ratio_median": ratio["median"], "ratio_p95": ratio["p95"],
            "ratio_max": ratio["max"],
            "clearance": summary_stats([r["clearance"] for r in ok])["median"],
            "mean_clearance": summary_stats([r["mean_clearance"] for r in ok])["median"],
            "turning": summary_stats([r["turning"] for r in ok])["median"],
            "seconds_median": secs["median"], "seconds_mean": secs["mean"]}


def _word(ours: float, theirs: float, higher_is_better: bool, margin: float = 0.03) -> str:
    if not (ours and theirs):
        return "n/a"
    rel = ours / theirs - 1.0
    if abs(rel) <= margin:
        return "ties"
    return "wins" if (rel > 0) == higher_is_better else "loses"


def _verdicts(rows, default) -> list[str]:
    """Where the fluid model wins and loses, worded from the measured medians."""
    a = {name: _agg([r for r in rows if r["method"] == name])
         for name in (f"fluidplan {default}", "octile dijkstra", "octile dijkstra + taut",
                      "scikit-fmm descent")}
    fp, dj, dt, fm = (a[k] for k in a)
    if not fp.get("problems") or not dj.get("problems"):
        return []
    out = ["Measured verdict for the default method (medians over the problems; "
           "'taut' = the optimal octile path pulled taut by the bench, the same kind "
           "of post-processing fluidplan gives its own paths):"]
    complete = fp["success"] == 1.0
    out.append(f"- completeness: fluidplan {fp['success_text']}, octile dijkstra "
               f"{dj['success_text']}, scikit-fmm {fm.get('success_text', 'skipped')}. "
               + ("fluidplan reached the goal on every problem (Theorem 1: no local minimum "
                  "but the goal); so do the complete searches: a tie on these maps."
                  if complete else "fluidplan LOSES here: some valid problems failed."))
    out.append(f"- length: fluidplan {fp['ratio_median']:.3f}x the octile optimum; the taut "
               f"optimum is {dt['ratio_median']:.3f}x: fluidplan "
               f"{_word(dt['ratio_median'], fp['ratio_median'], True, 0.01)} against the "
               f"taut optimal path (p95 {fp['ratio_p95']:.3f} vs {dt['ratio_p95']:.3f}).")
    out.append(f"- clearance: mean distance to walls along the path {fp['mean_clearance']:.2f} "
               f"cells vs {dj['mean_clearance']:.2f} (optimal) and {dt['mean_clearance']:.2f} "
               f"(taut): fluidplan {_word(fp['mean_clearance'], dt['mean_clearance'], True)}"
               f"; smallest distance {fp['clearance']:.2f} vs {dt['clearance']:.2f}.")
    out.append(f"- smoothness: total turning {fp['turning']:.0f}° vs {dj['turning']:.0f}° "
               f"(raw optimal grid path), {dt['turning']:.0f}° (taut) and "
               + (f"{fm['turning']:.0f}° (fmm descent)" if fm.get("problems") else "fmm skipped")
               + f": fluidplan {_word(dj['turning'], fp['turning'], True)} against the raw "
               f"grid path and {_word(dt['turning'], fp['turning'], True)} against the taut "
               "one.")
    out.append(f"- time for a single query: {fp['seconds_median']:.3f} s (solve + plan) vs "
               f"{dj['seconds_median']:.3f} s for one Dijkstra: fluidplan loses, "
               f"{fp['seconds_median'] / dj['seconds_median']:.1f}x; its cost is repaid only "
               "when the potential is reused for many starts (see the reuse bench).")
    return [out[0], "\n".join(out[1:])]


def _section(rows, default, methods, files, longest, stratified, quick) -> Section:
    names = [f"fluidplan {m}" for m in methods] + ["octile dijkstra", "octile dijkstra + taut",
                                                   "scikit-fmm descent"]
    by_method = []
    dij = _agg([r for r in rows if r["method"] == "octile dijkstra"])
    for name in names:
        sub = [r for r in rows if r["method"] == name]
        if not sub:
            continue
        a = _agg(sub)
        a["method"] = name + (" (default)" if name == f"fluidplan {default}" else "")
        if a["problems"] == 0:
            a["success_text"] = "skipped"
        elif dij.get("seconds_median") and a.get("seconds_median"):
            a["time_ratio"] = a["seconds_median"] / dij["seconds_median"]
        by_method.append(a)
    n_prob = len({(r["scen"], r["index"]) for r in rows})
    cols = [Column("method", "method", "str", "left"), Column("success_text", "reached", "str"),
            Column("ratio_median", "length/opt median"), Column("ratio_p95", "p95"),
            Column("ratio_max", "max"), Column("clearance", "min clearance"),
            Column("mean_clearance", "mean clearance"),
            Column("turning", "turning ° (median)"),
            Column("seconds_median", "s / problem (median)", "s"),
            Column("time_ratio", "÷dijkstra", "x")]
    t_methods = Table(f"All selected problems ({n_prob} problems, {len(files)} maps)", cols,
                      by_method, [
                          "reached = a valid path (starts at the start, ends on the goal "
                          "cell, touches no blocked cell, cuts no corner), checked by the "
                          "bench's own sampler, not the planner's.",
                          "length/opt = polyline length / the published octile optimum. "
                          "fluidplan's paths are any-angle after tightening, so below 1.0 "
                          "is possible: the octile optimum is not the Euclidean one.",
                          "min / mean clearance = the smallest / the average distance (cells) "
                          "from a point of the path to a blocked cell's edge, each the median "
                          "over problems (a taut any-angle path grazes corners: its minimum "
                          "is near 0 by design); turning = total absolute "
                          "heading change, median over problems (raw grid paths zig-zag in 45° "
                          "steps; '+ taut' is the optimal path pulled taut by the bench).",
                          "s / problem: fluidplan = one solve for the goal + one plan; "
                          "dijkstra = graph build + Dijkstra from the goal + path "
                          "extraction; fmm = travel time + descent. A solved potential "
                          "serves every later start for free (see the reuse bench)."])

    longest_rows = []
    for name in names:
        sub = [r for r in rows if r["method"] == name and r.get("is_longest")]
        if sub:
            a = _agg(sub)
            a["method"] = name + (" (default)" if name == f"fluidplan {default}" else "")
            longest_rows.append(a)
    t_longest = Table(f"The longest problems only ({longest} per map)", cols[:-2],
                      longest_rows)

    per_map = []
    for f in files:
        sub = [r for r in rows if r["scen"] == f.name]
        if not sub:
            continue
        fp = _agg([r for r in sub if r["method"] == f"fluidplan {default}"])
        dj = [r for r in sub if r["method"] == "octile dijkstra"]
        fmm = _agg([r for r in sub if r["method"] == "scikit-fmm descent"])
        per_map.append({
            "map": f.name.removesuffix(".map.scen"), "problems": fp["problems"],
            "success_text": fp.get("success_text"), "ratio_median": fp.get("ratio_median"),
            "ratio_max": fp.get("ratio_max"), "clearance": fp.get("mean_clearance"),
            "opt_clearance": _agg(dj).get("mean_clearance"),
            "fmm_ratio": fmm.get("ratio_median"),
            "fmm_success": fmm.get("success_text", "skipped"),
            "seconds": fp.get("seconds_median"),
            "dij_match": f"{sum(1 for r in dj if r.get('matches_published'))}/{len(dj)}"})
    mcols = [Column("map", "map", "str", "left"), Column("problems", "problems"),
             Column("success_text", "fluidplan reached", "str"),
             Column("ratio_median", "length/opt median"), Column("ratio_max", "max"),
             Column("clearance", "mean clearance"),
             Column("opt_clearance", "optimal's mean clearance"),
             Column("fmm_success", "fmm reached", "str"),
             Column("fmm_ratio", "fmm length/opt"),
             Column("seconds", "fluidplan s", "s"),
             Column("dij_match", "dijkstra = published", "str")]
    t_maps = Table(f"Per map: fluidplan's default ({default}) beside the peers", mcols,
                   per_map, ["'dijkstra = published': problems where our octile Dijkstra "
                             "reproduces the published optimum within the printed "
                             "precision (checks the peer and our reading of the files)."])

    fp_all = _agg([r for r in rows if r["method"] == f"fluidplan {default}"])
    fp_long = _agg([r for r in rows if r["method"] == f"fluidplan {default}"
                    and r.get("is_longest")])
    dj_rows = [r for r in rows if r["method"] == "octile dijkstra"]
    matched = sum(1 for r in dj_rows if r.get("matches_published"))
    targets = []
    if fp_all["problems"]:
        targets.append(Target(
            "MovingAI: success 100% and median length ≤ 1.15x optimal (default method)",
            "100%, ≤ 1.15", f"{fp_all['success_text']} reached, median "
            f"{fp_all['ratio_median'] or float('nan'):.3f}, p95 "
            f"{fp_all['ratio_p95'] or float('nan'):.3f} ({n_prob} problems, "
            f"{len(files)} maps)",
            None if quick else (fp_all["success"] == 1.0 and (fp_all["ratio_median"] or 9)
                                <= 1.15), "fluidplan bench quality"))
    if fp_long["problems"]:
        targets.append(Target(
            "MovingAI longest problems: median length ≤ 1.15x optimal",
            "≤ 1.15", f"median {fp_long['ratio_median'] or float('nan'):.3f} over "
            f"{fp_long['problems']} problems", None if quick else
            ((fp_long["ratio_median"] or 9) <= 1.15), "fluidplan bench quality"))
    targets.append(Target("octile Dijkstra peer reproduces the published optima", "all",
                          f"{matched}/{len(dj_rows)}", None if quick else
                          matched == len(dj_rows), "fluidplan bench quality"))
    intro = [
        f"MovingAI problems: per map the {longest} longest plus {stratified} drawn from equal "
        "length strata of the rest (seeded), so the table spans short and long problems "
        "and stays cheap. One solve per goal, then that problem's start. The maps and "
        "scenarios are bundled in `benchmarks/movingai/` (N. Sturtevant, Benchmarks for "
        "Grid-Based Pathfinding, IEEE TCIAIG 4(2), 2012; see its README).",
    ]
    intro += _verdicts(rows, default)
    sec = Section("quality", "Quality: MovingAI benchmark paths against the optimum",
                  intro, [t_methods, t_longest, t_maps], rows, targets)
    sec.extra["selection"] = {"longest": longest, "stratified": stratified,
                              "files": [f.name for f in files]}
    return sec
