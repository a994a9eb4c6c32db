"""Coarsening: wall-aware aggregation, the lattice shift, and low-degree elimination.

Aggregation (the seed's 2h grids, on a masked grid): the cells of each 2 x 2
block of the level's block lattice are split into their connected components
*inside the block*, and each component becomes one coarse node, so two
corridors that share a block but not a door stay two nodes and no flux leaks
through a thin wall.  With piecewise-constant interpolation the Galerkin
product is again a graph Laplacian whose edge weight between two aggregates is
the number of fine faces between them.

Elimination (after Livne & Brandt's LAMG): nodes of degree 1 or 2 are removed
exactly, an independent set at a time; a degree-2 node becomes one edge of
series conductance ``w1 w2 / (w1 + w2)``.  This keeps mazes, whose corridors
are long chains, as easy as open maps.  See docs/multigrid.md.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import connected_components

from .._kernels import Csr, index_dtype, node_priority
from .levels import EliminationLevel, SmoothingLevel

__all__ = ["eliminate_low_degree", "aggregate", "aggregate_red_black", "is_grid_graph",
           "degree_count", "merge_edges", "block_key", "best_shift", "block_components",
           "cell_blocks"]

#: Eliminate low-degree nodes while they are at least this fraction of a level.
ELIMINATE_MIN_FRACTION = 0.2
#: log2 of a block's side: aggregation works on 2 x 2 blocks of the level's lattice.
AGG_SHIFT = 1
#: Shift the block lattice only if that keeps this much more of the edges inside blocks.
SHIFT_GAIN = 1.05


def eliminate_low_degree(n, a, b, w, cnt=None):
    """Pick an independent set of degree-1/2 nodes and form the Schur complement.

    Returns ``None`` when too few nodes qualify, else
    ``(level, a', b', w', keep, order)`` with ``order`` the level's own
    numbering (kept nodes first).
    """
    if cnt is None:
        cnt = degree_count(n, a, b)
    cand = (cnt >= 1) & (cnt <= 2)
    if n <= 2 or cand.sum() < ELIMINATE_MIN_FRACTION * n:
        return None
    prio = node_priority(n)
    sel = cand.copy()
    both = cand[a] & cand[b]
    ea, eb = a[both], b[both]
    sel[np.where(prio[ea] < prio[eb], ea, eb)] = False
    nsel = int(sel.sum())
    if nsel < ELIMINATE_MIN_FRACTION * n or nsel >= n - 1:
        return None
    it = index_dtype(n)
    keep = np.flatnonzero(~sel).astype(it)
    elim = np.flatnonzero(sel).astype(it)
    nk, nf = keep.size, elim.size
    newid = np.full(n, -1, dtype=it)
    newid[keep] = np.arange(nk, dtype=it)
    fid = np.full(n, -1, dtype=it)
    fid[elim] = np.arange(nf, dtype=it)
    # incident edges of F nodes (an edge has at most one endpoint in F), by F node
    ia, ib = sel[a], sel[b]
    inc = Csr.from_coo(nf, nk, np.concatenate([fid[a[ia]], fid[b[ib]]]),
                       np.concatenate([newid[b[ia]], newid[a[ib]]]),
                       np.concatenate([w[ia], w[ib]]))
    start = inc.indptr[:-1]
    deg = np.diff(inc.indptr)
    nbr = np.empty((nf, 2), dtype=it)
    wt = np.zeros((nf, 2))
    nbr[:, 0] = inc.indices[start]
    wt[:, 0] = inc.data[start]
    two = deg == 2
    nbr[:, 1] = nbr[:, 0]
    nbr[two, 1] = inc.indices[start[two] + 1]
    wt[two, 1] = inc.data[start[two] + 1]
    dsum = wt.sum(axis=1)
    lv = EliminationLevel(n=n, nbr=nbr, wt=wt, invd=1.0 / dsum, n_next=nk)
    # the remaining graph: untouched edges plus one series edge per degree-2 node
    rest = ~(ia | ib)
    fa, fb = nbr[two, 0], nbr[two, 1]
    fw = wt[two, 0] * wt[two, 1] / dsum[two]
    a2 = np.concatenate([newid[a[rest]], fa])
    b2 = np.concatenate([newid[b[rest]], fb])
    w2 = np.concatenate([w[rest], fw])
    a2, b2, w2 = merge_edges(nk, a2, b2, w2)
    # the level's own numbering: kept nodes first (see EliminationLevel)
    return lv, a2, b2, w2, keep, np.concatenate([keep, elim])


def degree_count(n, a, b) -> np.ndarray:
    """The number of neighbours of every node."""
    cnt = np.bincount(a, minlength=n)
    cnt += np.bincount(b, minlength=n)
    return cnt


def merge_edges(n, a, b, w):
    """Sum parallel edges and drop self-loops; returns edges with a < b."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    ok = lo != hi
    if not ok.all():
        lo, hi, w = lo[ok], hi[ok], w[ok]
    m = Csr.from_coo(n, n, lo, hi, w, merge=True)
    return m.rows(), m.indices, m.data


def aggregate(n, a, b, w, br, bc):
    """Connected components inside each 2 x 2 block of the block lattice."""
    nc, agg, nbr_, nbc_ = block_components(n, a, b, br, bc, best_shift(a, b, br, bc))
    a2, b2, w2 = merge_edges(nc, agg[a], agg[b], w)
    return nc, agg, a2, b2, w2, nbr_, nbc_


def block_key(br, bc, shift=(0, 0)):
    """The block of every node on the lattice offset by ``shift``: ``(key, block row,
    block column, number of blocks)``."""
    cbr, cbc = (br + shift[0]) >> AGG_SHIFT, (bc + shift[1]) >> AGG_SHIFT
    width = int(cbc.max()) + 1 if cbc.size else 1
    height = int(cbr.max()) + 1 if cbr.size else 1
    key = cbr.astype(index_dtype(height * width))
    key *= width
    key += cbc
    return key, cbr, cbc, height * width


def best_shift(a, b, br, bc) -> tuple[int, int]:
    """The offset (0 or 1 per axis) of the block lattice that keeps the most edges in blocks.

    A coarse level's blocks should follow the map's own walls.  In a maze with
    3-wide corridors and 1-wide walls (period 4) the ``4 x 4`` cell blocks of
    the second aggregation either hold one maze cell each or straddle a wall
    and split in two; the right offset halves the coarse level (one node per
    maze cell, a tree that elimination then removes) and keeps twice the edges
    inside blocks.  On maps without such a period the offsets hardly differ,
    so the lattice stays put unless an offset keeps :data:`SHIFT_GAIN` times
    the edges of the unshifted one (numbers: docs/multigrid.md).
    """
    if a.size == 0:
        return (0, 0)
    ra, rb_, ca, cb = br[a], br[b], bc[a], bc[b]
    scores = {}
    for sr in (0, 1):
        same_r = ((ra + sr) >> AGG_SHIFT) == ((rb_ + sr) >> AGG_SHIFT)
        for sc in (0, 1):
            same = same_r & (((ca + sc) >> AGG_SHIFT) == ((cb + sc) >> AGG_SHIFT))
            scores[(sr, sc)] = int(np.count_nonzero(same))
    best = max(scores, key=lambda k: (scores[k], k == (0, 0)))
    return best if scores[best] >= SHIFT_GAIN * scores[(0, 0)] else (0, 0)


def block_components(n, a, b, br, bc, shift=(0, 0)):
    """Aggregates: the components of the intra-block edges ``(a, b)``.

    The blocks are those of the lattice offset by ``shift`` (see :func:`best_shift`).
    """
    key, cbr, cbc, _ = block_key(br, bc, shift)
    intra = key[a] == key[b]
    del key
    ia, ib = a[intra], b[intra]
    g = Csr.from_coo(n, n, ia, ib, np.ones(ia.size)).scipy()
    del ia, ib
    nc, agg = connected_components(g, directed=False)
    del g
    agg = agg.astype(index_dtype(n), copy=False)
    nbr_ = np.empty(nc, dtype=cbr.dtype)
    nbc_ = np.empty(nc, dtype=cbc.dtype)
    nbr_[agg] = cbr
    nbc_[agg] = cbc
    return nc, agg, nbr_, nbc_


def cell_blocks(n, br, bc):
    """Aggregates of a level whose nodes are distinct grid cells, from the cells alone.

    The free cells of a 2 x 2 block are connected (through the block) unless
    they are exactly one diagonal pair, which becomes two aggregates: on a
    4-connected grid graph this is :func:`block_components` without a graph
    search.  (Any aggregation gives a valid Galerkin operator, so a graph
    that is not a full grid graph only costs convergence, never correctness.)
    """
    key, cbr, cbc, nblk = block_key(br, bc)
    slot = ((br & 1) << 1) | (bc & 1)                 # 0 (0,0), 1 (0,1), 2 (1,0), 3 (1,1)
    occ = np.bincount(key, weights=np.left_shift(1, slot), minlength=nblk).astype(np.int8)
    present = occ != 0
    cid = np.cumsum(present, dtype=np.int64) - 1
    nmain = int(cid[-1]) + 1 if nblk else 0
    occ_n = occ[key]
    split = ((occ_n == 9) & (slot == 3)) | ((occ_n == 6) & (slot == 2))
    del occ_n
    it = index_dtype(n)
    agg = cid[key].astype(it)
    ns = int(split.sum())
    agg[split] = nmain + np.arange(ns, dtype=it)
    nc = nmain + ns
    blocks = np.flatnonzero(present)
    width = int(cbc.max()) + 1 if n else 1
    nbr_ = np.empty(nc, dtype=cbr.dtype)
    nbc_ = np.empty(nc, dtype=cbc.dtype)
    nbr_[:nmain] = blocks // width
    nbc_[:nmain] = blocks % width
    nbr_[nmain:] = cbr[split]
    nbc_[nmain:] = cbc[split]
    return nc, agg, nbr_, nbc_


def is_grid_graph(rows, cols, n_edges: int) -> bool:
    """Whether ``n_edges`` edges can only be the full 4-connected graph of these cells.

    The cells must be distinct and as many as there are 4-adjacent pairs
    among them (the caller's edges are 4-adjacent pairs, each once): then the
    edge set is the grid graph and :func:`cell_blocks` equals the components
    of each block.  Anything else takes the graph search: cell blocks on a
    graph with some grid edges missing cost several times the iterations
    (docs/multigrid.md).
    """
    if rows.size == 0:
        return False
    h, w = int(rows.max()) + 1, int(cols.max()) + 1
    if h * w > 64 * rows.size + 4096:      # a sparse scatter of cells: not worth a mask
        return False
    mask = np.zeros((h, w), dtype=bool)
    mask[rows, cols] = True
    if int(np.count_nonzero(mask)) != rows.size:
        return False
    pairs = np.count_nonzero(mask[:, :-1] & mask[:, 1:]) + np.count_nonzero(mask[:-1] & mask[1:])
    return int(pairs) == n_edges


def aggregate_red_black(lv: SmoothingLevel, a, b, br, bc, cells: bool):
    """Aggregation of a red-black level, and the coarse graph ``Pᵀ A P`` from ``W_br P_r``.

    Every edge is one entry of ``W_br``; merging ``W_br P_r`` (which the cycle
    needs anyway, kept as ``lv.m2``) and then its rows by the black node's
    aggregate gives the coarse edge weights with one pass less over the edges.
    """
    n, nr = lv.n, lv.nr
    if cells:
        nc, agg, nbr_, nbc_ = cell_blocks(n, br, bc)
    else:
        nc, agg, nbr_, nbc_ = block_components(n, a, b, br, bc, best_shift(a, b, br, bc))
    lv.agg = agg
    m2 = lv.galerkin_red_black(nc)
    ra = agg[nr:][m2.rows()]
    inter = ra != m2.indices
    a2, b2, w2 = merge_edges(nc, ra[inter], m2.indices[inter], m2.data[inter])
    lv.m2 = m2
    return nc, agg, a2, b2, w2, nbr_, nbc_
