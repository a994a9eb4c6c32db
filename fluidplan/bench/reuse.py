"""``fluidplan bench reuse``: one solve serving K starts, against K searches.

On one generated map (default: a 1024² forest, goal at the free cell nearest
the centre), for K random free starts:

``fluidplan``            one solve plus K traces with the default method
                         (``api.solve`` then ``api.plan``, in this process);
                         every K starts from a freshly solved potential object, so
                         each total includes the planner's one-off set-up.
``K x A*``               K separate A* queries (pure Python, binary heap, octile
                         heuristic, no corner cutting).  A* runs until its time
                         budget is spent; beyond that its total is the measured
                         mean per query times K, and marked as extrapolated.
``dijkstra + K paths``   one scipy Dijkstra from the goal (graph build + run) and K
                         path extractions along its predecessors (vectorised).

Then the whole command a user runs: ``fluidplan plan --reuse x.npz --starts
starts.csv -o OUTDIR`` as a subprocess, CSV writing included, for growing K,
against one Dijkstra from the goal (graph build + run): the issue-4 target is
at most 5x at K = 1000.

The same command for 1000 starts then runs on more maps (:data:`MORE_MAPS`): the
issue-15 sizes (forest 2048² and 4096²), a 3-wide maze, two maps from the held-out
generators (:mod:`.heldout`) and two ROS maps at their own resolution, in metres with
their default clearance, each against its own Dijkstra.
"""

from __future__ import annotations

import shutil
import time

import numpy as np

from ..api import plan, solve
from ..core.grid import Frame, OccupancyGrid
from ..core.problem import PLANNERS, Endpoint, PlannerOptions, Problem
from ..gallery import FAMILIES, random_free_cells
from . import peers
from .common import Log, centre_cell, fluidplan_exe, measure, run_process, save_map_png, workdir
from .heldout import WILLOW, heldout_map
from .report import Column, Section, Table, Target

__all__ = ["run", "KS", "PROCESS_KS"]

KS = (1, 10, 100, 1000, 10000, 100000)
PROCESS_KS = (1000, 10000)
#: Runs of the plan command (best taken) at K <= 1000; larger K run once.
PROCESS_REPEAT = 3
QUICK_KS = (1, 10)
QUICK_PROCESS_KS = (10,)
ASTAR_BUDGET = 20.0
SEED = 1


def _starts(free, k, seed=SEED + 1):
    rows, cols = random_free_cells(free, k, seed=seed)
    return rows, cols


def run(*, family: str = "forest", size: int = 1024, ks=KS, process_ks=PROCESS_KS,
        astar_budget: float = ASTAR_BUDGET, quick: bool = False, more_maps=None,
        log: Log | None = None) -> Section:
    log = log or Log(quiet=True)
    t_start = time.perf_counter()
    if quick:
        size, ks, process_ks, astar_budget = 64, QUICK_KS, QUICK_PROCESS_KS, 1.0
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}")
    free = FAMILIES[family](size, size, SEED)
    goal = centre_cell(free)
    kmax = max([*ks, *process_ks])
    n_free = int(free.sum())
    kmax = min(kmax, n_free)
    s_rows, s_cols = _starts(free, kmax)
    default = PlannerOptions().method
    log(f"reuse: {family} {size}² ({n_free:,} free cells), goal (x={goal[1]}, y={goal[0]}), "
        f"K up to {kmax:,}, method {default}")

    # fluidplan in process: one solve, then K traces
    grid = OccupancyGrid.from_free(free)
    problem = Problem(grid=grid, frame=Frame.for_grid(grid),
                      sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),))
    sol, t_solve, solve_mb = measure(lambda: solve(problem))
    log(f"reuse: solve {t_solve:.2f} s")
    rows = []
    for k in ks:
        k = min(k, kmax)
        starts = list(zip(s_cols[:k].tolist(), s_rows[:k].tolist(), strict=True))
        # each plan starts from the solution alone (no tables kept from the last K)
        paths, t_plan, plan_mb = measure(lambda starts=starts:
                                         plan(sol, starts, method=default))
        reached = sum(1 for p in paths if p.reached)
        del paths
        rows.append({"K": k, "fluidplan_solve": t_solve, "fluidplan_plan": t_plan,
                     "fluidplan": t_solve + t_plan, "fluidplan_reached": reached,
                     "fluidplan_plan_mb": plan_mb})
        log(f"reuse: fluidplan K={k:,}: plan {t_plan:.2f} s ({reached:,} reached)")

    # where one plan of PHASE_K starts spends its time (cProfile, cumulative per phase)
    kp = min(PHASE_K, kmax)
    phase_starts = list(zip(s_cols[:kp].tolist(), s_rows[:kp].tolist(), strict=True))
    phases, t_phase = _phases(lambda: plan(sol, phase_starts, method=default))
    log(f"reuse: phases of one plan of {kp:,} starts: {t_phase:.2f} s")

    # every method on the same starts (issue 15: each at most 3x the default)
    km = min(METHOD_K, kmax)
    m_starts = list(zip(s_cols[:km].tolist(), s_rows[:km].tolist(), strict=True))
    methods = []
    for meth in PLANNERS:
        paths, secs, _ = measure(lambda meth=meth: plan(sol, m_starts, method=meth),
                                 memory=False)
        methods.append({"method": meth, "K": km, "seconds": secs,
                        "reached": sum(1 for p in paths if p.reached),
                        "length": float(np.median([_cells_length(p) for p in paths
                                                   if p.reached] or [np.nan]))})
        log(f"reuse: method {meth}: {secs:.2f} s for {km} starts")
    base = next(m for m in methods if m["method"] == default)["seconds"]
    for m in methods:
        m["ratio"] = m["seconds"] / base if base > 0 else None

    # a second goal on the same map (issue 15: at most 0.5x the first goal's solve)
    # (both best of 2 here, after the solve above paid the one-off imports)
    second = (int(s_cols[-1]), int(s_rows[-1]))
    _, t_one, _ = measure(lambda: solve(problem), repeat=2, budget=1e9, memory=False)
    _, t_both, _ = measure(lambda: solve(problem, goals=[second]), repeat=2, budget=1e9,
                           memory=False)
    goals_row = {"one": t_one, "two": t_both, "further": t_both - t_one,
                 "ratio": (t_both - t_one) / t_one if t_one > 0 else None}
    log(f"reuse: one goal {t_one:.2f} s, two goals {t_both:.2f} s")

    # one Dijkstra from the goal, then K extractions
    w = free.shape[1]
    # best of 3, like the plan command below: one disturbed run must not decide the ratio
    best_dij = None
    for _ in range(3):
        res = peers.dijkstra_from(free, goal)
        if best_dij is None or res[2] + res[3] < best_dij[2] + best_dij[3]:
            best_dij = res
    dist, pred, t_build, t_run = best_dij
    for row in rows:
        k = row["K"]
        flat = s_rows[:k] * w + s_cols[:k]
        seqs, t_ext, _ = measure(lambda flat=flat: peers.extract_paths(pred, flat),
                                 memory=False)
        ok = int(np.isfinite(dist[flat]).sum())
        del seqs
        row.update({"dijkstra": t_build + t_run + t_ext, "dijkstra_once": t_build + t_run,
                    "dijkstra_extract": t_ext, "dijkstra_reached": ok})
    log(f"reuse: dijkstra {t_build:.2f} + {t_run:.2f} s")

    # K separate A* queries, within a time budget
    fp, pw = peers.pad_free(free)
    a_times = []
    a_ok = 0
    spent = 0.0
    for i in range(kmax):
        s = (int(s_rows[i]) + 1) * pw + int(s_cols[i]) + 1
        g = (goal[0] + 1) * pw + goal[1] + 1
        t0 = time.perf_counter()
        path, cost, _ = peers.astar(fp, pw, s, g)
        dt = time.perf_counter() - t0
        a_times.append(dt)
        a_ok += path is not None
        spent += dt
        if spent >= astar_budget:
            break
    done = len(a_times)
    mean = spent / max(done, 1)
    log(f"reuse: A* {done:,} queries in {spent:.1f} s ({mean * 1e3:.1f} ms each)")
    for row in rows:
        k = row["K"]
        if k <= done:
            row["astar"] = float(np.sum(a_times[:k]))
            row["astar_extrapolated"] = False
        else:
            row["astar"] = mean * k
            row["astar_extrapolated"] = True
        row["astar_measured"] = min(k, done)
        row["fluidplan_per_start_ms"] = row["fluidplan_plan"] / k * 1e3
        row["r_astar"] = row["fluidplan"] / row["astar"]
        row["r_dijkstra"] = row["fluidplan"] / row["dijkstra"]

    # the whole command, CSV writing included
    prows = []
    with workdir() as tmp:
        png = tmp / "map.png"
        save_map_png(png, free)
        npz = tmp / "x.npz"
        sp = run_process(fluidplan_exe() + ["solve", str(png), "--goal",
                                            f"{goal[1]},{goal[0]}", "-o", str(npz), "-q"])
        if sp.code != 0:
            raise RuntimeError(f"fluidplan solve failed: {sp.stderr.strip()}")
        log(f"reuse: fluidplan solve process {sp.seconds:.2f} s")
        for k in process_ks:
            k = min(k, kmax)
            csv = tmp / f"starts{k}.csv"
            body = np.column_stack([s_cols[:k], s_rows[:k]])
            np.savetxt(csv, body, fmt="%d", delimiter=",", header="x,y", comments="")
            out = tmp / f"out{k}"
            pr = _fastest(_plan_runs(npz, csv, out, PROCESS_REPEAT if k <= 1000 else 1))
            size_mb = ((out / "paths.csv").stat().st_size / 2**20
                       if (out / "paths.csv").exists() else None)
            prows.append({"K": k, "seconds": pr.seconds, "exit": pr.code,
                          "per_start_ms": pr.seconds / k * 1e3, "peak_mb": pr.max_rss_mb,
                          "paths_csv_mb": size_mb, "dijkstra": t_build + t_run,
                          "ratio": pr.seconds / (t_build + t_run),
                          "error": pr.stderr.strip().splitlines()[-1:] if pr.code else None})
            log(f"reuse: plan --reuse K={k:,}: {pr.seconds:.2f} s (exit {pr.code})")
            shutil.rmtree(out, ignore_errors=True)
            csv.unlink()
    for a, b in zip(prows, prows[1:], strict=False):
        b["marginal_ms"] = (b["seconds"] - a["seconds"]) / (b["K"] - a["K"]) * 1e3
    sec = _section(rows, prows, family, size, n_free, default, sp.seconds, t_build, t_run,
                   done, mean, quick)
    sec.tables += _extra_tables(phases, t_phase, kp, methods, default, goals_row, second,
                                size)
    sec.targets += _extra_targets(methods, default, goals_row, size, quick)
    more = _more_maps(QUICK_MORE_MAPS if quick else (MORE_MAPS if more_maps is None
                                                     else more_maps), quick, log)
    if more:
        sec.tables.append(_more_table(more))
        sec.targets.append(_more_target(more, quick))
        sec.extra["more_maps"] = more
    sec.extra.update({"phases": phases, "methods": methods, "second_goal": goals_row})
    sec.extra.update({"solve_seconds": t_solve, "solve_peak_mb": solve_mb,
                      "solve_process_seconds": sp.seconds, "astar_queries": done,
                      "astar_mean_seconds": mean, "astar_reached": a_ok,
                      "dijkstra_build_seconds": t_build, "dijkstra_run_seconds": t_run,
                      "process": prows, "map": {"family": family, "size": size,
                                                "free_cells": n_free,
                                                "goal": [goal[1], goal[0]]}})
    sec.seconds = time.perf_counter() - t_start
    return sec


#: The phases of planning, as (label, module path suffix, function): each phase's time is
#: its function's cumulative time in one profiled plan (phases nest: tighten holds relax).
PHASES = (
    ("route: one Dijkstra from the goal over 16 moves", "tracing/route.py", "route_successor"),
    ("walk along the route", "tracing/walk.py", "walk_cells"),
    ("clearance map (distance transform, corners)", "core/clearance.py", "__init__"),
    ("centre the vertices", "tracing/tighten.py", "centre"),
    ("tighten (all of it)", "tracing/tighten.py", "tighten"),
    ("  remove vertices", "tracing/tighten.py", "_remove"),
    ("  relax toward the chords (bisection)", "tracing/tighten.py", "_relax"),
    ("    snap onto corners", "tracing/tighten.py", "_snap"),
    ("  wrap and round corners", "tracing/tighten.py", "_wrap_corners"),
    ("  exact segment checks (inside the above)", "core/clearance.py", "segments_clear"),
    ("resample poses", "tracing/tighten.py", "resample"),
    ("round as written, speed profile", "core/planner.py", "_profile_paths"),
)
PHASE_K = 1000
METHOD_K = 20


def _plan_runs(npz, csv, out, runs: int) -> list:
    """``plan --reuse`` of the potential ``npz`` from the starts ``csv``, ``runs`` times, each
    into an emptied ``out`` (the last run's files stay there)."""
    results = []
    for _ in range(runs):
        shutil.rmtree(out, ignore_errors=True)
        results.append(run_process(fluidplan_exe() + ["plan", "--reuse", str(npz), "--starts",
                                                      str(csv), "-o", str(out), "-q"]))
    return results


def _fastest(results: list):
    """The fastest run that succeeded, else the first one (a failure, with its exit code)."""
    ok = [r for r in results if r.code == 0]
    return min(ok, key=lambda r: r.seconds) if ok else results[0]


def _cells_length(p) -> float:
    """A planned path's polyline length in cells."""
    return float(np.hypot(np.diff(p.col), np.diff(p.row)).sum())


def _phases(fn) -> tuple[list[dict], float]:
    """Run ``fn`` under cProfile: each phase's cumulative seconds (see :data:`PHASES`)."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    fn()
    prof.disable()
    total = time.perf_counter() - t0
    stats = pstats.Stats(prof).stats          # {(file, line, name): (cc, nc, tt, ct, callers)}
    out = []
    for label, path, name in PHASES:
        ct = sum(v[3] for (f, _line, n), v in stats.items()
                 if n == name and f.replace("\\", "/").endswith(path))
        out.append({"phase": label, "seconds": ct, "share": ct / total if total else None})
    return out, total


def _extra_tables(phases, t_phase, kp, methods, default, goals_row, second, size):
    t_ph = Table(f"Where planning spends its time: one `api.plan` of {kp:,} starts "
                 f"({size}², method {default}, {t_phase:.1f} s under cProfile)", [
                     Column("phase", "phase", "str", "left"), Column("seconds", "s", "s"),
                     Column("share", "share", "pct")], phases, [
                     "Cumulative time of each phase's function in one profiled run "
                     "(profiling adds ~10-20%); indented phases are inside the one above "
                     "them, and the exact segment checks are inside remove, relax, snap and "
                     "wrap."])
    t_m = Table(f"Every method on the same {methods[0]['K']} starts ({size}²)", [
        Column("method", "method", "str", "left"), Column("seconds", "plan s", "s"),
        Column("ratio", f"÷ {default}", "x"), Column("reached", "reached"),
        Column("length", "median length (cells)")], methods, [
        "`api.plan(solution, starts, method=M)` in this process, the same solution; one run "
        "each. The default routes over all moves and pulls paths taut; the descents follow "
        "φ (SFM Eq. (20)-(23), FDC, streamline: the seed's §4-5)."])
    t_g = Table("A second goal on the same map", [
        Column("one", "one goal s", "s"), Column("two", "two goals s", "s"),
        Column("further", "the second goal s", "s"), Column("ratio", "÷ the first", "x")],
        [goals_row], [
        f"`api.solve(problem)` against `api.solve(problem, goals=[{second}])`, in this "
        "process, best of 2 each: the multigrid hierarchy and what else does not depend "
        "on the goal are built once for both."])
    return [t_ph, t_m, t_g]


def _extra_targets(methods, default, goals_row, size, quick) -> list[Target]:
    out = []
    worst = max((m for m in methods if m["method"] != default),
                key=lambda m: m["ratio"] or 0.0, default=None)
    if worst is not None:
        out.append(Target(
            f"every method costs ≤ 3x the default on the same starts ({size}², issue 15)",
            "≤ 3x", "; ".join(f"{m['method']} {m['ratio']:.2f}x" for m in methods
                              if m["method"] != default),
            None if quick else all((m["ratio"] or 0) <= 3.0 for m in methods),
            "fluidplan bench reuse"))
    if goals_row.get("ratio") is not None:
        out.append(Target(
            f"a second goal's solve on the same map ≤ 0.5x the first ({size}², issue 15)",
            "≤ 0.5x", f"{goals_row['ratio']:.2f}x ({goals_row['further']:.2f} s vs "
            f"{goals_row['one']:.2f} s)", None if quick else goals_row["ratio"] <= 0.5,
            "fluidplan bench reuse"))
    return out


def _csv_note(prows) -> list[str]:
    sized = [p for p in prows if p.get("paths_csv_mb")]
    if not sized or max(p["K"] for p in prows) >= 100_000:
        return []
    per_start = sized[-1]["paths_csv_mb"] / sized[-1]["K"]
    return [f"The per-start cost to 100,000 starts is in the table above (in process, no "
            f"files); this command at 100,000 starts would write about "
            f"{per_start * 1e5 / 1024:.1f} GB of paths.csv ({per_start * 1e3:.0f} MB per "
            "1,000 starts), too long for `make bench`: run `fluidplan bench reuse "
            "--process-starts 1000,10000,100000` for it."]


def _section(rows, prows, family, size, n_free, default, solve_proc, t_build, t_run,
             astar_done, astar_mean, quick) -> Section:
    disp = []
    for r in rows:
        d = dict(r)
        d["K"] = r["K"]
        d["astar_text"] = (f"{r['astar']:.1f}*" if r["astar_extrapolated"] and
                           r["astar"] >= 10 else
                           (f"{r['astar']:.2f}*" if r["astar_extrapolated"] else r["astar"]))
        d["reached"] = f"{r['fluidplan_reached']:,}/{r['K']:,}"
        disp.append(d)
    cols = [Column("K", "K starts"), Column("fluidplan_solve", "fluidplan solve s", "s"),
            Column("fluidplan_plan", "+ plan K s", "s"), Column("fluidplan", "= total s", "s"),
            Column("fluidplan_per_start_ms", "plan ms/start"),
            Column("reached", "reached", "str"),
            Column("astar_text", "K x A* s", "s"), Column("dijkstra", "dijkstra + K paths s", "s"),
            Column("r_astar", "fluidplan ÷ A*", "x"),
            Column("r_dijkstra", "fluidplan ÷ dijkstra", "x")]
    t1 = Table(f"One solve + K traces vs K A* queries vs one Dijkstra + K extractions "
               f"({family} {size}², {n_free:,} free cells)", cols, disp, [
                   f"fluidplan: `api.solve` then `api.plan(solution, starts, method='{default}')` "
                   "in this process, no files; a fresh potential object per K so each total "
                   "includes the planner's one-off set-up (successor field, clearance map).",
                   f"A*: pure-Python A* (heapq, octile heuristic, no corner cutting); "
                   f"{astar_done:,} queries measured in the time budget "
                   f"({astar_mean * 1e3:.0f} ms each); * = extrapolated as mean x K.",
                   f"dijkstra: scipy csgraph Dijkstra from the goal ({t_build:.2f} s graph "
                   f"build + {t_run:.2f} s run), then every start's path read off the "
                   "predecessors (vectorised)."])
    pcols = [Column("K", "K starts"), Column("seconds", "plan --reuse s", "s"),
             Column("per_start_ms", "ms / start"), Column("marginal_ms", "marginal ms / start"),
             Column("paths_csv_mb", "paths.csv MB", "mb"), Column("peak_mb", "peak RSS MB", "mb"),
             Column("dijkstra", "one dijkstra s", "s"), Column("ratio", "÷ dijkstra", "x")]
    t2 = Table("The whole command: `fluidplan plan --reuse x.npz --starts starts.csv -o OUT`",
               pcols, prows, [
                   "Wall time of the subprocess: start-up, loading the potential, reading "
                   "the CSV, tracing, writing paths.csv and summary.csv; best of "
                   f"{PROCESS_REPEAT} runs up to 1,000 starts, one run above.",
                   f"The potential was written by `fluidplan solve` once ({solve_proc:.2f} s, "
                   "whole process), not counted here: that is the reuse.",
                   "÷ dijkstra = plan --reuse wall time / one scipy Dijkstra from the goal "
                   "on the 8-connected graph (graph build + run, best of 3), measured in "
                   "the same run.",
                   *_csv_note(prows)])
    targets = []
    at1000 = [p for p in prows if p["K"] == 1000]
    if at1000:
        p = at1000[0]
        measured = f"{p['ratio']:.2f}x ({p['seconds']:.2f} s vs {p['dijkstra']:.2f} s)"
        targets.append(Target("plan --reuse of 1000 starts within 5x one Dijkstra (1024²)",
                              "≤ 5x", measured,
                              None if quick or size != 1024 else (p["ratio"] <= 5.0
                                                                  and p["exit"] == 0),
                              "fluidplan bench reuse"))
        targets.append(Target(f"plan --reuse of 1000 starts ≤ 2x one Dijkstra ({size}², "
                              "issue 15)", "≤ 2x", measured,
                              None if quick else (p["ratio"] <= 2.0 and p["exit"] == 0),
                              "fluidplan bench reuse"))
    big = [r for r in rows if r["K"] >= 1000]
    if big:
        r = big[-1]
        targets.append(Target(
            f"reuse: one solve + {r['K']:,} traces vs {r['K']:,} A* queries",
            "fluidplan cheaper than K searches",
            f"{r['r_astar']:.3f}x of A*, {r['r_dijkstra']:.2f}x of dijkstra + K paths",
            None if quick else r["r_astar"] < 1.0, "fluidplan bench reuse"))
    intro = [
        "The seed's §4 promise: one solved potential serves any number of starts. Here one "
        "map, one goal, K random free starts (seeded), K from 1 up. Read the per-start "
        "columns for the marginal cost of a start once the potential exists.",
    ]
    return Section("reuse", "Reuse: one solve, K starts", intro, [t1, t2], rows, targets)


#: ``plan --reuse`` of :data:`MORE_K` starts on more maps: ``(kind, name, size, runs)``, kind
#: ``gallery`` (a family), ``heldout`` (:mod:`.heldout`) or ``ros`` (a ROS map as it ships,
#: world frame; ``size`` unused).  The best of ``runs`` runs is taken.
MORE_MAPS = (("gallery", "maze3", 1024, 2), ("gallery", "forest", 2048, 2),
             ("gallery", "forest", 4096, 1), ("heldout", "clutter", 1024, 2),
             ("heldout", "willow-up", 2048, 2), ("ros", "warehouse", None, 2),
             ("ros", WILLOW, None, 2))
QUICK_MORE_MAPS = (("gallery", "maze3", 64, 1), ("heldout", "clutter", 64, 1))
MORE_K = 1000


def _bench_map(kind: str, name: str, size: int | None, tmp):
    """The map of one :data:`MORE_MAPS` entry as a :class:`.robots.BenchMap` with its file,
    or ``None`` when its data does not ship here."""
    from .robots import ROS_DIR, BenchMap, read_ros_map

    if kind == "ros":
        yaml_path = ROS_DIR / name / f"{name}.yaml"
        return read_ros_map(yaml_path) if yaml_path.is_file() else None
    free = FAMILIES[name](size, size, SEED) if kind == "gallery" else heldout_map(name, size)
    if free is None:
        return None
    png = tmp / f"{name}{size}.png"
    save_map_png(png, free)
    return BenchMap(name=f"{name} {size}²", kind="generated", path=png, free=free)


def _more_maps(entries, quick: bool, log: Log) -> list[dict]:
    """``plan --reuse`` of :data:`MORE_K` starts on each map against one Dijkstra there.

    The goal is the free cell of the map's largest region nearest its centre, the starts
    random cells of that region (on a ROS map the region a robot is in); a ROS map's
    starts and goal are in metres, and its plan keeps the default clearance.
    """
    from .robots import _largest_region, _write_starts

    out = []
    k_want = 10 if quick else MORE_K
    with workdir() as tmp:
        for kind, name, size, runs in entries:
            m = _bench_map(kind, name, size, tmp)
            if m is None:
                log(f"reuse: {name}: its data does not ship here, skipped")
                continue
            region = _largest_region(m.free)
            goal = centre_cell(region)
            k = min(k_want, int(region.sum()))
            rows, cols = random_free_cells(region, k, seed=SEED + 1)
            gx, gy = m.to_frame(goal[1], goal[0])
            npz = tmp / "more.npz"
            sp = run_process(fluidplan_exe() + ["solve", str(m.path), "--goal",
                                                f"{float(gx)!r},{float(gy)!r}", "-o", str(npz),
                                                "-q"])
            if sp.code != 0:
                raise RuntimeError(f"fluidplan solve {m.path.name} failed: {sp.stderr.strip()}")
            csv = tmp / "more_starts.csv"
            _write_starts(csv, m, cols, rows, [f"s{i}" for i in range(k)])
            res = tmp / "more_out"
            results = _plan_runs(npz, csv, res, runs)
            for r in results:
                if r.code != 0:
                    raise RuntimeError(f"fluidplan plan on {m.name} failed: "
                                       f"{r.stderr.strip()}")
            best = _fastest(results)
            summary = (res / "summary.csv").read_text(encoding="utf-8").splitlines()[1:]
            reached = sum(1 for line in summary if line.split(",")[1] == "reached")
            csv_mb = (res / "paths.csv").stat().st_size / 2**20
            dij = min(sum(peers.dijkstra_from(m.free, goal)[2:]) for _ in range(runs + 1))
            h, w = m.free.shape
            out.append({"map": m.name, "kind": kind, "cells": f"{w} x {h}",
                        "free_cells": int(m.free.sum()), "K": k, "seconds": best.seconds,
                        "solve_seconds": sp.seconds, "reached": f"{reached:,}/{k:,}",
                        "reached_n": reached, "paths_csv_mb": csv_mb,
                        "peak_mb": best.max_rss_mb, "dijkstra": dij,
                        "ratio": best.seconds / dij if dij > 0 else None})
            log(f"reuse: plan --reuse on {m.name}: {best.seconds:.2f} s for {k:,} starts, "
                f"{reached:,} reached, one Dijkstra {dij:.2f} s")
            shutil.rmtree(res, ignore_errors=True)
    return out


def _more_table(more: list[dict]) -> Table:
    cols = [Column("map", "map", "str", "left"), Column("kind", "kind", "str", "left"),
            Column("cells", "cells", "str"), Column("free_cells", "free cells"),
            Column("seconds", f"plan --reuse of {more[0]['K']:,} s", "s"),
            Column("reached", "reached", "str"), Column("paths_csv_mb", "paths.csv MB", "mb"),
            Column("peak_mb", "peak RSS MB", "mb"), Column("dijkstra", "one dijkstra s", "s"),
            Column("ratio", "÷ dijkstra", "x")]
    return Table("The whole `plan --reuse` command on more maps", cols, more, [
        "As the table of the whole command above, on each map: the goal is the free cell of "
        "its largest region nearest the centre, the starts random cells of that region "
        "(seeded), the best of 2 runs (one at 4096²) against the best of 3 scipy Dijkstras "
        "(2 at 4096²) from the goal on that map (graph build + run).",
        "kind: `gallery` a family the project tuned on; `heldout` a generator it did not "
        "(`fluidplan.bench.heldout`); `ros` a ROS map as it ships, in metres, planned with "
        "the default clearance.",
        "On long paths the output alone is dear: paths.csv has a pose about every cell."])


def _more_target(more: list[dict], quick: bool) -> Target:
    return Target(f"plan --reuse of {more[0]['K']:,} starts ≤ 2x one Dijkstra on every map "
                  "(issue 15)",
                  "≤ 2x", "; ".join(f"{r['map']} {r['ratio']:.1f}x" for r in more),
                  None if quick else all((r["ratio"] or 0) <= 2.0 for r in more),
                  "fluidplan bench reuse")
