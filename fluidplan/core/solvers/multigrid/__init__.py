"""Multigrid for the Neumann-Poisson problem on a masked grid (seed §6, MAM).

The seed's MAM visits four grids ``h -> 2h -> 4h -> 8h -> 4h -> 2h -> h`` with
three relaxation sweeps on each.  On a *masked* grid a coarse cell must not
let fluid through a wall that its children do not (DESIGN-NOTES §2), so this
hierarchy is built from the free-cell graph itself: wall-aware aggregation
and exact elimination of low-degree nodes (:mod:`.coarsen`), multicolour
Gauss-Seidel (:mod:`.levels`), V- or K-cycles fused into a few sparse
products (:mod:`.hierarchy`), as a preconditioner of flexible CG.  The design
and the measurements behind it are in docs/multigrid.md.

``build_hierarchy(rows, cols, edges)`` is the setup (:mod:`.build`);
``Hierarchy.solve(b, tol=..., maxiter=...)`` the solve.
"""

from __future__ import annotations

from .build import build_hierarchy
from .hierarchy import Hierarchy

__all__ = ["build_hierarchy", "Hierarchy"]
