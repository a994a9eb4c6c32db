"""The one interface of every solver.

A solver is a function ``solve(graph, f, options, *, callback=None) -> SolveResult``
(:class:`Solver`) that returns ``φ`` with ``L φ ≈ f`` on one connected region.
It does not grade itself: :func:`.dispatch.solve_system` computes the residual
and the float64 floor of every result from the edge list
(:mod:`.residual`), decides whether it converged, falls back to the next
solver if not, and fixes the free constant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..problem import SolverOptions

__all__ = ["RegionGraph", "SolveResult", "Solver"]


@dataclass(frozen=True, eq=False)
class RegionGraph:
    """The 4-connected free-cell graph of one connected region, as a solver sees it.

    ``rows, cols`` are the cell of each node, ``edges`` an ``(m, 2)`` array of
    node pairs (each edge once), ``shape`` the grid's ``(height, width)`` or
    ``None`` (then the bounding box of the cells stands for it).
    """

    rows: np.ndarray
    cols: np.ndarray
    edges: np.ndarray
    shape: tuple[int, int] | None = None

    @property
    def n(self) -> int:
        return int(self.rows.size)


@dataclass(frozen=True, eq=False)
class SolveResult:
    """What a solver returns.

    ``x`` is ``φ`` per node up to a constant (the dispatcher pins it);
    ``update_norm`` is the seed's ``||φ^{k+1} - φ^k||`` (Eq. 26) at the stop,
    for the solvers that stop on it (``None`` otherwise); ``levels`` describes
    the grids of a multigrid solver (it goes into ``potential.npz``'s meta).
    """

    x: np.ndarray
    iterations: int
    update_norm: float | None = None
    levels: dict | None = None


class Solver(Protocol):
    def __call__(self, graph: RegionGraph, f: np.ndarray, options: SolverOptions, *,
                 callback=None) -> SolveResult: ...
