"""Solvers for ``L φ = f`` on one connected free region (seed §6).

``multigrid``  the hierarchy of :mod:`.multigrid` as a preconditioner for
               flexible CG, K-cycle; the default (``auto``).
``mam``        the seed's MAM: plain multigrid cycles, four grids, three
               sweeps each, for Table I.
``sor``        the seed's GSO, red-black SOR.
``direct``     scipy's sparse LU with one node pinned: the reference.

Every solver reports the relative residual ``||f - L φ|| / ||f||`` it really
reached (recomputed from the result, not taken from a recurrence).  One that
misses its tolerance falls back to a more robust method; if none reaches it,
:class:`~fluidplan.errors.ConvergenceError` is raised.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.linalg import spsolve

from ...errors import ConvergenceError
from ..laplacian import edge_laplacian
from ..problem import SolverOptions
from . import multigrid as _mg
from .residual import StallDetector, relative_residual, residual_and_floor, residual_floor
from .sor import optimal_omega, sor

__all__ = ["SolveInfo", "solve_system", "relative_residual", "residual_floor", "DIRECT_LIMIT",
           "METHODS"]

METHODS = ("multigrid", "mam", "sor", "direct")
#: The largest region the direct solver is tried on as a fallback (cells).
DIRECT_LIMIT = 1_500_000


@dataclass
class SolveInfo:
    """What a solve did; ends up in ``potential.npz``'s ``meta``."""

    solver: str
    requested: str
    iterations: int
    residual: float
    tol: float
    stop: str = "residual"
    update_norm: float | None = None
    seconds: float = 0.0
    attempts: list = field(default_factory=list)
    levels: dict | None = None
    residual_floor: float = 0.0
    converged_by: str = "tolerance"

    def as_dict(self) -> dict:
        upd = self.update_norm
        return {
            "solver": self.solver, "requested": self.requested,
            "iterations": self.iterations, "residual": self.residual, "tol": self.tol,
            "stop": self.stop,
            "update_norm": upd if upd is not None and math.isfinite(upd) else None,
            "seconds": self.seconds,
            "attempts": self.attempts, "levels": self.levels,
            "residual_floor": self.residual_floor, "converged_by": self.converged_by,
        }


def _direct(edges, f):
    n = f.size
    if n == 1:
        return np.zeros(1)
    L = edge_laplacian(n, edges[:, 0], edges[:, 1]).tocsc()
    x = np.zeros(n)
    # pin node 0: the constant of a connected region is free (DESIGN-NOTES §1)
    x[1:] = spsolve(L[1:, 1:], f[1:])
    return x


def _multigrid(rows, cols, edges, f, tol, maxiter, callback):
    h = _mg.build_hierarchy(rows, cols, edges)
    x, total = h.solve(f, tol=tol, maxiter=maxiter, callback=callback)
    return x, total, h.info


def _mam(rows, cols, edges, f, *, levels, sweeps, tol, maxiter, stop, mu, callback):
    """The seed's MAM: h -> 2h -> 4h -> 8h -> 4h -> 2h -> h with ``sweeps`` each (see .mam)."""
    from .mam import build_mam

    h = build_mam(rows, cols, edges, levels=levels, sweeps=sweeps)
    a = h.a
    nf = max(float(np.linalg.norm(f)), 1e-300)
    x = np.zeros_like(f)
    upd = math.inf
    it = 0
    stalled = StallDetector(edges, f)
    for it in range(1, maxiter + 1):
        old = x.copy()
        x = h.cycle(f, x)
        x -= x.mean()        # the constant is free; keep the iteration from drifting
        if stop == "update":
            upd = float(np.linalg.norm(x - old))      # Eq. (26)
            if upd < mu:                              # Eq. (27)
                break
        else:
            res = float(np.linalg.norm(f - a @ x)) / nf
            if callback is not None:
                callback(it, res)
            if res < tol or stalled(res, x):
                break
    info = {"levels": len(h.levels), "sizes": [lv.n for lv in h.levels],
            "kinds": ["smoothed-aggregation"] * (len(h.levels) - 1)
            + ["direct" if h.coarse_lu is not None else "relaxed"]}
    return x, it, upd, info


def _sink_node(f: np.ndarray) -> int:
    return int(np.argmin(f))


def solve_system(rows, cols, edges, f, options: SolverOptions | None = None, *,
                 grid_shape=None, callback=None) -> tuple[np.ndarray, SolveInfo]:
    """Solve ``L φ = f`` on one connected region; ``φ`` is 0 at the strongest sink.

    ``rows, cols`` are the cells of the nodes, ``edges`` the 4-connected node
    pairs, ``f`` the emission per node (sums to zero).  Returns ``(φ, info)``.
    """
    options = options or SolverOptions()
    n = int(f.size)
    t0 = time.perf_counter()
    method = options.method
    if method == "auto":
        method = "multigrid"
    tol = options.tol
    chain = {"multigrid": ["multigrid", "direct"], "mam": ["mam", "multigrid", "direct"],
             "sor": ["sor", "multigrid", "direct"], "direct": ["direct", "multigrid"]}[method]
    attempts = []
    x = None
    info_levels = None
    iterations = 0
    upd = None
    used = None
    res = math.inf
    for k, name in enumerate(chain):
        if name == "direct" and n > DIRECT_LIMIT and k > 0:
            continue
        maxiter = options.max_iter if (k == 0 and options.max_iter) else None
        if name == "multigrid":
            x, iterations, info_levels = _multigrid(rows, cols, edges, f, tol,
                                                    maxiter or 300, callback)
        elif name == "direct":
            x = _direct(edges, f)
            iterations = 1
        elif name == "sor":
            omega = options.omega or optimal_omega(*(grid_shape or (rows.max() + 1,
                                                                    cols.max() + 1)))
            x, iterations, _, upd = sor(
                rows, cols, edges, f, omega=omega, tol=tol, maxiter=maxiter or 20000,
                stop=options.stop, mu=options.mu or 1e-3, callback=callback,
                residual=lambda v: relative_residual(edges, f, v), stalled=StallDetector(edges, f))
        elif name == "mam":
            x, iterations, upd, info_levels = _mam(
                rows, cols, edges, f, levels=options.levels or 4, sweeps=3, tol=tol,
                maxiter=maxiter or 2000, stop=options.stop, mu=options.mu or 1e-3,
                callback=callback)
        res, floor = residual_and_floor(edges, f, x)
        finite = bool(np.all(np.isfinite(x)))
        if finite and res < tol:
            converged_by = "tolerance"
        elif finite and res <= floor:
            converged_by = "rounding floor"
        elif (finite and k == 0 and options.stop == "update" and upd is not None
              and options.mu is not None and upd < options.mu):
            converged_by = "update norm (Eq. 27)"
        else:
            converged_by = None
        attempts.append({"solver": name, "iterations": int(iterations), "residual": res,
                         "residual_floor": floor})
        if converged_by:
            used = name
            break
    if used is None:
        raise ConvergenceError("the potential did not converge", residual=res, tol=tol,
                               solver=" then ".join(a["solver"] for a in attempts))
    x = x - x[_sink_node(f)]
    info = SolveInfo(solver=used, requested=options.method, iterations=int(iterations),
                     residual=res, tol=tol, stop=options.stop, update_norm=upd,
                     seconds=time.perf_counter() - t0, attempts=attempts, levels=info_levels,
                     residual_floor=floor, converged_by=converged_by)
    return x, info
