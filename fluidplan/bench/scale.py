"""``fluidplan bench scale``: solve time, iterations, residual and memory from 256² to 4096².

For each generated map family and size, with the goal at the free cell nearest
the centre and the distributed source model (f = 1/n everywhere, -1 extra at
the sink, the system ``fluidplan solve --goal`` solves):

``fluidplan solve`` (whole process)
    ``fluidplan solve MAP.png --goal C,R -o x.npz --json`` as a subprocess:
    wall time with start-up, PNG reading and npz writing, the solver's own
    seconds, iterations and residual from its JSON, and the process's peak
    RSS above the start-up of the same command on a tiny map.  ``--solver sor``
    to 1e-10 is run on the small sizes only (``--sor-max``; it needs thousands of
    sweeps) on the open maps only (``--sor-max``).  The seed's MAM schedule is
    Table I's business, not this one's.
pyamg (in this process)
    Ruge-Stüben with the second pass and smoothed aggregation, each as a
    preconditioner for projected CG, setup + solve to the same relative
    residual (1e-10, or the float64 rounding floor fluidplan also accepts),
    on the same graph Laplacian (``laplacian_matrix(grid_graph(region))``, the goal's
    4-connected region, which is what fluidplan solves).
    Matrix assembly is not counted against pyamg.  Smoothed aggregation up to
    ``--sa-max`` (it is 2-3x slower than Ruge-Stüben everywhere here).
scipy direct (in this process)
    SuperLU with one node pinned, up to ``--direct-max``.

Maps: the gallery's forest, rooms and 3-wide maze (seed 1), and maps the project
did not tune on (:mod:`.heldout`: random rectangles and smoothed-noise blobs, seed
2027, and the Willow Garage building upscaled, from 1024² up).  Sizes above 1024²
run on the open map, the hard maze, the rectangles and the upscaled Willow only by
default (``FAMILIES_2048``), 4096² on the open map (``FAMILIES_4096``): that keeps
``make bench`` within its time.
scipy Dijkstra from the goal (in this process)
    The 8-connected no-corner-cutting graph, build + run: the NavFn-style
    navigation function a user would otherwise pick.

Peak memory of in-process peers is the growth of the resident set while they
run (kernel high-water mark, reset before each).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

from ..core.laplacian import grid_graph, laplacian_matrix
from ..gallery import FAMILIES
from . import peers
from .common import (
    Log,
    centre_cell,
    fluidplan_exe,
    growth_exponent,
    measure,
    run_process,
    save_map_png,
    workdir,
)
from .heldout import HELDOUT, WILLOW, heldout_map
from .report import Column, Section, Table, Target

__all__ = ["run", "SIZES", "FAMILIES_DEFAULT", "QUICK_SIZES"]

SIZES = (256, 512, 1024, 2048, 4096)
QUICK_SIZES = (48,)
#: The gallery's open map, rooms and hard maze; then maps the project did not tune on
#: (:mod:`.heldout`: two other generators, and the Willow Garage building upscaled).
FAMILIES_DEFAULT = ("forest", "rooms", "maze3", "clutter", "blobs", "willow-up")
#: Every name ``--families`` takes.
MAP_NAMES = tuple(FAMILIES) + tuple(HELDOUT)
#: The upscaled real map runs from this side up (below it, it is hardly upscaled).
UPSCALED_MIN = 1024
TOL = 1e-10
SEED = 1
#: Above these sizes (side, cells) a method is skipped by default (time or memory).
SOR_MAX = 256
SA_MAX = 1024
PEER_MAX = 2048
DIRECT_MAX = 1024
#: SOR to 1e-10 needs thousands of sweeps; on rooms and mazes it misses its iteration cap
#: and falls back to multigrid even at 256², so it is run where it is sensible: open maps.
SOR_FAMILIES = ("forest", "caves")
#: Sizes above 1024² are run on these families only by default (the open map and the hard
#: maze; each 2048² costs about 45 s, each 4096² about a minute, on 2 cores).
FAMILIES_2048 = ("forest", "maze3", "clutter", "willow-up")
FAMILIES_4096 = ("forest",)
PYAMG_MAXITER = 300


def _problem_rhs(free: np.ndarray, goal_rc):
    g = grid_graph(free)
    A = laplacian_matrix(g).tocsr()
    n = g.n
    b = np.full(n, 1.0 / n)
    b[g.index[goal_rc]] -= 1.0
    return g, A, b


def _solve_process(map_png: Path, goal_rc, out: Path, solver: str | None, baseline: float):
    args = fluidplan_exe() + ["solve", str(map_png), "--goal", f"{goal_rc[1]},{goal_rc[0]}",
                              "-o", str(out), "--json", "-q"]
    if solver:
        args += ["--solver", solver]
    pr = run_process(args)
    doc = pr.json()
    row = {"process_seconds": pr.seconds, "exit": pr.code,
           "peak_mb": (pr.max_rss_mb - baseline) if pr.max_rss_mb else None}
    if pr.code == 0 and doc:
        row.update({"seconds": float(doc.get("seconds", np.nan)),
                    "iterations": doc.get("iterations"), "residual": doc.get("residual"),
                    "residual_floor": doc.get("residual_floor"),
                    "converged_by": doc.get("converged_by"), "solver_used": doc.get("solver"),
                    "converged": True})
    else:
        last = (pr.stderr.strip().splitlines() or ["?"])[-1]
        row.update({"converged": False, "note": f"exit {pr.code}: {last}"})
    try:
        out.unlink()
    except FileNotFoundError:
        pass
    return row


def _startup(tmp: Path, warm_runs: int = 3) -> dict:
    """``fluidplan solve`` on a tiny map: its wall time cold (the package's bytecode caches
    removed first, as in a fresh clone before its first run) and warm (best of
    ``warm_runs`` after it), and its peak RSS (``baseline_mb``: the start-up's memory,
    subtracted from every solve's).  Nothing here is compiled beyond bytecode, so that is
    all a cold start pays."""
    import fluidplan

    free = np.zeros((8, 8), bool)
    free[1:-1, 1:-1] = True
    png = tmp / "tiny.png"
    save_map_png(png, free)
    args = fluidplan_exe() + ["solve", str(png), "--goal", "3,3", "-o", str(tmp / "tiny.npz"),
                              "-q"]
    removed = 0
    for cache in Path(fluidplan.__file__).resolve().parent.rglob("__pycache__"):
        try:
            shutil.rmtree(cache)
            removed += 1
        except OSError:
            pass
    cold = run_process(args).seconds
    warm = [run_process(args) for _ in range(max(warm_runs, 1))]
    return {"cold": cold, "warm": min(pr.seconds for pr in warm),
            "baseline_mb": warm[0].max_rss_mb or 0.0, "caches_removed": removed}


def _peer(fn, repeat: int, budget: float = 2.0) -> dict:
    try:
        res, secs, peak = measure(fn, repeat=repeat, budget=budget)
    except peers.PeerMissing as exc:
        return {"skipped": str(exc), "converged": None}
    except MemoryError:
        return {"skipped": "out of memory", "converged": False}
    row = res.as_row() if hasattr(res, "as_row") else dict(res)
    row["seconds"] = min(secs, row.get("seconds", secs)) if repeat > 1 else secs
    row["peak_mb"] = peak
    return row


def _dijkstra(free, goal_rc):
    dist, _, tb, tr = peers.dijkstra_from(free, goal_rc)
    reached = int(np.isfinite(dist).sum())
    return {"seconds": tb + tr, "build_seconds": tb, "run_seconds": tr,
            "reached": reached, "converged": True}     # it finishes on any map


def run(*, sizes=SIZES, families=FAMILIES_DEFAULT, quick: bool = False, sor_max=SOR_MAX,
        sa_max=SA_MAX, peer_max=PEER_MAX, direct_max=DIRECT_MAX, families_2048=FAMILIES_2048,
        families_4096=FAMILIES_4096, sor_families=SOR_FAMILIES,
        log: Log | None = None) -> Section:
    log = log or Log(quiet=True)
    t_start = time.perf_counter()
    if quick:
        sizes = QUICK_SIZES
        families = families[:1]
    rows: list[dict] = []
    _warm_up()
    with workdir() as tmp:
        startup = _startup(tmp, 1 if quick else 3)
        log(f"scale: start-up: cold {startup['cold']:.2f} s, warm {startup['warm']:.2f} s")
        baseline = startup["baseline_mb"]
        for fam in families:
            if fam not in MAP_NAMES:
                raise ValueError(f"unknown family {fam!r}")
            for size in sizes:
                if not quick and ((size >= 4096 and fam not in families_4096) or
                                  (1024 < size < 4096 and fam not in families_2048) or
                                  (fam == "willow-up" and size < UPSCALED_MIN)):
                    continue
                limits = {"sor": sor_max if fam in sor_families or quick else 0,
                          "sa": min(sa_max, peer_max), "rs": peer_max,
                          "direct": min(direct_max, peer_max)}
                rows.extend(_one_map(fam, size, tmp, baseline, limits, log, quick))
    sec = _section(rows, sizes, families, quick, startup)
    sec.seconds = time.perf_counter() - t_start
    sec.extra["baseline_rss_mb"] = baseline
    return sec


def _warm_up() -> None:
    """Import the peers and run each once on a tiny grid, so that no measured run pays
    for imports or first-call set-up."""
    free = np.ones((12, 12), bool)
    _, A, b = _problem_rhs(free, (5, 5))
    for kind in ("rs", "sa"):
        try:
            peers.pyamg_solve(A, b, kind)
        except peers.PeerMissing:
            return
    peers.direct_solve(A, b)
    peers.dijkstra_from(free, (5, 5))


def _free_of(fam: str, size: int) -> np.ndarray | None:
    """A gallery family's map (seed :data:`SEED`) or a held-out one (its own seed)."""
    if fam in FAMILIES:
        return FAMILIES[fam](size, size, SEED)
    return heldout_map(fam, size)


def _one_map(fam, size, tmp, baseline, limits, log, quick=False) -> list[dict]:
    free = _free_of(fam, size)
    if free is None:
        log(f"scale: {fam} {size}²: skipped (benchmarks/rosmaps/{WILLOW} is not here: it "
            "ships with a checkout)")
        return []
    goal = centre_cell(free)
    n = int(free.sum())
    png = tmp / f"{fam}_{size}.png"
    save_map_png(png, free)
    base = {"family": fam, "size": size, "free_cells": n}
    out = []
    # best of 3 up to 1024², where the tightest speed target is set, with fluidplan and
    # pyamg RS alternating run by run: on a shared machine the load drifts over minutes,
    # and alternating makes both see the same drift
    repeat = 3 if size <= 1024 and not quick else 1
    budget = 60.0 if size <= 1024 else 2.0

    def add(method, kind, row):
        row = {**base, "method": method, "kind": kind, **row}
        out.append(row)
        secs = row.get("process_seconds", row.get("seconds"))
        what = (f"{secs:.2f} s" if secs is not None else
                row.get("skipped") or row.get("note", ""))
        log(f"scale: {fam} {size}²: {method}: {what}")

    def better(new, old, key):
        return old is None or (bool(new.get("converged")) and
                               (not old.get("converged") or new[key] < old[key]))

    log(f"scale: {fam} {size}² ({n:,} free cells)")
    need = [k for k in ("rs", "sa", "direct") if size <= limits[k]]
    if need:
        # the peers solve what fluidplan solves: the goal's 4-connected region (on a map of
        # several regions the whole graph's system is singular in each and inconsistent)
        labels, _ = ndimage.label(free)
        g, A, b = _problem_rhs(labels == labels[goal], goal)
    best = rs = None
    for _ in range(repeat):
        r = _solve_process(png, goal, tmp / "x.npz", None, baseline)
        best = r if better(r, best, "process_seconds") else best
        if "rs" in need and not (rs and rs.get("skipped")):   # a missing peer: tried once
            row = _peer(lambda: peers.pyamg_solve(A, b, "rs", TOL, PYAMG_MAXITER), 1)
            rs = row if better(row, rs, "seconds") else rs
    add("fluidplan solve", "fluidplan", best)
    if size <= limits["sor"]:
        add("fluidplan solve --solver sor", "fluidplan",
            _solve_process(png, goal, tmp / "x.npz", "sor", baseline))
    for kind, label in (("rs", "pyamg RS+CG"), ("sa", "pyamg SA+CG"), ("direct", "scipy direct")):
        if kind not in need:
            opt = {"rs": "--peer-max", "sa": "--sa-max", "direct": "--direct-max"}[kind]
            add(label, "direct" if kind == "direct" else "pyamg",
                {"skipped": f"above {opt} {limits[kind]}"})
        elif kind == "rs":
            add(label, "pyamg", rs)
        elif kind == "direct":
            add(label, "direct", _peer(lambda: peers.direct_solve(A, b, TOL), 1))
        else:
            add(label, "pyamg", _peer(lambda kind=kind: peers.pyamg_solve(
                A, b, kind, TOL, PYAMG_MAXITER), 1))
    if need:
        del g, A, b
    add("scipy dijkstra", "dijkstra", _peer(lambda: _dijkstra(free, goal), repeat, budget))
    return out


# -- tables -----------------------------------------------------------------------------------

def _ratio_target(rows, families, size, method, peer, quick, title, goal, *,
                  fluidplan_time_when_peer_fails=False, limit: float = 0.5) -> Target | None:
    """The target "fluidplan's whole process ≤ ``limit`` x ``method``" at ``size``, or
    ``None``."""
    parts, ok_all, measured_any = [], True, False
    for fam in families:
        fp = _get(rows, fam, size, "fluidplan solve")
        other = _get(rows, fam, size, method)
        if not fp or not other or other.get("skipped"):
            continue
        measured_any = True
        ps = fp.get("process_seconds") if fp.get("converged") else None
        if other.get("converged"):
            ratio = _ratio(ps, other.get("seconds"))
            parts.append(f"{fam} {ratio:.2f}x" if ratio else f"{fam} fluidplan failed")
            ok_all &= bool(ratio and ratio <= limit)
        else:
            text = f"{fam}: {peer} did not converge"
            if fluidplan_time_when_peer_fails:
                text += f", fluidplan {ps:.1f} s" if ps else ", neither did fluidplan"
            parts.append(text)
            ok_all &= bool(ps)
    if not measured_any:
        return None
    return Target(title, goal, "; ".join(parts), None if quick else ok_all,
                  f"fluidplan bench scale --sizes {size}")


def _get(rows, fam, size, method):
    for r in rows:
        if r["family"] == fam and r["size"] == size and r["method"] == method:
            return r
    return None


def _sec(r):
    if r is None or r.get("skipped"):
        return None
    return r.get("seconds")


def _ok_seconds(r):
    """Seconds of a run that converged (a failed peer has no time to compare)."""
    if r is None or r.get("skipped") or not r.get("converged"):
        return None
    return r.get("seconds")


def _ratio(a, b):
    return a / b if a and b else None


def _cell_time(r, key="seconds"):
    if r is None:
        return None
    if r.get("skipped"):
        return "skipped"
    v = r.get(key)
    if not r.get("converged"):
        return "no conv." if v is None else f"{v:.1f} (no conv.)"
    return v


def _section(rows, sizes, families, quick, startup=None) -> Section:
    main = []
    for fam in families:
        for size in sizes:
            fp = _get(rows, fam, size, "fluidplan solve")
            if fp is None:
                continue
            rs = _get(rows, fam, size, "pyamg RS+CG")
            sa = _get(rows, fam, size, "pyamg SA+CG")
            dr = _get(rows, fam, size, "scipy direct")
            dj = _get(rows, fam, size, "scipy dijkstra")
            ps = fp.get("process_seconds") if fp.get("converged") else None
            main.append({
                "family": fam, "size": f"{size}²", "free_cells": fp["free_cells"],
                "process": ps if ps else "failed", "solver": fp.get("seconds"),
                "iterations": fp.get("iterations"), "residual": fp.get("residual"),
                "rs": _cell_time(rs), "sa": _cell_time(sa), "direct": _cell_time(dr),
                "dijkstra": _cell_time(dj),
                "r_rs": _ratio(ps, _ok_seconds(rs)), "r_sa": _ratio(ps, _ok_seconds(sa)),
                "r_direct": _ratio(ps, _ok_seconds(dr)), "r_dij": _ratio(ps, _sec(dj)),
            })
    cols = [Column("family", "map", "str", "left"), Column("size", "size", "str"),
            Column("free_cells", "free cells"),
            Column("process", "fluidplan solve s", "s"), Column("solver", "(solver s)", "s"),
            Column("iterations", "its"), Column("residual", "resid", "e"),
            Column("rs", "pyamg RS s", "s"), Column("sa", "pyamg SA s", "s"),
            Column("direct", "direct s", "s"), Column("dijkstra", "dijkstra s", "s"),
            Column("r_rs", "÷RS", "x"), Column("r_sa", "÷SA", "x"),
            Column("r_direct", "÷direct", "x"), Column("r_dij", "÷dijkstra", "x")]
    t_main = Table("Solve time: the whole `fluidplan solve` process against in-process peers",
                   cols, main, [
                       "'fluidplan solve s' is the wall time of the whole command (start-up, "
                       "PNG read, solve, npz write), best of 3 up to 1024², alternating run by run "
                       "with pyamg RS (also best of 3; SA and direct one run), one run above; "
                       "'(solver s)' is the solve alone as the command reports it.",
                       "pyamg: setup + projected PCG to relative residual 1e-10 (or the "
                       "float64 rounding floor), in-process, matrix assembly not counted. "
                       "RS = Ruge-Stüben with second pass, SA = smoothed aggregation, one "
                       f"V-cycle per CG iteration, at most {PYAMG_MAXITER} iterations.",
                       "÷X = fluidplan's whole process divided by X: below 1 means fluidplan "
                       "is faster. 'no conv.' = the peer did not reach the tolerance; no "
                       "ratio is given for it.",
                       "dijkstra = scipy.sparse.csgraph.dijkstra from the goal on the "
                       "8-connected no-corner-cutting graph, graph build + run: a navigation "
                       "function, not a potential (for reference)."])

    detail = []
    for r in rows:
        if r.get("kind") == "dijkstra":
            continue
        detail.append({
            "family": r["family"], "size": f"{r['size']}²", "method": r["method"],
            "seconds": ("skipped" if r.get("skipped") else
                        (r.get("process_seconds") if r["kind"] == "fluidplan"
                         else r.get("seconds"))),
            "solver_used": r.get("solver_used", ""),
            "iterations": r.get("iterations"), "residual": r.get("residual"),
            "floor": r.get("residual_floor"),
            "converged": ("—" if r.get("skipped") else
                          ("yes" if r.get("converged") else "NO")),
            "peak_mb": r.get("peak_mb"),
            "note": r.get("skipped") or r.get("note") or r.get("converged_by") or ""})
    dcols = [Column("family", "map", "str", "left"), Column("size", "size", "str"),
             Column("method", "method", "str", "left"), Column("seconds", "seconds", "s"),
             Column("solver_used", "solver used", "str", "left"),
             Column("iterations", "its"), Column("residual", "resid", "e"),
             Column("floor", "float64 floor", "e"), Column("converged", "conv.", "str"),
             Column("peak_mb", "peak MB", "mb"), Column("note", "note", "str", "left")]
    t_detail = Table("Every solver: iterations, residual reached, peak memory", dcols, detail, [
        "fluidplan rows: seconds = whole process; peak MB = the process's peak RSS minus "
        "that of the same command on a tiny map (start-up). Peer rows: the growth of this "
        "process's resident set while the peer ran (assembly of A not included).",
        "'float64 floor' = eps·|| |A||x| + |b| ||/||b||, the smallest residual float64 can "
        "certify; a run at or below it counts as converged (fluidplan's own rule).",
        "`--solver sor` (the seed's GSO, red-black) stops on the residual here (1e-10); "
        "one that misses it falls back to the default multigrid, shown under 'solver "
        "used'."])

    growth = []
    for fam in families:
        done = [s for s in sizes if _get(rows, fam, s, "fluidplan solve")]
        if len(done) < 2:
            continue
        lo, hi = done[0], done[-1]
        row = {"family": fam, "span": f"{lo}² → {hi}²"}
        for key, method, field in (("fp", "fluidplan solve", "process_seconds"),
                                   ("fps", "fluidplan solve", "seconds"),
                                   ("rs", "pyamg RS+CG", "seconds"),
                                   ("sa", "pyamg SA+CG", "seconds"),
                                   ("direct", "scipy direct", "seconds"),
                                   ("dij", "scipy dijkstra", "seconds")):
            pts = [(_get(rows, fam, s, method), s) for s in done]
            pts = [(r, s) for r, s in pts if r and not r.get("skipped") and r.get("converged")
                   and r.get(field)]
            if len(pts) >= 2:
                (r1, _), (r2, _) = pts[0], pts[-1]
                row[key] = growth_exponent(r1["free_cells"], r1[field], r2["free_cells"],
                                           r2[field])
                row[key + "_span"] = f"{pts[0][1]}→{pts[-1][1]}"
        mem = [(_get(rows, fam, s, "fluidplan solve"), s) for s in done]
        mem = [(r, s) for r, s in mem if r.get("peak_mb") and r["peak_mb"] > 50]
        if len(mem) >= 2:
            row["mem"] = growth_exponent(mem[0][0]["free_cells"], mem[0][0]["peak_mb"],
                                         mem[-1][0]["free_cells"], mem[-1][0]["peak_mb"])
            row["bytes_per_cell"] = mem[-1][0]["peak_mb"] * 2**20 / mem[-1][0]["free_cells"]
        growth.append(row)
    gcols = [Column("family", "map", "str", "left"), Column("span", "sizes", "str"),
             Column("fp", "fluidplan process k"), Column("fps", "fluidplan solver k"),
             Column("rs", "pyamg RS k"), Column("sa", "pyamg SA k"),
             Column("direct", "direct k"), Column("dij", "dijkstra k"),
             Column("mem", "fluidplan memory k"),
             Column("bytes_per_cell", "bytes / free cell (largest)", "mb")]
    t_growth = Table("Growth with N (free cells): time ∝ N^k between the smallest and the "
                     "largest size each method ran", gcols, growth, [
                         "k = 1 is linear. Each k uses the smallest and largest size that "
                         "method finished (pyamg and direct stop at --peer-max/--direct-max).",
                         "Memory k uses the fluidplan process's peak above start-up "
                         "(sizes where it exceeds 50 MB)."])

    targets = []
    for size in (1024, 2048):
        t = _ratio_target(rows, families, size, "pyamg RS+CG", "pyamg", quick,
                          f"solve at {size}²: whole process ≤ 0.5x pyamg RS (best)", "≤ 0.5x",
                          fluidplan_time_when_peer_fails=True)
        if t is not None:
            targets.append(t)
    for size in (1024, 2048):
        t = _ratio_target(rows, families, size, "pyamg RS+CG", "pyamg", quick,
                          f"solve at {size}²: whole process ≤ 0.25x pyamg RS (issue 15)",
                          "≤ 0.25x", fluidplan_time_when_peer_fails=True, limit=0.25)
        if t is not None:
            targets.append(t)
    for size in (2048, 4096):
        t = _ratio_target(rows, families, size, "scipy dijkstra", "scipy dijkstra", quick,
                          f"solve at {size}²: whole process ≤ one scipy Dijkstra from the "
                          "goal (issue 15)", "≤ 1x", limit=1.0)
        if t is not None:
            targets.append(t)
    t = _ratio_target(rows, families, 1024, "pyamg SA+CG", "pyamg SA", quick,
                      "solve at 1024²: whole process ≤ 0.5x pyamg SA", "≤ 0.5x (issue 8)")
    if t is not None:
        targets.append(t)
    m3 = [(fam, _get(rows, fam, 1024, "fluidplan solve"), _get(rows, fam, 1024, "pyamg RS+CG"))
          for fam in families if fam.startswith("maze")]
    for fam, fp, rs in m3:
        if fp is None or rs is None or rs.get("skipped"):
            continue
        targets.append(Target(
            f"{fam} 1024²: converge where pyamg does not",
            "fluidplan converges to 1e-10 (or the float64 floor)",
            f"fluidplan {'converged' if fp.get('converged') else 'FAILED'} "
            f"(residual {fp.get('residual') or float('nan'):.1e}, float64 floor "
            f"{fp.get('residual_floor') or float('nan'):.1e}); pyamg RS "
            f"{'converged' if rs.get('converged') else 'did not converge'} "
            f"(residual {rs.get('residual') or float('nan'):.1e}, floor "
            f"{rs.get('residual_floor') or float('nan'):.1e}, {rs.get('iterations')} its)"
            + ("; pyamg converges here only because the float64 floor counts as "
               "converged (fluidplan's rule): held to a strict 1e-10 it cannot"
               if rs.get("converged") and (rs.get("residual") or 0) >= TOL else ""),
            None if quick else bool(fp.get("converged")),
            "fluidplan bench scale --sizes 1024 --families maze3"))
    big = [r for r in rows if r["size"] == max(sizes) and r["method"] == "fluidplan solve"]
    if big and max(sizes) >= 4096:
        r = big[0]
        targets.append(Target(
            "4096² finishes (24 GB machine)", "converges within memory",
            f"{r['family']}: {'converged' if r.get('converged') else 'FAILED'}, "
            f"{r.get('process_seconds', 0):.0f} s, peak "
            f"{(r.get('peak_mb') or 0) / 1024:.1f} GB above start-up",
            None if quick else bool(r.get("converged")),
            "fluidplan bench scale --sizes 4096 --families forest"))
    intro = [
        "Generated maps (`fluidplan.gallery`, seed 1) and maps the project did not tune "
        "on (`fluidplan.bench.heldout`: random rectangles 'clutter' and smoothed-noise "
        "'blobs', seed 2027, and the Willow Garage building upscaled to the size, "
        "'willow-up', from 1024²), goal at the free cell nearest the centre, distributed "
        "source (every free cell emits 1/n, the goal drains 1). "
        "fluidplan runs as the user runs it, `fluidplan solve MAP.png --goal C,R -o x.npz "
        "--json`, one subprocess per measurement; the peers run in this process on the "
        "same graph Laplacian and right-hand side, to the same tolerance. To keep "
        "`make bench` bounded, 2048² runs on forest, maze3, clutter and willow-up only, "
        "4096² on forest only, "
        "smoothed aggregation and scipy's direct solver up to 1024², pyamg up to 2048², "
        "and SOR on the open map at 256² (see `fluidplan bench scale --help` to widen).",
    ]
    tables = [t_main, t_detail, t_growth]
    if startup:
        tables.append(Table(
            "Start-up: `fluidplan solve` on an 8 x 8 map", [
                Column("cold", "cold s", "s"), Column("warm", "warm s (best of 3)", "s")],
            [startup], [
                "Cold: the first run after the package's bytecode caches (__pycache__) "
                f"were removed ({startup.get('caches_removed', 0)} folders), as in a fresh "
                "clone; warm: the runs after it. Every 'fluidplan solve s' above includes "
                "the warm start-up. fluidplan compiles nothing else (no JIT), so there is "
                "no further first-run cost."]))
    return Section("scale", "Scale: solve time and memory from 256² to 4096²", intro,
                   tables, rows, targets)
