"""A hierarchy is built once per graph inside reuse_hierarchies, and never kept outside it."""

from __future__ import annotations

import numpy as np

import fluidplan.core.solvers.multigrid as mg
from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.solvers.interface import RegionGraph


def _graph():
    g = grid_graph(gallery.FAMILIES["rooms"](48, 48, 1))
    return RegionGraph(g.rows, g.cols, g.edges)


def _counting(monkeypatch):
    built = []
    real = mg.build_hierarchy

    def build(*args, **kwargs):
        built.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(mg, "build_hierarchy", build)
    return built


def test_the_same_graph_shares_one_hierarchy(monkeypatch):
    built = _counting(monkeypatch)
    g = _graph()
    copy = RegionGraph(g.rows.copy(), g.cols.copy(), g.edges.copy())
    other = RegionGraph(g.rows.copy(), g.cols.copy(), g.edges[:-1].copy())   # an edge fewer
    with mg.reuse_hierarchies():
        first = mg._hierarchy(g)
        assert mg._hierarchy(g) is first                 # the same arrays
        assert mg._hierarchy(copy) is first              # equal arrays: by their digest
        assert mg._hierarchy(other) is not first         # a different graph
        assert mg._hierarchy(copy) is first
    assert len(built) == 2
    mg._hierarchy(g)                                     # outside the block: built again
    assert len(built) == 3


def test_reused_hierarchies_solve_as_fresh_ones():
    g = _graph()
    rng = np.random.default_rng(4)
    opts = mg.SolverOptions()
    with mg.reuse_hierarchies():
        for _ in range(2):
            f = rng.standard_normal(g.n)
            f -= f.mean()
            got = mg.solve(g, f, opts).x
            fresh = mg.build_hierarchy(g.rows, g.cols, g.edges).solve(f, tol=opts.tol,
                                                                     maxiter=mg.MAX_ITER)[0]
            assert np.allclose(got - got.mean(), fresh - fresh.mean(), rtol=0, atol=1e-8)
