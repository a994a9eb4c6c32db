"""The seed's MAM: four grids, Gauss-Seidel sweeps, the seed's stopping test."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.problem import SolverOptions
from fluidplan.core.solvers import mam, relative_residual
from fluidplan.core.solvers.interface import RegionGraph
from fluidplan.core.solvers.mam import build_mam
from tests.core.solvers.common import rhs


@pytest.mark.parametrize("size", [64, 128, 256])
def test_mam_rate_is_independent_of_the_grid(size):
    """The seed's four-grid MAM: pyamg-style rate check, not exact floats."""
    free = gallery.fig1(size)
    g = grid_graph(free)
    f = np.zeros(g.n)
    f[0] += 1.0
    f[g.n - 1] -= 1.0
    h = build_mam(g.rows, g.cols, g.edges)
    assert len(h.levels) == 4
    x = np.zeros(g.n)
    res = []
    for _ in range(12):
        x = h.cycle(f, x)
        x -= x.mean()
        res.append(relative_residual(g.edges, f, x))
    rate = (res[-1] / res[0]) ** (1.0 / (len(res) - 1))
    assert rate < 0.3, rate


def _gauss_seidel_loop(a, b, x, order):
    """Textbook Gauss-Seidel, one node at a time in ``order`` (a plain loop)."""
    a = a.toarray()
    x = x.copy()
    for i in order:
        x[i] += (b[i] - a[i] @ x) / a[i, i]
    return x


@pytest.mark.parametrize("reverse", [False, True])
def test_mam_sweeps_are_gauss_seidel(reverse):
    """The fused sweeps of every MAM grid against the node-by-node loop."""
    g = grid_graph(gallery.fig1(32))
    h = build_mam(g.rows, g.cols, g.edges, exact_coarse=False)
    rng = np.random.default_rng(1)
    for k, lv in enumerate(h.levels):
        a = -lv.neg_a.scipy()
        b, x = rng.standard_normal(lv.n), rng.standard_normal(lv.n)
        if lv.lu is None:    # red-black: any order within a colour; colours in turn
            colours = [range(int(lv.bounds[c]), int(lv.bounds[c + 1]))
                       for c in range(len(lv.bounds) - 1)]
            order = [i for c in (colours[::-1] if reverse else colours) for i in c]
            # no colour has coupling inside it
            for c in colours:
                block = a[c.start:c.stop, c.start:c.stop].toarray()
                assert np.count_nonzero(block - np.diag(np.diag(block))) == 0
        else:
            order = range(lv.n - 1, -1, -1) if reverse else range(lv.n)
        want = _gauss_seidel_loop(a, b, x, order)
        got = x.copy()
        lv.sweep(b, got, reverse=reverse)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=f"grid {k}")


def test_solve_stops_on_the_update_norm_of_eq_27():
    """``stop="update"``: it stops at the first cycle that changes φ by less than µ."""
    g = grid_graph(gallery.fig1(64))
    f = rhs(g.n)
    out = mam.solve(RegionGraph(g.rows, g.cols, g.edges), f,
                    SolverOptions(method="mam", stop="update", mu=1e-4))
    h = build_mam(g.rows, g.cols, g.edges)
    x = np.zeros(g.n)
    updates = []
    while not updates or updates[-1] >= 1e-4:      # the seed's iteration, replayed
        new = h.cycle(f, x)
        new -= new.mean()
        updates.append(float(np.linalg.norm(new - x)))      # Eq. (26)
        x = new
    assert out.iterations == len(updates) > 1
    assert out.update_norm == updates[-1]
    np.testing.assert_array_equal(out.x, x)
    assert out.levels == h.info and h.info["kinds"][-1] == "direct"


def test_solve_reports_its_residual_and_reaches_the_tolerance():
    g = grid_graph(gallery.fig1(64))
    f = rhs(g.n)
    seen = []
    out = mam.solve(RegionGraph(g.rows, g.cols, g.edges), f, SolverOptions(method="mam"),
                    callback=lambda k, res: seen.append((k, res)))
    assert [k for k, _ in seen] == list(range(1, out.iterations + 1))
    assert seen[-1][1] < 1e-10 <= seen[-2][1]
    assert out.update_norm is None                  # not measured with the residual stop
    assert relative_residual(g.edges, f, out.x) < 1e-10
