"""``solve_system``: the registry of solvers, the fallback chain, and why a result counts
as converged (tolerance, rounding floor, the seed's update norm)."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.potential import solve_potential
from fluidplan.core.problem import SolverOptions
from fluidplan.core.solvers import METHODS, SolveInfo, SolveResult, direct, dispatch, solve_system
from fluidplan.core.solvers.interface import RegionGraph
from fluidplan.errors import ConvergenceError
from tests.core.solvers.common import middle_free_cell, problem, rhs
from tests.helpers import largest_component

META_KEYS = {"solver", "requested", "iterations", "residual", "tol", "stop", "update_norm",
             "seconds", "attempts", "levels", "residual_floor", "converged_by"}


def small_region():
    g = grid_graph(gallery.rooms(40, 40, seed=1))
    return g, rhs(g.n, sink=0)


def fake(x_of, *, update_norm=None, calls=None, name=""):
    """A solver with the registry's one signature, returning ``x_of(graph, f)``."""
    def solve(graph, f, options, *, callback=None):
        if calls is not None:
            calls.append((name, options.max_iter))
        return SolveResult(x=x_of(graph, f), iterations=3, update_norm=update_norm)
    return solve


def zeros(graph, f):
    return np.zeros(graph.n)


def exact(graph, f):
    return direct.solve(graph, f, SolverOptions()).x


@pytest.mark.parametrize("method", METHODS)
def test_every_solver_has_the_one_signature(method):
    g, f = small_region()
    out = dispatch.SOLVERS[method](RegionGraph(g.rows, g.cols, g.edges, (40, 40)), f,
                                   SolverOptions(method=method))
    assert isinstance(out, SolveResult)
    assert out.x.shape == (g.n,) and out.iterations >= 1


def test_direct_agrees_on_a_maze_with_1_wide_corridors():
    g = grid_graph(gallery.maze(63, 63, corridor=1, wall=1, seed=4))
    f = rhs(g.n, sink=0)
    x1, info1 = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="multigrid"))
    x2, info2 = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="direct"))
    np.testing.assert_allclose(x1, x2, rtol=0, atol=1e-8 * np.abs(x2).max())
    assert info1.solver == "multigrid" and info2.solver == "direct"
    assert x1[0] == x2[0] == 0.0          # pinned at the strongest sink, the node of least f


def test_the_solution_is_pinned_once_at_the_given_node():
    g, f = small_region()
    x, _ = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="direct"), pin=17)
    y, _ = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="direct"))
    assert x[17] == 0.0 and y[0] == 0.0
    np.testing.assert_allclose(x, y - y[17], atol=1e-12)


def test_a_solver_that_cannot_converge_raises(monkeypatch):
    g, f = small_region()
    calls = []
    monkeypatch.setitem(dispatch.SOLVERS, "multigrid", fake(zeros, calls=calls, name="mg"))
    monkeypatch.setitem(dispatch.SOLVERS, "direct", fake(zeros, calls=calls, name="lu"))
    with pytest.raises(ConvergenceError, match="residual 1.0") as caught:
        solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="multigrid", max_iter=7))
    assert caught.value.solver == "multigrid then direct"
    # the requested solver gets max_iter; its fallback runs on its own budget
    assert calls == [("mg", 7), ("lu", None)]


@pytest.mark.parametrize("method, chain", [("auto", ["multigrid", "direct"]),
                                           ("multigrid", ["multigrid", "direct"]),
                                           ("mam", ["mam", "multigrid", "direct"]),
                                           ("sor", ["sor", "multigrid", "direct"]),
                                           ("direct", ["direct", "multigrid"])])
def test_fallbacks_run_in_order_until_one_converges(method, chain, monkeypatch):
    g, f = small_region()
    calls = []
    for name in METHODS:
        monkeypatch.setitem(dispatch.SOLVERS, name, fake(zeros, calls=calls, name=name))
    last = chain[-1]
    monkeypatch.setitem(dispatch.SOLVERS, last, fake(exact, calls=calls, name=last))
    x, info = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method=method))
    assert [c[0] for c in calls] == chain
    assert [a["solver"] for a in info.attempts] == chain
    assert info.solver == last and info.requested == method
    assert info.converged_by in ("tolerance", "rounding floor")


def test_no_direct_fallback_on_a_huge_region(monkeypatch):
    g, f = small_region()
    calls = []
    monkeypatch.setattr(dispatch, "DIRECT_LIMIT", g.n - 1)
    for name in METHODS:
        monkeypatch.setitem(dispatch.SOLVERS, name, fake(zeros, calls=calls, name=name))
    with pytest.raises(ConvergenceError):
        solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="sor"))
    assert [c[0] for c in calls] == ["sor", "multigrid"]
    calls.clear()
    with pytest.raises(ConvergenceError):     # asked for, it runs whatever the size
        solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="direct"))
    assert [c[0] for c in calls] == ["direct", "multigrid"]


def test_a_result_that_is_not_finite_never_counts(monkeypatch):
    g, f = small_region()
    monkeypatch.setitem(dispatch.SOLVERS, "direct", fake(lambda graph, f: np.full(graph.n,
                                                                                  np.nan)))
    monkeypatch.setitem(dispatch.SOLVERS, "multigrid", fake(zeros))
    with pytest.raises(ConvergenceError):
        solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="direct"))


def test_update_norm_counts_only_for_the_requested_solver_and_the_update_stop(monkeypatch):
    g, f = small_region()
    monkeypatch.setitem(dispatch.SOLVERS, "sor", fake(zeros, update_norm=1e-5))
    monkeypatch.setitem(dispatch.SOLVERS, "multigrid", fake(zeros, update_norm=1e-5))
    monkeypatch.setitem(dispatch.SOLVERS, "direct", fake(zeros, update_norm=1e-5))
    x, info = solve_system(g.rows, g.cols, g.edges, f,
                           SolverOptions(method="sor", stop="update", mu=1e-3))
    assert info.converged_by == "update norm (Eq. 27)" and info.solver == "sor"
    assert info.residual > 0.5                 # the residual test alone would have failed
    assert info.as_dict()["update_norm"] == 1e-5
    for opts in (SolverOptions(method="sor", stop="update", mu=1e-6),   # not below µ
                 SolverOptions(method="sor", stop="update"),            # no µ given
                 SolverOptions(method="sor", mu=1e-3)):                 # residual stop
        with pytest.raises(ConvergenceError):
            solve_system(g.rows, g.cols, g.edges, f, opts)


def test_update_norm_stop_of_the_seed():
    """The seed's GSO stopped by Eq. (27) on Figure 1, before the residual test could pass."""
    free = gallery.fig1(64)
    prob = problem(free, middle_free_cell(free))
    pot = solve_potential(prob, solver=SolverOptions(method="sor", stop="update", mu=1e-3))
    assert pot.info["converged_by"] == "update norm (Eq. 27)"
    assert pot.info["solver"] == "sor"
    region = pot.info["regions"][0]
    assert region["update_norm"] < 1e-3
    assert region["residual"] >= region["tol"]           # it did not stop on the residual
    assert [a["solver"] for a in region["attempts"]] == ["sor"]


def test_meta_reports_the_levels_and_update_norm_of_the_last_attempt_that_had_them(monkeypatch):
    g, f = small_region()
    levels = {"levels": 2}

    def mam_like(graph, f, options, *, callback=None):
        return SolveResult(x=np.zeros(graph.n), iterations=5, update_norm=0.5, levels=levels)

    monkeypatch.setitem(dispatch.SOLVERS, "mam", mam_like)
    monkeypatch.setitem(dispatch.SOLVERS, "multigrid", fake(zeros))
    monkeypatch.setitem(dispatch.SOLVERS, "direct", fake(exact))
    x, info = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="mam"))
    assert info.solver == "direct" and info.iterations == 3
    assert info.levels is levels and info.update_norm == 0.5
    meta = info.as_dict()
    assert set(meta) == META_KEYS
    assert [a["iterations"] for a in meta["attempts"]] == [5, 3, 3]


def test_meta_keys_and_an_unmeasured_update_norm():
    g, f = small_region()
    x, info = solve_system(g.rows, g.cols, g.edges, f)
    assert isinstance(info, SolveInfo)
    meta = info.as_dict()
    assert set(meta) == META_KEYS
    assert meta["update_norm"] is None and meta["levels"]["kinds"][-1] == "direct"
    assert meta["solver"] == "multigrid" and meta["requested"] == "auto"


@pytest.mark.parametrize("method", ["mam", "sor"])
def test_a_residual_stalled_at_the_float64_floor_ends_the_iteration(method):
    """With the tolerance below the floor the residual can never pass; the iteration stops
    once it has stalled within twice the floor (not after max_iter: 2000 MAM cycles, 20000
    SOR sweeps), and solve_system judges the result by its own rule."""
    free = gallery.rooms(48, 48, seed=1)
    g = grid_graph(largest_component(free))
    f = rhs(g.n, sink=0)
    x, info = solve_system(g.rows, g.cols, g.edges, f,
                           SolverOptions(method=method, tol=1e-30))
    first = info.attempts[0]
    assert first["solver"] == method
    assert first["iterations"] < (100 if method == "mam" else 10000)
    assert first["residual"] <= 2.0 * first["residual_floor"]
    assert info.converged_by == "rounding floor"
    assert info.residual <= info.residual_floor
    if method == "mam":     # MAM's stall lies on the floor itself; SOR's may hand over
        assert info.solver == "mam"
