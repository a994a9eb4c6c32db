"""Coarsening: aggregates inside blocks, the lattice shift, and the grid-graph shortcut."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from fluidplan import gallery
from fluidplan.core.grid import label_regions
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.solvers import relative_residual
from fluidplan.core.solvers._kernels import index_dtype
from fluidplan.core.solvers.multigrid import build_hierarchy, coarsen
from tests.core.solvers.common import FAMILIES, graph, rhs


@pytest.mark.parametrize("family", FAMILIES)
def test_cell_blocks_are_the_block_components_of_a_grid_graph(family):
    g = graph(family, 128, seed=5)
    it = index_dtype(g.n)
    br, bc = g.rows.astype(it), g.cols.astype(it)
    a, b = g.edges[:, 0].astype(it), g.edges[:, 1].astype(it)
    assert coarsen.is_grid_graph(br, bc, a.size)
    nc1, agg1, r1, c1 = coarsen.cell_blocks(g.n, br, bc)
    nc2, agg2, r2, c2 = coarsen.block_components(g.n, a, b, br, bc)
    assert nc1 == nc2
    # the same partition: the pairs (agg1, agg2) are a bijection
    pairs = np.unique(agg1.astype(np.int64) * nc2 + agg2)
    assert pairs.size == nc1
    # every aggregate is connected and lies in one block
    key = (br >> 1).astype(np.int64) * 10**6 + (bc >> 1)
    assert np.all(np.bincount(agg1, weights=key) / np.bincount(agg1) == key[np.unique(
        agg1, return_index=True)[1]])
    intra = agg1[a] == agg1[b]
    m = sp.coo_matrix((np.ones(int(intra.sum())), (a[intra], b[intra])), shape=(g.n, g.n))
    assert connected_components(m, directed=False)[0] == nc1


@pytest.mark.parametrize("pad", [(0, 0), (0, 1), (1, 2), (3, 3)])
def test_coarse_blocks_line_up_with_a_mazes_walls(pad):
    """3-wide corridors, 1-wide walls: the 4 x 4 blocks of the second aggregation hold one
    maze cell each, wherever the maze sits on the lattice (unshifted, a block straddles a
    wall on three of the four offsets and the level has up to twice the nodes)."""
    pr, pc = pad
    m = gallery.maze(128, 128, corridor=3, wall=1, seed=2)
    free = np.zeros((128 + pr, 128 + pc), dtype=bool)
    free[pr:, pc:] = m
    g = grid_graph(free)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    # the maze cells: the free cells off the wall lines (rows and columns 1 mod 4)
    core = free.copy()
    core[(np.arange(free.shape[0]) - pr) % 4 == 1, :] = False
    core[:, (np.arange(free.shape[1]) - pc) % 4 == 1] = False
    cells = label_regions(core)[1]
    assert h.info["kinds"][:2] == ["smooth", "smooth"]
    assert h.info["sizes"][2] == cells
    f = rhs(g.n)
    residuals = []
    x, it = h.solve(f, tol=1e-10, maxiter=40, residuals=residuals)
    assert relative_residual(g.edges, f, x) < 1e-10
    assert it <= 20


def test_best_shift_keeps_the_most_edges_inside_blocks():
    rng = np.random.default_rng(7)
    br = rng.integers(0, 20, 400).astype(np.int32)
    bc = rng.integers(0, 20, 400).astype(np.int32)
    a = rng.integers(0, 400, 900).astype(np.int32)
    b = rng.integers(0, 400, 900).astype(np.int32)

    def inside(s):
        key = coarsen.block_key(br, bc, s)[0]
        return int(np.count_nonzero(key[a] == key[b]))

    best = coarsen.best_shift(a, b, br, bc)
    most = max(inside((sr, sc)) for sr in (0, 1) for sc in (0, 1))
    if best == (0, 0):      # stays put unless another offset gains enough
        assert most < coarsen.SHIFT_GAIN * inside((0, 0))
    else:
        assert inside(best) == most >= coarsen.SHIFT_GAIN * inside((0, 0))
    # a lattice whose edges all cross the unshifted block boundaries moves
    rows = np.array([1, 2, 3, 4], dtype=np.int32)
    e = np.array([0, 2], dtype=np.int32), np.array([1, 3], dtype=np.int32)
    assert coarsen.best_shift(*e, rows, np.zeros(4, dtype=np.int32))[0] == 1


def test_damaged_grid_graphs_take_the_graph_search():
    g = graph("forest", 64)
    it = index_dtype(g.n)
    br, bc = g.rows.astype(it), g.cols.astype(it)
    assert not coarsen.is_grid_graph(br, bc, g.edges.shape[0] - 1)
    assert not coarsen.is_grid_graph(np.concatenate([br, br[:1]]), np.concatenate([bc, bc[:1]]),
                                     g.edges.shape[0])
    # a connected graph with some grid edges missing still converges
    rng = np.random.default_rng(4)
    keep = rng.random(len(g.edges)) > 0.05
    e = g.edges[keep]
    m = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(g.n, g.n))
    nc, lab = connected_components(m, directed=False)
    dropped = g.edges[~keep]
    e = np.concatenate([e, dropped[lab[dropped[:, 0]] != lab[dropped[:, 1]]]])
    h = build_hierarchy(g.rows, g.cols, e)
    f = rhs(g.n)
    x, its = h.solve(f, tol=1e-10, maxiter=100)
    assert relative_residual(e, f, x) < 1e-10
    assert its < 40


def test_elimination_takes_an_independent_set_of_low_degree_nodes():
    """A path graph of 9 nodes: every eliminated node has degree 1 or 2 and no eliminated
    neighbour; the series edges keep the kept nodes' Schur complement a Laplacian."""
    n = 9
    a = np.arange(n - 1, dtype=np.int32)
    b = a + 1
    w = np.ones(n - 1)
    lv, a2, b2, w2, keep, order = coarsen.eliminate_low_degree(n, a, b, w)
    gone = np.setdiff1d(np.arange(n), keep)
    assert gone.size == lv.n - lv.n_next > 0
    assert not np.isin(gone + 1, gone).any()          # independent: no two neighbours go
    np.testing.assert_array_equal(order, np.concatenate([keep, gone]))
    # conductances in series: removing node i of a unit path joins i-1 and i+1 by 1/2
    joined = {(int(keep[p]), int(keep[q])): v for p, q, v in zip(a2, b2, w2, strict=True)}
    for i in gone:
        if 0 < i < n - 1:
            assert joined[(i - 1, i + 1)] == 0.5
