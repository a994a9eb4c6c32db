"""The seed's GSO: red-black SOR with the seed's ω and stopping test."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.problem import SolverOptions
from fluidplan.core.solvers import relative_residual, sor
from fluidplan.core.solvers.interface import RegionGraph
from fluidplan.core.solvers.multigrid.levels import smoothing_level
from tests.core.solvers.common import rhs


def region(free):
    g = grid_graph(free)
    return g, RegionGraph(g.rows, g.cols, g.edges, free.shape)


def test_optimal_omega_is_the_classical_estimate():
    assert sor.optimal_omega(64, 32) == 2.0 / (1.0 + math.sin(math.pi / 64))
    assert sor.optimal_omega(1, 1) == 2.0 / (1.0 + math.sin(math.pi / 2))   # at least 2 cells
    assert 1.0 < sor.optimal_omega(10, 10) < sor.optimal_omega(100, 10) < 2.0


def test_sor_reaches_the_tolerance_and_reports_each_check():
    g, graph = region(gallery.forest(64, 64, seed=3))
    f = rhs(g.n)
    seen = []
    out = sor.solve(graph, f, SolverOptions(method="sor", omega=1.9, tol=1e-8),
                    callback=lambda k, res: seen.append((k, res)))
    assert relative_residual(g.edges, f, out.x) < 1e-8
    assert out.iterations == seen[-1][0] and all(k % sor.RESIDUAL_EVERY == 0 for k, _ in seen)
    assert seen[-1][1] < 1e-8 <= seen[-2][1]
    assert out.update_norm is None


@pytest.mark.parametrize("mu", [1e-2, 1e-3])
def test_update_stop_is_eq_27_on_red_black_sweeps(mu):
    """The first sweep whose update is below µ ends it; the sweeps are the level's own."""
    free = gallery.fig1(32)
    g, graph = region(free)
    f = rhs(g.n)
    out = sor.solve(graph, f, SolverOptions(method="sor", stop="update", mu=mu))
    a, b = g.edges[:, 0].astype(np.int64), g.edges[:, 1].astype(np.int64)
    lv, order, inv, _, _ = smoothing_level(g.n, a, b, np.ones(a.size),
                                           g.rows.astype(np.int64), g.cols.astype(np.int64))
    omega = sor.optimal_omega(*free.shape)
    x = np.zeros(g.n)
    updates = []
    while not updates or updates[-1] >= mu:
        prev = x.copy()
        lv.sweep(f[order], x, omega=omega)
        updates.append(float(np.linalg.norm(x - prev)))     # Eq. (26)
    assert out.iterations == len(updates) > 1
    assert out.update_norm == updates[-1] < mu
    np.testing.assert_array_equal(out.x, x[inv])
