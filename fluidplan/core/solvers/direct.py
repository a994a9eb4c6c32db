"""The reference solver: scipy's sparse LU of ``L`` with one node pinned."""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import spsolve

from ..laplacian import edge_laplacian
from ..problem import SolverOptions
from .interface import RegionGraph, SolveResult

__all__ = ["solve"]


def solve(graph: RegionGraph, f: np.ndarray, options: SolverOptions, *,
          callback=None) -> SolveResult:
    """``L φ = f`` exactly (to rounding), with ``φ = 0`` at node 0.

    The constant of a connected region is free (DESIGN-NOTES §1), so removing
    node 0's row and column leaves a nonsingular system.
    """
    n = f.size
    if n == 1:
        return SolveResult(x=np.zeros(1), iterations=1)
    edges = graph.edges
    L = edge_laplacian(n, edges[:, 0], edges[:, 1]).tocsc()
    x = np.zeros(n)
    try:
        x[1:] = spsolve(L[1:, 1:], f[1:])
    except RuntimeError as exc:     # SuperLU's own allocator failing: out of memory, not a bug
        if "MALLOC" not in str(exc).upper():
            raise
        raise MemoryError(f"the sparse LU factorisation ran out of memory ({exc})") from None
    return SolveResult(x=x, iterations=1)
