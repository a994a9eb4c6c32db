"""Flexible CG: the textbook and the fused version, restarts, projection, the floor stop."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph, laplacian_matrix
from fluidplan.core.solvers import multigrid as mg
from fluidplan.core.solvers.krylov import fcg, fused_fcg


def graph(family, size=96, seed=3):
    return grid_graph(gallery.FAMILIES[family](size, size, seed))


def rhs(n):
    f = np.full(n, 1.0 / n)
    f[n // 2] -= 1.0
    return f


@pytest.mark.parametrize("family", ["forest", "maze3", "maze1"])
def test_fcg_with_and_without_the_fused_product_agree(family):
    g = graph(family)
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    b = h.to_internal_order(rhs(g.n))
    x1, it1, h1 = fcg(h.matvec, b, h.apply, tol=1e-10, maxiter=100)
    x2, it2, h2 = fused_fcg(h.matvec, b, h.apply_with_product, tol=1e-10, maxiter=100)
    assert abs(it1 - it2) <= 1
    r2 = b - h.matvec(x2)
    assert np.linalg.norm(r2) / np.linalg.norm(b) < 1e-9
    scale = np.abs(x1 - x1.mean()).max()
    np.testing.assert_allclose(x2 - x2.mean(), x1 - x1.mean(), atol=1e-7 * scale)


def test_the_two_versions_are_one_recurrence():
    """Given ``w = A z`` computed by a product, the fused version takes the textbook's steps."""
    g = graph("caves", 48)
    L = laplacian_matrix(g).tocsr()
    d = L.diagonal()
    b = rhs(g.n)

    def jacobi(r):
        return r / d

    def with_product(r, z, w):
        z[:] = jacobi(r)
        w[:] = L @ z

    x1, it1, h1 = fcg(lambda v: L @ v, b, jacobi, tol=1e-8, maxiter=300)
    x2, it2, h2 = fused_fcg(lambda v: L @ v, b, with_product, tol=1e-8, maxiter=300)
    assert it1 == it2 < 300
    np.testing.assert_allclose(h2, h1, rtol=1e-6)
    scale = np.abs(x1 - x1.mean()).max()
    np.testing.assert_allclose(x2 - x2.mean(), x1 - x1.mean(), atol=1e-8 * scale)


def test_fcg_keeps_the_residual_mean_free_and_restarts():
    g = graph("caves")
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    b = h.to_internal_order(rhs(g.n))
    x, it, hist = fused_fcg(h.matvec, b, h.apply_with_product, tol=1e-4, maxiter=50)
    r = b - h.matvec(x)
    assert abs(r.mean()) < 1e-12
    x2, it2, hist2 = fused_fcg(h.matvec, b, h.apply_with_product, tol=1e-11, maxiter=50, x0=x)
    assert hist2[0] == pytest.approx(hist[-1], rel=0.5)
    assert np.linalg.norm(b - h.matvec(x2)) / np.linalg.norm(b) < 1e-10


def test_the_floor_stops_where_float64_stops_resolving():
    """With ``floor`` the fused version ends once ``res < floor |x| / |b|``, not later."""
    g = graph("rooms")
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    b = h.to_internal_order(rhs(g.n))
    _, it_plain, hist = fused_fcg(h.matvec, b, h.apply_with_product, tol=1e-30, maxiter=40)
    x, it, hist_f = fused_fcg(h.matvec, b, h.apply_with_product, tol=1e-30, maxiter=40, floor=1e-12)
    assert it < it_plain
    np.testing.assert_array_equal(hist_f, hist[:it + 1])     # the same steps, fewer of them
    nb = np.linalg.norm(b)
    assert hist_f[-1] < 1e-12 * np.linalg.norm(x) / nb * 1.5
    assert hist_f[-2] >= 1e-12 * np.linalg.norm(x) / nb * 0.5


def test_exact_preconditioner_converges_in_one_step():
    g = graph("rooms", 24)
    L = laplacian_matrix(g).tocsr().toarray()
    pinv = np.linalg.pinv(L)
    b = rhs(g.n)
    x, it, hist = fcg(lambda v: L @ v, b, lambda r: pinv @ r, tol=1e-10, maxiter=5)
    assert it == 1
    np.testing.assert_allclose(L @ x, b, atol=1e-12)


def test_a_zero_right_hand_side_is_solved_by_zero():
    b = np.zeros(5)
    for x, it, hist in (fcg(lambda v: v, b, lambda r: r, tol=1e-10, maxiter=5),
                        fused_fcg(lambda v: v, b, None, tol=1e-10, maxiter=5)):
        assert it == 0 and hist == [0.0] and not x.any()
