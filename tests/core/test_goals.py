"""Several goals on one map: one solve each, the goal-independent setup built once."""

from __future__ import annotations

import math

import numpy as np

from fluidplan.core.problem import Robot, SolverOptions
from fluidplan.core.shapes import Shape
from fluidplan.core.solution import NOT_SOLVED, snap_goal, solve
from fluidplan.core.solvers import multigrid
from fluidplan.core.solvers.multigrid import build as mg_build
from tests.builders import problem_on, three_rooms

GOALS = [(20.0, 10.0), (50.0, 20.0), (60.0, 60.0)]


def test_each_goal_is_solved_as_on_its_own_and_the_hierarchy_is_built_once(monkeypatch):
    free = three_rooms()
    calls = []
    real = mg_build.build_hierarchy

    def counting(rows, cols, edges, *args, **kwargs):
        calls.append(rows.size)
        return real(rows, cols, edges, *args, **kwargs)

    monkeypatch.setattr(multigrid, "build_hierarchy", counting)
    rect = Shape("rectangle", length=10, width=3)
    robots = [Robot("r", 12.0, 20.0, 90.0, rect),
              Robot("q", 12.0, 20.0, 90.0, rect, goal=GOALS[0])]
    sol = solve(problem_on(free, (10, 10), robots=robots,
                           solver=SolverOptions(method="multigrid", tol=1e-12)),
                goals=GOALS)
    assert [s.goal for s in sol.by_goal] == [(10.0, 10.0)] + GOALS
    # the rectangle is solved for the goals its robots head to, its space kept for the rest
    assert [s.shapes[rect.key].reason == NOT_SOLVED for s in sol.by_goal] == [
        False, False, True, True]
    assert sol.by_goal[3].shapes[rect.key].cfree is sol.shapes[rect.key].cfree
    # one hierarchy for the map's free cells, one for the rectangle's C-space: 2, not 6
    assert len(calls) == 2, calls
    # each goal's potential is the one an independent solve (sparse LU) gives
    for s in sol.by_goal:
        alone = solve(problem_on(free, (int(s.goal[1]), int(s.goal[0])),
                                 solver=SolverOptions(method="direct")))
        a, b = s.point.phi, alone.point.phi
        assert np.array_equal(np.isfinite(a), np.isfinite(b))
        ok = np.isfinite(a)
        assert np.max(np.abs(a[ok] - b[ok])) <= 1e-6 * np.max(np.abs(b[ok]))


def test_snap_goal_is_the_nearest_cell_within_the_tolerance():
    rng = np.random.default_rng(5)
    for _ in range(200):
        space = rng.random((12, 15)) < 0.2
        x, y = rng.uniform(-1, 16), rng.uniform(-1, 13)
        t = rng.uniform(0, 6)
        got = snap_goal(space, (x, y), t)
        r0, c0 = math.floor(y + 0.5), math.floor(x + 0.5)
        if 0 <= r0 < 12 and 0 <= c0 < 15 and space[r0, c0]:
            assert got == (x, y)
            continue
        cands = sorted((math.hypot(c - x, r - y), r, c) for r in range(12) for c in range(15)
                       if space[r, c] and math.hypot(c - x, r - y) <= t)
        assert got == (None if not cands else (float(cands[0][2]), float(cands[0][1])))
