"""The solvers' low-level pieces: raw CSR on scipy's private kernels, and their fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from fluidplan import gallery
from fluidplan.core import pages
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.solvers import _kernels, relative_residual
from fluidplan.core.solvers import multigrid as mg
from fluidplan.core.solvers._kernels import Csr, index_dtype


def test_the_private_kernels_loaded():
    """Every fallback below is tested; this says the fast path is the one that runs."""
    assert _kernels.SPARSETOOLS is not None
    assert _kernels.COO_MATVEC is not None


@pytest.mark.parametrize("merge", [False, True])
def test_csr_from_coo_matches_scipy(merge):
    rng = np.random.default_rng(0)
    rows = rng.integers(0, 40, 300)
    cols = rng.integers(0, 30, 300)
    vals = rng.random(300)
    m = Csr.from_coo(40, 30, rows, cols, vals, merge=merge)
    ref = sp.coo_matrix((vals, (rows, cols)), shape=(40, 30)).toarray()
    np.testing.assert_allclose(m.scipy().toarray(), ref, rtol=1e-14)
    if merge:
        assert m.nnz == np.count_nonzero(ref)
    x = rng.random(30)
    y = np.ones(40)
    m.addmul(x, y)                       # accumulates: y += A x
    np.testing.assert_allclose(y, 1.0 + ref @ x, rtol=1e-13)
    np.testing.assert_array_equal(m.rows(), np.repeat(np.arange(40), np.diff(m.indptr)))
    s = m.row_slice(5, 17)
    np.testing.assert_allclose(s.scipy().toarray(), ref[5:17], rtol=1e-14)
    t = Csr.from_scipy(sp.csr_matrix(ref), -2.0)
    np.testing.assert_array_equal(t.scipy().toarray(), -2.0 * ref)


def test_index_dtype_switches_before_int32_overflows():
    assert index_dtype(0) is np.int32
    assert index_dtype(2**31 - 2) is np.int32
    assert index_dtype(2**31 - 1) is np.int64     # the largest int32 is not a valid count


def test_without_scipys_private_kernels(monkeypatch):
    monkeypatch.setattr(_kernels, "SPARSETOOLS", None)
    g = grid_graph(gallery.rooms(96, 96, seed=3))
    f = np.full(g.n, 1.0 / g.n)
    f[g.n // 2] -= 1.0
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    x, it = h.solve(f, tol=1e-10, maxiter=100)
    assert relative_residual(g.edges, f, x) < 1e-10


def test_setup_restores_numpys_huge_page_setting():
    switch = pages._HUGE_PAGES
    if switch is None:
        pytest.skip("this numpy has no huge-page switch")
    before = switch[0]()
    with pages.without_huge_pages():
        assert switch[0]() is False
    assert switch[0]() == before
    with pytest.raises(RuntimeError), pages.without_huge_pages():
        raise RuntimeError
    assert switch[0]() == before
    g = grid_graph(gallery.rooms(32, 32, seed=1))
    mg.build_hierarchy(g.rows, g.cols, g.edges)
    assert switch[0]() == before
