"""The seed's GSO: Gauss-Seidel with over-relaxation, vectorised red-black (seed §6).

Red-black ordering makes each half-sweep one sparse product; it has the same
asymptotic rate as the seed's lexicographic sweep and the same optimal
``ω`` estimate.  Stops on the seed's ``||φ^{k+1} - φ^k|| < µ`` (Eq. 26-27) or
on the relative residual.
"""

from __future__ import annotations

import math

import numpy as np

from .multigrid.levels import smoothing_level

__all__ = ["optimal_omega", "sor"]


def optimal_omega(height: int, width: int) -> float:
    """``2 / (1 + sin(π / M))`` for an ``M``-cell side, the classical optimum."""
    m = max(height, width, 2)
    return 2.0 / (1.0 + math.sin(math.pi / m))


def sor(rows, cols, edges, f, *, omega: float, tol: float, maxiter: int,
        stop: str = "residual", mu: float | None = None, residual_every: int = 10,
        callback=None, residual=None, stalled=None):
    """Red-black SOR for ``L φ = f``.

    ``residual(x)`` computes the relative residual in the caller's node order;
    ``stalled(res, x)``, if given, may end the iteration early (residual stop only).
    Returns ``(x, iterations, relative residual, last update norm)``.
    """
    n = int(rows.size)
    a = edges[:, 0].astype(np.int64)
    b = edges[:, 1].astype(np.int64)
    lv, order, inv, _, _ = smoothing_level(n, a, b, np.ones(a.size), rows.astype(np.int64),
                                         cols.astype(np.int64))
    rhs = f[order]
    x = np.zeros(n)
    res = math.inf
    upd = math.inf
    it = 0
    prev = np.empty(n)
    for it in range(1, maxiter + 1):
        if stop == "update":
            prev[:] = x
        lv.sweep(rhs, x, omega=omega)
        if stop == "update":
            upd = float(np.linalg.norm(x - prev))      # Eq. (26)
            if upd < mu:                                # Eq. (27)
                break
        elif it % residual_every == 0 or it == maxiter:
            xo = x[inv]
            res = residual(xo)
            if callback is not None:
                callback(it, res)
            if res < tol or (stalled is not None and stalled(res, xo)):
                break
    x = x[inv]
    res = residual(x)
    return x, it, res, upd
