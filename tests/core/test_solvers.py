"""The Neumann-Poisson solvers: hand-computed grids, agreement, accuracy, rates."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.laplacian import grid_graph
from fluidplan.core.potential import solve_potential
from fluidplan.core.problem import Endpoint, Problem, Robot, SolverOptions
from fluidplan.core.solvers import multigrid as mg
from fluidplan.core.solvers import relative_residual, solve_system
from fluidplan.core.solvers.krylov import fcg
from fluidplan.errors import ConvergenceError, ModelError
from tests.core.solvers.common import middle_free_cell, problem
from tests.helpers import largest_component, stencil_laplacian, stencil_laplacian_fast

SOLVERS = ["direct", "multigrid", "sor", "mam"]


# -- hand-computed -------------------------------------------------------------------

@pytest.mark.parametrize("method", SOLVERS)
def test_corridor_of_three_by_hand(method):
    # cells 0,1,2 in a row, sink at 0, distributed: each cell emits 1/3, sink drains 1.
    # flux 2->1 is 1/3, flux 1->0 is 2/3, so phi = [0, 2/3, 1].
    free = np.zeros((3, 5), bool)
    free[1, 1:4] = True
    pot = solve_potential(problem(free, (1, 1)), solver=SolverOptions(method=method))
    np.testing.assert_allclose(pot.phi[1, 1:4], [0.0, 2 / 3, 1.0], atol=1e-9)
    assert np.isnan(pot.phi[0]).all() and np.isnan(pot.phi[1, 0])


def test_point_source_corridor_by_hand():
    # a point source at the far end: all flux 1 passes each face, phi rises by 1 per cell
    free = np.zeros((3, 6), bool)
    free[1, 1:5] = True
    grid = OccupancyGrid.from_free(free)
    prob = Problem(grid=grid, frame=Frame.for_grid(grid), sinks=(Endpoint(1, 1, -1.0),),
                   source_model="point", robots=(Robot("a", 4, 1),))
    pot = solve_potential(prob)
    np.testing.assert_allclose(pot.phi[1, 1:5], [0, 1, 2, 3], atol=1e-9)
    assert pot.sources[0].rate == pytest.approx(1.0)


def test_two_by_two_room_symmetry():
    free = np.ones((2, 2), bool)
    pot = solve_potential(problem(free, (0, 0)), solver=SolverOptions(method="direct"))
    # each cell emits 1/4; by symmetry the two neighbours of the sink are equal
    assert pot.phi[0, 1] == pytest.approx(pot.phi[1, 0])
    assert pot.phi[1, 1] > pot.phi[0, 1] > pot.phi[0, 0] == 0.0
    lap = stencil_laplacian(pot.phi, free)
    np.testing.assert_allclose(lap[[0, 1, 1], [1, 0, 1]], 0.25, atol=1e-12)


# -- the model --------------------------------------------------------------------------

def test_unbalanced_rates_are_refused():
    free = np.ones((5, 5), bool)
    grid = OccupancyGrid.from_free(free)
    prob = Problem(grid=grid, frame=Frame.for_grid(grid), sinks=(Endpoint(0, 0, -1.0),),
                   sources=(Endpoint(4, 4, 2.0),), source_model="point",
                   explicit_sources=True)
    with pytest.raises(ModelError, match="sum to zero"):
        solve_potential(prob)


def test_point_model_without_sources_is_refused():
    free = np.ones((5, 5), bool)
    with pytest.raises(ModelError, match="point model needs a source"):
        solve_potential(problem(free, (0, 0), source_model="point"))


def test_only_the_goal_region_is_solved():
    free = np.zeros((5, 9), bool)
    free[1:4, 1:4] = True
    free[1:4, 5:8] = True
    pot = solve_potential(problem(free, (2, 2)))
    assert np.isfinite(pot.phi[1:4, 1:4]).all()
    assert np.isnan(pot.phi[1:4, 5:8]).all()
    assert pot.info["constant"].startswith("phi = 0")
    assert pot.phi[2, 2] == 0.0


# -- agreement and accuracy on generated maps ----------------------------------------------

@pytest.mark.parametrize("family", sorted(gallery.FAMILIES))
def test_solvers_agree_with_direct(family):
    free = gallery.FAMILIES[family](64, 64, 5)
    prob = problem(free, middle_free_cell(free))
    ref = solve_potential(prob, solver=SolverOptions(method="direct")).phi
    scale = np.nanmax(np.abs(ref))
    for method in ("multigrid", "sor", "mam"):
        phi = solve_potential(prob, solver=SolverOptions(method=method)).phi
        assert np.nanmax(np.abs(phi - ref)) <= 1e-6 * scale, method


def _sizes():
    out = []
    for fam in sorted(gallery.FAMILIES):
        out.append(pytest.param(fam, 256, id=f"{fam}-256"))
        marks = [] if fam in ("maze1", "maze3") else [pytest.mark.slow]
        out.append(pytest.param(fam, 1024, id=f"{fam}-1024", marks=marks))
    return out


@pytest.mark.parametrize("family, size", _sizes())
def test_distributed_emission_is_exact(family, size):
    free = gallery.FAMILIES[family](size, size, 11)
    goal = middle_free_cell(free)
    pot = solve_potential(problem(free, goal))
    n = free.sum()
    emission = 1.0 / n
    lap = stencil_laplacian_fast(pot.phi, free)
    lap[goal] += 1.0  # the sink drains b = 1 on top of its own emission
    err = np.nanmax(np.abs(lap[free] - emission))
    assert err <= 1e-3 * emission, f"{family}: error {err / emission:.2e} of the emission"
    assert pot.info["residual"] < 1e-10 or pot.info["converged_by"] == "rounding floor"


def test_point_model_is_harmonic_off_the_sources():
    free = gallery.rooms(96, 96, seed=2)
    cells = np.argwhere(free)
    goal = tuple(cells[10])
    starts = [cells[-5], cells[len(cells) // 2]]
    grid = OccupancyGrid.from_free(free)
    robots = tuple(Robot(f"r{i}", float(c), float(r)) for i, (r, c) in enumerate(starts))
    prob = Problem(grid=grid, frame=Frame.for_grid(grid),
                   sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),),
                   source_model="point", robots=robots)
    pot = solve_potential(prob)
    lap = stencil_laplacian_fast(pot.phi, free)
    expect = np.zeros(free.shape)
    expect[goal] = -1.0
    for r, c in starts:
        expect[r, c] += 0.5
    assert np.nanmax(np.abs(lap[free] - expect[free])) <= 1e-8


@pytest.mark.parametrize("family", sorted(gallery.FAMILIES))
def test_no_pits_in_the_distributed_model(family):
    free = gallery.FAMILIES[family](256, 256, 3)
    goal = middle_free_cell(free)
    phi = solve_potential(problem(free, goal)).phi
    p = np.pad(np.where(free, phi, np.inf), 1, constant_values=np.inf)
    c = p[1:-1, 1:-1]
    lowest = np.minimum.reduce([p[2:, 1:-1], p[:-2, 1:-1], p[1:-1, 2:], p[1:-1, :-2]])
    pits = free & ~(lowest < c)
    pits[goal] = False
    assert not pits.any(), f"{pits.sum()} cells without a lower 4-neighbour"


# -- convergence rates (pyamg's style: rate, not exact floats) ---------------------------------

@pytest.mark.parametrize("family", sorted(gallery.FAMILIES))
def test_multigrid_convergence_rate(family):
    free = gallery.FAMILIES[family](256, 256, 7)
    g = grid_graph(free)
    n = g.n
    f = np.full(n, 1.0 / n)
    f[n // 2] -= 1.0
    h = mg.build_hierarchy(g.rows, g.cols, g.edges)
    x, it, hist = fcg(h.matvec, h.to_internal_order(f), h.apply, tol=1e-10, maxiter=100)
    rate = (hist[-1] / hist[0]) ** (1.0 / max(it, 1))
    assert rate < 0.5, f"{family}: rate {rate:.3f} over {it} iterations"
    assert relative_residual(g.edges, f, h.to_caller_order(x)) < 1e-9


def test_direct_agrees_on_a_maze_with_1_wide_corridors():
    free = gallery.maze(63, 63, corridor=1, wall=1, seed=4)
    g = grid_graph(free)
    n = g.n
    f = np.full(n, 1.0 / n)
    f[0] -= 1.0
    x1, info1 = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="multigrid"))
    x2, info2 = solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="direct"))
    np.testing.assert_allclose(x1, x2, rtol=0, atol=1e-8 * np.abs(x2).max())
    assert info1.solver == "multigrid"


def test_update_norm_stop_of_the_seed():
    free = gallery.fig1(64)
    prob = problem(free, middle_free_cell(free))
    pot = solve_potential(prob, solver=SolverOptions(method="sor", stop="update", mu=1e-3))
    assert pot.info["converged_by"] in ("update norm (Eq. 27)", "tolerance")
    assert pot.info["regions"][0]["update_norm"] < 1e-3


def test_a_solver_that_cannot_converge_raises(monkeypatch):
    import fluidplan.core.solvers as solvers

    free = gallery.rooms(40, 40, seed=1)
    g = grid_graph(free)
    f = np.full(g.n, 1.0 / g.n)
    f[0] -= 1.0

    def broken(*args, **kwargs):
        return np.zeros(g.n), 3, None

    monkeypatch.setattr(solvers, "_multigrid", broken)
    monkeypatch.setattr(solvers, "_direct", lambda edges, f: np.zeros(f.size))
    with pytest.raises(ConvergenceError, match="residual 1.0"):
        solve_system(g.rows, g.cols, g.edges, f, SolverOptions(method="multigrid"))


# -- property: random maps ------------------------------------------------------------------

@st.composite
def random_maps(draw):
    h = draw(st.integers(3, 14))
    w = draw(st.integers(3, 14))
    bits = draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))
    free = largest_component(np.array(bits, bool).reshape(h, w))
    if free.sum() < 2:
        free[0, 0] = free[0, 1] = True
        free = largest_component(free)
    k = draw(st.integers(0, int(free.sum()) - 1))
    return free, tuple(int(v) for v in np.argwhere(free)[k])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps())
def test_property_solvers_agree_on_random_maps(case):
    free, goal = case
    prob = problem(free, goal)
    ref = solve_potential(prob, solver=SolverOptions(method="direct")).phi
    scale = max(np.nanmax(np.abs(ref)), 1e-300)
    for method in ("multigrid", "sor"):
        phi = solve_potential(prob, solver=SolverOptions(method=method)).phi
        assert np.nanmax(np.abs(phi - ref)) <= 1e-6 * scale
    lap = stencil_laplacian(ref, free)
    lap[goal] += 1.0
    np.testing.assert_allclose(lap[free], 1.0 / free.sum(), atol=1e-9)


@pytest.mark.parametrize("size", [64, 128, 256])
def test_mam_rate_is_independent_of_the_grid(size):
    """The seed's four-grid MAM: pyamg-style rate check, not exact floats."""
    from fluidplan.core.solvers.mam import build_mam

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
    from fluidplan.core.solvers.mam import build_mam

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


def test_sor_runs_on_its_own():
    from fluidplan.core.solvers.sor import sor

    g = grid_graph(gallery.forest(64, 64, seed=3))
    f = np.full(g.n, 1.0 / g.n)
    f[g.n // 2] -= 1.0
    xs, its, res, _ = sor(g.rows, g.cols, g.edges, f, omega=1.9, tol=1e-8, maxiter=20000,
                          residual=lambda v: relative_residual(g.edges, f, v))
    assert res < 1e-8


@pytest.mark.parametrize("method", ["mam", "sor"])
def test_a_residual_stalled_at_the_float64_floor_ends_the_iteration(method):
    """With the tolerance below the floor the residual can never pass; the iteration stops
    once it has stalled within twice the floor (not after max_iter: 2000 MAM cycles, 20000
    SOR sweeps), and solve_system judges the result by its own rule."""
    free = gallery.rooms(48, 48, seed=1)
    g = grid_graph(largest_component(free))
    f = np.full(g.n, 1.0 / g.n)
    f[0] -= 1.0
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
