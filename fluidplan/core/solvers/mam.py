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
* relaxation is Gauss-Seidel, three sweeps down and three (in reverse order)
  up: red-black on the fine grid, lexicographic on the coarse grids, where a
  sweep is one sparse triangular solve ``(D + L) x' = b - U x`` (SuperLU on
  the triangle itself, so no fill and no colouring);
* Ω8h is solved exactly.  The seed relaxes its coarser grids "1 to 4 times
  depending on the convergence rate"; relaxing Ω8h makes the cycle's rate grow
  with M, while the exact solve keeps it fixed (``exact_coarse=False``
  restores the relaxation; the rates: docs/multigrid.md).

Used as a plain iteration with the seed's stopping test (Eq. 26-27)
(:func:`solve`); the product's default solver is the K-cycle of :mod:`.multigrid`.

Cost.  Table I's grids are small, so a call's fixed cost counts as much as its
arithmetic: a coarse sweep is two compiled calls, products go straight to
scipy's ``csr_matvec`` (``y += A x``), and no coarse grid is coloured (the
dense smoothed-aggregation stencils need many colours, i.e. as many calls per
sweep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from ..laplacian import edge_laplacian
from ..problem import SolverOptions
from ._kernels import Csr, entry_rows
from .interface import RegionGraph, SolveResult
from .residual import StallDetector

__all__ = ["MAMHierarchy", "build_mam", "solve", "MAX_ITER", "MU", "LEVELS", "SWEEPS"]

#: Cycles allowed when ``options.max_iter`` is not set.
MAX_ITER = 2000
#: The seed's update threshold when ``options.mu`` is not set.
MU = 1e-3
#: The seed's four grids (``options.levels`` overrides) and three sweeps on each.
LEVELS = 4
SWEEPS = 3

OMEGA_P = 2.0 / 3.0   # damping of the Jacobi step that smooths the interpolation


@dataclass(eq=False)
class _Level:
    """One grid.  Relaxation is Gauss-Seidel: red-black on the fine grid (its nodes
    numbered red first: ``bounds``), lexicographic on the coarse grids (``lu``)."""

    n: int
    neg_a: Csr                 # -A (so that ``r = b; neg_a.addmul(x, r)`` is ``b - A x``)
    invd: np.ndarray
    bounds: np.ndarray | None = None    # red-black: colour k is [bounds[k], bounds[k + 1])
    slabs: list | None = None           # red-black: the rows of -A of each colour
    lu: object = None                   # lexicographic: D + L, factored (no fill)
    neg_upper: Csr | None = None       # lexicographic: -U (strictly upper part)
    neg_lower: Csr | None = None       # lexicographic: -L (strictly lower part)
    p: Csr | None = None       # interpolation from the next level
    r: Csr | None = None       # restriction Pᵀ

    def sweep(self, b: np.ndarray, x: np.ndarray, reverse: bool = False) -> None:
        """One Gauss-Seidel sweep, in place (backward: the reverse order)."""
        if self.lu is None and self.slabs is None:
            raise RuntimeError("this grid is solved exactly, not relaxed")
        if self.lu is not None:
            # forward: (D + L) x' = b - U x;  backward: (D + U) x' = b - L x, D + U = (D + L)ᵀ
            t = b.copy()
            (self.neg_lower if reverse else self.neg_upper).addmul(x, t)
            x[:] = self.lu.solve(t, trans="T" if reverse else "N")
            return
        ncol = len(self.slabs)
        for k in (range(ncol - 1, -1, -1) if reverse else range(ncol)):
            lo, hi = self.bounds[k], self.bounds[k + 1]
            t = b[lo:hi].copy()
            self.slabs[k].addmul(x, t)          # (b - A x) on colour k (no coupling inside)
            t *= self.invd[lo:hi]
            x[lo:hi] += t

    def residual(self, b: np.ndarray, x: np.ndarray) -> np.ndarray:
        r = b.copy()
        self.neg_a.addmul(x, r)
        return r


def _diagonal(a: sp.csr_matrix) -> np.ndarray:
    d = a.diagonal().copy()
    d[d == 0] = 1.0       # an isolated node (a zero row): relax it as if d = 1
    return d


def _red_black_level(a: sp.csr_matrix, red: np.ndarray) -> tuple[_Level, np.ndarray]:
    """The fine grid numbered red first; returns the level and its order."""
    order = np.concatenate([np.flatnonzero(red), np.flatnonzero(~red)])
    a = a[order][:, order].tocsr()
    nr = int(red.sum())
    bounds = np.array([0, nr, a.shape[0]], dtype=np.int64)
    slabs = [Csr.from_scipy(a[:nr], -1.0), Csr.from_scipy(a[nr:], -1.0)]
    return _Level(n=a.shape[0], neg_a=Csr.from_scipy(a, -1.0), invd=1.0 / _diagonal(a),
                  bounds=bounds, slabs=slabs), order


def _lexicographic_level(a: sp.csr_matrix) -> _Level:
    """A coarse grid relaxed in its own node order, a sweep being one triangular solve."""
    n = a.shape[0]
    d = _diagonal(a)
    rows = entry_rows(a.indptr, a.indices.dtype)
    cols, vals = a.indices, a.data
    lo, up = cols < rows, cols > rows
    neg_lower = Csr.from_coo(n, n, rows[lo], cols[lo], -vals[lo])
    neg_upper = Csr.from_coo(n, n, rows[up], cols[up], -vals[up])
    # D + U in CSR is (D + U)ᵀ in CSC, which is D + L because A is symmetric (the Galerkin
    # products are, to rounding: 2e-16 of the entries); SuperLU on the triangle
    # itself, natural order and no pivoting, factors it with no fill
    diag = np.arange(n, dtype=rows.dtype)
    du = Csr.from_coo(n, n, np.concatenate([rows[up], diag]), np.concatenate([cols[up], diag]),
                       np.concatenate([vals[up], d]), merge=True)
    lower = sp.csc_matrix((du.data, du.indices, du.indptr), shape=(n, n))
    lu = splu(lower, permc_spec="NATURAL", diag_pivot_thresh=0.0,
              options={"SymmetricMode": True})
    return _Level(n=n, neg_a=Csr.from_scipy(a, -1.0), invd=1.0 / d, lu=lu, neg_upper=neg_upper,
                  neg_lower=neg_lower)


def _tentative(rows, cols, a: sp.csr_matrix) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """Aggregates: connected components inside 2 x 2 blocks; returns P_tent and coarse cells."""
    n = rows.size
    key = (rows // 2) * (int(cols.max()) // 2 + 1) + cols // 2
    r = entry_rows(a.indptr, a.indices.dtype)
    c = a.indices
    inside = (r != c) & (key[r] == key[c])
    g = Csr.from_coo(n, n, r[inside], c[inside], np.ones(int(inside.sum()))).scipy()
    nc, agg = connected_components(g, directed=False)
    pt = sp.csr_matrix((np.ones(n), agg, np.arange(n + 1)), shape=(n, nc))
    crow = np.zeros(nc, dtype=np.int64)
    ccol = np.zeros(nc, dtype=np.int64)
    crow[agg] = rows // 2
    ccol[agg] = cols // 2
    return pt, crow, ccol


def _smoothed(a: sp.csr_matrix, pt: sp.csr_matrix) -> sp.csr_matrix:
    """``P = (I - ω D⁻¹ A) P_tent``: one damped Jacobi step on the tentative interpolation."""
    ap = (a @ pt).tocsr()
    ap.data *= np.repeat(-OMEGA_P / _diagonal(a), np.diff(ap.indptr))
    return (pt + ap).tocsr()


@dataclass(eq=False)
class MAMHierarchy:
    """The seed's grids, finest first, and the exact solve of the coarsest."""

    levels: list
    perm: np.ndarray              # fine level: the original node of each level-order node
    a: sp.csr_matrix              # the fine operator, original order
    sweeps: int = 3
    coarse_lu: object = None      # exact solve of Ω8h (node 0 pinned), or None to relax it

    @property
    def info(self) -> dict:
        """The grids, as ``potential.npz``'s meta reports them."""
        return {"levels": len(self.levels), "sizes": [lv.n for lv in self.levels],
                "kinds": ["smoothed-aggregation"] * (len(self.levels) - 1)
                + ["direct" if self.coarse_lu is not None else "relaxed"]}

    def cycle(self, b: np.ndarray, x: np.ndarray) -> np.ndarray:
        """One V-cycle h -> 2h -> 4h -> 8h -> 4h -> 2h -> h from ``x`` (returns the new x)."""
        xl = x[self.perm]
        self._cycle(0, b[self.perm], xl)
        out = np.empty_like(xl)
        out[self.perm] = xl
        return out

    def _cycle(self, k: int, b: np.ndarray, x: np.ndarray) -> None:
        lv = self.levels[k]
        if k + 1 == len(self.levels) and self.coarse_lu is not None:
            x[0] = 0.0
            x[1:] = self.coarse_lu.solve(b[1:])
            return
        for _ in range(self.sweeps):
            lv.sweep(b, x)
        if k + 1 < len(self.levels):
            ec = np.zeros(self.levels[k + 1].n)
            self._cycle(k + 1, lv.r.matmul(lv.residual(b, x)), ec)
            lv.p.addmul(ec, x)
        for _ in range(self.sweeps):
            lv.sweep(b, x, reverse=True)


def build_mam(rows: np.ndarray, cols: np.ndarray, edges: np.ndarray, *, levels: int = LEVELS,
              sweeps: int = SWEEPS, exact_coarse: bool = True) -> MAMHierarchy:
    """The seed's multigrid on the 4-connected free-cell graph ``(rows, cols, edges)``."""
    n = int(rows.size)
    a = edge_laplacian(n, edges[:, 0], edges[:, 1])
    mats, ps = [a], []
    r, c = rows.astype(np.int64), cols.astype(np.int64)
    while len(mats) < levels and a.shape[0] > 4:
        pt, r, c = _tentative(r, c, a)
        p = _smoothed(a, pt)                  # smoothed aggregation
        a = (p.T @ (a @ p)).tocsr()           # Galerkin
        a.eliminate_zeros()
        ps.append(p)
        mats.append(a)
    exact = exact_coarse and len(mats) > 1 and mats[-1].shape[0] > 1
    top, order = _red_black_level(mats[0], ((rows + cols) & 1) == 0)
    out = [top] + [_lexicographic_level(m) for m in mats[1:len(mats) - exact]]
    if exact:           # Ω8h is solved, not relaxed
        out.append(_Level(n=mats[-1].shape[0], neg_a=Csr.from_scipy(mats[-1], -1.0),
                          invd=1.0 / _diagonal(mats[-1])))
    for k, p in enumerate(ps):
        pk = (p[order] if k == 0 else p).tocsr()
        out[k].p = Csr.from_scipy(pk)
        out[k].r = Csr.from_scipy(pk.T.tocsr())
    lu = None
    if exact:
        lu = splu(mats[-1][1:, 1:].tocsc())
    return MAMHierarchy(levels=out, perm=order, a=mats[0], sweeps=sweeps, coarse_lu=lu)


def solve(graph: RegionGraph, f: np.ndarray, options: SolverOptions, *,
          callback=None) -> SolveResult:
    """The seed's MAM as a plain iteration: V-cycles from ``φ = 0``.

    With ``options.stop == "update"`` it stops once ``||φ^{k+1} - φ^k|| < µ``
    (Eq. 26-27); otherwise on the relative residual (taken with the fine
    matrix), or once that has stalled at float64's floor.
    """
    h = build_mam(graph.rows, graph.cols, graph.edges, levels=options.levels or LEVELS,
                  sweeps=SWEEPS)
    a = h.a
    by_update = options.stop == "update"
    mu = options.mu or MU
    nf = max(float(np.linalg.norm(f)), 1e-300)
    x = np.zeros_like(f)
    upd = math.inf
    it = 0
    stalled = StallDetector(graph.edges, f)
    for it in range(1, (options.max_iter or MAX_ITER) + 1):
        old = x.copy()
        x = h.cycle(f, x)
        x -= x.mean()        # the constant is free; keep the iteration from drifting
        if by_update:
            upd = float(np.linalg.norm(x - old))      # Eq. (26)
            if upd < mu:                              # Eq. (27)
                break
        else:
            res = float(np.linalg.norm(f - a @ x)) / nf
            if callback is not None:
                callback(it, res)
            if res < options.tol or stalled(res, x):
                break
    return SolveResult(x=x, iterations=it, update_norm=upd if by_update else None,
                       levels=h.info)
