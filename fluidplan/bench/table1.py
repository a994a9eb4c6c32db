"""``fluidplan bench table1``: the seed's Table I, GSO against MAM, beside the paper's numbers.

The seed (Li & Bui 1998, §6) solves its Figure 1 room (three polygons, one
source S+ and one sink S-) with Gauss-Seidel over-relaxation (GSO) and with
its multigrid adaptive method (MAM: four grids, h -> 2h -> 4h -> 8h -> 4h ->
2h -> h, three sweeps each) and stops both when ``||φ^{k+1} - φ^k|| < µ``
(Eq. 26-27).  We run the same schedule: ``SolverOptions(method="sor",
stop="update", mu=µ)`` for GSO and ``SolverOptions(method="mam", levels=4,
stop="update", mu=µ)`` for MAM, on :func:`fluidplan.gallery.fig1`,
point source model, S+ near the top-left corner and S- near the bottom-right.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..core.grid import Frame, OccupancyGrid
from ..core.potential import solve_potential
from ..core.problem import Endpoint, Problem, SolverOptions
from ..gallery import fig1
from .common import Log, measure
from .report import Column, Section, Table, Target

__all__ = ["run", "PAPER", "fig1_problem", "SIZES", "MUS"]

SIZES = (64, 128, 256)
MUS = (1e-3, 5e-4)
#: Table I of the seed: (M, µ) -> (GSO I.N, GSO T s, MAM I.N, MAM T s, speedup).
PAPER = {
    (64, 1e-3): (273, 8.6, 22, 1.1, 7.82),
    (64, 5e-4): (574, 18.5, 88, 4.0, 4.63),
    (128, 1e-3): (83, 23.4, 10, 2.8, 8.36),
    (128, 5e-4): (319, 83.8, 41, 8.3, 10.10),
    (256, 1e-3): (81, 171.0, 8, 16.1, 10.62),
    (256, 5e-4): (160, 304.6, 12, 18.4, 16.55),
}
#: Where S+ and S- go, as fractions of the side (x, y).
SOURCE_AT = (0.08, 0.08)
SINK_AT = (0.92, 0.92)
#: Iteration caps: GSO gets the solver's own default; MAM stops here and is reported as
#: not having met µ (it would otherwise fall back to the default multigrid).
MAM_MAX_ITER = 1000


def _nearest_free(free: np.ndarray, fx: float, fy: float) -> tuple[int, int]:
    rows, cols = np.nonzero(free)
    h, w = free.shape
    k = int(np.argmin((rows - fy * (h - 1)) ** 2 + (cols - fx * (w - 1)) ** 2))
    return int(rows[k]), int(cols[k])


def fig1_problem(m: int) -> Problem:
    """The seed's Figure 1 room at ``m x m`` with one point source and one sink (rate 1)."""
    free = fig1(m)
    grid = OccupancyGrid.from_free(free)
    sr, sc = _nearest_free(free, *SOURCE_AT)
    kr, kc = _nearest_free(free, *SINK_AT)
    return Problem(grid=grid, frame=Frame.for_grid(grid),
                   sinks=(Endpoint(float(kc), float(kr), -1.0),), source_model="point",
                   sources=(Endpoint(float(sc), float(sr), 1.0),))


def _attempt(pot) -> dict:
    """What the requested solver itself did (before any fallback)."""
    region = pot.info["regions"][0]
    first = region["attempts"][0]
    return {"iterations": int(first["iterations"]), "residual": float(first["residual"]),
            "solver_used": pot.info["solver"], "converged_by": pot.info["converged_by"],
            "fell_back": pot.info["solver"] != first["solver"]}


def _pair(problem: Problem, options: tuple[SolverOptions, SolverOptions], repeat: int,
          log: Log, label: str) -> list[dict]:
    """GSO and MAM run alternately ``repeat`` times; each keeps its fastest run.

    Alternating makes both see the same drift of load on a shared machine.
    """
    best = [None, None]
    secs = [math.inf, math.inf]
    for i in range(repeat):
        for k, (name, opts) in enumerate(zip(("GSO", "MAM"), options, strict=True)):
            if i == 0:
                log(f"table1: {label}: {name}")
            pot, dt, _ = measure(lambda opts=opts: solve_potential(problem, solver=opts),
                                 memory=False)
            if dt < secs[k]:
                best[k], secs[k] = pot, dt
    out = []
    for pot, dt in zip(best, secs, strict=True):
        row = _attempt(pot)
        row["seconds"] = dt if not row["fell_back"] else None
        out.append(row)
    return out


def _repeats(m: int, quick: bool) -> int:
    """Runs per solver: a 64² solve takes ~10 ms, where one disturbed run is most of it."""
    if quick:
        return 1
    return 9 if m <= 128 else 3


def run(*, sizes=SIZES, mus=MUS, quick: bool = False, log: Log | None = None) -> Section:
    log = log or Log(quiet=True)
    t_start = time.perf_counter()
    if quick:
        sizes, mus = (32,), (1e-3,)
    rows = []
    for m in sizes:
        problem = fig1_problem(m)
        for mu in mus:
            gso, mam = _pair(problem, (
                SolverOptions(method="sor", stop="update", mu=mu),
                SolverOptions(method="mam", levels=4, stop="update", mu=mu,
                              max_iter=MAM_MAX_ITER)), _repeats(m, quick), log,
                f"M={m} mu={mu:g}")
            paper = PAPER.get((m, mu))
            row = {
                "M": m, "mu": mu,
                "gso_iterations": gso["iterations"], "gso_seconds": gso["seconds"],
                "gso_residual": gso["residual"],
                "mam_iterations": mam["iterations"], "mam_seconds": mam["seconds"],
                "mam_residual": mam["residual"],
                "mam_met_mu": not mam["fell_back"],
                "speedup": (gso["seconds"] / mam["seconds"]
                            if gso["seconds"] and mam["seconds"] else None),
                "iteration_ratio": (gso["iterations"] / mam["iterations"]
                                    if mam["iterations"] and not mam["fell_back"] else None),
                "paper_gso_iterations": paper[0] if paper else None,
                "paper_gso_seconds": paper[1] if paper else None,
                "paper_mam_iterations": paper[2] if paper else None,
                "paper_mam_seconds": paper[3] if paper else None,
                "paper_speedup": paper[4] if paper else None,
            }
            if mam["fell_back"]:
                row["mam_iterations_text"] = f">{mam['iterations']} (µ not met)"
            rows.append(row)
    disp = []
    for r in rows:
        d = dict(r)
        d["mu_text"] = f"{r['mu']:.0e}".replace("e-0", "e-")
        if "mam_iterations_text" in r:
            d["mam_iterations"] = r["mam_iterations_text"]
        disp.append(d)
    cols = [Column("M", "M"), Column("mu_text", "µ", "str"),
            Column("gso_iterations", "GSO I.N"), Column("paper_gso_iterations", "paper"),
            Column("gso_seconds", "GSO s", "s"), Column("paper_gso_seconds", "paper s", "s"),
            Column("gso_residual", "GSO resid", "e"),
            Column("mam_iterations", "MAM I.N"), Column("paper_mam_iterations", "paper"),
            Column("mam_seconds", "MAM s", "s"), Column("paper_mam_seconds", "paper s", "s"),
            Column("mam_residual", "MAM resid", "e"),
            Column("speedup", "speedup", "x"), Column("paper_speedup", "paper", "x")]
    notes = [
        "GSO = `SolverOptions(method='sor', stop='update', mu=µ)` (red-black SOR, the "
        "solver's optimal ω); MAM = `SolverOptions(method='mam', levels=4, stop='update', "
        f"mu=µ, max_iter={MAM_MAX_ITER})`; both stop on Eq. (27), ||φ^(k+1) - φ^k|| < µ.",
        "I.N counts finest-level iterations (MAM: cycles), as the paper's table does. "
        "'resid' is the relative residual ||b - Aφ||/||b|| each run actually reached.",
        "Seconds are the best of "
        + ", ".join(f"{_repeats(m, quick)} (M = {m})" for m in sizes)
        + " runs, GSO and MAM taking turns run by run, on this machine; the paper's are "
        "on a 1998 SGI. "
        "Compare iteration counts and the speedup column, not seconds.",
        "µ is an absolute threshold on the update, so it depends on the scale of b "
        "(here b = 1 at S+ and S-); the paper does not give its b, so our iteration "
        "counts need not match its own, only the trend.",
    ]
    table = Table("Table I: GSO vs MAM on the seed's Figure 1 room (point source)", cols, disp,
                  notes)
    met = [r for r in rows if r["speedup"] is not None]
    faster = all(r["speedup"] > 1 for r in met) and len(met) == len(rows)
    fewer = all((r["iteration_ratio"] or 0) > 1 for r in rows)
    targets = [Target(
        "Table I reproduced: MAM meets µ in fewer iterations and less time than GSO",
        "MAM faster than GSO at every M and µ (paper: 4.6-16.6x)",
        ("speedup " + ", ".join(f"M={r['M']}/{r['mu']:g}: "
                                + (f"{r['speedup']:.1f}x" if r["speedup"] else "MAM missed µ")
                                for r in rows)),
        None if quick else (faster and fewer),
        "fluidplan bench table1")]
    intro = [
        "The seed's Table I: GSO (Gauss-Seidel over-relaxation) against MAM (its four-level "
        "multigrid, h→8h→h with 3 sweeps) on the Figure 1 room, stopped by the seed's own "
        "test ||φ^(k+1) − φ^k|| < µ (Eq. 26-27), printed beside the paper's numbers. "
        "S+ sits near the top-left corner and S− near the bottom-right "
        f"({SOURCE_AT[0]:.0%} and {SINK_AT[0]:.0%} of the side), rates ±1.",
    ]
    sec = Section("table1", "Table I (seed §6): GSO vs MAM", intro, [table], rows, targets)
    sec.extra["paper"] = [{"M": m, "mu": mu, "gso_iterations": v[0], "gso_seconds": v[1],
                           "mam_iterations": v[2], "mam_seconds": v[3], "speedup": v[4]}
                          for (m, mu), v in PAPER.items()]
    sec.seconds = time.perf_counter() - t_start
    return sec
