"""The batch planner: statuses, batches, every method on generated and MovingAI maps, speed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.core.path import Status
from fluidplan.core.planner import MissingShapeError, Planner, plan
from fluidplan.core.problem import PlannerOptions, Robot, SpeedOptions
from fluidplan.core.shapes import Shape
from tests.builders import robots_at, solved_on
from tests.helpers import check_path, octile_distances

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "movingai"
METHODS = ("shortest", "descent", "sfm", "fdc", "streamline")


def test_point_model_dead_ends_are_escaped_not_stuck():
    # 1-wide dead-end corridors are exactly flat in the point model (DESIGN-NOTES §3)
    free = gallery.maze(41, 41, corridor=1, wall=1, seed=2)
    cells = np.argwhere(free)
    goal, src = tuple(int(v) for v in cells[0]), cells[-1]
    sol = solved_on(free, goal, source_model="point",
                    robots=(Robot("s", float(src[1]), float(src[0])),))
    starts = robots_at([(float(c), float(r)) for r, c in cells[::7]])
    for method in METHODS:
        paths = plan(sol, starts, PlannerOptions(method=method))
        assert all(p.status == Status.REACHED for p in paths), method
        for p in paths:
            assert check_path(free, p.x, p.y, goal=goal) == []


# -- statuses and reuse --------------------------------------------------------------------------

def test_statuses_for_bad_starts():
    free = np.zeros((10, 20), bool)
    free[1:9, 1:9] = True
    free[1:9, 11:19] = True
    sol = solved_on(free, (4, 4))
    paths = plan(sol, robots_at([(2, 2), (0, 0), (50, 3), (15, 4)]))
    assert [p.status for p in paths] == [Status.REACHED, Status.START_BLOCKED,
                                         Status.OFF_MAP, Status.UNREACHABLE]
    assert [p.reason for p in paths] == ["", "the start lies on an obstacle (cell col=0, row=0)",
                                         "the start is off the map (20 x 10 cells)",
                                         "the start's free region holds no goal"]
    assert [p.name for p in paths] == ["start1", "start2", "start3", "start4"]
    # an unreached start keeps its start as its one pose
    assert [(p.x.tolist(), p.y.tolist()) for p in paths[1:]] == [([0.0], [0.0]), ([50.0], [3.0]),
                                                                 ([15.0], [4.0])]


def test_batch_equals_one_by_one():
    free = gallery.rooms(96, 96, seed=4)
    sol = solved_on(free, tuple(int(v) for v in np.argwhere(free)[50]))
    starts = robots_at([(float(c), float(r)) for r, c in np.argwhere(free)[::400]])
    batch = plan(sol, starts)
    planner = Planner(sol)
    for s, p in zip(starts, batch, strict=True):
        (q,) = planner.plan([s])
        np.testing.assert_array_equal(p.x, q.x)
        np.testing.assert_array_equal(p.y, q.y)


# -- quality on generated families (the thresholds, for the default method) --------------

@pytest.fixture(scope="module", params=sorted(gallery.FAMILIES))
def family_case(request):
    name = request.param
    free = gallery.FAMILIES[name](160, 160, 21)
    rows, cols = gallery.random_free_cells(free, 121, seed=5)
    goal = (int(rows[0]), int(cols[0]))
    starts = robots_at([(float(c), float(r)) for r, c in zip(rows[1:], cols[1:], strict=True)])
    return name, free, goal, starts, solved_on(free, goal), octile_distances(free, goal)


def test_default_method_is_valid_and_short(family_case):
    name, free, goal, starts, sol, opt = family_case
    paths = plan(sol, starts)
    ratios = []
    for s, p in zip(starts, paths, strict=True):
        assert p.status == Status.REACHED, (name, p.name)
        assert check_path(free, p.x, p.y, goal=goal) == [], name
        if opt[int(s.y), int(s.x)] > 0:
            ratios.append(p.length() / opt[int(s.y), int(s.x)])
    ratios = np.array(ratios)
    assert np.median(ratios) <= 1.15, (name, np.median(ratios))
    assert np.percentile(ratios, 95) <= 1.5, (name, np.percentile(ratios, 95))


@pytest.mark.parametrize("method", ["sfm", "fdc", "streamline"])
@pytest.mark.parametrize("tighten", [False, True])
def test_every_method_is_valid(family_case, method, tighten):
    name, free, goal, starts, sol, _ = family_case
    paths = plan(sol, starts[:40], PlannerOptions(method=method, tighten=tighten))
    for p in paths:
        assert p.status == Status.REACHED, (name, method)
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
        (p,) = plan(solved_on(free, (gy, gx)), robots_at([(sx, sy)]))
        assert p.status == Status.REACHED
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
    (p,) = plan(solved_on(free, goal), robots_at([(5.0, 20.0)]),
                speed=SpeedOptions(alpha=1.0, min=0.05, max=1.0))
    assert p.status == Status.REACHED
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


def test_a_shape_the_solution_lacks_is_refused_not_solved():
    free = np.ones((20, 20), bool)
    sol = solved_on(free, (10, 10))
    rect = Shape("rectangle", length=4, width=2)
    with pytest.raises(MissingShapeError, match="rectangle"):
        plan(sol, [Robot("cart", 3.0, 3.0, 0.0, rect)])
    assert sol.shapes == {}                          # nothing was solved on the way
