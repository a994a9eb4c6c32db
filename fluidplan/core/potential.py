"""The fluid model's velocity potential: set up the sources, solve, keep the field.

Seed §1: ``Δφ = -f`` with ``f = +b`` at sources, ``-b`` at sinks (Eq. 5-7),
zero flux on every wall (Eq. 8), rates summing to zero (Eq. 1-2).  Two source
models (DESIGN-NOTES §3):

``point``
    The seed's sources: the given ``sources``, or by default the starts of the
    robots, sharing the sink's drain equally.
``distributed``
    Every free cell of the sink's region emits ``b / |F|`` and the sink drains
    ``b``.  Eq. (2) holds, every cell has a real flux toward the sink (the flux
    through a cut is the free area behind it), and no water is stagnant, so a
    single solve serves starts anywhere.

Only regions that hold a sink are solved; other cells get NaN.  The constant
of each solved region is fixed by ``φ = 0`` at its strongest sink, so ``φ >= 0``
and ``|φ(P)|`` (FDC's Eq. (22)) is the potential drop from ``P`` to the goal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError
from .grid import Frame, OccupancyGrid
from .problem import Endpoint, Problem, Robot, SolverOptions, check_balance

__all__ = ["Potential", "SourceTerm", "solve_potential", "source_term", "CONSTANT_RULE",
           "estimate_solve_bytes"]

CONSTANT_RULE = "phi = 0 at the strongest sink of each solved region"

#: Peak memory of a solve, fitted to measured peak RSS (512^2 to 4096^2 mazes, open
#: maps and sparse combs): about 70 MiB + 45 B per cell + 250-306 B per free cell.
#: The constants below over-estimate every measurement by 1.2x to 1.4x.
BASE_BYTES = 100 * 2**20
BYTES_PER_FREE_CELL = 350
BYTES_PER_CELL = 50
#: The sparse LU of ``--solver direct`` fills in: measured 0.7-2.2 KB per free cell.
DIRECT_BYTES_PER_FREE_CELL = 2600


def estimate_solve_bytes(shape: tuple[int, int], n_free: int, method: str = "multigrid") -> int:
    """Peak memory of a solve: graph, multigrid hierarchy, vectors and outputs."""
    per_free = DIRECT_BYTES_PER_FREE_CELL if method == "direct" else BYTES_PER_FREE_CELL
    return int(BASE_BYTES + per_free * n_free + BYTES_PER_CELL * shape[0] * shape[1])


@dataclass(frozen=True, eq=False)
class Potential:
    """A solved potential: ``phi`` on the solved cells of ``grid``, NaN elsewhere."""

    phi: np.ndarray
    grid: OccupancyGrid
    frame: Frame
    sinks: tuple[Endpoint, ...]
    sources: tuple[Endpoint, ...] = ()
    source_model: str = "distributed"
    info: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        return self.grid.shape

    @property
    def solved(self) -> np.ndarray:
        """Cells with a potential: the free cells of the regions holding a sink."""
        return np.isfinite(self.phi)

    @property
    def goal_cells(self) -> list[tuple[int, int]]:
        return [s.cell for s in self.sinks]


def _region_sinks(grid: OccupancyGrid, sinks) -> dict[int, list[Endpoint]]:
    by_region: dict[int, list[Endpoint]] = {}
    for s in sinks:
        lab = grid.region_of(s.cell)
        if lab == 0:
            raise ModelError("a sink lies on an obstacle or off the map", key="goal",
                             value=[s.x, s.y])
        by_region.setdefault(lab, []).append(s)
    return by_region


@dataclass(frozen=True, eq=False)
class SourceTerm:
    """The source term ``f`` of Eq. (7) on the grid, and where it comes from.

    ``f`` is ``H x W`` (0 off the solved regions); ``sources`` the point sources
    used (none for the distributed model); ``by_region`` maps each solved region
    label to its sinks.
    """

    f: np.ndarray
    sources: tuple[Endpoint, ...]
    by_region: dict[int, list[Endpoint]]


def source_term(problem: Problem) -> SourceTerm:
    """The source term of ``problem``: sinks, and sources by its source model (Eq. 5-7)."""
    grid = problem.grid
    labels = grid.regions
    by_region = _region_sinks(grid, problem.sinks)
    f = np.zeros(grid.shape, dtype=np.float64)
    sources: list[Endpoint] = []
    if problem.source_model == "distributed":
        for lab, sinks in by_region.items():
            mask = labels == lab
            drain = math.fsum(-s.rate for s in sinks)
            f[mask] += drain / float(mask.sum())     # b / |F| per cell
    else:
        if problem.sources:
            sources = list(problem.sources)
            check_balance(sources, problem.sinks)
            for s in sources:
                lab = grid.region_of(s.cell)
                if lab not in by_region:
                    raise ModelError("a source lies in a free region that holds no sink; "
                                     "its fluid could not flow anywhere (Eq. 2 per region)",
                                     key="sources", value=[s.x, s.y])
            for lab, sinks in by_region.items():
                got = math.fsum(s.rate for s in sources if grid.region_of(s.cell) == lab)
                want = math.fsum(-s.rate for s in sinks)
                if abs(got - want) > 1e-9 * max(abs(want), 1.0):
                    raise ModelError(f"in the free region of the sink, sources give {got:g} "
                                     f"but sinks take {want:g} (Eq. 2 must hold per region)",
                                     key="sources")
        else:
            for lab, sinks in by_region.items():
                starts = [r for r in problem.robots if grid.region_of(r.cell) == lab]
                starts = _unique_cells(starts)
                if not starts:
                    raise ModelError("the point model needs a source in the goal's free "
                                     "region: give 'sources', or robots/starts that can "
                                     "reach the goal, or use source_model: distributed",
                                     key="source_model", value="point")
                drain = math.fsum(-s.rate for s in sinks)
                for r in starts:
                    sources.append(Endpoint(r.x, r.y, drain / len(starts)))
        for s in sources:
            f[s.cell] += s.rate
    for s in problem.sinks:
        f[s.cell] += s.rate
    return SourceTerm(f, tuple(sources), by_region)


def _unique_cells(robots: list[Robot]) -> list[Robot]:
    seen = set()
    out = []
    for r in robots:
        if r.cell not in seen:
            seen.add(r.cell)
            out.append(r)
    return out


def solve_potential(problem: Problem, *, solver: SolverOptions | None = None,
                    callback=None) -> Potential:
    """Solve the fluid model of ``problem`` (seed §1, §6)."""
    t0 = time.perf_counter()
    grid = problem.grid
    opts = solver or problem.solver
    term = source_term(problem)
    f, sources, by_region = term.f, term.sources, term.by_region
    labels = grid.regions
    phi = np.full(grid.shape, np.nan)
    # the solvers (and scipy.sparse.linalg) load only when a solve happens: planning
    # from a saved potential does not need them
    from .solvers import solve_system

    infos: list = []
    for lab, sinks in sorted(by_region.items()):
        g = grid.graph.subgraph(grid.graph.gather(labels) == lab)
        fr = g.gather(f)
        strongest = min(sinks, key=lambda s: s.rate).cell
        x, info = solve_system(g.rows, g.cols, g.edges, fr, opts, grid_shape=grid.shape,
                               pin=int(g.index[strongest]), callback=callback)
        phi[g.rows, g.cols] = x
        infos.append(info)
    total = time.perf_counter() - t0
    main = infos[0]
    info = {
        "solver": main.solver if len(infos) == 1 else ",".join(i.solver for i in infos),
        "requested": opts.method,
        "iterations": int(max(i.iterations for i in infos)),
        "residual": float(max(i.residual for i in infos)),
        "residual_floor": float(max(i.residual_floor for i in infos)),
        "converged_by": ",".join(sorted({i.converged_by for i in infos})),
        "tol": opts.tol,
        "stop": opts.stop,
        "mu": opts.mu,
        "update_norm": main.as_dict()["update_norm"],
        "seconds": total,
        "regions": [{"label": int(lab), "cells": int((labels == lab).sum()),
                     **i.as_dict()} for lab, i in zip(sorted(by_region), infos, strict=True)],
        "constant": CONSTANT_RULE,
    }
    return Potential(phi=phi, grid=grid, frame=problem.frame, sinks=tuple(problem.sinks),
                     sources=sources, source_model=problem.source_model, info=info)
