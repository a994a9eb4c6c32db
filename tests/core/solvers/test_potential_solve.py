"""Every solver through ``solve_potential``: hand-computed grids, the model, agreement
with the direct solve, and the accuracy of the emission on generated maps."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.potential import solve_potential
from fluidplan.core.problem import Endpoint, Problem, Robot, SolverOptions
from fluidplan.errors import ModelError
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
                   sources=(Endpoint(4, 4, 2.0),), source_model="point")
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
