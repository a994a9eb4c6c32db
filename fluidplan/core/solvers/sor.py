"""The seed's GSO: Gauss-Seidel with over-relaxation, vectorised red-black (seed §6).

Red-black ordering makes each half-sweep one sparse product; it has the same
asymptotic rate as the seed's lexicographic sweep and the same optimal
``ω`` estimate.  Stops on the seed's ``||φ^{k+1} - φ^k|| < µ`` (Eq. 26-27) or
on the relative residual.
"""

from __future__ import annotations

import math

import numpy as np

from ..problem import SolverOptions
from .interface import RegionGraph, SolveResult
from .multigrid.levels import smoothing_level
from .residual import StallDetector, relative_residual

__all__ = ["optimal_omega", "solve", "MAX_ITER", "MU", "RESIDUAL_EVERY"]

#: Sweeps allowed when ``options.max_iter`` is not set.
MAX_ITER = 20000
#: The seed's update threshold when ``options.mu`` is not set.
MU = 1e-3
#: With the residual stop, the residual is computed every this many sweeps.
RESIDUAL_EVERY = 10


def optimal_omega(height: int, width: int) -> float:
    """``2 / (1 + sin(π / M))`` for an ``M``-cell side, the classical optimum."""
    m = max(height, width, 2)
    return 2.0 / (1.0 + math.sin(math.pi / m))


def solve(graph: RegionGraph, f: np.ndarray, options: SolverOptions, *,
          callback=None) -> SolveResult:
    """Red-black SOR for ``L φ = f`` from ``φ = 0``.

    ``ω`` is ``options.omega`` or :func:`optimal_omega` of the grid.  With
    ``options.stop == "update"`` it stops once ``||φ^{k+1} - φ^k|| < µ``
    (Eq. 26-27); otherwise on the relative residual, or once that has stalled
    at float64's floor (:class:`.StallDetector`).
    """
    rows, cols, edges = graph.rows, graph.cols, graph.edges
    omega = options.omega or optimal_omega(*(graph.shape or (rows.max() + 1, cols.max() + 1)))
    maxiter = options.max_iter or MAX_ITER
    by_update = options.stop == "update"
    mu = options.mu or MU
    n = graph.n
    a = edges[:, 0].astype(np.int64)
    b = edges[:, 1].astype(np.int64)
    lv, order, inv, _, _ = smoothing_level(n, a, b, np.ones(a.size), rows.astype(np.int64),
                                           cols.astype(np.int64))
    rhs = f[order]
    stalled = StallDetector(edges, f)
    x = np.zeros(n)
    upd = math.inf
    it = 0
    prev = np.empty(n)
    for it in range(1, maxiter + 1):
        if by_update:
            prev[:] = x
        lv.sweep(rhs, x, omega=omega)
        if by_update:
            upd = float(np.linalg.norm(x - prev))      # Eq. (26)
            if upd < mu:                                # Eq. (27)
                break
        elif it % RESIDUAL_EVERY == 0 or it == maxiter:
            xo = x[inv]
            res = relative_residual(edges, f, xo)
            if callback is not None:
                callback(it, res)
            if res < options.tol or stalled(res, xo):
                break
    return SolveResult(x=x[inv], iterations=it, update_norm=upd if by_update else None)
