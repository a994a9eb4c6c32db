"""Tracing: the seed's equations on hand-made fields, validity, length, speed."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.descent import (
    REACHED,
    START_BLOCKED,
    UNREACHABLE,
    DescentField,
    _walk_cells,
    plan,
)
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.potential import Potential, solve_potential
from fluidplan.core.problem import Endpoint, Problem, Robot, SpeedOptions
from tests.helpers import check_path, octile_distances

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "movingai"
METHODS = ("shortest", "sfm", "fdc", "streamline")


def field_potential(phi: np.ndarray, sink) -> Potential:
    free = np.isfinite(phi)
    grid = OccupancyGrid.from_free(free)
    return Potential(phi=phi, grid=grid, frame=Frame.for_grid(grid),
                     sinks=(Endpoint(float(sink[1]), float(sink[0]), -1.0),))


def solved(free, goal):
    grid = OccupancyGrid.from_free(free)
    return solve_potential(Problem(grid=grid, frame=Frame.for_grid(grid),
                                   sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),)))


def cells_of(field, start, method="sfm", rho=3.0):
    seqs, _, ok = _walk_cells(field, np.array([start[0] * field.w + start[1]]), method, rho,
                              1000)
    return [divmod(int(v), field.w) for v in seqs[0]], ok[0]


# -- Eq. (19)-(21): SFM ---------------------------------------------------------------

def test_sfm_takes_the_steepest_distance_weighted_drop():
    phi = np.array([[9.0, 9.0, 9.0],
                    [9.0, 5.0, 4.2],
                    [9.0, 3.0, 9.0]])
    f = DescentField(phi, [(2, 1)])
    g = f.neighbour_drops(np.array([1]), np.array([1]))[0]
    # moves: E, N, W, S, NE, NW, SW, SE; xi = 1 on axes, 1/sqrt(2) on diagonals (Eq. 21)
    np.testing.assert_allclose(g[[0, 3]], [0.8, 2.0])
    np.testing.assert_allclose(g[4], (5.0 - 9.0) / math.sqrt(2))
    assert f.succ[1 * 3 + 1] == 2 * 3 + 1                       # Eq. (19): argmax is S


def test_diagonal_steps_never_cut_corners():
    # the lowest neighbour is diagonal, but one of its side cells is blocked
    phi = np.array([[np.nan, 0.0],
                    [5.0, 4.0]])
    f = DescentField(phi, [(0, 1)])
    assert f.succ[1 * 2 + 0] == 1 * 2 + 1                       # E, not the diagonal NE
    g = f.neighbour_drops(np.array([1]), np.array([0]))[0]
    assert g[4] == -np.inf


def test_sfm_descends_strictly_property_4():
    free = gallery.caves(64, 64, seed=3)
    goal = tuple(np.argwhere(free)[100])
    pot = solved(free, goal)
    f = DescentField(pot.phi, [goal])
    rng = np.random.default_rng(0)
    for r, c in np.argwhere(free)[rng.choice(free.sum(), 40, replace=False)]:
        cells, ok = cells_of(f, (r, c))
        assert ok
        vals = [pot.phi[rr, cc] for rr, cc in cells]
        assert all(a > b for a, b in zip(vals, vals[1:], strict=False))     # Eq. (16)
        assert cells[-1] == goal


# -- Eq. (22)-(24): FDC -------------------------------------------------------------------

def test_fdc_stretches_ambiguous_candidates():
    # from P = (5, 1) the E and SE candidates tie in one step (same xi-weighted drop), but
    # stretched along their own directions the diagonal line falls much faster.  M = 48
    # allows floor(M / 16) = 3 stretches.
    h, w = 11, 48
    phi = np.zeros((h, w))
    rr, cc = np.mgrid[0:h, 0:w]
    phi += 100.0 - 2.0 * cc                     # a gentle slope to the east everywhere
    phi[(rr - 5) == (cc - 1)] -= 1.0 * (cc[(rr - 5) == (cc - 1)] - 1) ** 2  # the diagonal dives
    p = (5, 1)
    e = phi[5, 2]
    phi[6, 2] = phi[5, 1] - (phi[5, 1] - e) * math.sqrt(2)   # tie: xi * drop equal
    sink = (10, 6)
    phi[sink] = phi.min() - 1
    f = DescentField(phi, [sink])
    g = f.neighbour_drops(np.array([5]), np.array([1]))[0]
    assert abs(g[0] - g[7]) < 1e-9                         # E and SE tie
    sfm_next = int(f.succ[p[0] * w + p[1]])
    fdc_next = int(f.fdc_next(np.array([p[0] * w + p[1]]), rho=3.0)[0])
    assert divmod(sfm_next, w) == (5, 2)                   # SFM: the first of the tie (E)
    assert divmod(fdc_next, w) == (6, 2)                   # FDC: the line that falls faster


def test_fdc_threshold_is_eq_22():
    phi = np.full((5, 5), 10.0)
    phi[2, 2] = 6.0
    phi[2, 3] = 5.0          # drop 1.0 east
    phi[3, 2] = 5.05         # drop 0.95 south
    phi[4, 4] = 0.0
    f = DescentField(phi, [(4, 4)])
    # epsilon = |phi(P)| / (rho M) = 6 / (rho * 5): rho = 1 -> 1.2 (ambiguous), rho = 20 -> 0.06
    assert f.fdc_next(np.array([2 * 5 + 2]), rho=20.0)[0] == 2 * 5 + 3
    assert f.fdc_next(np.array([2 * 5 + 2]), rho=1.0)[0] in (2 * 5 + 3, 3 * 5 + 2)


# -- Property 2: flat regions ---------------------------------------------------------------

def test_escape_from_a_flat_plateau():
    phi = np.full((7, 7), 50.0)              # a plateau with no descent at all
    phi[6, :] = np.linspace(40.0, 0.0, 7)    # and a falling row at the bottom
    f = DescentField(phi, [(6, 6)])
    cells, ok = cells_of(f, (1, 1))
    assert ok and cells[-1] == (6, 6)
    route = f.escape_route(1 * 7 + 1)
    assert divmod(route[-1], 7)[0] == 6      # the nearest lower ring is the bottom row


def test_point_model_dead_ends_are_escaped_not_stuck():
    # 1-wide dead-end corridors are exactly flat in the point model (DESIGN-NOTES §3)
    free = gallery.maze(41, 41, corridor=1, wall=1, seed=2)
    cells = np.argwhere(free)
    goal, src = tuple(cells[0]), cells[-1]
    grid = OccupancyGrid.from_free(free)
    prob = Problem(grid=grid, frame=Frame.for_grid(grid),
                   sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),),
                   source_model="point", robots=(Robot("s", float(src[1]), float(src[0])),))
    pot = solve_potential(prob)
    starts = [(float(c), float(r)) for r, c in cells[::7]]
    for method in METHODS:
        paths = plan(pot, starts, method=method)
        assert all(p.status == REACHED for p in paths), method
        for p in paths:
            assert check_path(free, p.x, p.y, goal=goal) == []


# -- statuses and reuse --------------------------------------------------------------------------

def test_statuses_for_bad_starts():
    free = np.zeros((10, 20), bool)
    free[1:9, 1:9] = True
    free[1:9, 11:19] = True
    pot = solved(free, (4, 4))
    paths = plan(pot, [(2, 2), (0, 0), (50, 3), (15, 4)])
    assert [p.status for p in paths] == [REACHED, START_BLOCKED, START_BLOCKED, UNREACHABLE]


def test_batch_equals_one_by_one():
    free = gallery.rooms(96, 96, seed=4)
    pot = solved(free, tuple(np.argwhere(free)[50]))
    starts = [(float(c), float(r)) for r, c in np.argwhere(free)[::400]]
    batch = plan(pot, starts)
    for s, p in zip(starts, batch, strict=True):
        (q,) = plan(pot, [s])
        np.testing.assert_array_equal(p.x, q.x)
        np.testing.assert_array_equal(p.y, q.y)


# -- quality on generated families (the thresholds, for the default method) --------------

@pytest.fixture(scope="module", params=sorted(gallery.FAMILIES))
def family_case(request):
    name = request.param
    free = gallery.FAMILIES[name](160, 160, 21)
    rows, cols = gallery.random_free_cells(free, 121, seed=5)
    goal = (int(rows[0]), int(cols[0]))
    starts = [(float(c), float(r)) for r, c in zip(rows[1:], cols[1:], strict=True)]
    return name, free, goal, starts, solved(free, goal), octile_distances(free, goal)


def test_default_method_is_valid_and_short(family_case):
    name, free, goal, starts, pot, opt = family_case
    paths = pot.plan(starts)
    ratios = []
    for (x, y), p in zip(starts, paths, strict=True):
        assert p.status == REACHED, (name, p.name)
        assert check_path(free, p.x, p.y, goal=goal) == [], name
        if opt[int(y), int(x)] > 0:
            ratios.append(p.length() / opt[int(y), int(x)])
    ratios = np.array(ratios)
    assert np.median(ratios) <= 1.15, (name, np.median(ratios))
    assert np.percentile(ratios, 95) <= 1.5, (name, np.percentile(ratios, 95))


@pytest.mark.parametrize("method", ["sfm", "fdc", "streamline"])
@pytest.mark.parametrize("tighten", [False, True])
def test_every_method_is_valid(family_case, method, tighten):
    name, free, goal, starts, pot, _ = family_case
    paths = plan(pot, starts[:40], method=method, tighten_paths=tighten)
    for p in paths:
        assert p.status == REACHED, (name, method)
        assert check_path(free, p.x, p.y, goal=goal) == [], (name, method)


def _read_scen(path):
    rows = []
    for line in path.read_text().splitlines()[1:]:
        parts = line.split()
        if len(parts) >= 9:
            rows.append((int(parts[4]), int(parts[5]), int(parts[6]), int(parts[7]),
                         float(parts[8])))
    return rows


def test_longest_movingai_problems():
    from fluidplan.io.maps import load_map

    m = load_map(FIXTURES / "den520d.map")
    free = m.grid.free
    problems = sorted(_read_scen(FIXTURES / "den520d.map.scen"), key=lambda p: -p[4])[:12]
    ratios = []
    for sx, sy, gx, gy, opt in problems:
        pot = solved(free, (gy, gx))
        (p,) = pot.plan([(float(sx), float(sy))])
        assert p.status == REACHED
        assert check_path(free, p.x, p.y, goal=(gy, gx)) == []
        ratios.append(p.length() / opt)
    assert np.median(ratios) <= 1.15, ratios


# -- Eq. (25): speed control, shown on the output ------------------------------------------------

def test_speed_profile_start_channel_open_goal():
    # an open room, a long 3-wide channel, another open room with the goal
    free = np.zeros((41, 121), bool)
    free[1:40, 1:40] = True
    free[19:22, 40:81] = True
    free[1:40, 81:120] = True
    goal = (20, 110)
    pot = solved(free, goal)
    (p,) = pot.plan([(5.0, 20.0)], speed=SpeedOptions(alpha=1.0, min=0.05, max=1.0))
    assert p.status == REACHED
    x, v = p.x, p.speed
    start = v[x < 7].mean()
    room = v[(x > 15) & (x < 30)].mean()
    channel = v[(x > 50) & (x < 70)].mean()
    last = v[-1]
    assert start < room            # starts gently
    assert channel < room          # slow in the narrow channel, fast in the open room
    assert last < 0.5 * room       # slows down at the goal
    dt = np.diff(p.time)
    ds = np.hypot(np.diff(p.x), np.diff(p.y))
    np.testing.assert_allclose(dt, ds / v[1:], rtol=1e-9)   # time integrates ds / v
