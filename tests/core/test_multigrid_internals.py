"""The multigrid's internals: fused operators against their textbook forms.

The fast path of :mod:`fluidplan.core.solvers.multigrid` folds smoothing,
restriction and prolongation into a few precomputed sparse products and takes
``A x`` from the last half-sweep; these tests check every shortcut against the
plain formula it replaces, on small generated maps.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from fluidplan import gallery
from fluidplan.core.grid import label_regions
from fluidplan.core.laplacian import grid_graph, laplacian_matrix
from fluidplan.core.solvers import multigrid as mg
from fluidplan.core.solvers import relative_residual
from fluidplan.core.solvers._kernels import index_dtype
from fluidplan.core.solvers.krylov import fcg, fused_fcg

FAMILIES = sorted(gallery.FAMILIES)


def graph(family, size=96, seed=3):
    return grid_graph(gallery.FAMILIES[family](size, size, seed))


def rhs(n, sink=None):
    f = np.full(n, 1.0 / n)
    f[n // 2 if sink is None else sink] -= 1.0
    return f


# -- levels ---------------------------------------------------------------------------

@pytest.mark.parametrize("family", FAMILIES)
def test_smooth_levels_apply_the_laplacian(family):
    g = graph(family)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    L = laplacian_matrix(g).tocsr()
    x = np.random.default_rng(1).random(g.n)
    if h.A0 is None:
        np.testing.assert_allclose(h.from_fine(h.matvec(h.to_fine(x))), L @ x, atol=1e-12)
    for lv in h.levels:
        if isinstance(lv, mg._Smooth):
            # the level's own operator is a graph Laplacian: symmetric, rows sum to zero
            e = np.eye(lv.n)[:, :min(lv.n, 40)]
            cols = np.stack([lv.matvec(c) for c in e.T], axis=1)
            np.testing.assert_allclose(lv.matvec(np.ones(lv.n)), 0.0, atol=1e-10)
            np.testing.assert_allclose(cols[:40], cols[:40].T, atol=1e-12)


@pytest.mark.parametrize("family", FAMILIES)
def test_colourings_are_proper_and_small(family):
    g = graph(family, 128)
    seen = []

    def spy(n, a, b, w, br, bc, d=None):
        lv, order, inv, a2, b2 = original(n, a, b, w, br, bc, d)
        colour = np.searchsorted(lv.bounds, np.arange(n), side="right") - 1
        assert np.all(colour[a2] != colour[b2])
        seen.append(len(lv.bounds) - 1)
        return lv, order, inv, a2, b2

    original = mg._smooth_level
    mg._smooth_level = spy
    try:
        mg.build_hierarchy(g.rows, g.cols, g.edges)
    finally:
        mg._smooth_level = original
    assert max(seen, default=0) <= 6


def _reference_cycle(h, k, b):
    """One cycle at level k written out: forward GS, restrict, coarse, prolong, backward GS."""
    lv = h.levels[k]
    x = np.zeros(lv.n)
    lv.sweep(b, x)
    r = b - lv.matvec(x)
    rc = np.bincount(lv.agg, weights=r, minlength=h.levels[k + 1].n)
    xc = np.empty(rc.size)
    h._fvisit(k + 1, rc, xc)
    x += mg.GAMMA * xc[lv.agg]
    lv.sweep(b, x, reverse=True)
    return x


@pytest.mark.parametrize("family", FAMILIES)
def test_fused_cycle_is_the_textbook_cycle(family):
    g = graph(family)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    rng = np.random.default_rng(2)
    checked = 0
    for k, lv in enumerate(h.levels):
        if not isinstance(lv, mg._Smooth) or lv.agg is None:
            continue
        b = rng.random(lv.n)
        b -= b.mean()
        x = np.empty(lv.n)
        nv = lv.n - lv.nr if lv.rb else lv.n
        ax = np.empty(nv)
        h._fcycle(k, b, x, ax)
        ref = _reference_cycle(h, k, b)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(x, ref, atol=1e-10 * scale)
        full = lv.matvec(x)
        if lv.rb:      # (A x)_r = b_r exactly; only the black part is formed
            np.testing.assert_allclose(full[:lv.nr], b[:lv.nr], atol=1e-10 * np.abs(b).max())
            np.testing.assert_allclose(ax, full[lv.nr:], atol=1e-10 * np.abs(full).max())
        else:
            np.testing.assert_allclose(ax, full, atol=1e-10 * np.abs(full).max())
        checked += 1
    assert checked or family == "maze1"   # 1-wide corridors: elimination all the way down


@pytest.mark.parametrize("family", ["rooms", "caves", "maze3", "serpentine"])
def test_kcycle_shortcuts_match_notays_formulas(family):
    g = graph(family, 128)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    rng = np.random.default_rng(3)
    checked = 0
    for k, lv in enumerate(h.levels):
        if not (isinstance(lv, mg._Smooth) and lv.kcycle):
            continue
        r = rng.random(lv.n)
        r -= r.mean()
        out = np.empty(lv.n)
        h._kcycle(k, r, out)

        def cyc(v, k=k, n=lv.n):
            o = np.empty(n)
            h._fcycle(k, v, o, None)
            return o

        c1 = cyc(r)
        v1 = lv.matvec(c1)
        rho1, a1 = c1 @ v1, c1 @ r
        r2 = r - (a1 / rho1) * v1
        if r2 @ r2 <= mg.KCYCLE_T ** 2 * (r @ r):
            ref = (a1 / rho1) * c1
        else:
            c2 = cyc(r2)
            v2 = lv.matvec(c2)
            gg = c2 @ v1
            rho2 = c2 @ v2 - gg * gg / rho1
            a2 = c2 @ r2
            ref = (a1 / rho1 - gg * a2 / (rho1 * rho2)) * c1 + (a2 / rho2) * c2
        np.testing.assert_allclose(out, ref, atol=1e-9 * np.abs(ref).max())
        checked += 1
    assert checked


def test_elimination_is_exact():
    # a maze with 1-wide corridors starts with elimination levels; solving the Schur
    # complement exactly and back-substituting must solve the fine system exactly
    g = grid_graph(gallery.maze(41, 41, corridor=1, wall=1, seed=2))
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    lv = h.levels[0]
    assert isinstance(lv, mg._Eliminate)
    L = laplacian_matrix(g).tocsr()
    P = sp.csr_matrix((np.ones(g.n), (np.arange(g.n), h.perm)), shape=(g.n, g.n))
    A = (P @ L @ P.T).tocsr()                 # the fine operator in the level's numbering
    nk = lv.n_next
    S = A[:nk, :nk] - A[:nk, nk:] @ sp.diags(1.0 / A.diagonal()[nk:]) @ A[nk:, :nk]
    b = rhs(g.n)[h.perm]
    bc = lv.restrict(b)
    xc = np.zeros(nk)
    xc[1:] = sp.linalg.spsolve(S[1:, 1:].tocsc(), bc[1:])
    x = lv.prolong(b, xc)
    np.testing.assert_allclose(A @ x, b, atol=1e-9)


# -- aggregation ------------------------------------------------------------------------

@pytest.mark.parametrize("family", FAMILIES)
def test_cell_blocks_are_the_block_components_of_a_grid_graph(family):
    g = graph(family, 128, seed=5)
    it = index_dtype(g.n)
    br, bc = g.rows.astype(it), g.cols.astype(it)
    a, b = g.edges[:, 0].astype(it), g.edges[:, 1].astype(it)
    assert mg._is_grid_graph(br, bc, a.size)
    nc1, agg1, r1, c1 = mg._cell_blocks(g.n, br, bc)
    nc2, agg2, r2, c2 = mg._block_components(g.n, a, b, br, bc)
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
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    # the maze cells: the free cells off the wall lines (rows and columns 1 mod 4)
    core = free.copy()
    core[(np.arange(free.shape[0]) - pr) % 4 == 1, :] = False
    core[:, (np.arange(free.shape[1]) - pc) % 4 == 1] = False
    cells = label_regions(core)[1]
    assert h.info["kinds"][:2] == ["smooth", "smooth"]
    assert h.info["sizes"][2] == cells
    f = rhs(g.n)
    y, it, _ = fcg(h.matvec, h.to_fine(f), h.apply, tol=1e-10, maxiter=40)
    assert relative_residual(g.edges, f, h.from_fine(y)) < 1e-9
    assert it <= 20


def test_best_shift_keeps_the_most_edges_inside_blocks():
    rng = np.random.default_rng(7)
    br = rng.integers(0, 20, 400).astype(np.int32)
    bc = rng.integers(0, 20, 400).astype(np.int32)
    a = rng.integers(0, 400, 900).astype(np.int32)
    b = rng.integers(0, 400, 900).astype(np.int32)

    def inside(s):
        key = mg._block_key(br, bc, s)[0]
        return int(np.count_nonzero(key[a] == key[b]))

    best = mg._best_shift(a, b, br, bc)
    most = max(inside((sr, sc)) for sr in (0, 1) for sc in (0, 1))
    if best == (0, 0):      # stays put unless another offset gains enough
        assert most < mg.SHIFT_GAIN * inside((0, 0))
    else:
        assert inside(best) == most >= mg.SHIFT_GAIN * inside((0, 0))
    # a lattice whose edges all cross the unshifted block boundaries moves
    rows = np.array([1, 2, 3, 4], dtype=np.int32)
    e = np.array([0, 2], dtype=np.int32), np.array([1, 3], dtype=np.int32)
    assert mg._best_shift(*e, rows, np.zeros(4, dtype=np.int32))[0] == 1


@pytest.mark.parametrize("seed", range(5))
def test_colouring_is_proper(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    a = rng.integers(0, n, 3 * n).astype(np.int32)
    b = rng.integers(0, n, 3 * n).astype(np.int32)
    keep = a != b
    a, b = a[keep], b[keep]
    color = mg._coloring(n, a, b, None, None)
    assert color.shape == (n,) and color.min() >= 0
    assert np.all(color[a] != color[b])
    deg = np.bincount(a, minlength=n) + np.bincount(b, minlength=n)
    assert color.max() <= deg.max()          # first fit never needs more than max degree + 1


def test_damaged_grid_graphs_take_the_graph_search():
    g = graph("forest", 64)
    it = index_dtype(g.n)
    br, bc = g.rows.astype(it), g.cols.astype(it)
    assert not mg._is_grid_graph(br, bc, g.edges.shape[0] - 1)
    assert not mg._is_grid_graph(np.concatenate([br, br[:1]]), np.concatenate([bc, bc[:1]]),
                                 g.edges.shape[0])
    # a connected graph with some grid edges missing still converges
    rng = np.random.default_rng(4)
    keep = rng.random(len(g.edges)) > 0.05
    e = g.edges[keep]
    m = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(g.n, g.n))
    nc, lab = connected_components(m, directed=False)
    dropped = g.edges[~keep]
    e = np.concatenate([e, dropped[lab[dropped[:, 0]] != lab[dropped[:, 1]]]])
    h = mg.build_hierarchy(g.rows, g.cols, e)
    f = rhs(g.n)
    x, its, hist = fused_fcg(h.matvec, h.to_fine(f), h.apply_ax, tol=1e-10, maxiter=100)
    assert relative_residual(e, f, h.from_fine(x)) < 1e-9
    assert its < 40


# -- the other schedules and the fallback kernels --------------------------------------------

def test_seed_schedule_and_sor_still_run():
    from fluidplan.core.solvers.sor import sor

    g = graph("forest", 64)
    f = rhs(g.n)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges, max_levels=4, eliminate=False, cycle="V",
                           sweeps=3, coarse_sweeps=3)
    assert h.info["grids"] == 4 and not h.fast
    b = h.to_fine(f)
    x = np.zeros(g.n)
    for _ in range(60):     # the seed's schedule relaxes its coarsest grid: slow but steady
        r = b - h.matvec(x)
        r -= r.mean()
        x += h.apply(r)
    assert np.linalg.norm(b - h.matvec(x)) / np.linalg.norm(b) < 1e-3
    xs, its, res, _ = sor(g.rows, g.cols, g.edges, f, omega=1.9, tol=1e-8, maxiter=20000,
                          residual=lambda v: relative_residual(g.edges, f, v))
    assert res < 1e-8


def test_w_cycles_and_v_cycles_converge():
    g = graph("caves")
    f = rhs(g.n)
    for cycle in ("V", "W"):
        h = mg.build_hierarchy(g.rows, g.cols, g.edges, cycle=cycle)
        x, it, hist = fused_fcg(h.matvec, h.to_fine(f), h.apply_ax, tol=1e-10, maxiter=200)
        assert relative_residual(g.edges, f, h.from_fine(x)) < 1e-9


# -- the black Schur complement -------------------------------------------------------------

@pytest.mark.parametrize("family", ["forest", "rooms", "maze3", "serpentine"])
def test_reduced_system_is_the_schur_complement(family):
    g = graph(family)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    red = h.reduced()
    assert red is not None
    lv = h.levels[0]
    nr = lv.nr
    rng = np.random.default_rng(5)
    b = h.to_fine(rhs(g.n))
    xb = rng.random(lv.n - nr)
    # expand() solves the red rows exactly, so the full residual is the reduced one
    x = red.expand(xb, b)
    r = b - h.matvec(x)
    np.testing.assert_allclose(r[:nr], 0.0, atol=1e-13)
    np.testing.assert_allclose(r[nr:], red.rhs(b) - red.matvec(xb), atol=1e-12)
    # the preconditioner's by-product is S z
    z, w = np.empty(lv.n - nr), np.empty(lv.n - nr)
    red.apply_ax(r[nr:], z, w)
    np.testing.assert_allclose(w, red.matvec(z), atol=1e-10 * np.abs(w).max())
    # it is the fine cycle with b_r = 0, restricted to the black nodes
    full = np.empty(lv.n)
    h._fcycle(0, np.concatenate([np.zeros(nr), r[nr:]]), full, None)
    np.testing.assert_allclose(z, full[nr:], atol=1e-10 * np.abs(z).max())


@pytest.mark.parametrize("family", FAMILIES)
def test_reduced_and_full_iterations_agree(family):
    g = graph(family, 128)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    red = h.reduced()
    if red is None:
        pytest.skip("the fine level is not a red-black smoothing level")
    f = rhs(g.n)
    b = h.to_fine(f)
    nb = np.linalg.norm(b)
    x1, it1, _ = fused_fcg(h.matvec, b, h.apply_ax, tol=1e-10, maxiter=100)
    y, it2, _ = fused_fcg(red.matvec, red.rhs(b), red.apply_ax, tol=1e-10, maxiter=100, norm=nb)
    assert abs(it1 - it2) <= 2
    x2 = h.from_fine(red.expand(y, b))
    assert relative_residual(g.edges, f, x2) < 1e-9
    ref = h.from_fine(x1)
    scale = np.abs(ref - ref.mean()).max()
    np.testing.assert_allclose(x2 - x2.mean(), ref - ref.mean(), atol=1e-7 * scale)
