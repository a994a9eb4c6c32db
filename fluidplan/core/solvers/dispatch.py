"""One solve of ``L φ = f`` on one connected region: the registry and the fallback chain.

Every solver has the signature of :class:`.interface.Solver`.  The dispatcher
runs the requested one, judges its result with the independent residual check
(:func:`.residual.residual_and_floor`), and falls back to the next solver of
the chain if it missed; if none converges,
:class:`~fluidplan.errors.ConvergenceError` is raised.  Converged means: the
relative residual ``||f - L φ|| / ||f||`` is below the tolerance, or at the
float64 floor (it cannot get lower), or, for the seed's stopping rule and the
requested solver only, the update norm is below ``µ`` (Eq. 27).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ...errors import ConvergenceError
from ..problem import SolverOptions
from . import direct, mam, multigrid, sor
from .interface import RegionGraph, Solver, SolveResult
from .residual import residual_and_floor

__all__ = ["SolveInfo", "solve_system", "SOLVERS", "FALLBACKS", "METHODS", "DIRECT_LIMIT"]

#: The solvers by name, each ``solve(graph, f, options, *, callback=None) -> SolveResult``.
SOLVERS: dict[str, Solver] = {
    "multigrid": multigrid.solve,
    "mam": mam.solve,
    "sor": sor.solve,
    "direct": direct.solve,
}
METHODS = tuple(SOLVERS)
#: What runs when a solver misses its tolerance, in order.
FALLBACKS: dict[str, tuple[str, ...]] = {
    "multigrid": ("direct",),
    "mam": ("multigrid", "direct"),
    "sor": ("multigrid", "direct"),
    "direct": ("multigrid",),
}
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


def solve_system(rows, cols, edges, f, options: SolverOptions | None = None, *,
                 grid_shape=None, callback=None, pin: int | None = None
                 ) -> tuple[np.ndarray, SolveInfo]:
    """Solve ``L φ = f`` on one connected region; ``φ`` is 0 at node ``pin``.

    ``rows, cols`` are the cells of the nodes, ``edges`` the 4-connected node
    pairs, ``f`` the emission per node (sums to zero), ``grid_shape`` the
    grid's (for SOR's ``ω``).  ``pin`` defaults to the strongest sink, the
    node of least ``f``.  Returns ``(φ, info)``.
    """
    options = options or SolverOptions()
    graph = RegionGraph(rows, cols, edges, grid_shape)
    t0 = time.perf_counter()
    method = "multigrid" if options.method == "auto" else options.method
    results: list[SolveResult] = []
    attempts: list[dict] = []
    for name in _chain(method, graph.n):
        # a fallback runs on its own iteration budget: max_iter is the requested solver's
        opts = options if not results else dataclasses.replace(options, max_iter=None)
        result = SOLVERS[name](graph, f, opts, callback=callback)
        res, floor = residual_and_floor(edges, f, result.x)
        converged_by = _converged_by(result, res, floor, options, requested=not results)
        results.append(result)
        attempts.append({"solver": name, "iterations": int(result.iterations), "residual": res,
                         "residual_floor": floor})
        if converged_by:
            break
    else:
        raise ConvergenceError("the potential did not converge", residual=res, tol=options.tol,
                               solver=" then ".join(a["solver"] for a in attempts))
    x = result.x - result.x[int(np.argmin(f)) if pin is None else pin]
    # update_norm and levels: the last attempt that reported them (a fallback may not)
    info = SolveInfo(solver=name, requested=options.method, iterations=int(result.iterations),
                     residual=res, tol=options.tol, stop=options.stop,
                     update_norm=_last(r.update_norm for r in results),
                     seconds=time.perf_counter() - t0, attempts=attempts,
                     levels=_last(r.levels for r in results), residual_floor=floor,
                     converged_by=converged_by)
    return x, info


def _chain(method: str, n: int) -> list[str]:
    """The requested solver, then its fallbacks (no direct fallback on a huge region)."""
    return [method] + [s for s in FALLBACKS[method] if not (s == "direct" and n > DIRECT_LIMIT)]


def _converged_by(result: SolveResult, res: float, floor: float, options: SolverOptions, *,
                  requested: bool) -> str | None:
    """Why ``result`` counts as converged, or ``None``."""
    if not np.all(np.isfinite(result.x)):
        return None
    if res < options.tol:
        return "tolerance"
    if res <= floor:
        return "rounding floor"
    upd = result.update_norm
    if (requested and options.stop == "update" and upd is not None and options.mu is not None
            and upd < options.mu):
        return "update norm (Eq. 27)"
    return None


def _last(values):
    """The last value that is not ``None`` (``None`` if there is none)."""
    return next((v for v in reversed(list(values)) if v is not None), None)
