"""Multigrid for the Neumann-Poisson problem on a masked grid (seed §6, MAM).

The seed's MAM visits four grids ``h -> 2h -> 4h -> 8h -> 4h -> 2h -> h`` with
three relaxation sweeps on each.  On a *masked* grid a coarse cell must not
let fluid through a wall that its children do not (DESIGN-NOTES §2), so the
hierarchy here is built from the free-cell graph itself:

* **Aggregation levels.**  The cells of each ``2 x 2`` block (of the level's
  block lattice) are split into their connected components *inside the
  block*; each component becomes one coarse node.  The coarse operator is the
  Galerkin product ``Pᵀ A P`` with piecewise-constant ``P``, which for a graph
  Laplacian is again a graph Laplacian whose edge weight between two
  aggregates is the number of fine faces between them ("conductance
  coarsening").  Two corridors that share a block but not a door stay two
  nodes, so no flux leaks through thin walls.
* **Elimination levels** (beyond the seed, after Livne & Brandt's LAMG).
  Nodes of degree 1 or 2 (dead-end tips and the cells of 1-wide corridors)
  are eliminated exactly, an independent set at a time: the Schur complement
  of a Laplacian is a Laplacian, a degree-2 node becomes one edge of series
  conductance ``w1 w2 / (w1 + w2)``.  This is what keeps mazes, whose
  corridors are long chains, as easy as open maps.
* **Smoothing** is symmetric multicolour Gauss-Seidel (red-black on the fine
  grid and wherever the block lattice still 2-colours the graph).
* **Cycles.**  ``V`` as in the seed; ``K`` (Notay's K-cycle: two steps of
  flexible CG on each coarse level that coarsens fast enough) as the robust
  default.  The hierarchy is a preconditioner for flexible CG
  (:func:`fcg`), or runs as plain cycles for Table I.

Everything is vectorised with numpy/scipy.sparse; nothing loops in Python over
cells.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

__all__ = ["Hierarchy", "build_hierarchy", "fcg"]

#: A level is solved directly once it has at most this many nodes.
COARSE_SIZE = 600
#: Eliminate low-degree nodes while they are at least this fraction of a level.
ELIMINATE_MIN_FRACTION = 0.2
#: Use the K-cycle on a level when it is at least this many times smaller than
#: the previous smoothing level (keeps the work of a cycle O(n)).
KCYCLE_MIN_RATIO = 2.8
AGG_SHIFT = 1


def _prio(n: int) -> np.ndarray:
    """A fixed pseudo-random priority per node (deterministic, no RNG state)."""
    i = np.arange(n, dtype=np.uint64)
    return (i * np.uint64(2654435761) + np.uint64(12345)) % np.uint64(4294967291)


def _laplacian(n, a, b, w, d):
    """``L = D - W`` from an edge list, as CSR."""
    idx = np.arange(n)
    return sp.csr_matrix((np.concatenate([-w, -w, d]),
                          (np.concatenate([a, b, idx]), np.concatenate([b, a, idx]))),
                         shape=(n, n))


def _coloring(n, a, b, br, bc) -> np.ndarray:
    """A proper colouring: block-lattice parity if it works, else Jones-Plassmann."""
    if br is not None:
        parity = ((br + bc) & 1).astype(np.int32)
        if a.size == 0 or np.all(parity[a] != parity[b]):
            return parity
    color = np.full(n, -1, dtype=np.int32)
    prio = _prio(n)
    c = 0
    while True:
        un = color < 0
        if not un.any():
            return color
        win = un.copy()
        both = un[a] & un[b]
        ea, eb = a[both], b[both]
        lose = np.where(prio[ea] < prio[eb], ea, eb)
        win[lose] = False
        color[win] = c
        c += 1


@dataclass(eq=False)
class _Smooth:
    """A level with multicolour Gauss-Seidel; nodes are sorted by colour."""

    n: int
    d: np.ndarray
    invd: np.ndarray
    bounds: np.ndarray          # colour k occupies [bounds[k], bounds[k+1])
    slabs: list                 # row blocks, per colour, of the off-diagonal weights W
    agg: np.ndarray | None = None   # node -> next-level node (aggregation)
    kcycle: bool = False

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """``A x = d x - W x``."""
        y = self.d * x
        for k, slab in enumerate(self.slabs):
            y[self.bounds[k]:self.bounds[k + 1]] -= slab @ x
        return y

    def sweep(self, b: np.ndarray, x: np.ndarray, reverse: bool = False,
              omega: float = 1.0) -> None:
        """One Gauss-Seidel (SOR if ``omega != 1``) sweep over the colours, in place."""
        ncol = len(self.slabs)
        order = range(ncol - 1, -1, -1) if reverse else range(ncol)
        for k in order:
            lo, hi = self.bounds[k], self.bounds[k + 1]
            new = (b[lo:hi] + self.slabs[k] @ x) * self.invd[lo:hi]
            if omega == 1.0:
                x[lo:hi] = new
            else:
                x[lo:hi] += omega * (new - x[lo:hi])

    def sweep_from_zero(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A forward sweep from ``x = 0``; returns ``(x, b - A x)``.

        The first colour needs no product, and the residual of the last colour
        is exactly zero after its own update, so it is never computed: on a
        red-black level the residual costs half a product.
        """
        x = np.zeros(self.n)
        r = np.zeros(self.n)
        bounds = self.bounds
        lo, hi = bounds[0], bounds[1]
        np.multiply(b[lo:hi], self.invd[lo:hi], out=x[lo:hi])
        ncol = len(self.slabs)
        for k in range(1, ncol):
            lo, hi = bounds[k], bounds[k + 1]
            t = self.slabs[k] @ x
            t += b[lo:hi]
            np.multiply(t, self.invd[lo:hi], out=x[lo:hi])
        for k in range(ncol - 1):
            lo, hi = bounds[k], bounds[k + 1]
            t = self.slabs[k] @ x
            t += b[lo:hi]
            t -= self.d[lo:hi] * x[lo:hi]
            r[lo:hi] = t
        return x, r


@dataclass(eq=False)
class _Eliminate:
    """An exact elimination of an independent set F of degree-1/2 nodes."""

    n: int
    keep: np.ndarray        # kept nodes (their order is the next level's numbering)
    elim: np.ndarray        # eliminated nodes
    nbr: np.ndarray         # (|F|, 2) next-level neighbours of each F node (dup. for degree 1)
    wt: np.ndarray          # (|F|, 2) weights (0 for the padding of degree-1 nodes)
    invd: np.ndarray        # 1 / d_f
    n_next: int = 0

    def restrict(self, b: np.ndarray) -> np.ndarray:
        """Right-hand side of the Schur complement: b_C + A_CF D_FF⁻¹ b_F (signs of L)."""
        bc = b[self.keep].copy()
        bf = b[self.elim] * self.invd
        bc += np.bincount(self.nbr[:, 0], weights=self.wt[:, 0] * bf, minlength=self.n_next)
        bc += np.bincount(self.nbr[:, 1], weights=self.wt[:, 1] * bf, minlength=self.n_next)
        return bc

    def prolong(self, b: np.ndarray, xc: np.ndarray) -> np.ndarray:
        """Back-substitution: x_F = D_FF⁻¹ (b_F + W_FC x_C)."""
        x = np.empty(self.n)
        x[self.keep] = xc
        x[self.elim] = (b[self.elim] + self.wt[:, 0] * xc[self.nbr[:, 0]]
                        + self.wt[:, 1] * xc[self.nbr[:, 1]]) * self.invd
        return x


@dataclass(eq=False)
class _Direct:
    """The coarsest level: a sparse LU of the Laplacian with node 0 pinned."""

    n: int
    lu: object = None
    L: sp.csr_matrix | None = None

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.zeros(self.n)
        if self.n > 1:
            x[1:] = self.lu.solve(b[1:])
        return x

    def matvec(self, x: np.ndarray) -> np.ndarray:
        return self.L @ x


@dataclass(eq=False)
class Hierarchy:
    """A multigrid hierarchy for the graph Laplacian of one connected region.

    ``perm`` maps the caller's node order to the fine level's (colour-sorted)
    order: ``fine = user[perm]``.
    """

    levels: list
    perm: np.ndarray
    inv_perm: np.ndarray
    cycle: str = "K"
    sweeps: int = 1
    coarse_sweeps: int | None = None   # the seed's schedule relaxes the coarsest level
    info: dict = field(default_factory=dict)
    A0: sp.csr_matrix | None = None    # the fine operator, when level 0 cannot apply it

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """The fine operator ``A x`` (in fine-level order)."""
        if self.A0 is not None:
            return self.A0 @ x
        return self.levels[0].matvec(x)

    @property
    def fine(self):
        return self.levels[0]

    def to_fine(self, v: np.ndarray) -> np.ndarray:
        return v[self.perm]

    def from_fine(self, v: np.ndarray) -> np.ndarray:
        return v[self.inv_perm]

    # -- one preconditioner application -----------------------------------------
    def apply(self, b: np.ndarray) -> np.ndarray:
        """Approximate ``A⁻¹ b`` with one cycle from a zero guess (fine-level order)."""
        return self._cycle(0, b)

    def _visit(self, k: int, b: np.ndarray) -> np.ndarray:
        lv = self.levels[k]
        if isinstance(lv, _Smooth) and lv.kcycle and self.cycle == "K":
            return self._kcycle(k, b)
        if isinstance(lv, _Smooth) and self.cycle == "W":
            x = self._cycle(k, b)
            return x + self._cycle(k, b - lv.matvec(x))
        return self._cycle(k, b)

    def _cycle(self, k: int, b: np.ndarray) -> np.ndarray:
        lv = self.levels[k]
        if isinstance(lv, _Direct):
            return lv.solve(b)
        if isinstance(lv, _Eliminate):
            return lv.prolong(b, self._visit(k + 1, lv.restrict(b)))
        if lv.agg is None:  # the seed's schedule: relax the coarsest grid instead of solving
            x, _ = lv.sweep_from_zero(b)
            for _ in range(1, self.coarse_sweeps or 1):
                lv.sweep(b, x)
            lv.sweep(b, x, reverse=True)
            return x
        x, r = lv.sweep_from_zero(b)
        if self.sweeps > 1:
            for _ in range(1, self.sweeps):
                lv.sweep(b, x)
            r = b - lv.matvec(x)
        rc = np.bincount(lv.agg, weights=r, minlength=_size(self.levels[k + 1]))
        x += self._visit(k + 1, rc)[lv.agg]
        for _ in range(self.sweeps):
            lv.sweep(b, x, reverse=True)
        return x

    def _kcycle(self, k: int, r: np.ndarray, t: float = 0.25) -> np.ndarray:
        """Two steps of flexible CG on level ``k`` (Notay 2008), the K-cycle."""
        lv = self.levels[k]
        c1 = self._cycle(k, r)
        v1 = lv.matvec(c1)
        rho1 = float(c1 @ v1)
        a1 = float(c1 @ r)
        if rho1 <= 0.0:
            return c1
        r2 = r - (a1 / rho1) * v1
        if np.linalg.norm(r2) <= t * np.linalg.norm(r):
            return (a1 / rho1) * c1
        c2 = self._cycle(k, r2)
        v2 = lv.matvec(c2)
        g = float(c2 @ v1)
        rho2 = float(c2 @ v2) - g * g / rho1
        a2 = float(c2 @ r2)
        if rho2 <= 0.0:
            return (a1 / rho1) * c1
        return (a1 / rho1 - g * a2 / (rho1 * rho2)) * c1 + (a2 / rho2) * c2


def _size(lv) -> int:
    return lv.n


def _smooth_level(n, a, b, w, br, bc):
    """A smoothing level from an edge list; returns (level, order) with nodes colour-sorted."""
    color = _coloring(n, a, b, br, bc)
    order = np.argsort(color, kind="stable")
    inv = np.empty(n, dtype=np.int64)
    inv[order] = np.arange(n)
    a, b = inv[a], inv[b]
    counts = np.bincount(color, minlength=int(color.max()) + 1 if n else 1)
    bounds = np.concatenate([[0], np.cumsum(counts)])
    d = np.bincount(a, weights=w, minlength=n) + np.bincount(b, weights=w, minlength=n)
    W = sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
                      shape=(n, n))
    W.sort_indices()
    slabs = [W[bounds[k]:bounds[k + 1]] for k in range(len(counts))]
    del W
    invd = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    lv = _Smooth(n=n, d=d, invd=invd, bounds=bounds, slabs=slabs)
    return lv, order, inv, a, b


def _eliminate(n, a, b, w):
    """Pick an independent set of degree-1/2 nodes and form the Schur complement.

    Returns ``None`` when too few nodes qualify, else (level, a', b', w', keep).
    """
    cnt = np.bincount(a, minlength=n) + np.bincount(b, minlength=n)
    cand = (cnt >= 1) & (cnt <= 2)
    if n <= 2 or cand.sum() < ELIMINATE_MIN_FRACTION * n:
        return None
    prio = _prio(n)
    sel = cand.copy()
    both = cand[a] & cand[b]
    ea, eb = a[both], b[both]
    sel[np.where(prio[ea] < prio[eb], ea, eb)] = False
    nsel = int(sel.sum())
    if nsel < ELIMINATE_MIN_FRACTION * n or nsel >= n - 1:
        return None
    keep = np.flatnonzero(~sel)
    elim = np.flatnonzero(sel)
    newid = np.full(n, -1, dtype=np.int64)
    newid[keep] = np.arange(keep.size)
    fid = np.full(n, -1, dtype=np.int64)
    fid[elim] = np.arange(elim.size)
    # incident edges of F nodes (an edge has at most one endpoint in F)
    ia, ib = sel[a], sel[b]
    f_node = np.concatenate([a[ia], b[ib]])
    other = np.concatenate([b[ia], a[ib]])
    f_w = np.concatenate([w[ia], w[ib]])
    o = np.argsort(fid[f_node], kind="stable")
    f_node, other, f_w = fid[f_node[o]], newid[other[o]], f_w[o]
    start = np.searchsorted(f_node, np.arange(elim.size))
    deg = np.bincount(f_node, minlength=elim.size)
    nbr = np.empty((elim.size, 2), dtype=np.int64)
    wt = np.zeros((elim.size, 2))
    nbr[:, 0] = other[start]
    wt[:, 0] = f_w[start]
    two = deg == 2
    nbr[:, 1] = nbr[:, 0]
    nbr[two, 1] = other[start[two] + 1]
    wt[two, 1] = f_w[start[two] + 1]
    dsum = wt.sum(axis=1)
    lv = _Eliminate(n=n, keep=keep, elim=elim, nbr=nbr, wt=wt, invd=1.0 / dsum,
                    n_next=keep.size)
    # the remaining graph: untouched edges plus one series edge per degree-2 node
    rest = ~(ia | ib)
    fa, fb = nbr[two, 0], nbr[two, 1]
    fw = wt[two, 0] * wt[two, 1] / dsum[two]
    a2 = np.concatenate([newid[a[rest]], fa])
    b2 = np.concatenate([newid[b[rest]], fb])
    w2 = np.concatenate([w[rest], fw])
    a2, b2, w2 = _merge_edges(keep.size, a2, b2, w2)
    return lv, a2, b2, w2, keep


def _merge_edges(n, a, b, w):
    """Sum parallel edges and drop self-loops; returns edges with a < b."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    ok = lo != hi
    m = sp.coo_matrix((w[ok], (lo[ok], hi[ok])), shape=(n, n)).tocsr()
    m = m.tocoo()
    return m.row.astype(np.int64), m.col.astype(np.int64), m.data.astype(np.float64)


def _aggregate(n, a, b, w, br, bc):
    """Connected components inside each 2 x 2 block of the block lattice."""
    cbr, cbc = br >> AGG_SHIFT, bc >> AGG_SHIFT
    width = int(cbc.max()) + 1 if n else 1
    key = cbr * width + cbc
    intra = key[a] == key[b]
    g = sp.csr_matrix((np.ones(int(intra.sum())), (a[intra], b[intra])), shape=(n, n))
    nc, agg = connected_components(g, directed=False)
    agg = agg.astype(np.int64)
    nbr_ = np.empty(nc, dtype=np.int64)
    nbc_ = np.empty(nc, dtype=np.int64)
    nbr_[agg] = cbr
    nbc_[agg] = cbc
    inter = ~intra
    a2, b2, w2 = _merge_edges(nc, agg[a[inter]], agg[b[inter]], w[inter])
    return nc, agg, a2, b2, w2, nbr_, nbc_


def build_hierarchy(rows: np.ndarray, cols: np.ndarray, edges: np.ndarray, *,
                    max_levels: int | None = None, eliminate: bool = True,
                    coarse_size: int = COARSE_SIZE, cycle: str = "K", sweeps: int = 1,
                    coarse_sweeps: int | None = None) -> Hierarchy:
    """Build the hierarchy for the graph with node cells ``(rows, cols)`` and ``edges``.

    ``max_levels`` counts smoothing (grid) levels, as the seed's "four levels"
    do; with ``coarse_sweeps`` set, the last one is relaxed rather than solved
    (the seed's schedule).  The graph must be connected.
    """
    n = int(rows.size)
    a = edges[:, 0].astype(np.int64)
    b = edges[:, 1].astype(np.int64)
    w = np.ones(a.size)
    a0, b0 = a, b
    br = rows.astype(np.int64)
    bc = cols.astype(np.int64)
    levels: list = []
    # the level whose map into the next level must follow that level's colour sort
    pending = None
    perm = None
    smooth_sizes: list[int] = []
    n_smooth = 0
    while True:
        last_grid = max_levels is not None and n_smooth + 1 >= max_levels
        if n <= coarse_size and coarse_sweeps is None or (n <= 1):
            L = _laplacian(n, a, b, w, np.bincount(a, weights=w, minlength=n)
                           + np.bincount(b, weights=w, minlength=n))
            lu = splu(L[1:, 1:].tocsc()) if n > 1 else None
            levels.append(_Direct(n=n, lu=lu, L=L))
            break
        if eliminate and not last_grid:
            res = _eliminate(n, a, b, w)
            if res is not None:
                lv, a, b, w, keep = res
                if perm is None:
                    perm = np.arange(n)
                levels.append(lv)
                pending = lv
                br, bc = br[keep], bc[keep]
                n = keep.size
                continue
        lv, order, inv, a, b = _smooth_level(n, a, b, w, br, bc)
        if perm is None:
            perm = order
        _renumber_next(pending, order, inv)
        br, bc = br[order], bc[order]
        if smooth_sizes and n * KCYCLE_MIN_RATIO <= smooth_sizes[-1]:
            lv.kcycle = True
        smooth_sizes.append(n)
        n_smooth += 1
        levels.append(lv)
        if last_grid or n <= 1:
            if coarse_sweeps is None:
                # solve the last grid directly
                levels.pop()
                L = _laplacian(n, a, b, w, lv.d)
                lu = splu(L[1:, 1:].tocsc()) if n > 1 else None
                levels.append(_Direct(n=n, lu=lu, L=L))
            break
        nc, agg, a, b, w, br, bc = _aggregate(n, a, b, w, br, bc)
        lv.agg = agg
        pending = lv
        if nc >= n:  # cannot coarsen (should not happen on a connected graph)
            lv.agg = None
            levels.pop()
            L = _laplacian(n, a, b, w, lv.d)
            break
        n = nc
    if perm is None:
        perm = np.arange(int(rows.size))
    inv_perm = np.empty_like(perm)
    inv_perm[perm] = np.arange(perm.size)
    h = Hierarchy(levels=levels, perm=perm, inv_perm=inv_perm, cycle=cycle, sweeps=sweeps,
                  coarse_sweeps=coarse_sweeps)
    if not isinstance(levels[0], _Smooth):
        n0 = int(rows.size)
        pa, pb = inv_perm[a0], inv_perm[b0]
        ones = np.ones(pa.size)
        h.A0 = _laplacian(n0, pa, pb, ones, np.bincount(pa, minlength=n0).astype(float)
                          + np.bincount(pb, minlength=n0))
    h.info = {
        "levels": len(levels),
        "sizes": [_size(lv) for lv in levels],
        "kinds": [type(lv).__name__.strip("_").lower() for lv in levels],
        "grids": n_smooth,
    }
    return h


def _renumber_next(lv, order, inv) -> None:
    """The level after ``lv`` sorted its nodes (``new = old[order]``): follow suit."""
    if isinstance(lv, _Smooth):
        lv.agg = inv[lv.agg]
    elif isinstance(lv, _Eliminate):
        lv.keep = lv.keep[order]
        lv.nbr = inv[lv.nbr]


def fcg(matvec, b: np.ndarray, precond, *, tol: float, maxiter: int, x0=None,
        callback=None, project: bool = True):
    """Flexible CG (Notay's FCG(1)) for a consistent singular SPD system.

    ``project`` removes the mean of the residual each step: the system's null
    space is the constants, and round-off must not push the residual there.
    Returns ``(x, iterations, relative residual history)``.
    """
    x = np.zeros_like(b) if x0 is None else x0.copy()
    r = b - matvec(x) if x0 is not None else b.copy()
    if project:
        r -= r.mean()
    nb = float(np.linalg.norm(b))
    if nb == 0.0:
        return x, 0, [0.0]
    hist = [float(np.linalg.norm(r)) / nb]
    if hist[0] < tol:
        return x, 0, hist
    p_prev = q_prev = None
    pq_prev = 1.0
    it = 0
    for it in range(1, maxiter + 1):
        z = precond(r)
        if p_prev is not None:
            p = z - (float(z @ q_prev) / pq_prev) * p_prev
        else:
            p = z
        q = matvec(p)
        pq = float(p @ q)
        if not pq > 0.0:
            break
        alpha = float(p @ r) / pq
        x += alpha * p
        r -= alpha * q
        if project:
            r -= r.mean()
        hist.append(float(np.linalg.norm(r)) / nb)
        if callback is not None:
            callback(it, hist[-1])
        if hist[-1] < tol:
            break
        p_prev, q_prev, pq_prev = p, q, pq
    return x, it, hist
