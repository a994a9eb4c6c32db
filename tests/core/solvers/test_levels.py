"""The multigrid's levels: smoothing operators, colourings, sweeps, elimination."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph, laplacian_matrix
from fluidplan.core.solvers.multigrid import Schedule, build, build_hierarchy
from fluidplan.core.solvers.multigrid.levels import (
    EliminationLevel,
    SmoothingLevel,
    colouring,
)
from tests.core.solvers.common import FAMILIES, graph, rhs


@pytest.mark.parametrize("family", FAMILIES)
def test_smoothing_levels_apply_the_laplacian(family):
    g = graph(family)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    L = laplacian_matrix(g).tocsr()
    x = np.random.default_rng(1).random(g.n)
    np.testing.assert_allclose(h.to_caller_order(h.matvec(h.to_internal_order(x))), L @ x,
                               atol=1e-12)
    for lv in h.levels:
        if isinstance(lv, SmoothingLevel):
            # the level's own operator is a graph Laplacian: symmetric, rows sum to zero
            e = np.eye(lv.n)[:, :min(lv.n, 40)]
            cols = np.stack([lv.matvec(c) for c in e.T], axis=1)
            np.testing.assert_allclose(lv.matvec(np.ones(lv.n)), 0.0, atol=1e-10)
            np.testing.assert_allclose(cols[:40], cols[:40].T, atol=1e-12)


@pytest.mark.parametrize("family", FAMILIES)
def test_colourings_are_proper_and_small(family, monkeypatch):
    g = graph(family, 128)
    seen = []
    original = build.smoothing_level

    def spy(n, a, b, w, br, bc, d=None):
        lv, order, inv, a2, b2 = original(n, a, b, w, br, bc, d)
        colour = np.searchsorted(lv.bounds, np.arange(n), side="right") - 1
        assert np.all(colour[a2] != colour[b2])
        seen.append(lv.colours)
        return lv, order, inv, a2, b2

    monkeypatch.setattr(build, "smoothing_level", spy)
    build_hierarchy(g.rows, g.cols, g.edges)
    assert seen or family == "maze1"      # 1-wide corridors: elimination all the way down
    assert max(seen, default=0) <= 6


@pytest.mark.parametrize("seed", range(5))
def test_colouring_is_proper(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    a = rng.integers(0, n, 3 * n).astype(np.int32)
    b = rng.integers(0, n, 3 * n).astype(np.int32)
    keep = a != b
    a, b = a[keep], b[keep]
    color = colouring(n, a, b, None, None)
    assert color.shape == (n,) and color.min() >= 0
    assert np.all(color[a] != color[b])
    deg = np.bincount(a, minlength=n) + np.bincount(b, minlength=n)
    assert color.max() <= deg.max()          # first fit never needs more than max degree + 1


def _gauss_seidel_loop(a, b, x, order, omega=1.0):
    """Textbook Gauss-Seidel (SOR), one node at a time in ``order`` (a plain loop)."""
    a = a.toarray()
    x = x.copy()
    for i in order:
        x[i] += omega * (b[i] - a[i] @ x) / a[i, i]
    return x


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("omega", [1.0, 1.6])
def test_sweeps_are_gauss_seidel_colour_by_colour(reverse, omega):
    """Every smoothing level's sweep against the node-by-node loop over its colours."""
    g = graph("caves", 64)
    h = build_hierarchy(g.rows, g.cols, g.edges, Schedule(coarse_size=20))   # 4-colour levels too
    rng = np.random.default_rng(4)
    checked = set()
    for k, lv in enumerate(h.levels):
        if not isinstance(lv, SmoothingLevel):
            continue
        a = sp.csr_matrix(np.stack([lv.matvec(e) for e in np.eye(lv.n)], axis=1))
        colours = [range(int(lv.bounds[c]), int(lv.bounds[c + 1])) for c in range(lv.colours)]
        order = [i for c in (colours[::-1] if reverse else colours) for i in c]
        b, x = rng.standard_normal(lv.n), rng.standard_normal(lv.n)
        want = _gauss_seidel_loop(a, b, x, order, omega)
        got = x.copy()
        lv.sweep(b, got, reverse=reverse, omega=omega)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=f"level {k}")
        checked.add(lv.rb)
    assert checked == {True, False}      # a red-black and a multicolour level


def test_elimination_is_exact():
    # a maze with 1-wide corridors starts with elimination levels; solving the Schur
    # complement exactly and back-substituting must solve the fine system exactly
    g = grid_graph(gallery.maze(41, 41, corridor=1, wall=1, seed=2))
    h = build_hierarchy(g.rows, g.cols, g.edges)
    lv = h.levels[0]
    assert isinstance(lv, EliminationLevel)
    L = laplacian_matrix(g).tocsr()
    P = sp.csr_matrix((np.ones(g.n), (np.arange(g.n), h.perm)), shape=(g.n, g.n))
    A = (P @ L @ P.T).tocsr()                 # the fine operator in the level's numbering
    nk = lv.n_next
    S = A[:nk, :nk] - A[:nk, nk:] @ sp.diags(1.0 / A.diagonal()[nk:]) @ A[nk:, :nk]
    b = h.to_internal_order(rhs(g.n))
    bc = lv.restrict(b)
    xc = np.zeros(nk)
    xc[1:] = sp.linalg.spsolve(S[1:, 1:].tocsc(), bc[1:])
    x = lv.prolong(b, xc)
    np.testing.assert_allclose(A @ x, b, atol=1e-9)
