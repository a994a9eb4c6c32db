"""The seed's MAM (§6, Table I): four grids, V-cycles, three sweeps on each.

"MAM contains four levels (Ωh, Ω2h, Ω4h and Ω8h) ... processed in the
following order: Ω2h, Ω4h, Ω8h, Ω4h, Ω2h with 3 sweeps each."  On a masked
grid the coarse grids must respect walls (DESIGN-NOTES §2), so:

* a coarse cell is a connected component of the free cells inside a 2 x 2
  block (two corridors sharing a block but no door stay two cells);
* interpolation is the piecewise-constant map *smoothed* by one damped Jacobi
  step (smoothed aggregation, Vaněk et al.): on an open grid it is the
  bilinear-like interpolation of geometric multigrid, and it only ever
  spreads along edges of the free-cell graph, so nothing leaks through a wall;
* coarse operators are Galerkin products ``Pᵀ A P``;
* relaxation is symmetric Gauss-Seidel in a multicolour order (red-black on
  the fine grid), three sweeps down and three up;
* Ω8h is solved exactly.  The seed relaxes its coarser grids "1 to 4 times
  depending on the convergence rate"; relaxing Ω8h only makes the cycle's
  rate depend on M (measured on the Figure 1 room: 0.20, 0.62, 0.88 per cycle
  at M = 64, 128, 256), while the exact solve gives 0.13 at every M
  (``exact_coarse=False`` restores the relaxation).

Used as a plain iteration with the seed's stopping test (Eq. 26-27); the
product's default solver is the K-cycle of :mod:`.multigrid`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..laplacian import edge_laplacian

__all__ = ["MAMHierarchy", "build_mam"]

OMEGA_P = 2.0 / 3.0   # damping of the Jacobi step that smooths the interpolation


def _colors(a: sp.csr_matrix) -> np.ndarray:
    """A proper colouring of the graph of ``a`` (Jones-Plassmann, deterministic)."""
    n = a.shape[0]
    coo = sp.triu(a, k=1).tocoo()
    i, j = coo.row, coo.col
    prio = (np.arange(n, dtype=np.uint64) * np.uint64(2654435761)) % np.uint64(4294967291)
    color = np.full(n, -1, dtype=np.int64)
    c = 0
    while (color < 0).any():
        un = color < 0
        win = un.copy()
        both = un[i] & un[j]
        ei, ej = i[both], j[both]
        win[np.where(prio[ei] < prio[ej], ei, ej)] = False
        color[win] = c
        c += 1
    return color


@dataclass(eq=False)
class _Level:
    a: sp.csr_matrix
    diag: np.ndarray
    blocks: list            # per colour: (index array, row slab of a)
    p: sp.csr_matrix | None = None
    r: sp.csr_matrix | None = None

    def sweep(self, b: np.ndarray, x: np.ndarray, reverse: bool = False) -> None:
        order = reversed(self.blocks) if reverse else self.blocks
        for idx, slab in order:
            # x_i <- x_i + (b_i - (A x)_i) / a_ii, one colour (no coupling inside it)
            x[idx] += (b[idx] - slab @ x) / self.diag[idx]


def _level(a: sp.csr_matrix, color: np.ndarray | None = None) -> _Level:
    a = a.tocsr()
    diag = a.diagonal().copy()
    diag[diag == 0] = 1.0
    if color is None:
        color = _colors(a)
    blocks = []
    for c in range(int(color.max()) + 1):
        idx = np.flatnonzero(color == c)
        blocks.append((idx, a[idx]))
    return _Level(a=a, diag=diag, blocks=blocks)


def _tentative(rows, cols, a: sp.csr_matrix) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """Aggregates: connected components inside 2 x 2 blocks; returns P_tent and coarse cells."""
    n = rows.size
    key = (rows // 2) * (int(cols.max()) // 2 + 1) + cols // 2
    coo = a.tocoo()
    off = (coo.row != coo.col) & (key[coo.row] == key[coo.col])
    g = sp.csr_matrix((np.ones(int(off.sum())), (coo.row[off], coo.col[off])), shape=(n, n))
    nc, agg = connected_components(g, directed=False)
    pt = sp.csr_matrix((np.ones(n), (np.arange(n), agg)), shape=(n, nc))
    crow = np.zeros(nc, dtype=np.int64)
    ccol = np.zeros(nc, dtype=np.int64)
    crow[agg] = rows // 2
    ccol[agg] = cols // 2
    return pt, crow, ccol


@dataclass(eq=False)
class MAMHierarchy:
    levels: list
    sweeps: int = 3
    coarse_lu: object = None      # exact solve of Ω8h (node 0 pinned), or None to relax it

    def cycle(self, b: np.ndarray, x: np.ndarray, k: int = 0) -> np.ndarray:
        """One V-cycle h -> 2h -> 4h -> 8h -> 4h -> 2h -> h from ``x`` (returns new x)."""
        lv = self.levels[k]
        for _ in range(self.sweeps):
            lv.sweep(b, x)
        if k + 1 < len(self.levels):
            r = b - lv.a @ x
            rc = lv.r @ r
            ec = self.cycle(rc, np.zeros(rc.size), k + 1)
            x += lv.p @ ec
            for _ in range(self.sweeps):
                lv.sweep(b, x, reverse=True)
        elif self.coarse_lu is not None:
            x[:] = 0.0
            x[1:] = self.coarse_lu.solve(b[1:])
        else:
            for _ in range(self.sweeps):     # relax the coarsest grid, too
                lv.sweep(b, x, reverse=True)
        return x


def build_mam(rows: np.ndarray, cols: np.ndarray, edges: np.ndarray, *, levels: int = 4,
              sweeps: int = 3, exact_coarse: bool = True) -> MAMHierarchy:
    """The seed's multigrid on the 4-connected free-cell graph ``(rows, cols, edges)``."""
    n = int(rows.size)
    a = edge_laplacian(n, edges[:, 0], edges[:, 1])
    out = [_level(a, ((rows + cols) & 1).astype(np.int64))]   # red-black on the fine grid
    r, c = rows.astype(np.int64), cols.astype(np.int64)
    while len(out) < levels and a.shape[0] > 4:
        pt, r, c = _tentative(r, c, a)
        dinv = sp.diags(1.0 / out[-1].diag)
        p = (pt - OMEGA_P * (dinv @ (a @ pt))).tocsr()     # smoothed aggregation
        ac = (p.T @ a @ p).tocsr()                         # Galerkin
        ac.eliminate_zeros()
        out[-1].p = p
        out[-1].r = p.T.tocsr()
        a = ac
        out.append(_level(a))
    lu = None
    if exact_coarse and len(out) > 1 and a.shape[0] > 1:
        from scipy.sparse.linalg import splu

        lu = splu(a[1:, 1:].tocsc())
    return MAMHierarchy(levels=out, sweeps=sweeps, coarse_lu=lu)
